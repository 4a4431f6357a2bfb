//! [`Chip`]: a whole chip or board under the debugger, on the reference
//! engine, stopped at a time with every core's state at that time.
//!
//! Heads up! read the docs of `s40_engine::debug` first.
//!
//! The view at a stop time `h` is the chip just before `h`: every event
//! before `h` handled, every opcode that starts before `h` retired. The
//! engine runs each core ahead to its next port access, so a core's state at
//! `h` comes from a copy of the state it last resumed from, run up to `h`
//! ([`Cursor`]); the real run is never changed, so a session handles the
//! same events in the same order as `s40 run --engine reference`.
//!
//! How a stop is found. Cores with a breakpoint, a watch or a step on them
//! are *watched*: the engine pauses after every event that lets one of them
//! run, and the debugger runs a copy of that core through the stretch it is
//! about to compute, opcode by opcode, to see whether (and when) it meets
//! its stop. The earliest stop known so far bounds the run
//! ([`Simulation::run_until`]); a later event can only find an earlier stop
//! on a watched core's next stretch, which is looked at as it starts. So a
//! breakpoint deep in a frame costs a plain reference run to it, plus one
//! core copy a resume and a second interpretation of the watched cores.

use crate::cursor::{Cursor, Ended};
use crate::stops::{Met, Stops};
use crate::target::{Reason, Stop, Target};
use crate::view::{CoreView, Status};
use s40_core::{Picos, PortRequest};
use s40_engine::{CoreId, Observer, Partner, Progress, SimError, SimEvent, Simulation, Endpoint};
use s40_isa::Port;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A chip or board under the debugger.
#[derive(Debug)]
pub struct Chip {
    built: Simulation,
    sim: Simulation,
    /// The last resume of each watched core already looked at, by `seq`.
    seen: Vec<u64>,
    /// How the run ended, once it did.
    ended: Option<Stop>,
    interrupt: Arc<AtomicBool>,
}

/// The last time the run may handle events at before the stop `best`
/// (the view is of the instant before its events).
fn before(best: &Option<(Picos, Reason, Option<CoreId>)>) -> Picos {
    best.as_ref().map_or(Picos(u64::MAX), |b| Picos(b.0 .0.saturating_sub(1)))
}

/// Status of core `c` of `sim`, parked on `req` since `since`.
pub(crate) fn waiting(sim: &Simulation, c: CoreId, since: Picos, req: PortRequest) -> Status {
    let ports = match req {
        PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. } => ports.iter().map(|p| (p, describe(sim, c, p))).collect(),
        _ => vec![],
    };
    Status::Waiting { since, req, ports }
}

/// What port `p` of core `c` faces: "east, core 13 `pe4`".
fn describe(sim: &Simulation, c: CoreId, p: Port) -> String {
    let board = sim.board();
    let side = board.side_of(c, p);
    match sim.partner(c, p) {
        Partner::None => format!("{side}, nothing there"),
        Partner::Device(d) => format!("{side}, device `{d}`"),
        Partner::Core(n, _, serdes) => {
            let role = sim.inspect(n).role.map(|r| format!(" `{r}`")).unwrap_or_default();
            let via = if serdes { "SerDes to core" } else { "core" };
            format!("{side}, {via} {}{role}", board.name(n))
        }
    }
}

/// Pauses the run after a word moves over a watched link.
struct LinkWatch<'a> {
    stops: &'a Stops,
    serdes: &'a [(CoreId, Port)],
    hit: Option<(usize, SimEvent)>,
}

impl Observer for LinkWatch<'_> {
    fn on_event(&mut self, e: &SimEvent) {
        if let SimEvent::Transfer { from: Endpoint::Core(a, p), to: Endpoint::Core(b, _), .. } = *e {
            if self.hit.is_none() {
                let serdes = self.serdes.contains(&(a, p));
                self.hit = self.stops.link_met(a, b, serdes).map(|i| (i, *e));
            }
        }
    }

    fn wants_pause(&mut self) -> bool {
        self.hit.is_some()
    }
}

impl Chip {
    /// The chip `sim` as built, stopped at time 0.
    pub fn new(sim: Simulation, interrupt: Arc<AtomicBool>) -> Chip {
        let mut built = sim;
        built.set_engine(s40_engine::Engine::Reference);
        built.keep_resumes();
        let mut chip = Chip { sim: built.clone(), seen: vec![0; built.core_count()], built, ended: None, interrupt };
        let _ = chip.restart();
        chip
    }

