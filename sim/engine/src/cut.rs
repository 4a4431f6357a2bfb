//! [`Simulation::cut_at`]: a run taken on the direct engine up to a time and
//! handed on there to the reference engine, as the reference engine would
//! have stood at that time; and [`CoreAtCut`], each core's state there as a
//! trace shows it. A trace window late in a run replays from such a cut,
//! not from step 0.
//!
//! Heads up! read the crate docs ("How time advances", "Two engines") and
//! `queue` first.
//!
//! The reference engine, about to handle its first event at or after a
//! time `at`, has handled every arrival before it. Each core is then
//! parked on an access it reached before `at` (its partner not there yet),
//! or has run ahead to its next access, at or after `at`, whose arrival is
//! in the queue; a core parked on a device that is ready only later has
//! that device's wake-up in the queue. The direct engine reaches the same
//! states with its step limit just before `at`: every arrival before it is
//! met as usual, and a core whose clock passes it is held where it is,
//! which the cut then runs on to its next access. The queue's order among
//! events at one time is the target's (the crate's ordering contract), a
//! function of the state and not of when each event was posted, which the
//! direct engine never knew: so the reference engine goes on from the cut
//! exactly as from step 0. Refused: a cut the rest of the crate does not
//! model this way (a SerDes word met before it whose transfer, after the
//! wire time, starts after it: its events belong to the window, told when
//! the meeting is handled; a run the direct engine hands over; a trap or
//! an interrupt on the way; a recorder or a log).

use crate::event::{Endpoint, Observer, SimEvent};
use crate::sim::{Link, Ran, Simulation, Wait};
use s40_core::{Picos, PortRequest, Step};
use s40_isa::{Port, Word};

/// One core's state at a cut, as a trace shows it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CoreAtCut {
    /// Parked on an access it reached before the cut: since when, and on what.
    pub waiting: Option<(Picos, PortRequest)>,
    /// Its latest transfer before the cut: start, end and its port.
    pub last: Option<(Picos, Picos, Port)>,
    /// The last word it read from a port.
    pub word: Word,
    /// Whether it took part in an odd number of transfers.
    pub odd: bool,
}

/// Each core's transfers as the direct engine meets them (a core's own in
/// their time order, whatever the order between cores), and whether one
/// met before the cut starts at or after it.
#[derive(Debug)]
struct Tally {
    cores: Vec<CoreAtCut>,
    at: Picos,
    ahead: bool,
}

impl Observer for Tally {
    fn on_event(&mut self, event: &SimEvent) {
        let SimEvent::Transfer { start, done, from, to, value } = *event else { return };
        self.ahead |= start >= self.at;
        for (end, reads) in [(from, false), (to, true)] {
            if let Endpoint::Core(c, p) = end {
                if let Some(core) = self.cores.get_mut(c.0 as usize) {
                    core.last = Some((start, done, p));
                    core.odd = !core.odd;
                    if reads {
                        core.word = value;
                    }
                }
            }
        }
    }

    fn any_order(&self) -> bool {
        true
    }
}

impl Simulation {
    /// Run a simulation not yet started up to `at`, then leave it as the
    /// reference engine would stand just before its first event at or after
    /// `at`: [`Simulation::run`] then goes on on the reference engine, with
    /// the events and results of a run from step 0 from there. Returns
    /// each core's state at `at`, or why this run cannot be cut there (the
    /// simulation is then spent: build another).
    pub fn cut_at(&mut self, at: Picos) -> Result<Vec<CoreAtCut>, String> {
        if self.started || self.ran.is_some() {
            return Err("the run has started".into());
        }
        if self.recorder.is_some() || self.resumes.is_some() || self.traffic.is_some() {
            return Err("the run records per-core detail".into());
        }
        let limit = self.limit;
        if at == Picos::ZERO || at > limit {
            return Err("the cut is at step 0 or past the step limit".into());
        }
        // The direct engine up to just before `at`.
        self.direct = true;
        self.started = true;
        self.limit = Picos(at.0 - 1);
        let mut tally = Tally { cores: vec![CoreAtCut::default(); self.nodes.len()], at, ahead: false };
        for c in 0..self.nodes.len() {
            if self.resume(c).halt().is_err() {
                return Err(self.handover.take().unwrap_or_else(|| "a core stopped the run".into()));
            }
        }
        if self.drain(&mut tally, None).is_err() {
            return Err(self.handover.take().unwrap_or_else(|| "a core stopped the run".into()));
        }
        if tally.ahead {
            // Its events belong to the window, and were told to no writer.
            return Err("a SerDes word met before the window crosses into it".into());
        }
        self.limit = limit;
        self.direct = false;
        self.beyond = false;
        // What the reference engine's queue holds at `at`: the arrival of
        // each core not parked (run on to it where the limit held the core
        // mid-computation), and the wake-up of each device a core waits for.
        let ncores = self.nodes.len();
        let mut pending = vec![];
        for c in 0..ncores {
            if let Some(wait) = self.nodes[c].wait {
                tally.cores[c].waiting = Some((wait.since, wait.req));
                if let Some(d) = self.device_awaited(c, wait) {
                    pending.push((d.0, (ncores + d.1) as u32));
                }
                continue;
            }
            // Held mid-computation: on to its next access, as it would have
            // run from its last resume; not past the limit, where it stopped
            // in any case (the cut's limit held it at its first opcode to end
            // at or after `at`, the run's at its first to end after the limit).
            if self.nodes[c].core.pending().is_none() && self.nodes[c].now <= self.limit {
                if let Step::Trap(_) = self.compute(c, false) {
                    return Err("a core traps after the cut".into());
                }
                if std::mem::take(&mut self.preempted) {
                    return Err("interrupted".into());
                }
            }
            pending.push((self.nodes[c].now, c as u32));
        }
        // The queue orders them as the reference engine would have (the
        // crate's ordering contract: by time, then target), whenever each
        // was posted.
        for (t, target) in pending {
            self.post(t, target);
        }
        self.now = at;
        self.ran = Some(Ran::Reference);
        Ok(tally.cores)
    }

    /// The device core `c`, parked on `wait`, waits for, and when it is
    /// ready: the wake-up the reference engine posted when the core parked.
    /// One at most: a wait on several ports with a device that will be
    /// ready is one the direct engine hands over (`could_meet`).
    fn device_awaited(&self, c: usize, Wait { since, req }: Wait) -> Option<(Picos, usize)> {
        let (ports, reading) = match req {
            PortRequest::Read { ports, .. } => (ports, true),
            PortRequest::Write { ports, .. } => (ports, false),
            _ => return None,
        };
        ports.iter().find_map(|p| match self.nodes[c].links[p.index()] {
            Link::Device(d) => {
                let dev = &self.devices[d as usize];
                let at = dev.ready_at().filter(|&at| at > since && dev.is_source() == reading)?;
                Some((at, d as usize))
            }
            _ => None,
        })
    }
}
