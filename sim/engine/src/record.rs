//! The happens-before graph of a run, recorded as it runs
//! ([`Simulation::record_graph`]), and what it answers exactly: the end time
//! under other costs ([`Graph::end_with`], one max-plus pass), the critical
//! path ([`Graph::critical_path`]) and each core's slack.
//!
//! Heads up! read the crate docs ("How time advances") first.
//!
//! A run of blocking point-to-point rendezvous is a Kahn network: each
//! core's sequence of opcodes and port accesses does not depend on timing.
//! So the run is a graph that no opcode cost changes: per core, *stretches*
//! (what it ran between two accesses, as opcode counts by class) joined at
//! *accesses* (a rendezvous with a core or a device, or an io write). Time
//! follows from it:
//!
//! ```text
//!   arrival(core at a) = ready(core) + Σ class counts of its stretch × its class costs
//!   arrival(source word k) = source start + k × interval      arrival(sink) = its last start + interval
//!   start(a) = max(arrivals) (+ the SerDes wire time)     done(a) = start(a) + memory-class cost = ready of both ends
//!   end = max(each core's last arrival, each sink's last done)
//! ```
//!
//! which is the engine's own arithmetic (module `sim`: `pass`, `transfer`,
//! `complete`, `end_time`), so re-timing the graph with the costs of the run
//! gives its end to the picosecond, and with other costs the end a rerun
//! with those costs gives. Accesses are kept in the order the engine
//! resolved them, a topological order of the graph.
//!
//! Not exact, and said so ([`Graph::inexact`]): a run whose answers depend
//! on global time (an `io` status read, an access that met or could meet
//! partners on several ports), and cores whose opcode costs differ within a
//! class (the graph counts opcodes by class).
//!
//! Size: 16 bytes an access, and a table of the distinct stretches (a few
//! thousand on a stereo frame: the programs loop). The critical path and the
//! slack keep two arrival times an access besides (16 bytes more).

use crate::grid::CoreId;
use crate::sim::Simulation;
use s40_core::{CostTable, Picos};
use s40_isa::Opcode;
use std::collections::HashMap;

/// An end that is a device: `DEVICE | index`.
const DEVICE: u16 = 0x8000;
/// No second end (an io write).
const NONE: u16 = 0xFFFF;

/// One access: its two ends (a core id, `DEVICE | d`, or `NONE`), the
/// stretch each core end ran before it, and whether it crossed SerDes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Access {
    writer: u16,
    reader: u16,
    writer_stretch: u32,
    reader_stretch: u32,
    serdes: bool,
}

/// What the engine records while a run goes on.
#[derive(Clone, Debug, Default)]
pub(crate) struct Recorder {
    /// Per class, a mask over the opcodes: all ones where the opcode is of the class.
    class_mask: [[u64; 32]; 4],
    /// Per core: its opcode counts when the current resume began.
    entered: Vec<[u64; 32]>,
    /// Per core: the opcode counts by class of the stretch so far.
    pending: Vec<[u32; 4]>,
    /// Per core: its last two stretches and their ids.
    recent: Vec<[([u32; 4], u32); 2]>,
    stretches: Vec<[u32; 4]>,
    index: HashMap<[u32; 4], u32>,
    accesses: Vec<Access>,
    inexact: Option<String>,
}

impl Recorder {
    pub(crate) fn new(cores: usize) -> Recorder {
        let mut class_mask = [[0u64; 32]; 4];
        for op in Opcode::ALL {
            class_mask[op.class().index()][op.code() as usize] = u64::MAX;
        }
        Recorder { class_mask, entered: vec![[0; 32]; cores], pending: vec![[0; 4]; cores], recent: vec![[([u32::MAX; 4], 0); 2]; cores], ..Recorder::default() }
    }

    /// Core `c` starts computing with opcode counts `counts`.
    #[inline]
    pub(crate) fn enter(&mut self, c: usize, counts: &[u64; 32]) {
        self.entered[c] = *counts;
    }

    /// Core `c` stops computing (at an access, or preempted) with `counts`:
    /// what it ran since [`Recorder::enter`], by class (masked sums, which
    /// the compiler vectorises: this is on every resume of a recorded run).
    #[inline]
    pub(crate) fn leave(&mut self, c: usize, counts: &[u64; 32]) {
        let mut delta = [0u64; 32];
        for ((d, n), e) in delta.iter_mut().zip(counts).zip(&self.entered[c]) {
            *d = n - e;
        }
        for (p, mask) in self.pending[c].iter_mut().zip(&self.class_mask) {
            let ran: u64 = delta.iter().zip(mask).map(|(d, m)| d & m).sum();
            *p = p.saturating_add(ran as u32);
        }
    }