    /// The simulation as it stands.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// Core `c` at time `h`: a cursor on its state and what it is doing.
    /// Run from the state it last resumed from, which also finds when a
    /// parked core arrived (the engine's end-of-run booking moves that).
    fn cursor_at(&self, c: CoreId, h: Picos) -> (Cursor, Status) {
        let st = self.sim.inspect(c);
        // The trapping opcode starts at the trap's time: run into it.
        let until = match &self.ended {
            Some(Stop { reason: Reason::Error(SimError::Trap { .. }), core: Some(t), at }) if *t == c && h >= *at => h + Picos(1),
            _ => h,
        };
        match self.sim.last_resume(c) {
            Some(r) if r.at <= h => {
                let mut cur = Cursor::new(r.core.clone(), r.at, r.counts);
                let status = match cur.run(self.sim.costs(c), until, true, &mut |_| false) {
                    Ended::Parked(req) => waiting(&self.sim, c, cur.now, req),
                    Ended::Trapped(t) => Status::Trapped(t),
                    Ended::Reached | Ended::Stopped => match cur.next_access() {
                        Some(req) => {
                            cur.core.step();
                            waiting(&self.sim, c, cur.now, req)
                        }
                        None => Status::Computing,
                    },
                };
                (cur, status)
            }
            Some(r) => (Cursor::new(r.core.clone(), r.at, r.counts), Status::Transferring { until: r.at }),
            None => (Cursor::new(st.core.clone(), st.now, *st.counts), Status::NotStarted),
        }
    }

    /// The first stop core `c` meets from `cur` on, up to where the engine
    /// has run it; a park counts only after `after`.
    fn scan(&self, c: CoreId, mut cur: Cursor, skip_first: bool, stops: &Stops, after: Picos) -> Option<(Picos, Met)> {
        let until = self.sim.inspect(c).now + Picos(1);
        let mut met = None;
        let end = cur.run(self.sim.costs(c), until, skip_first, &mut |k| {
            met = stops.met(c, k, false);
            met.is_some()
        });
        match end {
            Ended::Stopped => met.map(|m| (cur.now, m)),
            Ended::Parked(_) if cur.now > after => stops.met(c, &cur, true).map(|m| (cur.now, m)),
            _ => None,
        }
    }

    /// The core a trap names.
    fn trapped(&self, reason: &Reason) -> Option<CoreId> {
        match reason {
            Reason::Error(SimError::Trap { label, .. }) => self.cores().into_iter().find(|&c| self.sim.board().label(c) == *label),
            _ => None,
        }
    }

    fn stop(at: Picos, reason: Reason, core: Option<CoreId>) -> Stop {
        Stop { at, reason, core }
    }

    fn met_reason(m: Met, stops: &Stops) -> Reason {
        match m {
            Met::Break(i) => Reason::Break(stops.breaks[i].id),
            Met::Step => Reason::Step,
        }
    }
}

impl Target for Chip {
    fn step_ps(&self) -> u64 {
        self.sim.profile().step_ps
    }

    fn cores(&self) -> Vec<CoreId> {
        self.sim.board().ids().collect()
    }

    fn columns(&self) -> u16 {
        self.sim.board().grid.columns
    }

    fn chips(&self) -> Vec<String> {
        self.sim.board().chips.clone()
    }

    fn name(&self, c: CoreId) -> String {
        self.sim.board().name(c)
    }

    fn role(&self, c: CoreId) -> Option<String> {
        self.sim.inspect(c).role.map(str::to_string)
    }

    fn source(&self, c: CoreId) -> Option<s40_engine::SourceMap> {
        self.sim.inspect(c).source.cloned()
    }

    fn partners(&self, c: CoreId) -> Vec<(CoreId, bool)> {
        Port::ALL
            .iter()
            .filter_map(|&p| match self.sim.partner(c, p) {
                Partner::Core(n, _, serdes) => Some((n, serdes)),
                _ => None,
            })
            .collect()
    }

