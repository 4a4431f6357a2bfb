//! The direct engine: rendezvous resolved from the two local clocks, with
//! no global queue.
//!
//! Heads up! read the crate docs ("How time advances", "Two engines") first.
//!
//! A blocking point-to-point rendezvous needs no global time order: it
//! starts at the later of the two arrivals and completes a memory-class cost
//! later, whatever order the engine meets the two sides in. The same holds
//! for a device on one port: a source's word `k` is ready at its start plus
//! `k` intervals, a sink is free an interval after its last word, and only
//! that one core moves either on. So the engine keeps a stack of cores that
//! can go on, runs one until it blocks, and completes the rendezvous on the
//! spot when the partner is already parked on the matching access (which
//! makes both runnable) or parks it. The network is a Kahn network: each
//! port takes the same words at the same times as on the reference engine,
//! and every counter, suspended time, sink log and deadlock is the same.
//!
//! The common case has a lean path ([`Simulation::meet`]): when nothing
//! records per-core detail (no happens-before recorder, resume log or
//! traffic log), a core that reaches a read or write with one live port on
//! the chip, its partner core already parked on the matching access, moves
//! the word on the spot and computes on, the partner going on the ready
//! stack; a core whose partner is not there parks; a device's word is taken
//! the same way. So a word costs one check of the partner's wait and the
//! counts it books, not a trip through the ready stack and the general
//! arrival for each side. Everything else (SerDes, several live ports, io,
//! a partner on several live ports) takes the general path below, which
//! the lean one mirrors count for count: every golden holds on both.
//!
//! When the observer ignores events too, the word moves without the core
//! leaving its run: the interpreter asks [`Meeting`] at the access
//! ([`s40_core::Core::run_meeting`]) and goes on at the next opcode, the
//! books as [`Simulation::moved`] keeps them; the core returns to the loop
//! for anything else (a park, a device's word, the general path's cases, a
//! fetch from a port, the limit); a core whose partner is not there parks
//! from inside the run, its wait set there. Only [`Simulation::lean`]'s runs meet so:
//! a core resumed by the general path parks at its accesses, as before,
//! and is met when it is next handled, so the order cores are handled in
//! is the lean path's. A frame moves nearly all its core-to-core words
//! that way (a 128x72 chain-winner frame: 1.34 M of 1.37 M), saving the
//! return from the run and the next one (the 384x288 frame about 5 %
//! quicker; an 8-core word chain 6 % fewer instructions a word).
//! [`Simulation::words_met_in_runs`] counts them.
//!
//! What does depend on global time is handed over: an `io` status read, a
//! multiport read or write that could meet a partner on more than one port,
//! and a trap (the reference engine reports the first in time order). The
//! direct engine then gives the run to the reference engine from the chip as
//! built, and [`crate::Simulation::engine_ran`] says why. The shipped stereo
//! programs never hand over.

use crate::event::{Endpoint, Fingerprint, Observer, SimEvent};
use crate::grid::CoreId;
use crate::sim::{Finished, Halt, Link, Node, Outcome, Ready, Route, Simulation, Wait, DEVICE};
use crate::SimError;
use s40_core::{Picos, PortRequest, ReadKind, Rendezvous, Step};
use s40_isa::{Port, PortSet, Word};
use std::sync::atomic::{AtomicBool, Ordering};

/// Device words a core may move in a row before it goes back to the
/// engine's loop (and its looks at the interrupt flag): with two cores a
/// run of words ends on its own, the partner not being parked again.
const ALONE: u32 = 256;

/// What [`Simulation::meet`] did with an access.
enum Met {
    /// The word moved; this partner core can go on too.
    Moved(usize),
    /// The word moved to or from a device; the core goes on.
    Alone,
    /// No partner there: the core is parked.
    Parked,
    /// Not the lean case: the general path decides.
    Other,
}

impl Simulation {
    /// Run on the direct engine. `None`: it handed over (the reason is in
    /// `self.handover`) and the run must start again on the reference engine.
    pub(crate) fn run_direct<O: Observer>(&mut self, obs: &mut O) -> Option<Result<Finished, SimError>> {
        self.direct = true;
        if let Some(threaded) = self.run_threaded(obs.ignores_events()) {
            return threaded;
        }
        if !self.started {
            self.started = true;
            for c in 0..self.nodes.len() {
                if let Err(h) = self.resume(c).halt() {
                    return self.halted(h);
                }
            }
        }
        match self.drain(obs, None) {
            Ok(()) => self.end_direct(),
            Err(h) => self.halted(h),
        }
    }