    /// The stretch core `c` ran since its last access, interned; the next
    /// starts empty. Each core's last two stretches are looked at first: a
    /// looping program repeats a few.
    fn take(&mut self, c: usize) -> u32 {
        let s = std::mem::take(&mut self.pending[c]);
        let recent = &mut self.recent[c];
        if let Some(&(_, id)) = recent.iter().find(|(v, _)| *v == s) {
            return id;
        }
        let next = self.stretches.len() as u32;
        let id = *self.index.entry(s).or_insert_with(|| {
            self.stretches.push(s);
            next
        });
        recent[1] = recent[0];
        recent[0] = (s, id);
        id
    }

    /// An access between core or device `writer` and `reader` (core ids,
    /// `DEVICE | d`, or none for an io write).
    pub(crate) fn access(&mut self, writer: End, reader: End, serdes: bool) {
        let mut end = |e: End| match e {
            End::Core(c) => (c as u16, self.take(c)),
            End::Device(d) => (DEVICE | d as u16, 0),
            End::None => (NONE, 0),
        };
        let (writer, writer_stretch) = end(writer);
        let (reader, reader_stretch) = end(reader);
        self.accesses.push(Access { writer, reader, writer_stretch, reader_stretch, serdes });
    }

    /// The run's answer depends on global time: the graph is an estimate.
    pub(crate) fn inexact(&mut self, why: String) {
        self.inexact.get_or_insert(why);
    }
}

/// An end of an access, as the engine names it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum End {
    Core(usize),
    Device(usize),
    None,
}

/// A device's timing, as the graph needs it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceTiming {
    /// A source (else a sink).
    pub source: bool,
    /// A source's first word, ps.
    pub start_ps: u64,
    /// Between words, ps.
    pub interval_ps: u64,
}

/// The costs a graph is timed with: per core its class costs (ALU, memory,
/// control, `unext`, by [`s40_isa::Class::index`]), the memory-class cost of
/// a transfer, a SerDes word's wire time, and the devices.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Costs {
    /// Per core, its opcode cost by class, ps.
    pub class_ps: Vec<[u64; 4]>,
    /// A transfer's cost, ps (the profile's memory class).
    pub memory_ps: u64,
    /// A SerDes word's time before its transfer, ps (the word's time less a memory-class cost).
    pub wire_ps: u64,
    /// Per device.
    pub devices: Vec<DeviceTiming>,
}

impl Costs {
    /// The costs of a chip of `profile` whose cores cost `class_ps` and
    /// whose devices are `devices`: one reading for a simulation's graph
    /// and for a builder, so a what-if sees what a run has.
    fn new<'a>(profile: &crate::ChipProfile, class_ps: Vec<[u64; 4]>, devices: impl Iterator<Item = &'a crate::DeviceKind>) -> Costs {
        let devices = devices
            .map(|kind| match kind {
                crate::DeviceKind::Source { interval, start, .. } => DeviceTiming { source: true, start_ps: start.0, interval_ps: interval.0 },
                crate::DeviceKind::Sink { interval } => DeviceTiming { source: false, start_ps: 0, interval_ps: interval.0 },
            })
            .collect();
        let memory_ps = profile.classes.memory.ps;
        Costs { class_ps, memory_ps, wire_ps: profile.serdes_word().0 - memory_ps, devices }
    }
}

/// A run's happens-before graph.
#[derive(Clone, Debug)]
pub struct Graph {
    accesses: Vec<Access>,
    stretches: Vec<[u32; 4]>,
    /// Per core: the stretch after its last access (it ended parked on the next).
    finals: Vec<u32>,
    costs: Costs,
    inexact: Option<String>,
    end: Picos,
}

/// What a piece of the critical path is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Segment {
    /// A core computing.
    Compute(CoreId),
    /// A word's port cycle between two ends (writer, reader: a core id,
    /// `DEVICE | d` for a device, or the writer twice for an io write).
    Transfer(u16, u16),
    /// A word on a SerDes wire between two cores.
    Wire(u16, u16),
    /// Waiting for a source's word (a camera): from time 0 to the word's time.
    Source(u16),
    /// Waiting for a sink to take the next word.
    Sink(u16),
}

