//! Why a run takes its time, and what would make it faster: the critical
//! path of a run by kind, role, core and link, each core's slack, what-if
//! estimates from the recorded graph (checked against a rerun on request),
//! and the sensitivity of every role.
//!
//! ```text
//!   Simulation::record_graph ─run─► Graph ─critical_path─► CriticalPath ─► PathReport (by kind, role, core, link; slack)
//!                                     └─end_with(costs of a changed builder)─► what-if ─(--verify)─► the rerun's end
//! ```
//!
//! A what-if names what it changes and a factor on a time: `ROLE=F` (a
//! role; `pe*` for every role whose name starts `pe`), `core:N=F` (a core by
//! its board id, or `core:b:12` by chip and core) scale that core's opcode costs;
//! `serdes=F` the SerDes word's time; `camera=F` the time between a
//! source's words (0.5: cameras twice as fast). Every change is made in a
//! [`ChipBuilder`] ([`apply`]), and the estimate times the recorded graph
//! with that builder's costs, so the estimate and the rerun use one set of
//! numbers: on a Kahn network (every shipped program) they are equal to the
//! picosecond. Opcode costs scale by class, each rounded to the picosecond
//! (at least 1 ps); transfers keep the profile's memory-class cost.

use s40_engine::{ChipBuilder, ChipReport, CoreId, CostTable, CriticalPath, Graph, Picos, Segment};
use s40_mapping::LoadedRun;
use s40_reports::group;
use std::collections::BTreeMap;
use thiserror::Error;

/// What a what-if changes.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// Roles by name, `*` matching any run of characters, or a core
    /// (`core:N` by board id, `core:b:12` by chip and core).
    Roles(String),
    /// Every SerDes link's word time.
    Serdes,
    /// Every source's time between words.
    Camera,
}

/// One change: a target and a factor on its time.
#[derive(Clone, Debug, PartialEq)]
pub struct WhatIf {
    /// As the user wrote it.
    pub spec: String,
    /// What it changes.
    pub target: Target,
    /// The factor, above 0.
    pub factor: f64,
}

/// A refused what-if.
#[derive(Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum AnalysisError {
    /// Not `NAME=FACTOR`, or a factor that is not a number above 0.
    #[error("--what-if `{spec}`: {why}")]
    Spec {
        /// As given.
        spec: String,
        /// What is wrong.
        why: String,
    },
    /// No role or core of the chip matches.
    #[error("--what-if `{spec}`: no role or core `{name}` on this chip (roles: {known})")]
    Unknown {
        /// As given.
        spec: String,
        /// The name.
        name: String,
        /// The chip's roles, for the message.
        known: String,
    },
}

impl std::str::FromStr for WhatIf {
    type Err = AnalysisError;

    fn from_str(spec: &str) -> Result<WhatIf, AnalysisError> {
        let bad = |why: &str| AnalysisError::Spec { spec: spec.to_string(), why: why.to_string() };
        let (name, f) = spec.rsplit_once('=').ok_or_else(|| bad("expected NAME=FACTOR (a role, `pe*`, core:N, serdes or camera, and a factor on its time)"))?;
        let factor: f64 = f.trim().parse().map_err(|_| bad(&format!("`{f}` is not a number")))?;
        if !(factor.is_finite() && factor > 0.0) {
            return Err(bad(&format!("{f}: a factor is a number above 0")));
        }
        if factor > 1e6 {
            return Err(bad(&format!("{f}: a factor is at most 1,000,000")));
        }
        let name = name.trim();
        let target = match name {
            "" => return Err(bad("no name before `=`")),
            "serdes" => Target::Serdes,
            "camera" => Target::Camera,
            _ => Target::Roles(name.to_string()),
        };
        Ok(WhatIf { spec: spec.to_string(), target, factor })
    }
}

/// `name` matches `pattern`, `*` matching any run of characters.
fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((head, rest)) => {
            let Some(tail) = name.strip_prefix(head) else { return false };
            (0..=tail.len()).filter(|&i| tail.is_char_boundary(i)).any(|i| matches(rest, &tail[i..]))
        }
    }
}

