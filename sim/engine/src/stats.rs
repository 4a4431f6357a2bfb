//! What a run measured, per core and for the chip: opcode counts, active and
//! suspended time, words per port, energy, power.
//!
//! Active time is the sum of the cost of every retired opcode plus one
//! memory-class cost per instruction word fetched from a port. Suspended time
//! is booked to the port (and direction) a core waited on; waiting for code on
//! several ports at once (an idle core) is booked as idle. For every core,
//! active + suspended + idle = the run's end time (but after a step-limit
//! stop, where reports end at the limit and the opcode that crossed it may
//! reach past it).

use crate::grid::{Board, CoreId};
use crate::sim::{Node, Simulation};
use crate::build::DeviceKind;
use s40_isa::{Opcode, Port};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Suspended time on one port.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PortWait {
    /// Waiting to read, ps.
    pub read_ps: u64,
    /// Waiting to write, ps.
    pub write_ps: u64,
}

/// Words through one port.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PortWords {
    /// Words read.
    pub words_in: u64,
    /// Words written.
    pub words_out: u64,
}

/// One core's counters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CoreReport {
    /// Core id.
    pub id: CoreId,
    /// Column.
    pub x: u16,
    /// Row.
    pub y: u16,
    /// Role, when the core has a program.
    pub role: Option<String>,
    /// Opcodes retired.
    pub ops: u64,
    /// Opcodes retired, by name (only those that ran).
    pub ops_by_opcode: BTreeMap<String, u64>,
    /// Instruction words fetched from ports.
    pub port_fetches: u64,
    /// Time executing, ps.
    pub active_ps: u64,
    /// Time suspended on a port, ps.
    pub suspended_ps: u64,
    /// Time waiting for code on several ports, ps.
    pub idle_ps: u64,
    /// Suspended time by port name.
    pub wait_by_port: BTreeMap<String, PortWait>,
    /// Words by port name.
    pub words_by_port: BTreeMap<String, PortWords>,
    /// Active share of the run, 0..1.
    pub activity: f64,
    /// Energy: opcodes plus leakage while suspended or idle, joules.
    pub energy_j: f64,
    /// `+` and `+*` run with unsettled inputs (the carry timing hazard;
    /// counted when the profile's `hazards` is `warn`).
    #[serde(default)]
    pub hazards: u64,
    /// Where the first of them is: "file:line:col `source`", or the word
    /// address and slot when the core's program has no source.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_hazard: Option<String>,
}

/// One device's log summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DeviceReport {
    /// Name.
    pub name: String,
    /// "source" or "sink".
    pub kind: String,
    /// Core and side.
    pub core: CoreId,
    /// Words moved.
    pub words: u64,
}

/// The chip's counters (or a board's: [`Simulation::report`] sums every
/// chip, [`Simulation::chip_reports`] gives each).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChipReport {
    /// The chip's name on a board; `None` for a lone chip or a whole board.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chip: Option<String>,
    /// Chips counted (1 for a chip; the board's chips for a whole board).
    #[serde(skip)]
    pub chips: usize,
    /// Words written over SerDes links to other chips.
    #[serde(skip_serializing_if = "is_zero")]
    pub serdes_words: u64,
    /// Profile name.
    pub profile: String,
    /// The reporting step, ps.
    pub step_ps: u64,
    /// Run end, ps.
    pub end_ps: u64,
    /// Run end in reporting steps (rounded up).
    pub steps: u64,
    /// Run end, seconds.
    pub seconds: f64,
    /// Opcodes retired on the whole chip.
    pub ops: u64,
    /// Words moved (core to core and with devices).
    pub transfers: u64,
    /// Energy, joules.
    pub energy_j: f64,
    /// Average power, mW.
    pub power_mw: f64,
    /// Average power as % of the profile's maximum.
    pub power_pct_of_max: f64,
    /// Event-stream fingerprint (hex).
    pub fingerprint: String,
    /// The engine that ran ("direct", "reference", or why the reference one did).
    pub engine: String,
    /// Per core, by id.
    pub cores: Vec<CoreReport>,
    /// Per device.
    pub devices: Vec<DeviceReport>,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl ChipReport {
    /// Chip `chip` of the board (its cores numbered on the chip), or with
    /// `None` every core of the board (numbered on the board).
    pub(crate) fn of(sim: &Simulation, chip: Option<usize>) -> ChipReport {
        let p = &sim.profile;
        let board = &sim.board;
        let end = sim.stopped_at.unwrap_or_else(|| sim.end_time().max(sim.now)).0;
        let nodes = || sim.nodes.iter().enumerate().filter(|(i, _)| on_chip(board, chip, *i));
        let serdes_words = nodes().map(|(_, n)| serdes_sent(n)).sum();
        let cores: Vec<CoreReport> = nodes().map(|(i, n)| core_report(sim, n, CoreId(i as u16), chip, end)).collect();
        let devices = device_reports(sim, chip);
        let energy_j: f64 = cores.iter().map(|c| c.energy_j).sum();
        let seconds = end as f64 * 1e-12;
        let power_mw = if end == 0 { 0.0 } else { energy_j / seconds * 1e3 };
        let chips = if chip.is_some() { 1 } else { board.chips.len() };
        ChipReport {
            chip: chip.filter(|_| board.is_board()).map(|k| board.chips[k].clone()),
            chips,
            serdes_words,
            profile: p.name.clone(),
            step_ps: p.step_ps,
            end_ps: end,
            steps: end.div_ceil(p.step_ps),
            seconds,
            ops: cores.iter().map(|c| c.ops).sum(),
            transfers: match chip {
                None => sim.transfers,
                Some(_) => cores.iter().flat_map(|c| c.words_by_port.values()).map(|w| w.words_in).sum::<u64>()
                    + devices.iter().filter(|d| d.kind == "sink").map(|d| d.words).sum::<u64>(),
            },
            energy_j,
            power_mw,
            power_pct_of_max: power_mw / (p.max_power_mw * chips as f64) * 100.0,
            fingerprint: sim.fingerprint().to_string(),
            engine: match (&sim.ran, sim.threads_used) {
                (None, _) => "not run".to_string(),
                (Some(ran), n) if n > 1 => format!("{ran} on {n} threads"),
                (Some(ran), _) => ran.to_string(),
            },
            cores,
            devices,
        }
    }
}