/// The critical path: the chain of stretches, transfers and waits that sets
/// the end time, from the end back to time 0.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CriticalPath {
    /// Its length: the end time.
    pub length: Picos,
    /// Each piece and its time, from the end backwards; consecutive
    /// stretches of one core and transfers of one link stay separate.
    pub segments: Vec<(Segment, Picos)>,
    /// Per core: how much later it could arrive at any of its accesses
    /// (the least float of its stretches) without moving the end; 0 on the path.
    pub slack: Vec<Picos>,
}

impl Graph {
    /// Whether the re-timing is an estimate, and why.
    pub fn inexact(&self) -> Option<&str> {
        self.inexact.as_deref()
    }

    /// The costs the run had.
    pub fn costs(&self) -> &Costs {
        &self.costs
    }

    /// The end the run had.
    pub fn end(&self) -> Picos {
        self.end
    }

    /// Accesses recorded (words moved and io writes).
    pub fn accesses(&self) -> usize {
        self.accesses.len()
    }

    /// Bytes the graph takes in memory.
    pub fn bytes(&self) -> usize {
        self.accesses.len() * std::mem::size_of::<Access>() + self.stretches.len() * 16 + self.finals.len() * 4
    }

    fn duration(&self, costs: &Costs, core: u16, stretch: u32) -> u64 {
        let n = &self.stretches[stretch as usize];
        let c = &costs.class_ps[core as usize];
        (0..4).map(|k| n[k] as u64 * c[k]).sum()
    }

    /// Every stretch's duration for each distinct set of class costs, and
    /// which set each core has: a forward pass then looks durations up.
    fn durations(&self, costs: &Costs) -> (Vec<Vec<u64>>, Vec<usize>) {
        let mut sets: Vec<[u64; 4]> = vec![];
        let of_core = costs
            .class_ps
            .iter()
            .map(|c| match sets.iter().position(|s| s == c) {
                Some(i) => i,
                None => {
                    sets.push(*c);
                    sets.len() - 1
                }
            })
            .collect();
        let tables = sets.iter().map(|c| self.stretches.iter().map(|n| (0..4).map(|k| n[k] as u64 * c[k]).sum()).collect()).collect();
        (tables, of_core)
    }

    /// The end time with `costs`, and for each access the arrival times of
    /// its writer and reader (given to `each`).
    fn forward(&self, costs: &Costs, mut each: impl FnMut(usize, u64, u64)) -> (u64, Vec<u64>) {
        let (tables, of_core) = self.durations(costs);
        let dur = |core: u16, stretch: u32| tables[of_core[core as usize]][stretch as usize];
        let mut ready = vec![0u64; self.finals.len()];
        let mut next = vec![0u64; costs.devices.len()];
        let mut sink_free = vec![0u64; costs.devices.len()];
        let mut sink_done = 0u64;
        for (i, a) in self.accesses.iter().enumerate() {
            let aw = match a.writer {
                w if w & DEVICE == 0 => ready[w as usize] + dur(w, a.writer_stretch),
                w => {
                    let d = &costs.devices[(w & !DEVICE) as usize];
                    let k = &mut next[(w & !DEVICE) as usize];
                    let t = d.start_ps.saturating_add(d.interval_ps.saturating_mul(*k));
                    *k += 1;
                    t
                }
            };
            let ar = match a.reader {
                NONE => aw,
                r if r & DEVICE == 0 => ready[r as usize] + dur(r, a.reader_stretch),
                r => sink_free[(r & !DEVICE) as usize],
            };
            each(i, aw, ar);
            let start = aw.max(ar) + if a.serdes { costs.wire_ps } else { 0 };
            let done = start + costs.memory_ps;
            for e in [a.writer, a.reader] {
                match e {
                    NONE => {}
                    e if e & DEVICE == 0 => ready[e as usize] = done,
                    e => {
                        let d = (e & !DEVICE) as usize;
                        if !costs.devices[d].source {
                            sink_free[d] = start.saturating_add(costs.devices[d].interval_ps);
                            sink_done = sink_done.max(done);
                        }
                    }
                }
            }
        }
        let finals: Vec<u64> = (0..self.finals.len()).map(|c| ready[c] + self.duration(costs, c as u16, self.finals[c])).collect();
        (finals.iter().copied().max().unwrap_or(0).max(sink_done), finals)
    }

    /// The end time the run would have with `costs`.
    pub fn end_with(&self, costs: &Costs) -> Picos {
        Picos(self.forward(costs, |_, _, _| {}).0)
    }