/// The cores `w` changes on `chip` (none for SerDes and cameras), or why it names none.
fn cores_of(chip: &LoadedRun, w: &WhatIf) -> Result<Vec<CoreId>, AnalysisError> {
    let board = chip.builder.board_shape();
    let Target::Roles(name) = &w.target else { return Ok(vec![]) };
    let by_core = name.strip_prefix("core:").and_then(|n| {
        board.ids().find(|&id| n.parse::<u16>().ok() == Some(id.0) || board.name(id) == n)
    });
    // On a board a role is `chip/role`: a name without a chip names the role on every chip.
    // A relay (`relay:a/pe15.succ#1`) keeps its whole name: `pe*` names no relay.
    let unprefixed = |role: &str| if role.starts_with("relay:") { role.to_string() } else { role.split_once('/').map_or(role, |(_, r)| r).to_string() };
    let named = |role: &str| matches(name, role) || (!name.contains('/') && matches(name, &unprefixed(role)));
    let cores: Vec<CoreId> = match by_core {
        Some(c) => vec![c],
        None => chip.roles.iter().filter(|r| named(&r.role)).map(|r| r.core).collect(),
    };
    if cores.is_empty() {
        let mut known: Vec<String> = vec![];
        for r in chip.roles.iter().filter(|r| !r.role.starts_with("relay:")).map(|r| unprefixed(&r.role)) {
            if !known.contains(&r) {
                known.push(r);
            }
        }
        let mut known = known.join(", ");
        if board.is_board() {
            known += &format!("; a role without a chip is every chip's, `{}/pe3` names one chip's", board.chips[0]);
        }
        return Err(AnalysisError::Unknown { spec: w.spec.clone(), name: name.clone(), known });
    }
    Ok(cores)
}

/// Check that every what-if names something on `chip`.
pub fn check(chip: &LoadedRun, what_ifs: &[WhatIf]) -> Result<(), AnalysisError> {
    what_ifs.iter().try_for_each(|w| cores_of(chip, w).map(|_| ()))
}

fn scale(t: u64, f: f64) -> u64 {
    ((t as f64 * f).round() as u64).max(1)
}

/// `b` with core `c`'s opcode times scaled by `f`.
fn scale_core(b: ChipBuilder, c: CoreId, f: f64) -> ChipBuilder {
    let mut table: CostTable = b.core_cost_table(c);
    for t in &mut table.time {
        t.0 = scale(t.0, f);
    }
    b.core_costs(c, table)
}

/// The chip of `chip` with every what-if applied: the builder a rerun builds.
pub fn apply(chip: &LoadedRun, what_ifs: &[WhatIf]) -> Result<ChipBuilder, AnalysisError> {
    let mut b = chip.builder.clone();
    for w in what_ifs {
        match w.target {
            Target::Roles(_) => {
                for c in cores_of(chip, w)? {
                    b = scale_core(b, c, w.factor);
                }
            }
            Target::Serdes => {
                let mut p = b.profile().clone();
                p.serdes.word_ps = scale(p.serdes.word_ps, w.factor);
                p.serdes.latency_ps = (p.serdes.latency_ps as f64 * w.factor).round() as u64;
                b = b.with_profile(p).unwrap_or_else(|_| chip.builder.clone());
            }
            Target::Camera => {
                let sources: Vec<(usize, u64)> = b
                    .devices()
                    .iter()
                    .enumerate()
                    .filter_map(|(i, d)| match &d.kind {
                        s40_engine::DeviceKind::Source { interval, .. } => Some((i, interval.0)),
                        _ => None,
                    })
                    .collect();
                for (i, interval) in sources {
                    b = b.device_interval(i, Picos((interval as f64 * w.factor).round() as u64));
                }
            }
        }
    }
    Ok(b)
}

/// How a piece of the path is named in tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// A core computing.
    Computing,
    /// A word's port cycle.
    Transfer,
    /// A word on a SerDes wire.
    SerdesWire,
    /// Waiting for a source's word (a camera, on a stereo chip).
    Camera,
    /// Waiting for a sink to take a word.
    Sink,
}

