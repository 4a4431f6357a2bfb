//! What the engine tells observers, and the cheap fingerprint of it.
//!
//! Observers get every [`SimEvent`] as it happens; reports and trace writers
//! consume these and never re-derive engine state. With [`NoObserver`] the
//! calls compile away.

use crate::grid::CoreId;
use s40_core::{Picos, PortRequest};
use s40_isa::{Port, Word};

/// One end of a transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Endpoint {
    /// A core, through one of its ports.
    Core(CoreId, Port),
    /// A device, by index in the builder's order.
    Device(usize),
}

/// Something that happened at a simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimEvent {
    /// A core reached a port or io access and found no partner: it sleeps.
    Suspend {
        /// When it arrived.
        time: Picos,
        /// The core.
        core: CoreId,
        /// What it waits on.
        request: PortRequest,
    },
    /// A word moved. `start` is the later arrival, `done` the completion.
    Transfer {
        /// When both sides were there.
        start: Picos,
        /// When both resume.
        done: Picos,
        /// The writer.
        from: Endpoint,
        /// The reader.
        to: Endpoint,
        /// The word.
        value: Word,
    },
}

/// Receives the event stream.
pub trait Observer {
    /// Called for every event, in handling order.
    fn on_event(&mut self, event: &SimEvent);
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    #[inline(always)]
    fn on_event(&mut self, _: &SimEvent) {}
}

/// Two observers see every event, the first first.
impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline]
    fn on_event(&mut self, event: &SimEvent) {
        self.0.on_event(event);
        self.1.on_event(event);
    }
}

/// A 64-bit FNV-1a-style hash over every transfer (time, both ends, the word),
/// mixing one 64-bit value per step rather than one byte, which keeps it off
/// the engine's profile. Two runs with equal fingerprints moved the same words
/// between the same ends at the same times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fingerprint(pub u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Fingerprint(0xcbf2_9ce4_8422_2325)
    }
}

impl Fingerprint {
    /// Mix in one transfer.
    #[inline]
    pub fn transfer(&mut self, done: Picos, from: Endpoint, to: Endpoint, value: Word) {
        let code = |e: Endpoint| match e {
            Endpoint::Core(c, p) => (c.0 as u64) << 2 | p.index() as u64,
            Endpoint::Device(d) => 1 << 40 | d as u64,
        };
        for v in [done.0, code(from) << 20 ^ code(to), value.get() as u64] {
            self.0 = (self.0 ^ v).wrapping_mul(0x0100_0000_01b3).rotate_left(29);
        }
    }
}

impl std::fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}
