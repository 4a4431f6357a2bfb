//! What a debugger and a replay need from the engine: a run that pauses (at
//! a time, when an observer asks, or when a watched core is let run), each
//! core's state as the engine holds it, the state each core last resumed
//! from, and every port access of every core as a compact log.
//!
//! Heads up! read the crate docs ("How time advances") first.
//!
//! Why the engine keeps resume states rather than stepping every core in
//! lock step. A core runs ahead on its local clock to its next port access,
//! so when the engine has handled every event up to a time `t`, some cores
//! are past `t`. Their state at `t` follows from the state they resumed
//! from, which nothing outside them can change: a debugger runs a copy of it
//! up to `t` (see `s40-debug`). The real run goes on untouched, so a paused
//! and continued run handles every event in the order a plain run does (the
//! ordering contract), and reaching a time costs a plain reference run to it
//! plus one copy of a core (about 0.7 kB) per resume.
//!
//! The traffic log. [`Simulation::record_traffic`] keeps, for each core, every
//! access it completes (port reads and writes, instruction fetches from a
//! port, io reads and writes): its kind, port, word and completion time,
//! enough to run that core alone against what its neighbours did
//! ([`Access`], `s40 replay`). Each access is one kind-and-port byte, the
//! time since the core's previous completion and the word, both as LEB128
//! varints: 5 to 7 bytes, every word moved appearing in the logs of its
//! writer and its reader. Both engines log the same accesses in each core's
//! own time order.

use crate::build::SourceMap;
use crate::event::Observer;
use crate::grid::CoreId;
use crate::sim::{Finished, Link, Ran, Simulation};
use crate::SimError;
use s40_core::{Core, CostTable, Picos, PortRequest, ReadKind};
use s40_isa::{Port, Word};

/// A core's state when the engine last let it run, and when that was: a
/// view of the core at a later time starts here.
#[derive(Clone, Debug)]
pub struct Resumed {
    /// Its local time then.
    pub at: Picos,
    /// The core.
    pub core: Core,
    /// Opcodes retired by then, by code.
    pub counts: [u64; 32],
    /// How many times the core was let run, this one included.
    pub seq: u64,
}

/// The resume states kept for a debugger.
#[derive(Clone, Debug)]
pub(crate) struct Resumes {
    last: Vec<Option<Resumed>>,
    watched: Vec<bool>,
    /// A watched core was let run since the last pause.
    hit: bool,
}

impl Resumes {
    #[cold]
    pub(crate) fn note(&mut self, c: usize, at: Picos, core: &Core, counts: &[u64; 32]) {
        let seq = self.last[c].as_ref().map_or(1, |r| r.seq + 1);
        self.last[c] = Some(Resumed { at, core: core.clone(), counts: *counts, seq });
        self.hit |= self.watched[c];
    }
}

/// Where [`Simulation::run_until`] stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Progress {
    /// Paused: every event up to the time asked for was handled, or a
    /// watched core was let run, or the observer asked
    /// ([`Observer::wants_pause`]). The run goes on with the next call.
    Paused,
    /// The chip is quiet: the run ended well.
    Finished(Finished),
}

/// What a port of a core is wired to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Partner {
    /// Nothing.
    None,
    /// A core, the name its end gives the port, and whether the link is a
    /// SerDes link to another chip.
    Core(CoreId, Port, bool),
    /// A device, by name.
    Device(String),
}

/// A core as the engine holds it now.
#[derive(Clone, Copy, Debug)]
pub struct CoreState<'a> {
    /// The core.
    pub core: &'a Core,
    /// Its local time: of the pending arrival while parked or before it is
    /// handled, else of its last opcode.
    pub now: Picos,
    /// What it waits on and since when, once its arrival was handled.
    pub wait: Option<(Picos, PortRequest)>,
    /// Its role.
    pub role: Option<&'a str>,
    /// Where its words came from.
    pub source: Option<&'a SourceMap>,
    /// Opcodes retired, by code.
    pub counts: &'a [u64; 32],
    /// Instruction words fetched from a port.
    pub port_fetches: u64,
}

/// What a completed access was.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum AccessKind {
    /// A data read from a port.
    Read,
    /// An instruction word fetched from a port.
    Fetch,
    /// A write to a port.
    Write,
    /// A read of the io register.
    IoRead,
    /// A write of the io register.
    IoWrite,
}

impl AccessKind {
    const ALL: [AccessKind; 5] = [AccessKind::Read, AccessKind::Fetch, AccessKind::Write, AccessKind::IoRead, AccessKind::IoWrite];

