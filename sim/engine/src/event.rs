//! What the engine tells observers, and the cheap fingerprint of it.
//!
//! Observers get every [`SimEvent`] as it happens, unless they ignore events
//! ([`Observer::ignores_events`]: then none, and a time now and then for a
//! progress display); reports and trace writers consume these and never
//! re-derive engine state. With [`NoObserver`] the calls compile away.

use crate::grid::CoreId;
use s40_core::{Picos, PortRequest};
use s40_isa::{Port, Word};

/// One end of a transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
///
/// By default an observer gets events in global time order (equal times in
/// the ordering contract's order), which only the reference engine gives:
/// a run with such an observer runs on it. An observer that says
/// [`Observer::any_order`] also runs with the direct engine, which hands out
/// each core's events in that core's time order but interleaves cores as it
/// resolves them.
pub trait Observer {
    /// Called for every event, in handling order.
    fn on_event(&mut self, event: &SimEvent);

    /// True when the observer takes events in any order across cores.
    fn any_order(&self) -> bool {
        false
    }

    /// The run starts again from time 0 (the direct engine met an access
    /// whose answer depends on global time and hands the run to the
    /// reference engine): forget every event seen. Called only on observers
    /// that take events in any order.
    fn restart(&mut self) {}

    /// Asked after each event [`crate::Simulation::run_until`] handles: true
    /// pauses the run there (a debugger's breakpoint on a transfer).
    fn wants_pause(&mut self) -> bool {
        false
    }

    /// True when the observer does nothing with events, so a run may go on
    /// several threads ([`crate::ChipBuilder::threads`]) without telling it,
    /// and [`crate::Simulation::run`] on one thread tells it none: building
    /// the events cost a stereo frame 4.9 % of its instructions, for an
    /// observer that only counted them.
    fn ignores_events(&self) -> bool {
        false
    }

    /// Called now and then, events or not (every 4,096 cores the direct
    /// engine handles, every 4,096 arrivals the reference engine's queue
    /// hands out; not on a run on several threads), with a simulated time
    /// the run has reached, for a progress display. The direct engine's
    /// cores run apart, so a time can be behind an earlier one.
    fn on_progress(&mut self, _time: Picos) {}
}

/// An observer that ignores events, as a run drives it: no events told (an
/// observer's `on_event` is not a call the compiler can leave out when the
/// observer is only known to ignore them at run time), the rest passed on.
pub(crate) struct Quiet<'a, O: Observer>(pub(crate) &'a mut O);

impl<O: Observer> Observer for Quiet<'_, O> {
    #[inline(always)]
    fn on_event(&mut self, _: &SimEvent) {}

    fn any_order(&self) -> bool {
        self.0.any_order()
    }

    fn restart(&mut self) {
        self.0.restart();
    }

    fn wants_pause(&mut self) -> bool {
        self.0.wants_pause()
    }

    fn ignores_events(&self) -> bool {
        true
    }

    fn on_progress(&mut self, time: Picos) {
        self.0.on_progress(time);
    }
}

/// An observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    #[inline(always)]
    fn on_event(&mut self, _: &SimEvent) {}

    fn any_order(&self) -> bool {
        true
    }

    fn ignores_events(&self) -> bool {
        true
    }
}

/// Two observers see every event, the first first.
impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline]
    fn on_event(&mut self, event: &SimEvent) {
        self.0.on_event(event);
        self.1.on_event(event);
    }

    fn any_order(&self) -> bool {
        self.0.any_order() && self.1.any_order()
    }

    fn restart(&mut self) {
        self.0.restart();
        self.1.restart();
    }

    fn wants_pause(&mut self) -> bool {
        self.0.wants_pause() | self.1.wants_pause()
    }

    fn ignores_events(&self) -> bool {
        self.0.ignores_events() && self.1.ignores_events()
    }

    fn on_progress(&mut self, time: Picos) {
        self.0.on_progress(time);
        self.1.on_progress(time);
    }
}

/// An observer lent to a run watches it as it would itself.
impl<O: Observer + ?Sized> Observer for &mut O {
    #[inline]
    fn on_event(&mut self, event: &SimEvent) {
        (**self).on_event(event);
    }

    fn any_order(&self) -> bool {
        (**self).any_order()
    }

    fn restart(&mut self) {
        (**self).restart();
    }

    fn wants_pause(&mut self) -> bool {
        (**self).wants_pause()
    }

    fn ignores_events(&self) -> bool {
        (**self).ignores_events()
    }

    fn on_progress(&mut self, time: Picos) {
        (**self).on_progress(time);
    }
}

/// A 64-bit FNV-1a-style hash of every transfer (completion time, both ends,
/// the word), mixing one 64-bit value per step rather than one byte, which
/// keeps it off the engine's profile. Two runs with equal fingerprints moved
/// the same words between the same ends at the same times.
///
/// It does not depend on the order the engine resolved transfers in: each
/// receiving end (a core's port, a sink) keeps its own hash of the words it
/// took, in its own time order, and the fingerprint folds those hashes in
/// core, port and device order. So both engines give the same fingerprint
/// for the same run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fingerprint(pub u64);

const FNV_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

impl Fingerprint {
    /// Mix one 64-bit value into `h`.
    #[inline(always)]
    fn mix(h: u64, v: u64) -> u64 {
        (h ^ v).wrapping_mul(0x0100_0000_01b3).rotate_left(29)
    }

    /// Mix a transfer into `h`, the hash of its receiving end.
    #[inline(always)]
    pub(crate) fn transfer(h: &mut u64, done: Picos, from: Endpoint, value: Word) {
        let code = match from {
            Endpoint::Core(c, p) => (c.0 as u64) << 2 | p.index() as u64,
            Endpoint::Device(d) => 1 << 40 | d as u64,
        };
        for v in [done.0, code, value.get() as u64] {
            *h = Fingerprint::mix(*h, v);
        }
    }

    /// Fold the hashes of every receiving end, in their order.
    pub(crate) fn fold(ends: impl Iterator<Item = u64>) -> Fingerprint {
        Fingerprint(ends.fold(FNV_BASIS, Fingerprint::mix))
    }

    /// A receiving end's hash before it took anything.
    pub(crate) const fn start() -> u64 {
        FNV_BASIS
    }
}

impl std::fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}