impl Kind {
    /// For people.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Computing => "computing",
            Kind::Transfer => "transfer",
            Kind::SerdesWire => "SerDes wire",
            Kind::Camera => "waiting for a source",
            Kind::Sink => "waiting for a sink",
        }
    }
}

/// The critical path in the chip's terms.
#[derive(Clone, Debug)]
pub struct PathReport {
    /// Its length: the run's end.
    pub length: Picos,
    /// Time by kind, in [`Kind`] order.
    pub by_kind: Vec<(Kind, Picos)>,
    /// Time on the path by core (computing, and half of each transfer and wire it takes part in), by core id.
    pub by_core: Vec<Picos>,
    /// Links the path crosses: name, words on the path, time (transfer and wire), most time first.
    pub links: Vec<(String, u64, Picos)>,
    /// The same by pair of ends (core ids, `0x8000 | d` for a device): time on the path.
    pub pairs: Vec<(u16, u16, Picos)>,
    /// Each core's slack.
    pub slack: Vec<Picos>,
    /// Pieces on the path.
    pub pieces: usize,
}

/// A name for an end of a transfer: a link's name for a pair of cores on it, a device's name.
fn end_name(chip: &LoadedRun, e: u16) -> String {
    let board = chip.builder.board_shape();
    if e & 0x8000 != 0 {
        return chip.builder.devices().get((e & 0x7FFF) as usize).map_or_else(|| format!("device {}", e & 0x7FFF), |d| d.name.clone());
    }
    match chip.roles.iter().find(|r| r.core.0 == e) {
        Some(r) => r.role.clone(),
        None => board.name(CoreId(e)),
    }
}

/// The link a word between `a` and `b` moves on: the placement's link
/// whose path has them side by side, or the two ends' names.
fn link_name(chip: &LoadedRun, pairs: &BTreeMap<(u16, u16), String>, a: u16, b: u16) -> String {
    if let Some(n) = pairs.get(&(a.min(b), a.max(b))) {
        return n.clone();
    }
    format!("{} -> {}", end_name(chip, a), end_name(chip, b))
}

impl PathReport {
    /// The path of `p` on `chip`.
    pub fn new(chip: &LoadedRun, p: &CriticalPath) -> PathReport {
        let n = chip.builder.board_shape().len();
        let mut by_kind: BTreeMap<Kind, u64> = BTreeMap::new();
        let mut by_core = vec![0u64; n];
        let mut links: BTreeMap<(u16, u16), (u64, u64)> = BTreeMap::new();
        for &(s, t) in &p.segments {
            let t = t.0;
            let (kind, ends) = match s {
                Segment::Compute(c) => {
                    by_core[c.0 as usize] += t;
                    (Kind::Computing, None)
                }
                Segment::Transfer(a, b) => (Kind::Transfer, Some((a, b))),
                Segment::Wire(a, b) => (Kind::SerdesWire, Some((a, b))),
                Segment::Source(_) => (Kind::Camera, None),
                Segment::Sink(_) => (Kind::Sink, None),
            };
            *by_kind.entry(kind).or_default() += t;
            if let Some((a, b)) = ends {
                let l = links.entry((a, b)).or_default();
                if kind == Kind::Transfer {
                    l.0 += 1;
                }
                l.1 += t;
                for e in [a, b] {
                    if e & 0x8000 == 0 {
                        by_core[e as usize] += t / 2;
                    }
                }
            }
        }
        let mut pairs = BTreeMap::new();
        for l in &chip.links {
            for w in l.path.windows(2) {
                pairs.insert((w[0].0.min(w[1].0), w[0].0.max(w[1].0)), l.name.clone());
            }
        }
        let pairs_on_path: Vec<(u16, u16, Picos)> = links.iter().map(|(&(a, b), &(_, t))| (a, b, Picos(t))).collect();
        let mut named: BTreeMap<String, (u64, u64)> = BTreeMap::new();
        for ((a, b), (words, t)) in links {
            let e = named.entry(link_name(chip, &pairs, a, b)).or_default();
            e.0 += words;
            e.1 += t;
        }
        let mut links: Vec<(String, u64, Picos)> = named.into_iter().map(|(name, (w, t))| (name, w, Picos(t))).collect();
        links.sort_by(|a, b| b.2.cmp(&a.2).then(a.0.cmp(&b.0)));
        PathReport {
            length: p.length,
            by_kind: by_kind.into_iter().map(|(k, t)| (k, Picos(t))).collect(),
            by_core: by_core.into_iter().map(Picos).collect(),
            links,
            pairs: pairs_on_path,
            slack: p.slack.clone(),
            pieces: p.segments.len(),
        }
    }