    /// Handle the cores on the ready stack until none is left, or the
    /// interrupt flag or `stop` (another thread's end) is seen.
    pub(crate) fn drain<O: Observer>(&mut self, obs: &mut O, stop: Option<&AtomicBool>) -> Result<(), Halt> {
        // The lean path when nothing records per-core detail (no recorder,
        // resume log or traffic log): fixed for the run. With an observer
        // that ignores events, its word moves happen inside a core's run.
        let lean = self.recorder.is_none() && self.resumes.is_none() && self.traffic.is_none();
        let in_runs = lean && obs.ignores_events();
        loop {
            if std::mem::take(&mut self.preempted) {
                return Err(Halt::Interrupted);
            }
            let Some(next) = self.ready.pop() else { return Ok(()) };
            // Counted across calls: a thread of a threaded run drains often, a few cores at a time.
            self.handled = self.handled.wrapping_add(1);
            if self.handled.is_multiple_of(4096) {
                let flagged = |f: Option<&AtomicBool>| f.is_some_and(|f| f.load(Ordering::Relaxed));
                let halt = match (flagged(self.interrupt.as_deref()), flagged(stop)) {
                    (true, _) => Some(Halt::Interrupted),
                    (_, true) => Some(Halt::Stopped),
                    _ => None,
                };
                if let Some(h) = halt {
                    self.ready.push(next);
                    return Err(h);
                }
                obs.on_progress(self.nodes[next.core as usize].now);
            }
            let outcome = if lean { self.lean(next, obs, in_runs) } else { self.arrive_direct(next, obs) };
            outcome.halt()?;
        }
    }

    /// Go on with the ready core `next` while its rendezvous take the lean
    /// path: its access first, if it has reached one, then computing on;
    /// each word moved puts the partner on the ready stack and lets the core
    /// compute on at once. Any other access goes the general way.
    #[inline(always)]
    fn lean<O: Observer>(&mut self, next: Ready, obs: &mut O, in_runs: bool) -> Outcome {
        let c = next.core as usize;
        let mut alone = 0;
        if let Some(req) = next.req {
            if let Some(outcome) = self.lean_access(c, req, &mut alone, obs) {
                return outcome;
            }
        }
        loop {
            let step = self.compute(c, in_runs);
            if let Step::Port(req) = step {
                if self.nodes[c].wait.is_some() {
                    // Parked inside the run, its partner not there (`Meeting`).
                    return Outcome::Done;
                }
                if self.nodes[c].now <= self.limit {
                    match self.lean_access(c, req, &mut alone, obs) {
                        Some(outcome) => return outcome,
                        None => continue,
                    }
                }
            }
            return self.computed(c, step);
        }
    }

    /// Core `c`'s access `req` on the lean path: `None` when the core goes
    /// on computing (a word moved, its partner put on the ready stack),
    /// else how its turn ends. `alone` counts its device words in a row.
    #[inline(always)]
    fn lean_access<O: Observer>(&mut self, c: usize, req: PortRequest, alone: &mut u32, obs: &mut O) -> Option<Outcome> {
        match self.meet(c, req, obs) {
            Met::Moved(n) => self.ready.push(Ready { core: n as u32, req: None }),
            Met::Alone if *alone < ALONE => *alone += 1,
            Met::Alone => {
                // Back to the loop, which looks at the interrupt and stop
                // flags: a core trading with devices alone would otherwise
                // never return to it.
                self.ready.push(Ready { core: c as u32, req: None });
                return Some(Outcome::Done);
            }
            Met::Parked => return Some(Outcome::Done),
            Met::Other => return Some(self.arrive_direct(Ready { core: c as u32, req: Some(req) }, obs)),
        }
        None
    }