    fn view(&self, c: CoreId, at: Picos) -> CoreView {
        let (cur, status) = self.cursor_at(c, at);
        let board = self.sim.board();
        let st = self.sim.inspect(c);
        CoreView {
            id: c,
            name: board.name(c),
            label: board.label(c),
            role: st.role.map(str::to_string),
            local: cur.now,
            opcodes: cur.opcodes(),
            core: cur.core,
            status,
            source: st.source.cloned(),
        }
    }

    fn advance(&mut self, stops: &Stops, last: &Stop) -> Stop {
        if let Some(end) = &self.ended {
            return end.clone();
        }
        let at = last.at;
        let skip = match last.reason {
            Reason::Break(_) | Reason::Step => last.core,
            _ => None,
        };
        let watched = stops.watched();
        let mut best: Option<(Picos, Reason, Option<CoreId>)> = stops.time_after(at).map(|(t, i)| {
            let reason = match i {
                Some(i) => Reason::Break(stops.breaks[i].id),
                None => Reason::Until,
            };
            (t, reason, None)
        });
        let offer = |best: &mut Option<(Picos, Reason, Option<CoreId>)>, hit: Option<(Picos, Met)>, c: CoreId| {
            if let Some((t, m)) = hit {
                if best.as_ref().is_none_or(|b| t < b.0) {
                    *best = Some((t, Chip::met_reason(m, stops), Some(c)));
                }
            }
        };
        for c in self.cores() {
            self.sim.watch_resumes(c, watched.contains(&c));
        }
        for &c in &watched {
            let (cur, _) = self.cursor_at(c, at);
            let hit = self.scan(c, cur, skip == Some(c), stops, at);
            offer(&mut best, hit, c);
            self.seen[c.0 as usize] = self.sim.last_resume(c).map_or(0, |r| r.seq);
        }
        let serdes: Vec<(CoreId, Port)> = match stops.watches_links() {
            true => self
                .cores()
                .into_iter()
                .flat_map(|c| Port::ALL.map(|p| (c, p)))
                .filter(|&(c, p)| matches!(self.sim.partner(c, p), Partner::Core(_, _, true)))
                .collect(),
            false => vec![],
        };
        self.sim.set_interrupt(self.interrupt.clone());
        loop {
            let until = before(&best);
            let mut obs = LinkWatch { stops, serdes: &serdes, hit: None };
            let result = self.sim.run_until(&mut obs, until);
            let (t_end, end) = match result {
                Ok(Progress::Paused) => {
                    if let Some((i, e)) = obs.hit {
                        let SimEvent::Transfer { from, to, value, .. } = e else { continue };
                        return Chip::stop(self.sim.now(), Reason::Link { id: stops.breaks[i].id, from, to, value }, None);
                    }
                    for &c in &watched {
                        let seq = self.sim.last_resume(c).map_or(0, |r| r.seq);
                        if seq != self.seen[c.0 as usize] {
                            self.seen[c.0 as usize] = seq;
                            if let Some(r) = self.sim.last_resume(c) {
                                let hit = self.scan(c, Cursor::new(r.core.clone(), r.at, r.counts), false, stops, at);
                                offer(&mut best, hit, c);
                            }
                        }
                    }
                    let until = before(&best);
                    match (self.sim.next_event(), &best) {
                        (Some(t), Some(b)) if t > until => return Chip::stop(b.0, b.1.clone(), b.2),
                        _ => continue,
                    }
                }
                Ok(Progress::Finished(f)) => (f.end, Reason::Finished),
                Err(e) => (e.time().unwrap_or(self.sim.now()), Reason::Error(e)),
            };
            if let Some(b) = best.filter(|b| b.0 <= t_end) {
                return Chip::stop(b.0, b.1, b.2);
            }
            let core = self.trapped(&end);
            let stop = Chip::stop(t_end, end, core);
            if !matches!(stop.reason, Reason::Error(SimError::Interrupted { .. })) {
                self.ended = Some(stop.clone());
            }
            return stop;
        }
    }

    fn restart(&mut self) -> Result<(), SimError> {
        self.sim = self.built.clone();
        self.ended = None;
        self.seen.iter_mut().for_each(|s| *s = 0);
        // A core that traps before its first access ends the run at once.
        if let Err(e) = self.sim.start() {
            let at = e.time().unwrap_or(Picos::ZERO);
            let reason = Reason::Error(e);
            self.ended = Some(Chip::stop(at, reason.clone(), self.trapped(&reason)));
        }
        Ok(())
    }
}
