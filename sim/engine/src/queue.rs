//! [`EventQueue`]: the pending events, earliest first.
//!
//! A key packs `time << 64 | seq << 16 | target`, so one integer comparison
//! orders events by (time, sequence number), the crate's ordering contract;
//! sequence numbers are unique, so no two keys are equal.
//!
//! Why a sorted vector and not a binary heap: at most one event is pending
//! per running core plus a few device wake-ups, so the queue is short (about
//! a dozen keys through a stereo frame), and a core that resumes usually
//! posts a time among the earliest pending (its next port access is a few
//! steps away; the other keys are cores deep in computation and devices
//! waiting out their interval). Keeping the keys in descending order makes a
//! pop a `Vec::pop` and a post a short scan from the earliest end, where a
//! heap pays a full sift on both.
#[derive(Clone, Debug, Default)]
pub(crate) struct EventQueue {
    /// Pending keys, latest first.
    keys: Vec<u128>,
}

impl EventQueue {
    /// Add `key` in its place.
    #[inline]
    pub(crate) fn push(&mut self, key: u128) {
        let i = self.keys.partition_point(|&k| k > key);
        self.keys.insert(i, key);
    }

    /// Take the smallest key.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<u128> {
        self.keys.pop()
    }

    /// How many keys are pending.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.keys.len()
    }
}

#[cfg(test)]
mod tests {
    use super::EventQueue;
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;

    /// Random pushes and pops come out exactly as from a binary heap.
    #[test]
    fn pops_in_the_order_a_heap_does() {
        let mut q = EventQueue::default();
        let mut heap = BinaryHeap::new();
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for seq in 0..200_000u128 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if x % 5 < 3 {
                let key = u128::from(x % 1000) << 64 | seq << 16;
                q.push(key);
                heap.push(Reverse(key));
            } else {
                assert_eq!(q.pop(), heap.pop().map(|Reverse(k)| k));
            }
            assert_eq!(q.len(), heap.len());
        }
        while let Some(Reverse(k)) = heap.pop() {
            assert_eq!(q.pop(), Some(k));
        }
        assert_eq!(q.pop(), None);
    }
}
