//! The event loop: arrivals in time order, rendezvous, devices, io status,
//! and the end of a run (finished, deadlocked, limited or trapped).
//!
//! Heads up! read the crate docs ("How time advances", "Ordering contract")
//! and `ISA.md` §4 first.

use crate::build::{ChipBuilder, DeviceKind, DeviceSetup, SourceMap};
use crate::error::{BlockedCore, DeadlockReport, SimError};
use crate::record::End;
use crate::event::{Endpoint, Fingerprint, Observer, Quiet, SimEvent};
use crate::grid::{Board, CoreId, Grid, Side};
use crate::profile::ChipProfile;
use crate::queue::EventQueue;
use crate::stats::ChipReport;
use petgraph::graph::{DiGraph, NodeIndex};
use s40_core::{Core, CostTable, Picos, PortRequest, ReadKind, Step};
use s40_isa::{Port, PortSet, Word};
use std::collections::HashMap;

/// A core the direct engine can go on with, and the access it has reached
/// (`None`: it computes on, preempted while computing or freed by a lean
/// rendezvous). Carried here rather than read back from the core: the core
/// has only just stored it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ready {
    pub(crate) core: u32,
    pub(crate) req: Option<PortRequest>,
}

/// What a port of a core is wired to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Link {
    /// Nothing: an outward port with no device.
    None,
    /// A neighbouring core, or the far end of a SerDes link, and the name
    /// its end gives the link's port (the same name on one chip, ISA.md
    /// §1.2; each end's own across a SerDes link).
    Core(u16, Port),
    /// A device, by index.
    Device(u16),
}

/// Where an access on a set of ports goes on the lean rendezvous
/// ([`Node::routes`]): one live port, on the chip, to a core or a device;
/// anything else (no live port, several, a SerDes link) is the general
/// path's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Route {
    /// Port `p` to core `n`, whose port is `q`.
    Core { n: u16, q: Port, p: Port },
    /// Port `p` to device `d`.
    Device { d: u16, p: Port },
    /// The general path.
    Other,
}

/// A parked core: what it waits on and since when.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Wait {
    pub(crate) since: Picos,
    pub(crate) req: PortRequest,
}

/// One core in the engine.
///
/// `repr(C)` keeps the declared order: the fields a rendezvous reads and
/// books (wait, clock, links, word and wait counters) first, then the core
/// (which puts its own hot fields first), then the per-opcode counts.
#[derive(Clone, Debug)]
#[repr(C)]
pub(crate) struct Node {
    pub(crate) wait: Option<Wait>,
    /// Local time: of the pending arrival while parked, else of the last opcode.
    pub(crate) now: Picos,
    pub(crate) links: [Link; 4],
    /// The ports with something on them, as [`PortSet`] bits.
    pub(crate) linked: u8,
    /// The ports that are SerDes links to another chip, as [`PortSet`] bits.
    pub(crate) serdes: u8,
    /// Where an access on each set of ports goes on the lean rendezvous,
    /// by [`PortSet`] bits: made once from `links`, `linked` and `serdes`,
    /// so the access looks up one entry.
    pub(crate) routes: [Route; 16],
    /// Its opcode costs: an index into `Simulation::tables`.
    pub(crate) table: u16,
    pub(crate) io_written: u32,
    pub(crate) port_fetches: u64,
    pub(crate) words_in: [u64; 4],
    pub(crate) words_out: [u64; 4],
    /// Suspended picoseconds by port: [read, write].
    pub(crate) suspended: [[u64; 2]; 4],
    /// Fingerprint hash of the words each port took (see [`Fingerprint`]).
    pub(crate) taken: [u64; 4],
    /// Suspended picoseconds waiting for code on several ports (idle).
    pub(crate) idle: u64,
    pub(crate) core: Core,
    pub(crate) counts: [u64; 32],
    pub(crate) role: Option<String>,
    pub(crate) source: Option<SourceMap>,
    /// Its native code on the direct engine (module `native`).
    pub(crate) native: crate::native::Slot,
}

impl Node {
    /// Make `routes` from the links (which nothing changes after).
    fn make_routes(&mut self) {
        for bits in 0..16u8 {
            let live = bits & self.linked;
            self.routes[bits as usize] = match PortSet::from_bits(live).only() {
                Some(p) if live & self.serdes == 0 => match self.links[p.index()] {
                    Link::Core(n, q) => Route::Core { n, q, p },
                    Link::Device(d) => Route::Device { d, p },
                    Link::None => Route::Other,
                },
                _ => Route::Other,
            };
        }
    }

    /// True when port `p` is a SerDes link to another chip.
    #[inline(always)]
    pub(crate) fn is_serdes(&self, p: Port) -> bool {
        self.serdes & PortSet::single(p).bits() != 0
    }

    /// Book `waited` picoseconds of suspension on `req`: to the port `p` it
    /// waited on (read or write), or as idle when it waited for code on
    /// several ports.
    pub(crate) fn book_wait(&mut self, req: PortRequest, p: Port, waited: u64) {
        match req {
            PortRequest::Read { ports, kind: ReadKind::Fetch } if ports.is_multi() => self.idle += waited,
            PortRequest::Read { .. } => self.suspended[p.index()][0] += waited,
            _ => self.suspended[p.index()][1] += waited,
        }
    }
}

/// A device in the engine.
#[derive(Clone, Debug)]
pub(crate) struct Device {
    pub(crate) setup: DeviceSetup,
    pub(crate) core: u16,
    pub(crate) port: Port,
    /// Source: next word to offer.
    pub(crate) next: usize,
    /// Sink: earliest time it takes the next word.
    pub(crate) free_at: Picos,
    /// Each word it moved, with the end of its transfer.
    pub(crate) log: Vec<(Picos, Word)>,
    /// Sink: fingerprint hash of the words it took.
    pub(crate) taken: u64,
}

impl Device {
    pub(crate) fn ready_at(&self) -> Option<Picos> {
        match &self.setup.kind {
            DeviceKind::Source { words, interval, start } => {
                (self.next < words.len()).then(|| Picos(start.0.saturating_add(interval.0.saturating_mul(self.next as u64))))
            }
            DeviceKind::Sink { .. } => Some(self.free_at),
        }
    }

    pub(crate) fn is_source(&self) -> bool {
        matches!(self.setup.kind, DeviceKind::Source { .. })
    }

    /// A source's next word, moving now and done at `done`: logged, and the
    /// source on to the word after.
    pub(crate) fn give(&mut self, done: Picos) -> Word {
        let DeviceKind::Source { words, .. } = &self.setup.kind else { unreachable!("only a source gives words") };
        let v = words[self.next];
        self.next += 1;
        self.log.push((done, v));
        v
    }