    /// The lean rendezvous: core `c` has reached `req`, a read or write
    /// with one live port, wired on the chip (no SerDes) to core `n`. When
    /// `n` is parked on the matching access with one live port, the word
    /// moves here, with exactly the counts, suspended time, fingerprint and
    /// events of [`Simulation::pass`], and both cores are free (`Moved(n)`);
    /// `c` parks when `n` is not there (`Parked`); a device's port goes to
    /// [`Simulation::meet_device`]. Everything else (io, several live
    /// ports, SerDes, a partner on several live ports) is `Other`, for
    /// [`Simulation::arrive_direct`].
    #[inline(always)]
    fn meet<O: Observer>(&mut self, c: usize, req: PortRequest, obs: &mut O) -> Met {
        let (ports, reading) = match req {
            PortRequest::Read { ports, .. } => (ports, true),
            PortRequest::Write { ports, .. } => (ports, false),
            _ => return Met::Other,
        };
        let node = &self.nodes[c];
        let (n, q, p) = match node.routes[ports.bits() as usize & 15] {
            Route::Core { n, q, p } => (n as usize, q, p),
            Route::Device { d, p } => return self.meet_device(c, p, d as usize, req, obs),
            Route::Other => return Met::Other,
        };
        let t = node.now;
        let partner = &self.nodes[n];
        let Some(Wait { since, req: theirs }) = partner.wait else { return self.park_lean(c, t, req, obs) };
        let (value, their) = match (theirs, req) {
            (PortRequest::Write { ports, value }, PortRequest::Read { .. }) if ports.contains(q) => (value, ports),
            (PortRequest::Read { ports, .. }, PortRequest::Write { value, .. }) if ports.contains(q) => (value, ports),
            _ => return self.park_lean(c, t, req, obs),
        };
        if their.bits() & partner.linked != PortSet::single(q).bits() {
            return Met::Other;
        }
        let start = t.max(since);
        if start > t {
            obs.on_event(&SimEvent::Suspend { time: t, core: CoreId(c as u16), request: req });
        }
        let done = start + Picos(self.profile.classes.memory.ps);
        if reading {
            self.moved((n, q, since), (c, p, t, req), value, start, done, obs);
        } else {
            self.moved((c, p, t), (n, q, since, theirs), value, start, done, obs);
        }
        Met::Moved(n)
    }

    /// [`Simulation::meet`] on a port with a device: a source's next word
    /// or a sink's next place is ready at a time known now, so the core
    /// takes it (`Alone`) or parks as [`Simulation::arrive_direct`] would,
    /// booked as [`Simulation::transfer`] books it.
    #[inline(always)]
    fn meet_device<O: Observer>(&mut self, c: usize, p: Port, d: usize, req: PortRequest, obs: &mut O) -> Met {
        let t = self.nodes[c].now;
        let Some(start) = self.device_start(c, d, req, obs) else { return self.park_lean(c, t, req, obs) };
        let done = start + Picos(self.profile.classes.memory.ps);
        self.nodes[c].wait = Some(Wait { since: t, req });
        match req {
            PortRequest::Write { value, .. } => {
                self.taken(c, p, start, done);
                self.devices[d].take(value, start, done);
                self.record(Endpoint::Core(CoreId(c as u16), p), Endpoint::Device(d), value, start, done, obs);
            }
            _ => {
                let value = self.devices[d].give(done);
                self.deliver(Endpoint::Device(d), c, p, value, start, done, obs);
            }
        }
        Met::Alone
    }