    /// Each kind's share of the path: "computing 91.1 %, transfer 8.9 %".
    pub fn kinds(&self) -> String {
        let len = self.length.0.max(1) as f64;
        let kinds: Vec<String> = self.by_kind.iter().map(|(k, t)| format!("{} {:.1} %", k.name(), t.0 as f64 * 100.0 / len)).collect();
        kinds.join(", ")
    }

    /// The report's lines: `(label, text)`, as a summary prints them.
    pub fn lines(&self, chip: &LoadedRun, report: &ChipReport) -> Vec<(String, String)> {
        let step = report.step_ps.max(1);
        let len = self.length.0.max(1) as f64;
        let pct = |t: Picos| t.0 as f64 * 100.0 / len;
        let mut out = vec![(
            "critical path".to_string(),
            format!("{} steps, the run's end ({} ps, {} pieces)", group(self.length.0.div_ceil(step)), group(self.length.0), group(self.pieces as u64)),
        )];
        out.push(("path by kind".into(), self.kinds()));
        let mut roles: Vec<(String, Picos)> = role_times(chip, &self.by_core);
        roles.truncate(8);
        let roles: Vec<String> = roles.iter().map(|(r, t)| format!("{r} {:.1} %", pct(*t))).collect();
        out.push(("path by role".into(), roles.join(", ")));
        for (name, words, t) in self.links.iter().take(5) {
            out.push(("path link".into(), format!("{name}: {} word{} on the path, {:.1} %", group(*words), if *words == 1 { "" } else { "s" }, pct(*t))));
        }
        out
    }

    /// The table as CSV: a row a programmed core (role, critical time and
    /// share, busy time, slack; times in ns).
    pub fn csv(&self, chip: &LoadedRun, report: &ChipReport) -> String {
        let board = chip.builder.board_shape();
        let mut s = String::from("core,role,critical_ns,critical_pct,busy_ns,slack_ns\n");
        let len = self.length.0.max(1) as f64;
        for r in &chip.roles {
            let c = r.core.0 as usize;
            let busy = report.cores.get(c).map_or(0, |x| x.active_ps);
            s.push_str(&format!(
                "{},{},{:.3},{:.3},{:.3},{:.3}\n",
                board.name(r.core),
                r.role,
                self.by_core[c].0 as f64 / 1e3,
                self.by_core[c].0 as f64 * 100.0 / len,
                busy as f64 / 1e3,
                self.slack[c].0 as f64 / 1e3
            ));
        }
        s
    }
}

/// Time by role, most first.
fn role_times(chip: &LoadedRun, by_core: &[Picos]) -> Vec<(String, Picos)> {
    let mut v: Vec<(String, Picos)> = chip.roles.iter().map(|r| (r.role.clone(), by_core[r.core.0 as usize])).filter(|(_, t)| t.0 > 0).collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    v
}

/// Factors [`sensitivity`] times every role at.
pub const SENSITIVITY: [f64; 3] = [0.5, 0.9, 1.1];

