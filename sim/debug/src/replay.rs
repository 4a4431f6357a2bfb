//! [`Replay`]: one core run alone against the traffic a run recorded: each
//! access it reaches is completed with the word and at the time the full
//! run had, so it retires the same opcodes at the same times. A program
//! that asks for other traffic than the recording holds (a changed program,
//! `--with`) stops at the first access that departs, named with its source
//! line. A [`Target`] too, so `s40 debug --replay` steps it.

use crate::cursor::{Cursor, Ended};
use crate::recording::CoreRecord;
use crate::stops::{Goal, Stops};
use crate::target::{Reason, Stop, Target};
use crate::view::{steps, CoreView, Status};
use s40_core::{Core, CostTable, Picos, PortRequest};
use s40_engine::{Access, AccessKind, CoreId, SimError, SourceMap};
use s40_isa::Port;

/// One core against its recorded traffic.
#[derive(Debug)]
pub struct Replay {
    info: CoreRecord,
    id: CoreId,
    costs: CostTable,
    source: Option<SourceMap>,
    log: Vec<Access>,
    start: Cursor,
    cur: Cursor,
    /// Accesses completed.
    next: usize,
    step_ps: u64,
    ended: Option<Stop>,
}

/// What a replay to the end gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Accesses completed.
    pub accesses: usize,
    /// Opcodes retired.
    pub opcodes: u64,
    /// Instruction words fetched from a port.
    pub port_fetches: u64,
    /// Its local time at the end.
    pub end: Picos,
    /// Where its traffic departed from the recording, if it did.
    pub departed: Option<String>,
    /// It trapped.
    pub trapped: Option<String>,
}

impl Replay {
    /// Core `info` from the start, against `log`; `program` replaces its
    /// start state and source map (a changed program).
    pub fn new(info: CoreRecord, log: Vec<Access>, step_ps: u64, program: Option<(Core, Option<SourceMap>)>) -> Replay {
        let (mut core, source) = program.unwrap_or_else(|| (info.start(), info.source_map()));
        // As the run had it: a trap there is a trap here.
        core.set_hazard_check(info.hazard_check());
        let start = Cursor::new(core, Picos::ZERO, [0; 32]);
        Replay { id: CoreId(info.id), costs: info.costs(), source, log, cur: start.clone(), start, next: 0, step_ps, ended: None, info }
    }

    /// The core as recorded.
    pub fn info(&self) -> &CoreRecord {
        &self.info
    }

    /// "at access 12 (step 5,678)".
    fn site(&self) -> String {
        let c = &self.cur.core;
        let (addr, slot) = match c.slot() {
            4 => (c.p() & 0x1FF, 0),
            s => (c.word_addr(), s),
        };
        self.source.as_ref().and_then(|m| m.describe(addr, slot)).map(|s| format!(" at {s}")).unwrap_or_default()
    }

    /// Complete the access the core is parked on with the next recorded
    /// one; `Err` says how they differ.
    fn complete(&mut self, req: PortRequest) -> Result<(), String> {
        let n = self.next + 1;
        let Some(a) = self.log.get(self.next).copied() else {
            return Err(format!("the program asks for a {} at step {} (access {n}), but the recording ends before it", AccessKind::of(req), steps(self.cur.now, self.step_ps)));
        };
        let port_ok = match req {
            PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. } => ports.contains(a.port),
            _ => true,
        };
        let value_ok = match req {
            PortRequest::Write { value, .. } | PortRequest::IoWrite(value) => value == a.value,
            _ => true,
        };
        let at = format!("traffic departs from the recording at access {n} (step {}){}", steps(self.cur.now, self.step_ps), self.site());
        if AccessKind::of(req) != a.kind || !port_ok || !value_ok {
            let want = describe(a.kind, Some(a.port), Some(a.value));
            let got = match req {
                PortRequest::Read { ports, .. } => format!("a {} on {}", AccessKind::of(req), ports.iter().map(Port::name).collect::<Vec<_>>().join("/")),
                PortRequest::Write { ports, value } => format!("a write of 0x{:05X} to {}", value.get(), ports.iter().map(Port::name).collect::<Vec<_>>().join("/")),
                other => describe(AccessKind::of(other), None, None),
            };
            return Err(format!("{at}: the recording has {want}, the program asks for {got}"));
        }
        if a.done < self.cur.now {
            return Err(format!(
                "{at}: the program reaches {} only after the recorded one completed (step {}), so its neighbours would have waited otherwise",
                describe(a.kind, Some(a.port), Some(a.value)),
                steps(a.done, self.step_ps)
            ));
        }
        self.next += 1;
        self.cur.now = a.done;
        let op = match a.kind {
            AccessKind::Read | AccessKind::Fetch | AccessKind::IoRead => self.cur.core.complete_read(a.value),
            AccessKind::Write | AccessKind::IoWrite => self.cur.core.complete_write(),
        };
        if let Some(op) = op {
            self.cur.counts[op.code() as usize & 31] += 1;
        }
        Ok(())
    }

    /// Run to the end of the recording (or the first departure or trap).
    pub fn run_to_end(&mut self) -> Outcome {
        let stops = Stops::default();
        let stop = self.advance(&stops, &Stop::start());
        let (departed, trapped) = match stop.reason {
            Reason::Departed(why) => (Some(why), None),
            Reason::Error(e) => (None, Some(e.to_string())),
            _ => (None, None),
        };
        Outcome { accesses: self.next, opcodes: self.cur.opcodes(), port_fetches: self.fetches(), end: self.cur.now, departed, trapped }
    }

    fn fetches(&self) -> u64 {
        self.log[..self.next].iter().filter(|a| a.kind == AccessKind::Fetch).count() as u64
    }
}