    /// The word `value` moved from core `w` (its port, the time it arrived)
    /// to core `r` (its port, arrival and request) in `[start, done]`: the
    /// books of [`Simulation::taken`] and [`Simulation::deliver`], which
    /// `pass` calls, written out for the lean path with neither core's wait
    /// set for it, one call site a direction so each is laid out with its
    /// roles fixed (calling those two instead costs a frame 2.9 % more
    /// instructions: the arriving core's wait set only to be taken, a
    /// traffic check and the roles chosen at run time). [`Meeting`] books a
    /// word moved inside a run alike, but for the running core's opcode
    /// count, registers and time: a change here goes there too (the tests
    /// hold both to the reference engine).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn moved<O: Observer>(&mut self, (w, wp, w_since): (usize, Port, Picos), (r, rp, r_since, r_req): (usize, Port, Picos, PortRequest), value: Word, start: Picos, done: Picos, obs: &mut O) {
        let writer = &mut self.nodes[w];
        writer.words_out[wp.index()] += 1;
        writer.suspended[wp.index()][1] += (start - w_since).0;
        writer.wait = None;
        writer.now = done;
        if let Some(op) = writer.core.complete_write() {
            writer.counts[op.code() as usize & 31] += 1;
        }
        let reader = &mut self.nodes[r];
        reader.words_in[rp.index()] += 1;
        reader.book_wait(r_req, rp, (start - r_since).0);
        reader.wait = None;
        reader.now = done;
        match reader.core.complete_read(value) {
            Some(op) => reader.counts[op.code() as usize & 31] += 1,
            None => reader.port_fetches += 1,
        }
        let from = Endpoint::Core(CoreId(w as u16), wp);
        Fingerprint::transfer(&mut reader.taken[rp.index()], done, from, value);
        self.transfers += 1;
        obs.on_event(&SimEvent::Transfer { start, done, from, to: Endpoint::Core(CoreId(r as u16), rp), value });
    }

    /// [`Simulation::meet`] found no partner: `c` parks on `req` at `t`.
    #[inline(always)]
    fn park_lean<O: Observer>(&mut self, c: usize, t: Picos, req: PortRequest, obs: &mut O) -> Met {
        self.nodes[c].wait = Some(Wait { since: t, req });
        obs.on_event(&SimEvent::Suspend { time: t, core: CoreId(c as u16), request: req });
        Met::Parked
    }

    /// What a run halted by `h` returns (`None`: hand over).
    pub(crate) fn halted(&mut self, h: Halt) -> Option<Result<Finished, SimError>> {
        match h {
            Halt::Interrupted | Halt::Stopped => Some(Err(SimError::Interrupted { time: self.end_time() })),
            Halt::Stop(e) => Some(Err(*e)),
            Halt::Handover => None,
        }
    }

    /// The ready stack is empty: the run went past its step limit, or it ends.
    pub(crate) fn end_direct(&mut self) -> Option<Result<Finished, SimError>> {
        if self.beyond {
            self.now = self.limit;
            self.stopped_at = Some(self.limit);
            return Some(Err(SimError::StepLimit { steps: self.step_limit, time: self.limit }));
        }
        Some(self.finish())
    }

    /// Stop the direct engine: core `c` did what only global time order answers.
    pub(crate) fn hand_over(&mut self, c: usize, what: &str) -> Outcome {
        let role = self.nodes[c].role.as_deref().unwrap_or("(no program)");
        self.handover = Some(format!("core {} ({role}) {what}", self.board.label(CoreId(c as u16))));
        Outcome::Handover
    }

    /// A core has reached its pending access at its local time.
    fn arrive_direct<O: Observer>(&mut self, next: Ready, obs: &mut O) -> Outcome {
        let c = next.core as usize;
        let Some(req) = next.req else {
            // A continuation: the core computes on.
            return self.resume(c);
        };
        let t = self.nodes[c].now;
        self.nodes[c].wait = Some(Wait { since: t, req });
        let (ports, reading) = match req {
            PortRequest::Read { ports, .. } => (ports, true),
            PortRequest::Write { ports, .. } => (ports, false),
            PortRequest::IoWrite(v) => {
                self.nodes[c].io_written = v.get();
                return self.complete(c, t, None);
            }
            PortRequest::IoRead => return self.hand_over(c, "reads io status"),
        };
        let live = self.live(c, ports);
        if self.remote.is_some() && live.iter().any(|q| self.is_away(c, q)) {
            return self.arrive_away(c, req, live, t);
        }
        let Some(p) = live.only() else {
            if live.is_multi() && self.could_meet(c, live, reading) {
                return self.hand_over(c, if reading { "reads from several live ports" } else { "writes to several live ports" });
            }
            return self.park(c, req, obs);
        };
        match self.nodes[c].links[p.index()] {
            Link::Core(n, q) => {
                let n = n as usize;
                let (their, value) = match (self.nodes[n].wait.map(|w| w.req), req) {
                    (Some(PortRequest::Write { ports, value }), PortRequest::Read { .. }) => (ports, value),
                    (Some(PortRequest::Read { ports, .. }), PortRequest::Write { value, .. }) => (ports, value),
                    _ => return self.park(c, req, obs),
                };
                if !their.contains(q) {
                    return self.park(c, req, obs);
                }
                if self.live(n, their).is_multi() {
                    return self.hand_over(n, if reading { "writes to several live ports" } else { "reads from several live ports" });
                }
                let since = self.nodes[n].wait.map_or(t, |w| w.since);
                let start = t.max(since);
                if start > t {
                    // The partner parked later in time, though met first: this
                    // core waits, as the reference engine would have told.
                    obs.on_event(&SimEvent::Suspend { time: t, core: CoreId(c as u16), request: req });
                } else {
                    self.wire_wait(c, p, t, req, obs);
                }
                if reading {
                    self.pass((n, q), (c, p), value, start, obs)
                } else {
                    self.pass((c, p), (n, q), value, start, obs)
                }
            }
            Link::Device(d) => {
                let d = d as usize;
                let Some(start) = self.device_start(c, d, req, obs) else {
                    return self.park(c, req, obs);
                };
                if reading {
                    self.transfer((Endpoint::Device(d), DEVICE | d as u32), &[(c, p, p)], start, obs)
                } else {
                    self.transfer((Endpoint::Core(CoreId(c as u16), p), c as u32), &[(DEVICE as usize | d, p, p)], start, obs)
                }
            }
            Link::None => self.park(c, req, obs),
        }
    }

    /// When core `c`, at its access `req` to device `d`, meets it (`None`:
    /// not now, the core parks; past the step limit the run ends there, as
    /// on the reference engine); the core's wait until then is told to `obs`.
    fn device_start<O: Observer>(&mut self, c: usize, d: usize, req: PortRequest, obs: &mut O) -> Option<Picos> {
        let dev = &self.devices[d];
        if matches!(req, PortRequest::Read { .. }) != dev.is_source() {
            return None;
        }
        let at = dev.ready_at()?;
        if at > self.limit {
            // The reference engine ends the run at this wake-up.
            self.beyond = true;
            return None;
        }
        let t = self.nodes[c].now;
        if at > t {
            obs.on_event(&SimEvent::Suspend { time: t, core: CoreId(c as u16), request: req });
        }
        Some(t.max(at))
    }

    /// The ports of `ports` with something on them at core `c`.
    pub(crate) fn live(&self, c: usize, ports: PortSet) -> PortSet {
        PortSet::from_bits(ports.bits() & self.nodes[c].linked)
    }

    /// Whether a multiport access of `c` on `live` could ever meet a partner
    /// on one of them: a core parked on the matching access now, a source
    /// with words left, or a sink.
    pub(crate) fn could_meet(&self, c: usize, live: PortSet, reading: bool) -> bool {
        live.iter().any(|q| match self.nodes[c].links[q.index()] {
            Link::Core(n, theirs) => match self.nodes[n as usize].wait.map(|w| w.req) {
                Some(PortRequest::Write { ports, .. }) => reading && ports.contains(theirs),
                Some(PortRequest::Read { ports, .. }) => !reading && ports.contains(theirs),
                _ => false,
            },
            Link::Device(d) => {
                let dev = &self.devices[d as usize];
                dev.is_source() == reading && dev.ready_at().is_some()
            }
            Link::None => false,
        })
    }

    /// Leave `c` parked on `request` (its wait is set).
    fn park<O: Observer>(&mut self, c: usize, request: PortRequest, obs: &mut O) -> Outcome {
        let time = self.nodes[c].now;
        obs.on_event(&SimEvent::Suspend { time, core: CoreId(c as u16), request });
        Outcome::Done
    }
}