/// Whether core `i` (a board core id) is on chip `chip`; every core is, for `None`.
fn on_chip(board: &Board, chip: Option<usize>, i: usize) -> bool {
    chip.is_none_or(|k| board.chip_of(CoreId(i as u16)) == k)
}

/// Words node `n` wrote over SerDes links to other chips.
fn serdes_sent(n: &Node) -> u64 {
    Port::ALL.iter().filter(|&&q| n.is_serdes(q)).map(|q| n.words_out[q.index()]).sum()
}

/// Node `n`'s counters (board core `id`, numbered on its chip for a report
/// of one `chip`) for a run that ended at `end`, ps.
fn core_report(sim: &Simulation, n: &Node, id: CoreId, chip: Option<usize>, end: u64) -> CoreReport {
    let board = &sim.board;
    let (x, y) = board.pos(id);
    let (active, energy_j) = active_and_energy(sim, n, end);
    CoreReport {
        id: if chip.is_some() { board.local(id) } else { id },
        x,
        y,
        role: n.role.clone(),
        ops: n.counts.iter().sum(),
        ops_by_opcode: ops_by_opcode(n),
        port_fetches: n.port_fetches,
        hazards: n.core.hazards(),
        first_hazard: n.core.first_hazard().map(|(addr, slot)| n.source.as_ref().and_then(|s| s.site(addr, slot)).unwrap_or_else(|| format!("word 0x{addr:02X} slot {slot}"))),
        active_ps: active,
        suspended_ps: n.suspended.iter().map(|[r, w]| r + w).sum(),
        idle_ps: n.idle,
        wait_by_port: wait_by_port(n),
        words_by_port: words_by_port(n),
        activity: if end == 0 { 0.0 } else { (active as f64 / end as f64).min(1.0) },
        energy_j,
    }
}

/// Node `n`'s time executing, ps, and its energy, joules, for a run that
/// ended at `end`: its opcodes and port fetches, the words it wrote over
/// SerDes, and leakage for the rest of the run.
fn active_and_energy(sim: &Simulation, n: &Node, end: u64) -> (u64, f64) {
    let p = &sim.profile;
    let mem = p.classes.memory;
    let costs = &sim.tables[n.table as usize];
    // 128-bit sums: counts times costs cannot wrap, whatever the profile.
    let sum = |each: &dyn Fn(usize) -> u64, fetch: u64| -> u128 {
        (0..32).map(|c| n.counts[c] as u128 * each(c) as u128).sum::<u128>() + n.port_fetches as u128 * fetch as u128
    };
    let active = u64::try_from(sum(&|c| costs.time[c].0, mem.ps)).unwrap_or(u64::MAX);
    let active_fj = sum(&|c| costs.energy[c].0, mem.fj);
    let parked = end.saturating_sub(active);
    let serdes_fj = serdes_sent(n) as u128 * p.serdes.fj_per_word as u128;
    let energy_j = (active_fj + serdes_fj) as f64 * 1e-15 + parked as f64 * 1e-12 * p.suspended_nw * 1e-9;
    (active, energy_j)
}

/// Node `n`'s opcodes retired, by name (only those that ran).
fn ops_by_opcode(n: &Node) -> BTreeMap<String, u64> {
    Opcode::ALL.iter().filter(|op| n.counts[op.code() as usize] > 0).map(|op| (op.name().to_string(), n.counts[op.code() as usize])).collect()
}

/// Node `n`'s suspended time by port name (only ports it waited on).
fn wait_by_port(n: &Node) -> BTreeMap<String, PortWait> {
    Port::ALL
        .iter()
        .filter(|q| n.suspended[q.index()] != [0, 0])
        .map(|q| (q.name().to_string(), PortWait { read_ps: n.suspended[q.index()][0], write_ps: n.suspended[q.index()][1] }))
        .collect()
}

/// Node `n`'s words by port name (only ports that moved any).
fn words_by_port(n: &Node) -> BTreeMap<String, PortWords> {
    Port::ALL
        .iter()
        .filter(|q| n.words_in[q.index()] + n.words_out[q.index()] > 0)
        .map(|q| (q.name().to_string(), PortWords { words_in: n.words_in[q.index()], words_out: n.words_out[q.index()] }))
        .collect()
}

/// The devices on chip `chip` (every device, for `None`), their cores
/// numbered on the chip for a report of one chip.
fn device_reports(sim: &Simulation, chip: Option<usize>) -> Vec<DeviceReport> {
    let board = &sim.board;
    sim.devices
        .iter()
        .filter(|d| on_chip(board, chip, d.core as usize))
        .map(|d| DeviceReport {
            name: d.setup.name.clone(),
            kind: if matches!(d.setup.kind, DeviceKind::Source { .. }) { "source" } else { "sink" }.to_string(),
            core: if chip.is_some() { board.local(d.setup.core) } else { d.setup.core },
            words: if matches!(d.setup.kind, DeviceKind::Source { .. }) { d.next as u64 } else { d.log.len() as u64 },
        })
        .collect()
}

/// A count with thousands separators, as messages and reports print it: 24988679 → "24,988,679".
pub fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