    /// `value` came in `[start, done]`: logged, and a sink free again an
    /// interval after `start`.
    pub(crate) fn take(&mut self, value: Word, start: Picos, done: Picos) {
        self.log.push((done, value));
        if let DeviceKind::Sink { interval } = self.setup.kind {
            self.free_at = Picos(start.0.saturating_add(interval.0));
        }
    }
}

/// Words a sink collected.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SinkLog {
    /// The device name.
    pub name: String,
    /// Each word with the time it arrived.
    pub words: Vec<(Picos, Word)>,
}

/// A run that ended with every core idle or drained: waiting for input the
/// sources have finished giving, or for code.
#[derive(Clone, Debug, PartialEq)]
pub struct Finished {
    /// Time of the last activity.
    pub end: Picos,
    /// What the sinks got.
    pub sinks: Vec<SinkLog>,
    /// Sources that still held words nobody read: (name, words left).
    pub undelivered: Vec<(String, usize)>,
}

/// A chip ready to run. Made by [`ChipBuilder::build`].
#[derive(Clone, Debug)]
pub struct Simulation {
    pub(crate) profile: ChipProfile,
    /// The chips and their SerDes links.
    pub(crate) board: Board,
    /// The distinct opcode cost tables (one, unless some cores cost
    /// otherwise): one table is 512 bytes, and forty copies of it would
    /// crowd the cores out of the L1 cache.
    pub(crate) tables: Vec<CostTable>,
    pub(crate) nodes: Vec<Node>,
    pub(crate) devices: Vec<Device>,
    /// Pending events, by target: a core id, or `ncores` + a device index.
    pub(crate) queue: EventQueue,
    pub(crate) now: Picos,
    pub(crate) limit: Picos,
    pub(crate) step_limit: u64,
    pub(crate) transfers: u64,
    /// Of those, the words moved from inside a core's run (`direct::Meeting`).
    pub(crate) met_in_runs: u64,
    /// The engine asked for.
    engine: Engine,
    /// What ran, once [`Simulation::run`] started.
    pub(crate) ran: Option<Ran>,
    /// Direct engine: cores that can go on, as a stack.
    pub(crate) ready: Vec<Ready>,
    /// Direct engine: the chip as built, to hand to the reference engine.
    pub(crate) snapshot: Option<Box<Simulation>>,
    /// Direct engine: a core or rendezvous went past the step limit.
    pub(crate) beyond: bool,
    /// The direct engine is running (cores go on the `ready` stack).
    pub(crate) direct: bool,
    /// Why the direct engine handed over.
    pub(crate) handover: Option<String>,
    pub(crate) started: bool,
    pub(crate) interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// Simulated ps a core runs between looks at the interrupt flag.
    slice: Picos,
    /// A core saw the interrupt flag mid-computation and posted its
    /// continuation; the run stops after the event being handled.
    pub(crate) preempted: bool,
    /// Where a run stopped on its step limit: reports end there.
    pub(crate) stopped_at: Option<Picos>,
    /// The happens-before graph being recorded, when asked for ([`Simulation::record_graph`]).
    pub(crate) recorder: Option<Box<crate::record::Recorder>>,
    /// Each core's state at its last resume, for a debugger ([`Simulation::keep_resumes`]).
    pub(crate) resumes: Option<Box<crate::debug::Resumes>>,
    /// Every access of every core, when asked for ([`Simulation::record_traffic`]).
    pub(crate) traffic: Option<Box<crate::debug::Traffic>>,
    /// Threads the direct engine may use on a board (module `threads`).
    pub(crate) threads: usize,
    /// Chips kept on one thread, by index.
    pub(crate) atoms: Vec<Vec<usize>>,
    /// A copy's place in a threaded run (module `threads`); `None` on one thread.
    pub(crate) remote: Option<crate::threads::Remote>,
    /// Threads the last run used.
    pub(crate) threads_used: usize,
    /// Direct engine: ready cores handled, for the looks at the interrupt flag.
    pub(crate) handled: u32,
    /// Direct engine: run cores on native code where it has it (module `native`).
    pub(crate) native: bool,
    /// The native code made so far.
    pub(crate) natives: crate::native::Natives,
}

/// Opcodes a computing core runs between looks at the interrupt flag (at the
/// cheapest opcode's cost): a few milliseconds of wall time, so Ctrl-C stops
/// a core that never touches a port as quickly as one that does.
const SLICE_OPS: u64 = 1 << 20;

/// Why the direct engine's loop stopped before the chip was quiet.
pub(crate) enum Halt {
    /// The interrupt flag was seen.
    Interrupted,
    /// Another thread of a threaded run ended it.
    Stopped,
    /// An error ends the run.
    Stop(Box<SimError>),
    /// The reference engine must run it (the reason is in `Simulation::handover`).
    Handover,
}

/// What handling an arrival decided.
pub(crate) enum Outcome {
    Done,
    /// Boxed: the error is rare and large, and every handler returns this.
    Stop(Box<SimError>),
    /// The direct engine met an access it cannot resolve alone; the reason
    /// is in `Simulation::handover`.
    Handover,
}

impl Outcome {
    /// As the direct engine's loop takes it: go on, or halt.
    #[inline(always)]
    pub(crate) fn halt(self) -> Result<(), Halt> {
        match self {
            Outcome::Done => Ok(()),
            Outcome::Stop(e) => Err(Halt::Stop(e)),
            Outcome::Handover => Err(Halt::Handover),
        }
    }
}

/// Which engine resolves the rendezvous. The crate docs ("Two engines")
/// say how they differ.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// Each core runs until it blocks; a rendezvous completes when its
    /// second side arrives, with no global queue. The default.
    #[default]
    Direct,
    /// Every arrival through one time-ordered queue: the oracle.
    Reference,
}

/// Which engine ran a chip.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ran {
    /// The direct engine, to the end.
    Direct,
    /// The reference engine, as asked.
    Reference,
    /// The reference engine, though the direct one was asked for: why.
    HandedOver(String),
}

impl std::fmt::Display for Ran {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ran::Direct => write!(f, "direct"),
            Ran::Reference => write!(f, "reference"),
            Ran::HandedOver(why) => write!(f, "reference (the direct engine handed over: {why})"),
        }
    }
}