/// The lean rendezvous from inside a core's run ([`s40_core::Rendezvous`]):
/// core `c`, at a data read or write whose one live port is wired on the
/// chip to a partner already parked on the matching access with one live
/// port, moves the word there and runs on; the books are
/// [`Simulation::moved`]'s, but for the opcode's count, the core's
/// registers and its time, which the run does. A partner not parked on
/// the matching access leaves the core parked, its wait set here as
/// `park_lean` sets it, so [`Simulation::lean`] does not look at the
/// partner again (a second look cost a 128x72 frame 3.9 % of its
/// instructions; no suspend event is owed, the meeting being on only
/// for an observer that ignores events). Anything else (a device, io,
/// SerDes, several live ports here or at the partner, the limit passed)
/// stops the run at the access, for `lean` to take up as before; a fetch
/// from a port never asks.
///
/// Why pointers: the run holds core `c`'s core, time and counts
/// ([`Simulation::compute`] takes them from `nodes` itself); `meet`
/// touches only node `c`'s port books, routes and wait, the partner's node
/// (never `c`), the ready stack and the transfer counts, all through these
/// pointers, so no two live references overlap.
pub(crate) struct Meeting {
    nodes: *mut Node,
    c: usize,
    ready: *mut Vec<Ready>,
    transfers: *mut u64,
    met: *mut u64,
    len: usize,
    memory: Picos,
    limit: Picos,
    on: bool,
}