    /// The critical path of the run as recorded, and every core's slack.
    pub fn critical_path(&self) -> CriticalPath {
        let costs = &self.costs;
        let mut arrivals = vec![(0u64, 0u64); self.accesses.len()];
        let (end, finals) = self.forward(costs, |i, aw, ar| arrivals[i] = (aw, ar));
        let segments = self.walk_back(end, &finals, &arrivals);
        let slack = self.slack(end, &finals, &arrivals);
        CriticalPath { length: Picos(end), segments, slack }
    }

    fn start_of(&self, i: usize, arrivals: &[(u64, u64)]) -> u64 {
        let (aw, ar) = arrivals[i];
        aw.max(ar) + if self.accesses[i].serdes { self.costs.wire_ps } else { 0 }
    }

    /// The last access before `i` that core `c` took part in.
    fn previous(&self, c: u16, i: usize) -> Option<usize> {
        (0..i).rev().find(|&j| self.accesses[j].writer == c || self.accesses[j].reader == c)
    }

    /// The last access before `i` at sink `d` (`DEVICE | d`).
    fn previous_at(&self, e: u16, i: usize) -> Option<usize> {
        (0..i).rev().find(|&j| self.accesses[j].reader == e)
    }

    /// From the end back to time 0: each piece of the chain that set it.
    fn walk_back(&self, end: u64, finals: &[u64], arrivals: &[(u64, u64)]) -> Vec<(Segment, Picos)> {
        let mut out = vec![];
        let n = self.accesses.len();
        // The end is a core's last arrival, or else a sink's last word.
        let mut at: Option<usize> = match finals.iter().position(|&t| t == end) {
            Some(c) => {
                out.push((Segment::Compute(CoreId(c as u16)), Picos(self.duration(&self.costs, c as u16, self.finals[c]))));
                self.previous(c as u16, n).inspect(|&j| self.push_transfer(&mut out, j))
            }
            None => {
                let j = (0..n).rev().find(|&j| {
                    let r = self.accesses[j].reader;
                    r != NONE && r & DEVICE != 0 && self.start_of(j, arrivals) + self.costs.memory_ps == end
                });
                j.inspect(|&j| self.push_transfer(&mut out, j))
            }
        };
        // At the start of access `j`: the later arrival set it.
        while let Some(j) = at {
            let a = self.accesses[j];
            let (aw, ar) = arrivals[j];
            let (e, stretch, t) = if ar > aw && a.reader != NONE { (a.reader, a.reader_stretch, ar) } else { (a.writer, a.writer_stretch, aw) };
            at = match e {
                e if e & DEVICE == 0 => {
                    out.push((Segment::Compute(CoreId(e)), Picos(self.duration(&self.costs, e, stretch))));
                    self.previous(e, j).inspect(|&k| self.push_transfer(&mut out, k))
                }
                e if self.costs.devices[(e & !DEVICE) as usize].source => {
                    out.push((Segment::Source(e & !DEVICE), Picos(t)));
                    None
                }
                e => {
                    let k = self.previous_at(e, j);
                    if k.is_some() {
                        out.push((Segment::Sink(e & !DEVICE), Picos(self.costs.devices[(e & !DEVICE) as usize].interval_ps)));
                    }
                    k
                }
            };
        }
        out
    }

    /// The transfer of access `j` (and its wire time), as path pieces.
    fn push_transfer(&self, out: &mut Vec<(Segment, Picos)>, j: usize) {
        let a = self.accesses[j];
        let reader = if a.reader == NONE { a.writer } else { a.reader };
        out.push((Segment::Transfer(a.writer, reader), Picos(self.costs.memory_ps)));
        if a.serdes {
            out.push((Segment::Wire(a.writer, reader), Picos(self.costs.wire_ps)));
        }
    }