    /// The kind of access `req` asks for.
    pub fn of(req: PortRequest) -> AccessKind {
        match req {
            PortRequest::Read { kind: ReadKind::Data, .. } => AccessKind::Read,
            PortRequest::Read { kind: ReadKind::Fetch, .. } => AccessKind::Fetch,
            PortRequest::Write { .. } => AccessKind::Write,
            PortRequest::IoRead => AccessKind::IoRead,
            PortRequest::IoWrite(_) => AccessKind::IoWrite,
        }
    }
}

impl std::fmt::Display for AccessKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AccessKind::Read => "read",
            AccessKind::Fetch => "fetch",
            AccessKind::Write => "write",
            AccessKind::IoRead => "io read",
            AccessKind::IoWrite => "io write",
        })
    }
}

/// One access a core completed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Access {
    /// What it was.
    pub kind: AccessKind,
    /// The port it went through (port 0, `Right`, for io accesses).
    pub port: Port,
    /// The word read or written.
    pub value: Word,
    /// When it completed: the core went on from here.
    pub done: Picos,
}

/// Every access of every core, encoded (module docs).
#[derive(Clone, Debug, Default)]
pub struct Traffic {
    /// Each core's log, by core id.
    pub cores: Vec<Vec<u8>>,
    /// Accesses in each core's log.
    pub accesses: Vec<u64>,
    last: Vec<u64>,
}

/// A traffic log that does not decode.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the traffic log is cut or damaged at byte {0}")]
pub struct TrafficError(pub usize);

impl Traffic {
    fn new(cores: usize) -> Traffic {
        Traffic { cores: vec![vec![]; cores], accesses: vec![0; cores], last: vec![0; cores] }
    }

    #[cold]
    fn push(&mut self, c: usize, a: Access) {
        let kind = AccessKind::ALL.iter().position(|&k| k == a.kind).unwrap_or(0) as u8;
        let log = &mut self.cores[c];
        log.push(kind | (a.port.index() as u8) << 3);
        varint(log, a.done.0.saturating_sub(self.last[c]));
        varint(log, u64::from(a.value.get()));
        self.last[c] = a.done.0;
        self.accesses[c] += 1;
    }