/// For every role (relays left out), the end with its opcode costs at each
/// of [`SENSITIVITY`]'s factors, from the graph, on `threads` threads: most
/// gained at 0.5 first. A role whose end does not move at 1.1 has slack.
pub fn sensitivity(chip: &LoadedRun, graph: &Graph, threads: usize) -> Vec<(String, [Picos; 3])> {
    let base = chip.builder.costs();
    let roles: Vec<&s40_mapping::RoleInfo> = chip.roles.iter().filter(|r| !r.role.starts_with("relay:")).collect();
    let at = |r: &s40_mapping::RoleInfo, f: f64| {
        let mut costs = base.clone();
        let c = &mut costs.class_ps[r.core.0 as usize];
        *c = c.map(|t| scale(t, f));
        graph.end_with(&costs)
    };
    let chunk = roles.len().div_ceil(threads.max(1)).max(1);
    let mut rows: Vec<(String, [Picos; 3])> = std::thread::scope(|s| {
        let workers: Vec<_> = roles.chunks(chunk).map(|part| s.spawn(move || part.iter().map(|r| (r.role.clone(), SENSITIVITY.map(|f| at(r, f)))).collect::<Vec<_>>())).collect();
        workers.into_iter().flat_map(|w| w.join().unwrap_or_default()).collect()
    });
    rows.sort_by(|a, b| a.1.cmp(&b.1).then(a.0.cmp(&b.0)));
    rows
}

/// The critical path and every role's sensitivity as summary lines, and
/// the path's report (for its table and picture).
pub fn explain(chip: &LoadedRun, report: &ChipReport, graph: &Graph, threads: usize) -> (Vec<(String, String)>, PathReport) {
    let step = report.step_ps.max(1);
    let steps = |t: Picos| group(t.0.div_ceil(step));
    let mut lines = vec![];
    if let Some(why) = graph.inexact() {
        lines.push(("note".to_string(), format!("the estimates below are not exact: {why}; a rerun can differ")));
    }
    let path = PathReport::new(chip, &graph.critical_path());
    lines.extend(path.lines(chip, report));
    lines.push(("sensitivity".into(), "the run's steps with one role's opcode costs scaled, most gained first".into()));
    lines.push(("".into(), format!("{:<24} {:>22} {:>22} {:>22}", "role", "x0.5", "x0.9", "x1.1")));
    let end = graph.end().0.max(1) as f64;
    // Rounded first, plus 0: a change below 0.005 % reads +0.00, not -0.00.
    let cell = |t: Picos| format!("{} ({:+.2} %)", steps(t), ((t.0 as f64 / end - 1.0) * 1e4).round() / 100.0 + 0.0);
    for (role, [half, nine, slower]) in sensitivity(chip, graph, threads) {
        lines.push(("".into(), format!("{role:<24} {:>22} {:>22} {:>22}", cell(half), cell(nine), cell(slower))));
    }
    (lines, path)
}

/// Each role's share of the path beside its busy share, most critical first.
pub fn shares(chip: &LoadedRun, report: &ChipReport, path: &PathReport) -> Vec<s40_reports::plots::PathShare> {
    let len = path.length.0.max(1) as f64;
    let end = report.end_ps.max(1) as f64;
    let mut rows: Vec<s40_reports::plots::PathShare> = chip
        .roles
        .iter()
        .map(|r| s40_reports::plots::PathShare {
            role: r.role.clone(),
            critical_pct: path.by_core[r.core.0 as usize].0 as f64 * 100.0 / len,
            busy_pct: report.cores.get(r.core.0 as usize).map_or(0.0, |c| c.active_ps as f64 * 100.0 / end),
        })
        .collect();
    rows.sort_by(|a, b| b.critical_pct.total_cmp(&a.critical_pct).then(a.role.cmp(&b.role)));
    rows
}

/// The path to draw over the heatmap: links between cores and the cores
/// it computes on, as shares of the path.
pub fn overlay(path: &PathReport) -> s40_reports::heatmap::PathOverlay {
    let len = path.length.0.max(1) as f64;
    s40_reports::heatmap::PathOverlay {
        links: path.pairs.iter().filter(|(a, b, _)| a & 0x8000 == 0 && b & 0x8000 == 0 && a != b).map(|&(a, b, t)| (CoreId(a), CoreId(b), t.0 as f64 / len)).collect(),
        cores: path.by_core.iter().enumerate().filter(|(_, t)| t.0 > 0).map(|(c, t)| (CoreId(c as u16), t.0 as f64 / len)).collect(),
    }
}