impl Simulation {
    pub(crate) fn new(b: ChipBuilder) -> Simulation {
        let grid = &b.board;
        let mut nodes: Vec<Node> = grid
            .ids()
            .map(|id| Node {
                core: Core::new(),
                now: Picos::ZERO,
                wait: None,
                counts: [0; 32],
                port_fetches: 0,
                suspended: [[0; 2]; 4],
                taken: [Fingerprint::start(); 4],
                idle: 0,
                words_in: [0; 4],
                words_out: [0; 4],
                io_written: 0x15555,
                links: Port::ALL.map(|p| match grid.neighbour(id, grid.side_of(id, p)) {
                    Some(n) => Link::Core(n.0, grid.port_of(n, grid.side_towards(n, id).unwrap_or(Side::North))),
                    None => Link::None,
                }),
                linked: 0,
                serdes: Port::ALL
                    .iter()
                    .filter(|&&p| grid.is_serdes(id, grid.side_of(id, p)))
                    .map(|&p| PortSet::single(p).bits())
                    .sum(),
                routes: [Route::Other; 16],
                table: 0,
                role: None,
                source: None,
                native: Default::default(),
            })
            .collect();
        for c in b.cores {
            let n = &mut nodes[c.core.0 as usize];
            n.core = Core::with_program(&c.image, c.entry);
            n.role = Some(c.role);
            n.source = c.source;
        }
        let devices = b
            .devices
            .into_iter()
            .enumerate()
            .map(|(i, d)| {
                let port = grid.port_of(d.core, d.side);
                nodes[d.core.0 as usize].links[port.index()] = Link::Device(i as u16);
                Device { core: d.core.0, port, next: 0, free_at: Picos::ZERO, log: vec![], taken: Fingerprint::start(), setup: d }
            })
            .collect();
        for n in &mut nodes {
            n.core.set_hazard_check(b.profile.hazards);
            n.linked = Port::ALL.iter().filter(|p| n.links[p.index()] != Link::None).map(|&p| PortSet::single(p).bits()).sum();
            n.make_routes();
        }
        let step = b.profile.step_ps;
        let mut tables = vec![b.profile.cost_table()];
        for (core, table) in b.core_costs {
            let i = tables.iter().position(|t| *t == table).unwrap_or_else(|| {
                tables.push(table);
                tables.len() - 1
            });
            nodes[core.0 as usize].table = i as u16;
        }
        for n in &mut nodes {
            n.core.set_costs(&tables[n.table as usize]);
        }
        let cheapest = tables.iter().flat_map(|t| t.time.iter()).map(|t| t.0).filter(|&t| t > 0).min().unwrap_or(1);
        Simulation {
            tables,
            board: b.board,
            profile: b.profile,
            nodes,
            devices,
            queue: EventQueue::default(),
            now: Picos::ZERO,
            limit: Picos(b.step_limit.saturating_mul(step)),
            step_limit: b.step_limit,
            transfers: 0,
            met_in_runs: 0,
            engine: b.engine,
            ran: None,
            ready: vec![],
            snapshot: None,
            beyond: false,
            direct: false,
            handover: None,
            started: false,
            interrupt: None,
            slice: Picos(SLICE_OPS * cheapest),
            preempted: false,
            stopped_at: None,
            recorder: None,
            resumes: None,
            traffic: None,
            threads: b.threads,
            atoms: b.atoms,
            remote: None,
            threads_used: 1,
            handled: 0,
            native: true,
            natives: Default::default(),
        }
    }

    /// Stop [`Simulation::run`] with [`SimError::Interrupted`] once `flag` is
    /// set (checked every 4096 events, and every 2^20 opcodes of a core that
    /// computes without touching a port). Not set by default. An interrupted
    /// run can be continued by calling [`Simulation::run`] again.
    pub fn set_interrupt(&mut self, flag: std::sync::Arc<std::sync::atomic::AtomicBool>) {
        self.interrupt = Some(flag);
    }

    /// The interrupt flag set with [`Simulation::set_interrupt`], if any.
    pub fn interrupt_flag(&self) -> Option<std::sync::Arc<std::sync::atomic::AtomicBool>> {
        self.interrupt.clone()
    }

    /// The engine asked for.
    pub fn engine(&self) -> Engine {
        self.engine
    }

    /// The profile the chip was built with.
    pub fn profile(&self) -> &ChipProfile {
        &self.profile
    }

    /// The grid.
    pub fn grid(&self) -> Grid {
        self.profile.grid
    }

    /// The core at `id` (for tests and inspection).
    pub fn core(&self, id: CoreId) -> &Core {
        &self.nodes[id.0 as usize].core
    }

    /// Fingerprint of the transfers so far.
    pub fn fingerprint(&self) -> Fingerprint {
        let cores = self.nodes.iter().flat_map(|n| n.taken);
        let sinks = self.devices.iter().filter(|d| !d.is_source()).map(|d| d.taken);
        Fingerprint::fold(cores.chain(sinks))
    }

    /// Which engine ran (or runs) the chip, and why the reference engine
    /// did when the direct one was asked for. `None` before [`Simulation::run`].
    pub fn engine_ran(&self) -> Option<&Ran> {
        self.ran.as_ref()
    }

    /// Run on `engine` (the direct engine by default). Only before
    /// [`Simulation::run`] is first called.
    pub fn set_engine(&mut self, engine: Engine) {
        if self.ran.is_none() {
            self.engine = engine;
        }
    }

    /// Whether the direct engine runs cores on native code where it can
    /// (the default; the `s40-jit` crate). Off, it runs the interpreter
    /// alone, as the reference engine always does.
    pub fn set_native(&mut self, native: bool) {
        self.native = native;
    }

    /// Cores with native code now (direct engine; module `native`).
    pub fn native_cores(&self) -> usize {
        self.nodes.iter().filter(|n| n.native.has_code()).count()
    }

    /// Words moved so far (core-to-core and device transfers).
    pub fn transfers(&self) -> u64 {
        self.transfers
    }

    /// Of [`Simulation::transfers`], the words the direct engine moved from
    /// inside a core's run: a core meeting a partner already parked, on the
    /// lean path with an observer that ignores events (module `direct`).
    /// None on the reference engine, or with events or per-core detail kept.
    pub fn words_met_in_runs(&self) -> u64 {
        self.met_in_runs
    }

    /// Counters so far, at the current time: of the chip, or of every chip
    /// of a board together (cores numbered on the board).
    pub fn report(&self) -> ChipReport {
        ChipReport::of(self, None)
    }

    /// Each chip's counters (cores numbered on their chip); one report, the
    /// same as [`Simulation::report`]'s, for a lone chip.
    pub fn chip_reports(&self) -> Vec<ChipReport> {
        match self.board.is_board() {
            true => (0..self.board.chips.len()).map(|k| ChipReport::of(self, Some(k))).collect(),
            false => vec![self.report()],
        }
    }

    /// The chips and their SerDes links.
    pub fn board(&self) -> &Board {
        &self.board
    }

    /// Post an event; one after the limit only ends the run, so it is posted
    /// at the limit + 1 ps (which keeps times below the queue's horizon).
    pub(crate) fn post(&mut self, time: Picos, target: u32) {
        self.queue.push(time.min(self.limit + Picos(1)), target);
    }

    /// Words the sinks have taken so far.
    pub fn sinks(&self) -> Vec<SinkLog> {
        self.devices
            .iter()
            .filter(|d| !d.is_source())
            .map(|d| SinkLog { name: d.setup.name.clone(), words: d.log.clone() })
            .collect()
    }