    /// The accesses of one core's log, in order.
    pub fn decode(log: &[u8]) -> impl Iterator<Item = Result<Access, TrafficError>> + '_ {
        let mut at = 0;
        let mut done = 0u64;
        std::iter::from_fn(move || {
            if at >= log.len() {
                return None;
            }
            let start = at;
            let head = log[at];
            at += 1;
            let kind = AccessKind::ALL.get(usize::from(head & 7)).copied();
            let port = Port::ALL.get(usize::from(head >> 3)).copied();
            let dt = read_varint(log, &mut at);
            let value = read_varint(log, &mut at);
            let (Some(kind), Some(port), Some(dt), Some(value)) = (kind, port, dt, value) else {
                at = log.len();
                return Some(Err(TrafficError(start)));
            };
            if value > u64::from(Word::MASK) {
                at = log.len();
                return Some(Err(TrafficError(start)));
            }
            done = done.saturating_add(dt);
            Some(Ok(Access { kind, port, value: Word::masked(value as u32), done: Picos(done) }))
        })
    }
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn read_varint(log: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let b = *log.get(*at)?;
        *at += 1;
        v |= u64::from(b & 0x7F) << shift;
        if b & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

impl Simulation {
    /// Keep each core's state at every resume ([`Simulation::last_resume`]).
    /// Off by default: a run that keeps nothing pays one branch a resume.
    pub fn keep_resumes(&mut self) {
        let n = self.nodes.len();
        self.resumes = Some(Box::new(Resumes { last: vec![None; n], watched: vec![false; n], hit: false }));
    }

    /// Pause [`Simulation::run_until`] after an event that let core `core`
    /// run (with [`Simulation::keep_resumes`]), or stop doing so.
    pub fn watch_resumes(&mut self, core: CoreId, on: bool) {
        if let Some(w) = self.resumes.as_mut().and_then(|r| r.watched.get_mut(core.0 as usize)) {
            *w = on;
        }
    }

    /// The state core `core` was last let run from, if resumes are kept and it ran.
    pub fn last_resume(&self, core: CoreId) -> Option<&Resumed> {
        self.resumes.as_ref()?.last.get(core.0 as usize)?.as_ref()
    }

    /// Run on the reference engine until the next event is after `until`, a
    /// watched core was let run, or `obs` asks to pause after an event. The
    /// run goes on from there with the next call, exactly as one
    /// [`Simulation::run`] would have gone: the same events in the same
    /// order. Only on a chip whose run has not started on the direct engine.
    pub fn run_until<O: Observer>(&mut self, obs: &mut O, until: Picos) -> Result<Progress, SimError> {
        if self.ran.is_none() {
            self.ran = Some(Ran::Reference);
        }
        Ok(match self.drive(obs, until)? {
            Some(f) => Progress::Finished(f),
            None => Progress::Paused,
        })
    }

    /// Let every core run to its first access, as a run's start does, and
    /// handle nothing yet: each core then has a resume state at time 0.
    pub fn start(&mut self) -> Result<(), SimError> {
        if self.ran.is_none() {
            self.ran = Some(Ran::Reference);
        }
        if !self.started {
            self.started = true;
            for c in 0..self.nodes.len() {
                if let crate::sim::Outcome::Stop(e) = self.resume(c) {
                    return Err(*e);
                }
            }
            self.take_resume_hit();
        }
        Ok(())
    }

    /// Take the pause a watched core's resume asked for.
    pub(crate) fn take_resume_hit(&mut self) -> bool {
        self.resumes.as_mut().is_some_and(|r| std::mem::take(&mut r.hit))
    }

    /// Time of the last event handled.
    pub fn now(&self) -> Picos {
        self.now
    }

    /// Time of the next pending event, if any.
    pub fn next_event(&self) -> Option<Picos> {
        self.queue.peek_time()
    }

    /// Cores on the chip or board.
    pub fn core_count(&self) -> usize {
        self.nodes.len()
    }

    /// Core `id` as the engine holds it now.
    pub fn inspect(&self, id: CoreId) -> CoreState<'_> {
        let n = &self.nodes[id.0 as usize];
        CoreState {
            core: &n.core,
            now: n.now,
            wait: n.wait.map(|w| (w.since, w.req)),
            role: n.role.as_deref(),
            source: n.source.as_ref(),
            counts: &n.counts,
            port_fetches: n.port_fetches,
        }
    }

    /// What port `p` of core `id` is wired to.
    pub fn partner(&self, id: CoreId, p: Port) -> Partner {
        let n = &self.nodes[id.0 as usize];
        match n.links[p.index()] {
            Link::None => Partner::None,
            Link::Core(m, q) => Partner::Core(CoreId(m), q, n.is_serdes(p)),
            Link::Device(d) => Partner::Device(self.devices[d as usize].setup.name.clone()),
        }
    }

    /// The opcode costs of core `id`.
    pub fn costs(&self, id: CoreId) -> &CostTable {
        &self.tables[self.nodes[id.0 as usize].table as usize]
    }

    /// Log every access of every core ([`Traffic`]); call before
    /// [`Simulation::run`], take the log after with [`Simulation::take_traffic`].
    pub fn record_traffic(&mut self) {
        self.traffic = Some(Box::new(Traffic::new(self.nodes.len())));
    }

    /// The traffic log of the run, if it was recorded.
    pub fn take_traffic(&mut self) -> Option<Traffic> {
        self.traffic.take().map(|t| *t)
    }

    /// Log an access core `c` completed at `done` (with [`Simulation::record_traffic`]).
    #[inline(always)]
    pub(crate) fn log_access(&mut self, c: usize, req: PortRequest, port: Port, value: Word, done: Picos) {
        if let Some(t) = self.traffic.as_mut() {
            t.push(c, Access { kind: AccessKind::of(req), port, value, done });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every kind, port, large times and full words come back as logged.
    #[test]
    fn traffic_log_round_trips() {
        let mut t = Traffic::new(1);
        let mut want = vec![];
        let mut done = 0;
        for (i, kind) in AccessKind::ALL.iter().cycle().take(40).enumerate() {
            done += [0, 1, 127, 128, 1 << 40][i % 5];
            let a = Access { kind: *kind, port: Port::ALL[i % 4], value: Word::masked((i as u32).wrapping_mul(0x2F3A7) & Word::MASK), done: Picos(done) };
            t.push(0, a);
            want.push(a);
        }
        let got: Vec<Access> = Traffic::decode(&t.cores[0]).collect::<Result<_, _>>().unwrap();
        assert_eq!(got, want);
        assert_eq!(t.accesses[0], 40);
    }

    /// A log cut anywhere inside an access says where.
    #[test]
    fn a_cut_log_is_an_error() {
        let mut t = Traffic::new(1);
        t.push(0, Access { kind: AccessKind::Read, port: Port::Down, value: Word::masked(0x3FFFF), done: Picos(1 << 30) });
        let log = &t.cores[0];
        for cut in 1..log.len() {
            let got: Vec<_> = Traffic::decode(&log[..cut]).collect();
            assert_eq!(got, vec![Err(TrafficError(0))], "cut at {cut}");
        }
    }
}