impl Meeting {
    /// A meeting for core `c` of `sim`, moving words when `on`.
    ///
    /// # Safety
    /// While it lives, nothing may reach `sim.nodes`, `sim.ready`,
    /// `sim.transfers` or `sim.met_in_runs` but through it and through the
    /// core, time and counts of node `c` taken from [`Meeting::node`] (even
    /// a shared look at another node retags the whole slice, against the
    /// core's borrow).
    #[inline(always)]
    pub(crate) unsafe fn new(sim: &mut Simulation, c: usize, on: bool) -> Meeting {
        assert!(c < sim.nodes.len(), "core {c} of {}", sim.nodes.len());
        Meeting {
            nodes: sim.nodes.as_mut_ptr(),
            c,
            ready: std::ptr::addr_of_mut!(sim.ready),
            transfers: std::ptr::addr_of_mut!(sim.transfers),
            met: std::ptr::addr_of_mut!(sim.met_in_runs),
            len: sim.nodes.len(),
            memory: Picos(sim.profile.classes.memory.ps),
            limit: sim.limit,
            on,
        }
    }

    /// Node `c`.
    #[inline(always)]
    pub(crate) fn node(&self) -> *mut Node {
        // SAFETY: `c` is in range (`new` asserts it).
        unsafe { self.nodes.add(self.c) }
    }
}

impl Rendezvous for Meeting {
    #[inline(always)]
    fn meet(&mut self, ports: PortSet, write: Option<Word>, now: Picos) -> Option<(Word, Picos)> {
        if !self.on || now > self.limit {
            return None;
        }
        // SAFETY: the pointers are valid for the run (`new`), and used as
        // the type's docs say: node `c` only for its routes, port books and wait,
        // the partner (another node) whole.
        unsafe {
            let me = self.nodes.add(self.c);
            let Route::Core { n, q, p } = (*me).routes[ports.bits() as usize & 15] else { return None };
            let n = n as usize;
            debug_assert!(n < self.len, "a route to core {n} of {}", self.len);
            if n == self.c {
                return None;
            }
            let partner = &mut *self.nodes.add(n);
            // The match `Simulation::meet` makes, written out: one helper
            // for both, returning the match, cost a 128x72 frame 6 % more
            // instructions.
            let matched = match (partner.wait, write) {
                (Some(Wait { since, req: theirs @ PortRequest::Write { ports, value } }), None) if ports.contains(q) => Some((since, theirs, value, ports)),
                (Some(Wait { since, req: theirs @ PortRequest::Read { ports, .. } }), Some(value)) if ports.contains(q) => Some((since, theirs, value, ports)),
                _ => None,
            };
            let Some((since, theirs, value, their)) = matched else {
                // No partner there: the core parks, as `meet` would park it
                // (`park_lean`), and `lean` finds it parked.
                let req = match write {
                    None => PortRequest::Read { ports, kind: ReadKind::Data },
                    Some(value) => PortRequest::Write { ports, value },
                };
                (*me).wait = Some(Wait { since: now, req });
                return None;
            };
            if their.bits() & partner.linked != PortSet::single(q).bits() {
                return None;
            }
            let start = now.max(since);
            let done = start + self.memory;
            partner.wait = None;
            partner.now = done;
            match write {
                None => {
                    partner.words_out[q.index()] += 1;
                    partner.suspended[q.index()][1] += (start - since).0;
                    if let Some(op) = partner.core.complete_write() {
                        partner.counts[op.code() as usize & 31] += 1;
                    }
                    (*me).words_in[p.index()] += 1;
                    (*me).suspended[p.index()][0] += (start - now).0;
                    Fingerprint::transfer(&mut (*me).taken[p.index()], done, Endpoint::Core(CoreId(n as u16), q), value);
                }
                Some(_) => {
                    (*me).words_out[p.index()] += 1;
                    (*me).suspended[p.index()][1] += (start - now).0;
                    partner.words_in[q.index()] += 1;
                    partner.book_wait(theirs, q, (start - since).0);
                    match partner.core.complete_read(value) {
                        Some(op) => partner.counts[op.code() as usize & 31] += 1,
                        None => partner.port_fetches += 1,
                    }
                    Fingerprint::transfer(&mut partner.taken[q.index()], done, Endpoint::Core(CoreId(self.c as u16), p), value);
                }
            }
            *self.transfers += 1;
            *self.met += 1;
            (*self.ready).push(Ready { core: n as u32, req: None });
            Some((value, done))
        }
    }
}