    /// Each core's least float: the latest each of its arrivals could be
    /// without moving `end`, less the earliest, at the least.
    fn slack(&self, end: u64, finals: &[u64], arrivals: &[(u64, u64)]) -> Vec<Picos> {
        let costs = &self.costs;
        let cores = self.finals.len();
        let mut slack: Vec<u64> = (0..cores).map(|c| end - finals[c]).collect();
        let mut late_ready: Vec<u64> = (0..cores).map(|c| end - self.duration(costs, c as u16, self.finals[c])).collect();
        let mut sink_late = vec![u64::MAX; costs.devices.len()];
        for i in (0..self.accesses.len()).rev() {
            let a = self.accesses[i];
            let wire = if a.serdes { costs.wire_ps } else { 0 };
            let mut late_done = u64::MAX;
            let mut late_start = u64::MAX;
            for e in [a.writer, a.reader] {
                match e {
                    NONE => {}
                    e if e & DEVICE == 0 => late_done = late_done.min(late_ready[e as usize]),
                    e if !costs.devices[(e & !DEVICE) as usize].source => {
                        late_done = late_done.min(end);
                        late_start = late_start.min(sink_late[(e & !DEVICE) as usize]);
                    }
                    _ => {}
                }
            }
            let late_arrival = late_start.min(late_done.saturating_sub(costs.memory_ps)).saturating_sub(wire);
            let (aw, ar) = arrivals[i];
            for (e, stretch, t) in [(a.writer, a.writer_stretch, aw), (a.reader, a.reader_stretch, ar)] {
                match e {
                    NONE => {}
                    e if e & DEVICE == 0 => {
                        slack[e as usize] = slack[e as usize].min(late_arrival.saturating_sub(t));
                        late_ready[e as usize] = late_arrival.saturating_sub(self.duration(costs, e, stretch));
                    }
                    e if !costs.devices[(e & !DEVICE) as usize].source => {
                        sink_late[(e & !DEVICE) as usize] = late_arrival.saturating_sub(costs.devices[(e & !DEVICE) as usize].interval_ps);
                    }
                    _ => {}
                }
            }
        }
        slack.into_iter().map(Picos).collect()
    }
}

impl Simulation {
    /// Record the run's happens-before graph ([`Graph`]); call before
    /// [`Simulation::run`], take it after with [`Simulation::take_graph`].
    /// Off by default: a run that records nothing pays one branch an access.
    pub fn record_graph(&mut self) {
        self.recorder = Some(Box::new(Recorder::new(self.nodes.len())));
    }

    /// The graph of the run just ended, if it was recorded.
    pub fn take_graph(&mut self) -> Option<Graph> {
        let mut r = *self.recorder.take()?;
        let finals: Vec<u32> = (0..self.nodes.len()).map(|c| r.take(c)).collect();
        let class_ps = self.nodes.iter().map(|n| class_costs(&self.tables[n.table as usize])).collect::<Vec<_>>();
        if r.inexact.is_none() {
            if let Some(c) = self.nodes.iter().position(|n| !uniform_by_class(&self.tables[n.table as usize])) {
                r.inexact = Some(format!("core {} has opcode costs that differ within a class", self.board.label(CoreId(c as u16))));
            }
        }
        let costs = Costs::new(&self.profile, class_ps, self.devices.iter().map(|d| &d.setup.kind));
        Some(Graph { accesses: r.accesses, stretches: r.stretches, finals, costs, inexact: r.inexact, end: self.end_time() })
    }
}

impl crate::ChipBuilder {
    /// The costs a run of this chip has, as a [`Graph`] times them: what a
    /// what-if changes in the builder (per-core cost tables, the profile's
    /// SerDes cost, device intervals) is what the re-timing sees.
    pub fn costs(&self) -> Costs {
        let base = class_costs(&self.profile.cost_table());
        let mut class_ps = vec![base; self.board.len()];
        for (core, table) in &self.core_costs {
            class_ps[core.0 as usize] = class_costs(table);
        }
        Costs::new(&self.profile, class_ps, self.devices.iter().map(|d| &d.kind))
    }

    /// The opcode costs core `c` runs with: its own table, if it was given
    /// one ([`crate::ChipBuilder::core_costs`]), else the profile's.
    pub fn core_cost_table(&self, c: CoreId) -> CostTable {
        self.core_costs.iter().rev().find(|(core, _)| *core == c).map_or_else(|| self.profile.cost_table(), |(_, t)| t.clone())
    }

    /// Device `index` (in the order devices were added) paced at `interval`
    /// instead: a source's words, a sink's slots.
    pub fn device_interval(mut self, index: usize, interval: Picos) -> crate::ChipBuilder {
        if let Some(d) = self.devices.get_mut(index) {
            match &mut d.kind {
                crate::DeviceKind::Source { interval: i, .. } | crate::DeviceKind::Sink { interval: i } => *i = interval,
            }
        }
        self
    }
}

/// A cost table's time by class (each class's first opcode's).
pub fn class_costs(t: &CostTable) -> [u64; 4] {
    let mut c = [0u64; 4];
    for op in Opcode::ALL.iter().rev() {
        c[op.class().index()] = t.time[op.code() as usize].0;
    }
    c
}

fn uniform_by_class(t: &CostTable) -> bool {
    let c = class_costs(t);
    Opcode::ALL.iter().all(|op| t.time[op.code() as usize].0 == c[op.class().index()])
}
