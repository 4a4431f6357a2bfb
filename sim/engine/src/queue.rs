//! [`EventQueue`]: the reference engine's pending events in the crate's
//! ordering contract, (time, target): earliest first, and among equal
//! times the cores by id, then the devices. (The direct engine needs no
//! queue.)
//!
//! Why a sorted vector and not a binary heap: at most one event is pending
//! per running core plus a few device wake-ups, so the queue is short (about
//! a dozen events through a stereo frame). Kept in descending time order, a
//! pop is a `Vec::pop`, and a post is one pass that moves every earlier
//! event down a place with masks instead of branches: where a new event
//! lands is data no branch predictor can guess, and on a stereo frame the
//! misses of a heap's sifts (or of a binary search) cost more than the pass.
//! An event is one 64-bit key, `time << 16 | target`, whose order is the
//! contract's, so the comparison is one 64-bit compare (two equal keys, a
//! device's wake-ups posted twice for one time, are interchangeable). That
//! holds times below [`HORIZON`]: the builder refuses a step limit past it,
//! and the engine posts every event after the limit (which only ends the
//! run) at the limit + 1 ps. Targets fit the 16 bits: a profile has at most
//! 4096 cores, and devices sit one to an outward port.
//!
//! The last event posted waits in a staging slot and enters the vector only
//! when the next one is posted: when it is the earliest of all (about one
//! pop in eight on a stereo frame), the pop takes it straight from the slot
//! and it is never inserted.

use s40_core::Picos;

/// Event times stay below 2^48 ps (281 s of chip time).
pub(crate) const HORIZON: Picos = Picos(1 << 48);

/// Pending events: the last posted in `staged`, the others latest first as
/// keys `time << 16 | target`.
#[derive(Clone, Debug, Default)]
pub(crate) struct EventQueue {
    staged: Option<(u64, u32)>,
    keys: Vec<u64>,
}

impl EventQueue {
    /// Post an event for `target` at `time`.
    #[inline]
    pub(crate) fn push(&mut self, time: Picos, target: u32) {
        if let Some((t, target)) = self.staged.replace((time.0, target)) {
            self.insert(t, target);
        }
    }

    /// Put an event into the vector in its place.
    #[inline]
    fn insert(&mut self, t: u64, target: u32) {
        // The key has 48 bits of time and 16 of target: beyond, it would wrap.
        assert!(t < HORIZON.0 && target <= 0xFFFF, "an event past the horizon or for target {target}");
        let key = t << 16 | u64::from(target);
        let n = self.keys.len();
        self.keys.push(key);
        let keys = &mut self.keys[..=n];
        let mut later = 0;
        for j in (0..n).rev() {
            let before = keys[j] <= key;
            let mask = u64::from(before).wrapping_neg();
            keys[j + 1] = (keys[j] & mask) | (keys[j + 1] & !mask);
            later += usize::from(!before);
        }
        keys[later] = key;
    }

    /// Take the earliest event, unless it is after `until`.
    #[inline]
    pub(crate) fn pop_until(&mut self, until: Picos) -> Option<(Picos, u32)> {
        if let Some((t, target)) = self.staged {
            if self.keys.last().is_none_or(|&first| (t << 16 | u64::from(target)) < first) {
                if t > until.0 {
                    return None;
                }
                self.staged = None;
                return Some((Picos(t), target));
            }
        }
        let k = *self.keys.last()?;
        if k >> 16 > until.0 {
            return None;
        }
        self.keys.pop();
        Some((Picos(k >> 16), (k & 0xFFFF) as u32))
    }

    /// Time of the earliest event.
    #[inline]
    pub(crate) fn peek_time(&self) -> Option<Picos> {
        let vec = self.keys.last().map(|&k| k >> 16);
        let staged = self.staged.map(|(t, _)| t);
        match (staged, vec) {
            (Some(a), Some(b)) => Some(Picos(a.min(b))),
            (a, b) => a.or(b).map(Picos),
        }
    }

    /// How many events are pending.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.keys.len() + usize::from(self.staged.is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::EventQueue;
    use s40_core::Picos;
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    /// Random posts and pops come out exactly as from a binary heap ordered
    /// by (time, target), with many equal times.
    #[test]
    fn pops_in_time_then_target_order() {
        let mut q = EventQueue::default();
        let mut heap = BinaryHeap::new();
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for seq in 0..200_000u64 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if x % 5 < 3 {
                let (time, target) = (x % 100, (x >> 32) as u32 & 0xFFFF);
                q.push(Picos(time), target);
                heap.push(Reverse((time, target, seq)));
            } else {
                let want = heap.pop().map(|Reverse((t, target, _))| (Picos(t), target));
                assert_eq!(q.pop_until(Picos(u64::MAX)), want);
            }
            assert_eq!(q.len(), heap.len());
        }
        while let Some(Reverse((t, target, _))) = heap.pop() {
            assert_eq!(q.pop_until(Picos(u64::MAX)), Some((Picos(t), target)));
        }
        assert_eq!(q.pop_until(Picos(u64::MAX)), None);
        q.push(Picos(5), 1);
        assert_eq!(q.pop_until(Picos(4)), None);
        assert_eq!(q.peek_time(), Some(Picos(5)));
        assert_eq!(q.pop_until(Picos(5)), Some((Picos(5), 1)));
    }
}