    /// The words device `name` moved so far, each with its transfer's end, borrowed.
    pub fn device_words(&self, name: &str) -> &[(Picos, Word)] {
        self.devices.iter().find(|d| d.setup.name == name).map_or(&[], |d| d.log.as_slice())
    }

    /// Run a core from its local time to its next port access and post it
    /// (reference engine) or put it on the ready stack (direct engine).
    /// With an interrupt flag, the core runs in slices and looks at the flag
    /// after each; once it is set, the core posts its continuation instead
    /// (handled as a core with nothing pending).
    pub(crate) fn resume(&mut self, c: usize) -> Outcome {
        if let Some(r) = self.recorder.as_mut() {
            r.enter(c, &self.nodes[c].counts);
        }
        if let Some(r) = self.resumes.as_mut() {
            let n = &self.nodes[c];
            r.note(c, n.now, &n.core, &n.counts);
        }
        let step = self.compute(c, false);
        if let Some(r) = self.recorder.as_mut() {
            r.leave(c, &self.nodes[c].counts);
        }
        self.computed(c, step)
    }

    /// Run core `c`'s interpreter from its local time to its next port
    /// access it cannot finish (with `in_runs`, the direct engine's lean
    /// path, an access whose partner is parked already moves its word and
    /// the run goes on: `direct::Meeting`), a trap, the step limit or (with
    /// an interrupt flag set) a preemption, which sets `self.preempted`.
    #[inline(always)]
    pub(crate) fn compute(&mut self, c: usize, in_runs: bool) -> Step {
        if self.direct && self.native && self.nodes[c].native.watched() {
            return self.compute_native(c);
        }
        // SAFETY: until it goes, at the end of this function, `self.nodes`
        // is reached only through `meeting` and the three fields below;
        // `self.ready` and the transfer counts not at all (the loop reads
        // the interrupt flag, the limits and sets `preempted`).
        let mut meeting = unsafe { crate::direct::Meeting::new(self, c, in_runs) };
        let node = meeting.node();
        // SAFETY: `node` is node `c` (`Meeting::node`); the three fields
        // are disjoint, and `meeting` touches none of them (its docs).
        let (core, now, counts) = unsafe { (&mut *std::ptr::addr_of_mut!((*node).core), &mut *std::ptr::addr_of_mut!((*node).now), &mut *std::ptr::addr_of_mut!((*node).counts)) };
        loop {
            let until = match &self.interrupt {
                Some(_) => self.limit.min(*now + self.slice),
                None => self.limit,
            };
            match core.run_meeting(now, until, counts, &mut meeting) {
                Step::Retired(_) if *now <= self.limit => {
                    if self.interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                        self.preempted = true;
                        break Step::Retired(s40_isa::Opcode::Nop);
                    }
                }
                step => break step,
            }
        }
    }

    /// [`Simulation::compute`] for a core with native code, or still looked
    /// at for it (module `native`). Out of line, and the loop written out
    /// twice: with the test inside the loop above a frame cost 4 % more
    /// instructions, and with one loop shared through a closure 3.5 %.
    #[inline(never)]
    fn compute_native(&mut self, c: usize) -> Step {
        let node = &mut self.nodes[c];
        loop {
            let until = match &self.interrupt {
                Some(_) => self.limit.min(node.now + self.slice),
                None => self.limit,
            };
            match node.native.run(&mut node.core, &mut self.natives, &mut node.now, until, &mut node.counts) {
                Step::Retired(_) if node.now <= self.limit => {
                    if self.interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                        self.preempted = true;
                        break Step::Retired(s40_isa::Opcode::Nop);
                    }
                }
                step => break step,
            }
        }
    }

    /// What follows [`Simulation::compute`]: a trap reported (or handed
    /// over), and the core's arrival posted (reference engine) or put on
    /// the ready stack (direct engine).
    pub(crate) fn computed(&mut self, c: usize, step: Step) -> Outcome {
        match step {
            // Retired: past the limit (the event posted below ends the run),
            // or preempted (the event continues the core).
            Step::Port(_) | Step::Retired(_) => {}
            Step::Trap(_) if self.direct => {
                // The reference engine reports the first trap in time order.
                return self.hand_over(c, "trapped");
            }
            Step::Trap(trap) => {
                let grid = &self.board;
                let node = &self.nodes[c];
                return Outcome::Stop(Box::new(SimError::Trap {
                    label: grid.label(CoreId(c as u16)),
                    role: node.role.clone().unwrap_or_else(|| "(no program)".into()),
                    trap,
                    time: node.now,
                    site: node.source.as_ref().and_then(|s| s.site(node.core.word_addr(), node.core.slot())),
                }));
            }
        }
        let t = self.nodes[c].now;
        if !self.direct {
            self.post(t, c as u32);
        } else if t > self.limit {
            self.beyond = true;
        } else {
            let req = match step {
                Step::Port(req) => Some(req),
                _ => None,
            };
            self.ready.push(Ready { core: c as u32, req });
        }
        Outcome::Done
    }

    /// Run until the chip is quiet, deadlocked, trapped or past the step
    /// limit, on the engine asked for ([`Engine::Direct`] by default). The
    /// direct engine runs only with an observer that takes events in any
    /// order; it hands the run to the reference engine, from time 0, when it
    /// meets an access whose answer depends on global time.
    /// [`Simulation::engine_ran`] then says why. An observer that ignores
    /// events is told none ([`Observer::ignores_events`]): the engines are
    /// compiled for it once more, with every event left out.
    pub fn run<O: Observer>(&mut self, obs: &mut O) -> Result<Finished, SimError> {
        if obs.ignores_events() {
            return self.run_told(&mut Quiet(obs));
        }
        self.run_told(obs)
    }

    /// [`Simulation::run`] telling `obs` every event.
    fn run_told<O: Observer>(&mut self, obs: &mut O) -> Result<Finished, SimError> {
        if self.ran.is_none() {
            self.ran = Some(match self.engine {
                Engine::Reference => Ran::Reference,
                Engine::Direct if obs.any_order() => Ran::Direct,
                Engine::Direct => Ran::HandedOver("an observer takes events in time order only".into()),
            });
            if self.ran == Some(Ran::Direct) {
                self.snapshot = Some(Box::new(self.clone()));
            }
        }
        if self.ran == Some(Ran::Direct) {
            if let Some(result) = self.run_direct(obs) {
                return result;
            }
            let why = self.handover.take().unwrap_or_default();
            if let Some(built) = self.snapshot.take() {
                // The flag set last, which may be newer than the chip as built.
                let interrupt = self.interrupt.take();
                *self = *built;
                self.interrupt = interrupt;
            }
            self.ran = Some(Ran::HandedOver(why));
            obs.restart();
        }
        self.run_reference(obs)
    }

    /// [`Simulation::run`] on the reference engine.
    fn run_reference<O: Observer>(&mut self, obs: &mut O) -> Result<Finished, SimError> {
        loop {
            if let Some(f) = self.drive(obs, Picos(u64::MAX))? {
                return Ok(f);
            }
        }
    }

    /// The reference event loop, up to the first event after `until`, or up
    /// to a pause a watched core or `obs` asks for ([`Simulation::run_until`]):
    /// `None` when it paused.
    pub(crate) fn drive<O: Observer>(&mut self, obs: &mut O, until: Picos) -> Result<Option<Finished>, SimError> {
        if !self.started {
            self.started = true;
            for c in 0..self.nodes.len() {
                if let Outcome::Stop(e) = self.resume(c) {
                    return Err(*e);
                }
            }
            if self.take_resume_hit() {
                return Ok(None);
            }
        }
        if std::mem::take(&mut self.preempted) {
            return Err(SimError::Interrupted { time: self.end_time().max(self.now) });
        }
        let ncores = self.nodes.len() as u32;
        let mut handled: u32 = 0;
        while let Some((t, target)) = self.queue.pop_until(until) {
            handled = handled.wrapping_add(1);
            let now_and_then = handled.is_multiple_of(4096);
            if now_and_then && self.interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
                self.post(t, target);
                return Err(SimError::Interrupted { time: self.now });
            }
            if t > self.limit {
                self.now = self.limit;
                self.stopped_at = Some(self.limit);
                return Err(SimError::StepLimit { steps: self.step_limit, time: self.limit });
            }
            if now_and_then {
                obs.on_progress(t);
            }
            self.now = t;
            let outcome = if target < ncores {
                self.arrive(target as usize, obs)
            } else {
                self.device_ready((target - ncores) as usize, obs)
            };
            if let Outcome::Stop(e) = outcome {
                return Err(*e);
            }
            if std::mem::take(&mut self.preempted) {
                return Err(SimError::Interrupted { time: self.end_time().max(self.now) });
            }
            if self.take_resume_hit() | obs.wants_pause() {
                return Ok(None);
            }
        }
        match self.queue.peek_time() {
            Some(_) => Ok(None),
            None => self.finish().map(Some),
        }
    }

    /// Handle core `c` arriving at its pending request at `self.now`.
    fn arrive<O: Observer>(&mut self, c: usize, obs: &mut O) -> Outcome {
        let Some(req) = self.nodes[c].core.pending() else {
            // A continuation: the core was preempted while computing.
            return self.resume(c);
        };
        let now = self.now;
        self.nodes[c].wait = Some(Wait { since: now, req });
        // The common case first: one port, to a core.
        if let PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. } = req {
            if let Some((p, Link::Core(n, q))) = ports.only().map(|p| (p, self.nodes[c].links[p.index()])) {
                let n = n as usize;
                return match (req, self.nodes[n].wait.map(|w| w.req)) {
                    (PortRequest::Read { .. }, Some(PortRequest::Write { ports: wp, value })) if wp.contains(q) => {
                        self.wire_wait(c, p, now, req, obs);
                        self.pass((n, q), (c, p), value, now, obs)
                    }
                    (PortRequest::Write { value, .. }, Some(PortRequest::Read { ports: rp, .. })) if rp.contains(q) => {
                        self.wire_wait(c, p, now, req, obs);
                        self.pass((c, p), (n, q), value, now, obs)
                    }
                    _ => {
                        // No device on the port, so no wake-up to post.
                        obs.on_event(&SimEvent::Suspend { time: now, core: CoreId(c as u16), request: req });
                        Outcome::Done
                    }
                };
            }
        }
        self.arrive_general(c, req, now, obs)
    }

    /// [`Simulation::arrive`] for io, multiport and device accesses.
    fn arrive_general<O: Observer>(&mut self, c: usize, req: PortRequest, now: Picos, obs: &mut O) -> Outcome {
        match req {
            PortRequest::IoRead => {
                if let Some(r) = self.recorder.as_mut() {
                    r.inexact(format!("core {} reads io status, which depends on global time", self.board.label(CoreId(c as u16))));
                }
                let v = self.io_status(c);
                self.complete(c, now, Some(v))
            }
            PortRequest::IoWrite(v) => {
                self.nodes[c].io_written = v.get();
                self.complete(c, now, None)
            }
            PortRequest::Read { ports, .. } => {
                if let Some((port, from, theirs)) = self.find_writer(c, ports) {
                    self.wire_wait(c, port, now, req, obs);
                    self.transfer(from, &[(c, theirs, port)], now, obs)
                } else {
                    self.suspend(c, req, ports, obs);
                    Outcome::Done
                }
            }
            PortRequest::Write { ports, .. } => {
                let readers = self.find_readers(c, ports);
                if readers.is_empty() {
                    self.suspend(c, req, ports, obs);
                    Outcome::Done
                } else {
                    let port = readers.items[0].1;
                    for &(_, wp, _) in readers.as_slice() {
                        self.wire_wait(c, wp, now, req, obs);
                    }
                    self.transfer((Endpoint::Core(CoreId(c as u16), port), c as u32), readers.as_slice(), now, obs)
                }
            }
        }
    }

    /// A recorded run in which core `c` meets a partner on an access that
    /// names several live ports (which partner it meets depends on global
    /// time) is an estimate.
    fn note_multiport(&mut self, c: usize) {
        let ports = match self.nodes[c].wait.map(|w| w.req) {
            Some(PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. }) => ports,
            _ => return,
        };
        if (ports.bits() & self.nodes[c].linked).count_ones() > 1 {
            let why = format!("core {} met a partner on an access to several live ports, which depends on global time", self.board.label(CoreId(c as u16)));
            if let Some(r) = self.recorder.as_mut() {
                r.inexact(why);
            }
        }
    }

    /// Park `c`, and wake it later if a device on one of its ports will be ready.
    fn suspend<O: Observer>(&mut self, c: usize, request: PortRequest, ports: PortSet, obs: &mut O) {
        obs.on_event(&SimEvent::Suspend { time: self.now, core: CoreId(c as u16), request });
        for p in ports.iter() {
            if let Link::Device(d) = self.nodes[c].links[p.index()] {
                let dev = &self.devices[d as usize];
                let wants = matches!(request, PortRequest::Read { .. }) == dev.is_source();
                if let (true, Some(at)) = (wants, dev.ready_at()) {
                    if at > self.now {
                        let ncores = self.nodes.len() as u32;
                        self.post(at, ncores + d as u32);
                    }
                }
            }
        }
    }

    /// A device's next word (or free slot) is ready: serve its core if it waits.
    fn device_ready<O: Observer>(&mut self, d: usize, obs: &mut O) -> Outcome {
        let dev = &self.devices[d];
        let (c, port) = (dev.core as usize, dev.port);
        let Some(wait) = self.nodes[c].wait else {
            return Outcome::Done;
        };
        match wait.req {
            PortRequest::Read { ports, .. } if ports.contains(port) && dev.is_source() => {
                match self.find_writer(c, ports) {
                    Some((p, from, theirs)) => self.transfer(from, &[(c, theirs, p)], self.now, obs),
                    None => Outcome::Done,
                }
            }
            PortRequest::Write { ports, .. } if ports.contains(port) && !dev.is_source() => {
                let readers = self.find_readers(c, ports);
                if readers.is_empty() {
                    return Outcome::Done;
                }
                let first = readers.items[0].1;
                self.transfer((Endpoint::Core(CoreId(c as u16), first), c as u32), readers.as_slice(), self.now, obs)
            }
            _ => Outcome::Done,
        }
    }

    /// The first partner (right, down, left, up) ready to write to `c` on `ports`.
    /// Returns the port, the writer as (endpoint, node-or-device code), and
    /// the writer's name for the port.
    fn find_writer(&self, c: usize, ports: PortSet) -> Option<(Port, (Endpoint, u32), Port)> {
        for p in ports.iter() {
            match self.nodes[c].links[p.index()] {
                Link::Core(n, q) => {
                    if let Some(Wait { req: PortRequest::Write { ports: wp, .. }, .. }) = self.nodes[n as usize].wait {
                        if wp.contains(q) {
                            return Some((p, (Endpoint::Core(CoreId(n), q), n as u32), q));
                        }
                    }
                }
                Link::Device(d) => {
                    let dev = &self.devices[d as usize];
                    if dev.is_source() && dev.ready_at().is_some_and(|t| t <= self.now) {
                        return Some((p, (Endpoint::Device(d as usize), DEVICE | d as u32), p));
                    }
                }
                Link::None => {}
            }
        }
        None
    }

    /// Every partner ready to read what `c` writes on `ports`.
    fn find_readers(&self, c: usize, ports: PortSet) -> Readers {
        let mut out = Readers::default();
        for p in ports.iter() {
            match self.nodes[c].links[p.index()] {
                Link::Core(n, q) => {
                    if let Some(Wait { req: PortRequest::Read { ports: rp, .. }, .. }) = self.nodes[n as usize].wait {
                        if rp.contains(q) {
                            out.push((n as usize, p, q));
                        }
                    }
                }
                Link::Device(d) => {
                    let dev = &self.devices[d as usize];
                    if !dev.is_source() && dev.free_at <= self.now {
                        out.push((DEVICE as usize | d as usize, p, p));
                    }
                }
                Link::None => {}
            }
        }
        out
    }

    /// The common rendezvous: core `w` writes `value` through its port `wp`
    /// to core `r` alone, which reads it on its port `rp`. Does what
    /// [`Simulation::transfer`] does for that case, in the same order,
    /// without its device and multiport cases.
    pub(crate) fn pass<O: Observer>(&mut self, (w, wp): (usize, Port), (r, rp): (usize, Port), value: Word, start: Picos, obs: &mut O) -> Outcome {
        if self.recorder.is_some() {
            self.note_multiport(w);
            self.note_multiport(r);
            let serdes = self.nodes[w].is_serdes(wp);
            if let Some(rec) = self.recorder.as_mut() {
                rec.access(End::Core(w), End::Core(r), serdes);
            }
        }
        let start = start + self.wire(w, wp);
        let done = start + Picos(self.profile.classes.memory.ps);
        if self.traffic.is_some() {
            self.log_write(w, wp, value, done);
        }
        self.taken(w, wp, start, done);
        self.deliver(Endpoint::Core(CoreId(w as u16), wp), r, rp, value, start, done, obs);
        match self.resume(w) {
            Outcome::Done => self.resume(r),
            stop => stop,
        }
    }

    /// The writer's side of a word core `w` wrote on its port `p` to one
    /// reader: counted, its wait closed at `start`, its write finished at `done`.
    #[inline(always)]
    pub(crate) fn taken(&mut self, w: usize, p: Port, start: Picos, done: Picos) {
        self.nodes[w].words_out[p.index()] += 1;
        self.settle(w, p, start, done);
        self.finish_write(w);
    }

    /// Tell `obs` that core `c`, meeting its partner on port `p` at `time`,
    /// waits for the word to cross a SerDes link: it is suspended until the
    /// transfer starts (the partner, parked already, was told when it parked).
    #[inline(always)]
    pub(crate) fn wire_wait<O: Observer>(&self, c: usize, p: Port, time: Picos, request: PortRequest, obs: &mut O) {
        if self.nodes[c].is_serdes(p) {
            obs.on_event(&SimEvent::Suspend { time, core: CoreId(c as u16), request });
        }
    }

    /// The time a word on port `p` of core `c` spends on the wire before
    /// the port cycle that completes it: none on the chip; across a SerDes
    /// link, the SerDes word's time less a memory-class cost. Both ends wait
    /// for it, suspended, so a transfer over SerDes starts that much after
    /// the later arrival and completes a memory-class cost after that (a
    /// SerDes word takes at least a memory-class cost).
    #[inline(always)]
    pub(crate) fn wire(&self, c: usize, p: Port) -> Picos {
        if self.nodes[c].is_serdes(p) {
            Picos(self.profile.serdes_word().0 - self.profile.classes.memory.ps)
        } else {
            Picos::ZERO
        }
    }

    /// Move the word from `from` to each reader (reader, the writer's name
    /// for the port, the reader's), completing at `start` + the memory-class
    /// cost (after the wire time, when a reader is across a SerDes link), and
    /// resume every core involved.
    pub(crate) fn transfer<O: Observer>(
        &mut self,
        from: (Endpoint, u32),
        readers: &[(usize, Port, Port)],
        start: Picos,
        obs: &mut O,
    ) -> Outcome {
        let wire = readers.iter().filter(|&&(r, _, _)| r & DEVICE as usize == 0).map(|&(r, _, rp)| self.wire(r, rp)).max().unwrap_or(Picos::ZERO);
        if self.recorder.is_some() {
            self.record_transfer(from.0, from.1, readers, wire > Picos::ZERO);
        }
        let start = start + wire;
        let done = start + Picos(self.profile.classes.memory.ps);
        let (from_end, from_code) = from;
        let value = match from_end {
            Endpoint::Device(d) => self.devices[d].give(done),
            Endpoint::Core(..) => match self.nodes[from_code as usize].wait.map(|w| w.req) {
                Some(PortRequest::Write { value, .. }) => value,
                _ => Word::ZERO,
            },
        };
        let mut to_resume = [0usize; 5];
        let mut resumes = 0;
        if let Endpoint::Core(_, p) = from_end {
            let w = from_code as usize;
            if self.traffic.is_some() {
                self.log_write(w, p, value, done);
            }
            for &(_, wp, _) in readers {
                self.nodes[w].words_out[wp.index()] += 1;
            }
            self.settle(w, p, start, done);
            to_resume[resumes] = w;
            resumes += 1;
        }
        for &(r, _, p) in readers {
            if r & DEVICE as usize != 0 {
                let d = r & !(DEVICE as usize);
                self.devices[d].take(value, start, done);
                self.record(from_end, Endpoint::Device(d), value, start, done, obs);
            } else {
                self.deliver(from_end, r, p, value, start, done, obs);
                to_resume[resumes] = r;
                resumes += 1;
            }
        }
        if let Endpoint::Core(..) = from_end {
            self.finish_write(from_code as usize);
        }
        for &c in &to_resume[..resumes] {
            match self.resume(c) {
                Outcome::Done => {}
                other => return other,
            }
        }
        Outcome::Done
    }

    /// Hand `value` from `from` to core `r` on its port `p`: close its wait,
    /// finish its read, and record the transfer.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn deliver<O: Observer>(&mut self, from: Endpoint, r: usize, p: Port, value: Word, start: Picos, done: Picos, obs: &mut O) {
        self.nodes[r].words_in[p.index()] += 1;
        if self.traffic.is_some() {
            if let Some(req) = self.nodes[r].core.pending() {
                self.log_access(r, req, p, value, done);
            }
        }
        self.settle(r, p, start, done);
        let node = &mut self.nodes[r];
        match node.core.complete_read(value) {
            Some(op) => node.counts[op.code() as usize] += 1,
            None => node.port_fetches += 1,
        }
        self.record(from, Endpoint::Core(CoreId(r as u16), p), value, start, done, obs);
    }

    /// Count a moved word, mix it into the fingerprint and tell the observer.
    #[inline(always)]
    pub(crate) fn record<O: Observer>(&mut self, from: Endpoint, to: Endpoint, value: Word, start: Picos, done: Picos, obs: &mut O) {
        let taken = match to {
            Endpoint::Core(c, p) => &mut self.nodes[c.0 as usize].taken[p.index()],
            Endpoint::Device(d) => &mut self.devices[d].taken,
        };
        Fingerprint::transfer(taken, done, from, value);
        self.transfers += 1;
        obs.on_event(&SimEvent::Transfer { start, done, from, to, value });
    }

    /// Log the write core `w` completes at `done` (with a traffic log).
    #[cold]
    fn log_write(&mut self, w: usize, p: Port, value: Word, done: Picos) {
        if let Some(req) = self.nodes[w].core.pending() {
            self.log_access(w, req, p, value, done);
        }
    }

    /// Finish the pending write of core `w` once its word is taken.
    #[inline(always)]
    pub(crate) fn finish_write(&mut self, w: usize) {
        let node = &mut self.nodes[w];
        if let Some(op) = node.core.complete_write() {
            node.counts[op.code() as usize] += 1;
        }
    }

    /// Record a transfer from `from` (`code`: its core, or `DEVICE | d`) to `readers`.
    #[cold]
    fn record_transfer(&mut self, from: Endpoint, code: u32, readers: &[(usize, Port, Port)], serdes: bool) {
        let end = |x: usize| if x & DEVICE as usize != 0 { End::Device(x & !(DEVICE as usize)) } else { End::Core(x) };
        let writer = match from {
            Endpoint::Device(d) => End::Device(d),
            Endpoint::Core(..) => End::Core(code as usize),
        };
        let reader = readers.first().map_or(End::None, |&(r, _, _)| end(r));
        if let End::Core(w) = writer {
            self.note_multiport(w);
        }
        for &(r, _, _) in readers {
            if r & DEVICE as usize == 0 {
                self.note_multiport(r);
            }
        }
        let Some(rec) = self.recorder.as_mut() else { return };
        if readers.len() > 1 {
            rec.inexact("a write met several readers at once".into());
        }
        rec.access(writer, reader, serdes);
    }

    /// Close a core's wait on `p`: book the suspended time and set its clock to `done`.
    #[inline(always)]
    pub(crate) fn settle(&mut self, c: usize, p: Port, start: Picos, done: Picos) {
        let node = &mut self.nodes[c];
        if let Some(w) = node.wait.take() {
            node.book_wait(w.req, p, (start - w.since).0);
        }
        node.now = done;
    }

    /// Finish an io access of `c` that needs no partner.
    pub(crate) fn complete(&mut self, c: usize, start: Picos, read: Option<Word>) -> Outcome {
        if let Some(r) = self.recorder.as_mut() {
            r.access(End::Core(c), End::None, false);
        }
        let done = start + Picos(self.profile.classes.memory.ps);
        if self.traffic.is_some() {
            if let Some(req) = self.nodes[c].core.pending() {
                let value = match (req, read) {
                    (PortRequest::IoWrite(v), _) => v,
                    (_, v) => v.unwrap_or(Word::ZERO),
                };
                self.log_access(c, req, Port::Right, value, done);
            }
        }
        let node = &mut self.nodes[c];
        node.wait = None;
        node.now = done;
        let op = match read {
            Some(v) => node.core.complete_read(v),
            None => node.core.complete_write(),
        };
        if let Some(op) = op {
            node.counts[op.code() as usize] += 1;
        }
        self.resume(c)
    }

    /// The io register of `c` as read now (ISA.md §1.3): for each port with a
    /// partner, bit r− is 0 while the partner reads and bit w is 1 while it
    /// writes; every other bit reads back as the inverse of the last value
    /// written.
    fn io_status(&self, c: usize) -> Word {
        // (r- bit, w bit) for right, down, left, up.
        const BITS: [(u32, u32); 4] = [(16, 15), (14, 13), (12, 11), (10, 9)];
        let node = &self.nodes[c];
        let mut v = !node.io_written & Word::MASK;
        for p in Port::ALL {
            let (rbit, wbit) = BITS[p.index()];
            let (reading, writing) = match node.links[p.index()] {
                Link::None => continue,
                Link::Core(n, q) => match self.nodes[n as usize].wait.map(|w| w.req) {
                    Some(PortRequest::Read { ports, .. }) if ports.contains(q) => (true, false),
                    Some(PortRequest::Write { ports, .. }) if ports.contains(q) => (false, true),
                    _ => (false, false),
                },
                Link::Device(d) => {
                    let dev = &self.devices[d as usize];
                    let ready = dev.ready_at().is_some_and(|t| t <= self.now);
                    if dev.is_source() { (false, ready) } else { (ready, false) }
                }
            };
            v &= !((1 << rbit) | (1 << wbit));
            if !reading {
                v |= 1 << rbit;
            }
            if writing {
                v |= 1 << wbit;
            }
        }
        Word::masked(v)
    }

    /// The queue is empty: decide between a finished run and a deadlock.
    pub(crate) fn finish(&mut self) -> Result<Finished, SimError> {
        let end = self.end_time();
        self.now = end;
        let n = self.nodes.len();
        // A parked core is drained when every partner on its ports is an
        // exhausted source or a drained core (least fixpoint): it waits, in
        // the end, only for input the sources have finished giving. Whatever
        // else is parked (but idle cores waiting for code) is a deadlock.
        let mut drained = vec![false; n];
        loop {
            let mut changed = false;
            for c in 0..n {
                if drained[c] {
                    continue;
                }
                let ports = match self.nodes[c].wait.map(|w| w.req) {
                    Some(PortRequest::Read { ports, kind: ReadKind::Data }) | Some(PortRequest::Write { ports, .. }) => ports,
                    _ => continue,
                };
                let all = ports.iter().all(|p| match self.nodes[c].links[p.index()] {
                    Link::Device(d) => self.devices[d as usize].is_source() && self.devices[d as usize].ready_at().is_none(),
                    Link::Core(m, _) => drained[m as usize],
                    Link::None => false,
                });
                if all {
                    drained[c] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let stuck: Vec<usize> = (0..n)
            .filter(|&c| match self.nodes[c].wait.map(|w| w.req) {
                Some(PortRequest::Read { kind: ReadKind::Fetch, .. }) | None => false,
                Some(_) => !drained[c],
            })
            .collect();
        let deadlock = (!stuck.is_empty()).then(|| self.deadlock_report(&stuck));
        // Book the time every parked core has waited up to the end.
        for c in 0..n {
            let node = &mut self.nodes[c];
            if let Some(w) = node.wait {
                if let PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. } = w.req {
                    node.book_wait(w.req, ports.iter().next().unwrap_or(Port::Right), (end - w.since).0);
                }
                node.wait = Some(Wait { since: end, req: w.req });
            }
        }
        if let Some(report) = deadlock {
            return Err(SimError::Deadlock(report));
        }
        let sinks = self.sinks();
        let undelivered = self
            .devices
            .iter()
            .filter_map(|d| match &d.setup.kind {
                DeviceKind::Source { words, .. } if d.next < words.len() => Some((d.setup.name.clone(), words.len() - d.next)),
                _ => None,
            })
            .collect();
        Ok(Finished { end, sinks, undelivered })
    }

    /// Time of the last thing that happened.
    pub(crate) fn end_time(&self) -> Picos {
        let cores = self.nodes.iter().map(|n| n.wait.map_or(n.now, |w| w.since));
        let devs = self.devices.iter().filter_map(|d| d.log.last().map(|(t, _)| *t));
        cores.chain(devs).max().unwrap_or(Picos::ZERO)
    }

    fn deadlock_report(&self, stuck: &[usize]) -> DeadlockReport {
        let grid = &self.board;
        let step = self.profile.step_ps;
        let mut blocked = vec![];
        let mut graph = DiGraph::<u16, ()>::new();
        let index: HashMap<usize, NodeIndex> = stuck.iter().map(|&c| (c, graph.add_node(c as u16))).collect();
        for &c in stuck {
            let node = &self.nodes[c];
            let (dir, ports) = match node.core.pending() {
                Some(PortRequest::Read { ports, kind: ReadKind::Data }) => ("read", ports),
                Some(PortRequest::Read { ports, kind: ReadKind::Fetch }) => ("fetch", ports),
                Some(PortRequest::Write { ports, .. }) => ("write", ports),
                _ => ("io", PortSet::default()),
            };
            let names: Vec<String> = ports.iter().map(|p| format!("{p} ({})", describe_link(self, c, p))).collect();
            let since = node.wait.map_or(node.now, |w| w.since);
            for p in ports.iter() {
                if let Link::Core(m, _) = node.links[p.index()] {
                    if let Some(&to) = index.get(&(m as usize)) {
                        graph.add_edge(index[&c], to, ());
                    }
                }
            }
            blocked.push(BlockedCore {
                core: CoreId(c as u16),
                label: grid.label(CoreId(c as u16)),
                role: node.role.clone().unwrap_or_else(|| "(no program)".into()),
                ports: names.join(", "),
                dir,
                since,
                since_steps: since.0 / step,
                site: node.source.as_ref().and_then(|s| s.site(node.core.word_addr(), node.core.slot())),
            });
        }
        let mut cycles = vec![];
        for scc in petgraph::algo::tarjan_scc(&graph) {
            if scc.len() < 2 {
                continue;
            }
            let members: Vec<u16> = scc.iter().map(|&i| graph[i]).collect();
            let start = *members.iter().min().unwrap_or(&0);
            let mut cycle = vec![CoreId(start)];
            let mut at = index[&(start as usize)];
            loop {
                let next = graph
                    .neighbors(at)
                    .filter(|nb| members.contains(&graph[*nb]))
                    .min_by_key(|nb| {
                        let id = graph[*nb];
                        (cycle.contains(&CoreId(id)) && id != start, id)
                    });
                let Some(nb) = next else { break };
                let id = graph[nb];
                cycle.push(CoreId(id));
                if id == start || cycle.len() > members.len() + 1 {
                    break;
                }
                at = nb;
            }
            cycles.push(cycle);
        }
        cycles.sort();
        DeadlockReport { blocked, cycles }
    }
}

/// Up to four readers of one write (one per port), without allocating.
#[derive(Clone, Copy, Debug)]
struct Readers {
    items: [(usize, Port, Port); 4],
    len: usize,
}

impl Default for Readers {
    fn default() -> Readers {
        Readers { items: [(0, Port::Right, Port::Right); 4], len: 0 }
    }
}

impl Readers {
    fn push(&mut self, r: (usize, Port, Port)) {
        self.items[self.len] = r;
        self.len += 1;
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn as_slice(&self) -> &[(usize, Port, Port)] {
        &self.items[..self.len]
    }
}

/// Flag marking a device in a reader or writer code.
pub(crate) const DEVICE: u32 = 1 << 31;

/// The compass side of port `p` of `c` and what is there.
fn describe_link(sim: &Simulation, c: usize, p: Port) -> String {
    let side: Side = sim.board.side_of(CoreId(c as u16), p);
    match sim.nodes[c].links[p.index()] {
        Link::Core(n, _) if sim.nodes[c].is_serdes(p) => format!("{side}, SerDes to core {}", sim.board.name(CoreId(n))),
        Link::Core(n, _) => format!("{side}, core {}", sim.board.name(CoreId(n))),
        Link::Device(d) => format!("{side}, device `{}`", sim.devices[d as usize].setup.name),
        Link::None => format!("{side}, nothing there"),
    }
}