fn describe(kind: AccessKind, port: Option<Port>, value: Option<s40_isa::Word>) -> String {
    match (kind, port, value) {
        (AccessKind::Write, Some(p), Some(v)) => format!("a write of 0x{:05X} to {p}", v.get()),
        (AccessKind::IoWrite, _, Some(v)) => format!("an io write of 0x{:05X}", v.get()),
        (AccessKind::IoRead | AccessKind::IoWrite, _, _) => format!("an {kind}"),
        (k, Some(p), _) => format!("a {k} on {p}"),
        (k, None, _) => format!("a {k}"),
    }
}

impl Target for Replay {
    fn step_ps(&self) -> u64 {
        self.step_ps
    }

    fn cores(&self) -> Vec<CoreId> {
        vec![self.id]
    }

    fn columns(&self) -> u16 {
        1
    }

    fn chips(&self) -> Vec<String> {
        vec![String::new()]
    }

    fn name(&self, _: CoreId) -> String {
        self.info.name.clone()
    }

    fn role(&self, _: CoreId) -> Option<String> {
        self.info.role.clone()
    }

    fn source(&self, _: CoreId) -> Option<SourceMap> {
        self.source.clone()
    }

    fn partners(&self, _: CoreId) -> Vec<(CoreId, bool)> {
        vec![]
    }

    fn view(&self, c: CoreId, _: Picos) -> CoreView {
        let status = match &self.ended {
            Some(Stop { reason: Reason::Error(SimError::Trap { trap, .. }), .. }) => Status::Trapped(*trap),
            _ => match self.cur.core.pending() {
                Some(req) => Status::Waiting { since: self.cur.now, req, ports: vec![] },
                None => Status::Computing,
            },
        };
        CoreView {
            id: c,
            name: self.info.name.clone(),
            label: self.info.label.clone(),
            role: self.info.role.clone(),
            local: self.cur.now,
            status,
            core: self.cur.core.clone(),
            opcodes: self.cur.opcodes(),
            source: self.source.clone(),
        }
    }

    fn advance(&mut self, stops: &Stops, last: &Stop) -> Stop {
        if let Some(end) = &self.ended {
            return end.clone();
        }
        let skip = matches!(last.reason, Reason::Break(_) | Reason::Step);
        let time = stops.time_after(last.at);
        let until = time.map_or(Picos(u64::MAX), |t| t.0);
        let mut first = skip;
        loop {
            if let Some(req) = self.cur.core.pending() {
                if let Err(why) = self.complete(req) {
                    let stop = Stop { at: self.cur.now, reason: Reason::Departed(why), core: Some(self.id) };
                    self.ended = Some(stop.clone());
                    return stop;
                }
                if stops.step.is_some_and(|(_, g)| matches!(g, Goal::Opcodes(n) if self.cur.opcodes() >= n)) {
                    return Stop { at: self.cur.now, reason: Reason::Step, core: Some(self.id) };
                }
            }
            let id = self.id;
            let mut met = None;
            let end = self.cur.run(&self.costs, until, std::mem::take(&mut first), &mut |k| {
                met = stops.met(id, k, false);
                met.is_some()
            });
            match end {
                Ended::Stopped => {
                    let reason = match met {
                        Some(crate::stops::Met::Break(i)) => Reason::Break(stops.breaks[i].id),
                        _ => Reason::Step,
                    };
                    return Stop { at: self.cur.now, reason, core: Some(id) };
                }
                Ended::Reached => {
                    let reason = match time.and_then(|t| t.1) {
                        Some(i) => Reason::Break(stops.breaks[i].id),
                        None => Reason::Until,
                    };
                    return Stop { at: until, reason, core: Some(id) };
                }
                Ended::Parked(_) if self.next == self.log.len() => {
                    let stop = Stop { at: self.cur.now, reason: Reason::Finished, core: Some(id) };
                    self.ended = Some(stop.clone());
                    return stop;
                }
                Ended::Parked(_) => {
                    if stops.met(id, &self.cur, true).is_some() && self.cur.now > last.at {
                        return Stop { at: self.cur.now, reason: Reason::Step, core: Some(id) };
                    }
                }
                Ended::Trapped(trap) => {
                    let e = SimError::Trap { label: self.info.label.clone(), role: self.info.role.clone().unwrap_or_default(), trap, time: self.cur.now, site: None };
                    let stop = Stop { at: self.cur.now, reason: Reason::Error(e), core: Some(id) };
                    self.ended = Some(stop.clone());
                    return stop;
                }
            }
        }
    }

    fn restart(&mut self) -> Result<(), SimError> {
        self.cur = self.start.clone();
        self.next = 0;
        self.ended = None;
        Ok(())
    }
}
