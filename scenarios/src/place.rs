//! Placement search, measured: `s40 place`. The search itself (problem,
//! proxy, annealing) is [`s40_mapping::place`]; this module runs it on a
//! scenario or placement and simulates the best candidates in full.
//!
//! ```text
//!   base (scenario or placement) + placement with free roles
//!     ─► Problem ─anneal (words alike)─► a legal start ─probe run (step limit)─► words per link
//!     ─anneal (words weighted by the objective)─► candidates in proxy order
//!     ─► the first K that route (Placement::load) ─full runs, in parallel─► ranked by the objective
//! ```
//!
//! Every candidate runs the base as it is, with each role's core set by key
//! (`roles.NAME.core`), so a stereo candidate is checked bit for bit against
//! the reference like any other run. When the placement as read has every
//! role on a core (the search freed them with `--free`), it runs too, as
//! candidate `given`, the yardstick.
//!
//! Objectives, and what the proxy weighs for each (words as the probe
//! counted them, mean 1; a relay core's own cost):
//!
//! | objective | ranks measured runs by | proxy: words × | relay core |
//! | --- | --- | --- | --- |
//! | `steps` | steps, then energy | 1 | 0.25 |
//! | `energy` | energy, then steps | 1 | 1 |
//! | `relays` | relays, then steps | 0 | 1 |
//! | `steps=A,energy=B,relays=C` | A × steps/best + B × mJ/best + C × relays | A + B | A/4 + B + C |

use crate::error::ScenarioError;
use crate::experiment::{Experiment, Inputs, Kinds, Measured, Metrics};
use crate::sweep::Row;
use s40_engine::json::KeyError;
use s40_engine::CoreId;
use s40_mapping::place::{search, Anneal, Found, Problem, Weights};
use s40_mapping::{grid_map, FileKind, Folder, InputFile, Placement};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// What a placement is chosen for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Objective {
    /// Fewest steps.
    Steps,
    /// Least energy.
    Energy,
    /// Fewest relays.
    Relays,
    /// Fewest steps, links weighed by the words the probe's critical path
    /// moves on them rather than by all their words.
    Critical,
    /// A weighted mix.
    Mix {
        /// Weight of steps (over the best candidate's).
        steps: f64,
        /// Weight of energy (over the best candidate's).
        energy: f64,
        /// Weight of each relay.
        relays: f64,
    },
}

impl std::str::FromStr for Objective {
    type Err = String;

    fn from_str(s: &str) -> Result<Objective, String> {
        match s {
            "steps" => return Ok(Objective::Steps),
            "energy" => return Ok(Objective::Energy),
            "relays" => return Ok(Objective::Relays),
            "critical" => return Ok(Objective::Critical),
            _ => {}
        }
        let (mut steps, mut energy, mut relays) = (0.0, 0.0, 0.0);
        let known = "steps, energy, relays, critical, or a mix like steps=1,energy=0.5,relays=0.1";
        let mut seen: Vec<&str> = vec![];
        for part in s.split(',') {
            let (k, v) = part.split_once('=').ok_or_else(|| format!("`{s}`: `{part}` is not an objective ({known})"))?;
            if seen.contains(&k.trim()) {
                return Err(format!("`{s}`: `{}` is weighed twice; give each figure once", k.trim()));
            }
            seen.push(k.trim());
            let v: f64 = v
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| format!("`{s}`: the weight of `{}` must be a number >= 0, not `{}`", k.trim(), v.trim()))?;
            match k.trim() {
                "steps" => steps = v,
                "energy" => energy = v,
                "relays" => relays = v,
                other => return Err(format!("`{s}`: `{other}` is not a figure to weigh (steps, energy, relays)")),
            }
        }
        if steps + energy + relays == 0.0 {
            return Err(format!("`{s}`: give at least one weight above 0"));
        }
        Ok(Objective::Mix { steps, energy, relays })
    }
}

impl Objective {
    /// The proxy's weights from the words the probe counted per link.
    fn weights(self, words: &[u64]) -> Weights {
        match self {
            Objective::Steps | Objective::Critical => Weights::from_words(words, 1.0, 0.25),
            Objective::Energy => Weights::from_words(words, 1.0, 1.0),
            Objective::Relays => Weights::from_words(words, 0.0, 1.0),
            Objective::Mix { steps, energy, relays } => Weights::from_words(words, steps + energy, steps / 4.0 + energy + relays),
        }
    }

    /// Scores of measured runs, lower is better; `None` for a run that failed.
    fn scores(self, runs: &[Option<Metrics>]) -> Vec<Option<f64>> {
        let best = |f: &dyn Fn(&Metrics) -> f64| runs.iter().flatten().map(f).fold(f64::MAX, f64::min).max(f64::MIN_POSITIVE);
        let (s0, e0) = (best(&|m| m.steps as f64), best(&|m| m.mj_per_frame));
        runs.iter()
            .map(|m| {
                m.as_ref().map(|m| {
                    let (s, e, r) = (m.steps as f64 / s0, m.mj_per_frame / e0, m.relays as f64);
                    match self {
                        // The second figure breaks ties only.
                        Objective::Steps | Objective::Critical => s + e * 1e-9,
                        Objective::Energy => e + s * 1e-9,
                        Objective::Relays => r + s * 1e-9,
                        Objective::Mix { steps, energy, relays } => steps * s + energy * e + relays * r,
                    }
                })
            })
            .collect()
    }
}

/// How to search.
#[derive(Clone, Debug)]
pub struct Options {
    /// What to choose for.
    pub objective: Objective,
    /// Restarts and moves, and the seed.
    pub anneal: Anneal,
    /// Candidates to simulate in full.
    pub candidates: usize,
    /// Step limit of the probe run that counts words per link.
    pub probe_steps: u64,
    /// Threads.
    pub jobs: usize,
}

/// A placement search over one base.
#[derive(Debug)]
pub struct Search {
    /// The base file (a scenario or a placement).
    pub base: PathBuf,
    base_input: InputFile,
    /// The placement searched.
    pub placement_file: PathBuf,
    /// The placement, with the freed roles free.
    pub placement: Placement,
    /// Each role's core as read, when every role had one.
    given: Option<Vec<CoreId>>,
    /// The problem it poses.
    pub problem: Problem,
    data: Option<PathBuf>,
}

/// One simulated candidate.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// `1`, `2`, ... in objective order, or `given`.
    pub label: String,
    /// The placement.
    pub placement: Placement,
    /// Its row: status, figures, proxy.
    pub row: Row,
    /// Its grid map.
    pub map: String,
}

/// What a search found.
#[derive(Debug)]
pub struct Outcome {
    /// Simulated candidates, best first (`given` among them, where it ran).
    pub candidates: Vec<Candidate>,
    /// The probe: its steps and words per link name.
    pub probe: Probe,
    /// Seconds: the searches (both), the probe, the full runs.
    pub seconds: [f64; 3],
}

/// The short run that counts each link's words.
#[derive(Debug)]
pub struct Probe {
    /// Steps it ran (at most the probe's limit).
    pub steps: u64,
    /// Words per link ("a -- b"), as the problem lists them.
    pub words: Vec<(String, u64)>,
}

fn key_err(file: &Path, key: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Key(KeyError::new(&file.display().to_string(), key, message))
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    s40_mapping::files::read_text(path).map_err(|e| key_err(path, "", format!("cannot read it: {e}")))
}

/// A candidate's id: the hash of its cores.
fn id_of(cores: &[CoreId]) -> String {
    crate::sweep::hash_bytes(cores.iter().flat_map(|c| c.0.to_le_bytes()))
}

impl Search {
    /// Load `base` (a scenario or a placement), the placement to search
    /// (`placement`, or the scenario's own), free the roles `free` and pose
    /// the problem. `data` replaces a scenario's image folder.
    pub fn load(base: &Path, placement: Option<&Path>, free: &[String], data: Option<&Path>) -> Result<Search, ScenarioError> {
        let base_input = InputFile::parse(&base.display().to_string(), read(base)?)?;
        let placement_file = match (base_input.kind(), placement) {
            (FileKind::Run, _) => return Err(key_err(base, "", "a run file puts programs on cores by hand; give a placement or a scenario")),
            (FileKind::Placement, Some(_)) => return Err(key_err(base, "", "--placement replaces a scenario's placement, but this is a placement")),
            (FileKind::Placement, None) => base.to_path_buf(),
            (FileKind::Scenario, Some(p)) => p.to_path_buf(),
            (FileKind::Scenario, None) => {
                let p = base_input.get("placement").and_then(Value::as_str).ok_or_else(|| key_err(base, "placement", "missing: the scenario names no placement"))?;
                base.parent().unwrap_or(Path::new("")).join(p)
            }
        };
        let ptext = read(&placement_file)?;
        let pname = placement_file.display().to_string();
        let mut placement = Placement::parse(&pname, &ptext)?;
        let given: Option<Vec<CoreId>> = placement.roles().map(|r| placement.core_of(r).map(CoreId)).collect();
        placement.free_roles(&pname, free)?;
        let folder = Folder { base: placement_file.parent().map(Path::to_path_buf).unwrap_or_default() };
        let problem = placement.problem(&pname, &folder)?;
        if problem.free().next().is_none() {
            return Err(key_err(&placement_file, "roles", "every role has a core: nothing to search (free some with --free ROLE,... or --free all)"));
        }
        Ok(Search { base: base.to_path_buf(), base_input, placement_file, placement, given, problem, data: data.map(Path::to_path_buf) })
    }

    /// The base with every role on `cores`, loaded: routing it is the legality check.
    pub fn experiment(&self, cores: &[CoreId]) -> Result<Experiment, ScenarioError> {
        let keys: Vec<(String, Value)> = self.problem.roles.iter().zip(cores).map(|(r, c)| (format!("roles.{r}.core"), Value::from(c.0))).collect();
        let mut input = self.base_input.clone();
        if input.kind() == FileKind::Scenario {
            crate::experiment::on_placement(&mut input, &self.placement_file)?;
        }
        let folder = self.base.parent().map(Path::to_path_buf).unwrap_or_default();
        let files = Folder { base: folder.clone() };
        let inputs = Inputs { placement_keys: &keys, data: self.data.as_deref(), ..Inputs::new(&files, &folder) };
        Experiment::load(&input, inputs, &Kinds::builtin())
    }

    /// Search, probe, search again with the probe's words, and simulate the
    /// best `o.candidates` legal candidates (and the given placement, when
    /// there is one) on `o.jobs` threads. Refused when no legal placement
    /// turns up. `say` hears a line as each phase ends. Once `interrupt` is
    /// set, the phase under way stops and the result is `None`.
    pub fn run(&self, o: &Options, interrupt: Option<&Arc<AtomicBool>>, say: &dyn Fn(String)) -> Result<Option<Outcome>, ScenarioError> {
        let phases = Phases { search: self, o, interrupt, say };
        let Some((start, search_s0)) = phases.uniform_search()? else { return Ok(None) };
        let Some((probe, words, probe_s)) = phases.probe(start)? else { return Ok(None) };
        let weights = o.objective.weights(&words);
        let Some(weighted) = phases.weighted_search(&weights)? else { return Ok(None) };
        let Some(full) = phases.full_runs(&weighted.found, weighted.legal, &weights) else { return Ok(None) };
        let candidates = self.ranked(o.objective, &full);
        Ok(Some(Outcome { candidates, probe, seconds: [search_s0 + weighted.seconds, probe_s, full.seconds] }))
    }

    /// The refusal when no search can start: the free roles do not fit.
    fn no_start(&self) -> ScenarioError {
        key_err(&self.placement_file, "roles", "the free roles do not fit the cores the pins leave them")
    }

    /// Words per link of the problem, as run `m` of `exp` counted them. A
    /// scenario that splits its frame over a board runs a copy of the
    /// placement on each chip (roles `chip/role`): the copies' words add up.
    fn link_words(&self, exp: &Experiment, m: &Measured) -> Vec<u64> {
        let p = &self.problem;
        let mut words = vec![0u64; p.links.len()];
        let chip = exp.scenario.chip();
        let board = chip.builder.board_shape();
        let unprefixed = |role: &str| match board.is_board() {
            true => role.split_once('/').map_or(role, |(_, r)| r).to_string(),
            false => role.to_string(),
        };
        for link in &chip.links {
            let (a_role, b_role) = (unprefixed(&link.ends.0), unprefixed(&link.ends.1));
            let (Some(l), [a, b, ..]) = (p.link(&a_role, &b_role), link.path.as_slice()) else { continue };
            let Some(side) = board.side_towards(*a, *b) else { continue };
            let port = board.port_of(*a, side).name();
            if let Some(w) = m.report.cores[a.0 as usize].words_by_port.get(port) {
                words[l] += w.words_in + w.words_out;
            }
        }
        words
    }

    /// Words per link of the problem on the critical path of the probe's
    /// graph `g` (a run stopped at its step limit: the path of what ran).
    fn critical_words(&self, exp: &Experiment, g: &s40_engine::Graph) -> Vec<u64> {
        let p = &self.problem;
        let chip = exp.scenario.chip();
        let board = chip.builder.board_shape();
        let unprefixed = |role: &str| match board.is_board() {
            true => role.split_once('/').map_or(role, |(_, r)| r).to_string(),
            false => role.to_string(),
        };
        let mut of_pair: BTreeMap<(u16, u16), usize> = BTreeMap::new();
        for link in &chip.links {
            if let Some(l) = p.link(&unprefixed(&link.ends.0), &unprefixed(&link.ends.1)) {
                for w in link.path.windows(2) {
                    of_pair.insert((w[0].0.min(w[1].0), w[0].0.max(w[1].0)), l);
                }
            }
        }
        let mut words = vec![0u64; p.links.len()];
        for (seg, _) in g.critical_path().segments {
            if let s40_engine::Segment::Transfer(a, b) = seg {
                if let Some(&l) = of_pair.get(&(a.min(b), a.max(b))) {
                    words[l] += 1;
                }
            }
        }
        words
    }

    /// The candidates `full` ran, best by `objective` first (failed runs
    /// last, ties in run order), numbered in that order but for `given`.
    fn ranked(&self, objective: Objective, full: &FullRuns) -> Vec<Candidate> {
        let (runs, rows) = (&full.runs, &full.rows);
        let scores = objective.scores(&rows.iter().map(|(r, _)| if r.status == "ok" { r.metrics.clone() } else { None }).collect::<Vec<_>>());
        let mut order: Vec<usize> = (0..runs.len()).collect();
        order.sort_by(|&a, &b| {
            let (sa, sb) = (scores[a].unwrap_or(f64::MAX), scores[b].unwrap_or(f64::MAX));
            sa.total_cmp(&sb).then(a.cmp(&b))
        });
        let mut candidates = vec![];
        let mut rank = 0;
        for &k in &order {
            let (label, cores, _) = &runs[k];
            let label = if label == "given" {
                label.clone()
            } else {
                rank += 1;
                rank.to_string()
            };
            let (mut row, map) = rows[k].clone();
            row.settings.insert("candidate".into(), Value::from(label.clone()));
            candidates.push(Candidate { label, placement: self.placement.with_cores(&self.problem, cores), row, map });
        }
        candidates
    }

    /// The first `k` states of `found` that keep every rule and route, and
    /// how many of all of them do not.
    fn legal(&self, found: &[Found], k: usize) -> (Vec<Vec<CoreId>>, usize) {
        let mut out = vec![];
        let mut illegal = 0;
        for f in found {
            if f.broken > 0 || self.experiment(&f.cores).is_err() {
                illegal += 1;
            } else if out.len() < k {
                out.push(f.cores.clone());
            }
        }
        (out, illegal)
    }

    fn none_found(&self, found: &[Found], o: &Options) -> ScenarioError {
        let why = match found.first() {
            Some(f) if f.broken > 0 => format!("the closest breaks {} rule(s): {}", f.broken, self.broken(f).join("; ")),
            Some(f) => match self.experiment(&f.cores) {
                // Not the search's fault: a file the placement needs is missing, say.
                Err(e) if !is_routing(&e) => return e,
                Err(e) => format!("the closest does not route: {}", e.to_string().lines().next().unwrap_or_default()),
                Ok(_) => "every state it ended in was refused".into(),
            },
            None => "no restart ran".into(),
        };
        ScenarioError::Key(KeyError::new(
            &self.placement_file.display().to_string(),
            "roles",
            format!(
                "no legal placement found in {} restarts of {} moves ({why}); try more --moves or --restarts, or fewer pins",
                o.anneal.restarts, o.anneal.moves
            ),
        ))
    }

    /// The rules state `f` breaks, in words.
    fn broken(&self, f: &Found) -> Vec<String> {
        let p = &self.problem;
        let grid = p.grid;
        let near = |a: CoreId, b: CoreId| grid.side_towards(a, b).is_some();
        let mut out: Vec<String> = p
            .links
            .iter()
            .filter(|l| !l.directed && !near(f.cores[l.a], f.cores[l.b]))
            .map(|l| format!("`{}` and `{}` have a plain link but are not neighbours", p.roles[l.a], p.roles[l.b]))
            .collect();
        out.truncate(3);
        if out.is_empty() {
            out.push("a role's devices lack outward sides".into());
        }
        out
    }

    /// The placement of `c` as JSON text to be written into folder `dir`
    /// (which exists): its paths rewritten relative to `dir`.
    pub fn placement_text(&self, c: &Candidate, dir: &Path) -> String {
        let from = self.placement_file.parent().map(Path::to_path_buf).unwrap_or_default();
        let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
        let mut p = c.placement.clone();
        p.rebase(&|path: &str| {
            let target = from.join(path);
            let target = target.canonicalize().unwrap_or(target);
            pathdiff::diff_paths(&target, &dir).unwrap_or(target).display().to_string()
        });
        serde_json::to_string_pretty(&p).unwrap_or_default() + "\n"
    }
}

/// A candidate to simulate: its label, each role's core, its proxy cost.
type CandidateRun = (String, Vec<CoreId>, f64);

/// What the second search found.
struct Weighted {
    /// Its end states, as [`search`] orders them.
    found: Vec<Found>,
    /// The first legal ones, as many as the candidates asked for.
    legal: Vec<Vec<CoreId>>,
    /// The seconds it took.
    seconds: f64,
}

/// The candidates run in full.
struct FullRuns {
    /// The runs, in their order.
    runs: Vec<CandidateRun>,
    /// Each run's row and grid map, alike in order.
    rows: Vec<(Row, String)>,
    /// The seconds they took.
    seconds: f64,
}

/// A search as [`Search::run`] goes through its phases: the options, the
/// interrupt that stops the phase under way, and where each phase's line goes.
struct Phases<'a> {
    search: &'a Search,
    o: &'a Options,
    interrupt: Option<&'a Arc<AtomicBool>>,
    say: &'a dyn Fn(String),
}

impl Phases<'_> {
    /// Whether the interrupt is set.
    fn stopped(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The first search, every link alike: the first legal state, loaded,
    /// and the seconds it took. Refused when no state is legal; `None` once
    /// interrupted.
    fn uniform_search(&self) -> Result<Option<(Experiment, f64)>, ScenarioError> {
        let (s, o, p) = (self.search, self.o, &self.search.problem);
        let t = std::time::Instant::now();
        let stop = self.interrupt.map(|f| f.as_ref());
        let uniform = search(p, &o.objective.weights(&vec![1; p.links.len()]), &o.anneal, o.jobs, stop).ok_or_else(|| s.no_start())?;
        if self.stopped() {
            return Ok(None);
        }
        let (start, illegal0) = s.legal(&uniform, 1);
        let Some(start_cores) = start.first() else {
            return Err(s.none_found(&uniform, o));
        };
        let start_exp = s.experiment(start_cores)?;
        let search_s0 = t.elapsed().as_secs_f64();
        (self.say)(format!(
            "search    {} restarts x {} moves, every link alike: {search_s0:.2} s; {} distinct end states, {} legal\n",
            o.anneal.restarts,
            s40_reports::group(o.anneal.moves),
            uniform.len(),
            uniform.len() - illegal0
        ));
        Ok(Some((start_exp, search_s0)))
    }

    /// The probe: a short run of `exp` (the first legal state) that counts
    /// each link's words. The probe, the words per link, and the seconds it
    /// took; `None` once interrupted.
    fn probe(&self, mut exp: Experiment) -> Result<Option<(Probe, Vec<u64>, f64)>, ScenarioError> {
        let (o, p) = (self.o, &self.search.problem);
        let t = std::time::Instant::now();
        exp.set_step_limit(o.probe_steps);
        let mut sim = exp.build()?;
        if let Some(f) = self.interrupt {
            sim.set_interrupt(f.clone());
        }
        let (m, graph) = match o.objective {
            Objective::Critical => exp.run_recorded(sim, &mut s40_engine::NoObserver),
            _ => (exp.run_on(sim, &mut s40_engine::NoObserver), None),
        };
        if self.stopped() {
            return Ok(None);
        }
        let words = match graph {
            Some(g) => self.search.critical_words(&exp, &g),
            None => self.search.link_words(&exp, &m),
        };
        let probe = Probe {
            steps: m.report.steps,
            words: p.links.iter().zip(&words).map(|(l, &w)| (format!("{} -- {}", p.roles[l.a], p.roles[l.b]), w)).collect(),
        };
        let probe_s = t.elapsed().as_secs_f64();
        let (lo, hi) = probe.words.iter().fold((u64::MAX, 0), |(a, b), (_, w)| (a.min(*w), b.max(*w)));
        (self.say)(format!(
            "probe     the first legal placement for {} steps (limit {}): {} to {} words a link, {probe_s:.2} s\n",
            s40_reports::group(probe.steps),
            s40_reports::group(o.probe_steps),
            s40_reports::group(if lo == u64::MAX { 0 } else { lo }),
            s40_reports::group(hi)
        ));
        Ok(Some((probe, words, probe_s)))
    }

    /// The second search, links weighted by `weights`. Refused when no
    /// state it ends in is legal; `None` once interrupted.
    fn weighted_search(&self, weights: &Weights) -> Result<Option<Weighted>, ScenarioError> {
        let (s, o, p) = (self.search, self.o, &self.search.problem);
        let t = std::time::Instant::now();
        let stop = self.interrupt.map(|f| f.as_ref());
        let weighted = search(p, weights, &o.anneal, o.jobs, stop).ok_or_else(|| s.no_start())?;
        if self.stopped() {
            return Ok(None);
        }
        let (legal, illegal) = s.legal(&weighted, o.candidates);
        if legal.is_empty() {
            return Err(s.none_found(&weighted, o));
        }
        let search_s = t.elapsed().as_secs_f64();
        (self.say)(format!(
            "search    again, links weighted by the probe's words{}: {search_s:.2} s; {} distinct end states, {} legal\n",
            if o.objective == Objective::Critical { " on its critical path" } else { "" },
            weighted.len(),
            weighted.len() - illegal
        ));
        Ok(Some(Weighted { found: weighted, legal, seconds: search_s }))
    }

    /// The full runs: the `legal` states (their proxies as `weighted` has
    /// them) labelled `1`, `2`, ..., and the given placement (its proxy
    /// under `weights`), which fails with its refusal when it does not
    /// route or build; `None` once interrupted.
    fn full_runs(&self, weighted: &[Found], legal: Vec<Vec<CoreId>>, weights: &Weights) -> Option<FullRuns> {
        let (s, o) = (self.search, self.o);
        let t = std::time::Instant::now();
        let mut runs: Vec<CandidateRun> = vec![];
        for (k, cores) in legal.into_iter().enumerate() {
            let proxy = weighted.iter().find(|f| f.cores == cores).map(|f| f.proxy).unwrap_or_default();
            runs.push((format!("{}", k + 1), cores, proxy));
        }
        let legal_count = runs.len();
        // The given placement is a row whether or not it builds: refused, its row says why.
        if let Some(g) = &s.given {
            runs.push(("given".into(), g.clone(), s40_mapping::place::proxy(&s.problem, weights, g)));
        }
        let rows = s.run_all(&runs, o.jobs, self.interrupt);
        if self.stopped() {
            return None;
        }
        let runs_s = t.elapsed().as_secs_f64();
        (self.say)(format!(
            "runs      {} candidate(s){} in full on {} thread(s): {runs_s:.2} s\n",
            legal_count,
            if runs.len() > legal_count { " and the given placement" } else { "" },
            o.jobs
        ));
        Some(FullRuns { runs, rows, seconds: runs_s })
    }
}

/// Whether `e` is a refusal of where the roles sit (routing, ports,
/// devices), which another placement may avoid, rather than of the files.
fn is_routing(e: &ScenarioError) -> bool {
    matches!(
        e,
        ScenarioError::Map(s40_mapping::MapError::Placement(_))
            | ScenarioError::Map(s40_mapping::MapError::Build { error: s40_engine::BuildError::DeviceOnInnerCore { .. }, .. })
    )
}

impl Search {
    /// Run every candidate on `jobs` threads into rows and grid maps, in their order.
    fn run_all(&self, runs: &[CandidateRun], jobs: usize, interrupt: Option<&Arc<AtomicBool>>) -> Vec<(Row, String)> {
        let next = AtomicUsize::new(0);
        let rows: Mutex<Vec<(Row, String)>> = Mutex::new(vec![Default::default(); runs.len()]);
        std::thread::scope(|s| {
            for _ in 0..jobs.clamp(1, runs.len().max(1)) {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((label, cores, proxy)) = runs.get(k) else { break };
                    let row = self.run_one(label, cores, *proxy, interrupt);
                    rows.lock().unwrap_or_else(|e| e.into_inner())[k] = row;
                });
            }
        });
        rows.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    fn run_one(&self, label: &str, cores: &[CoreId], proxy: f64, interrupt: Option<&Arc<AtomicBool>>) -> (Row, String) {
        let t = std::time::Instant::now();
        let mut row = Row { id: id_of(cores), settings: BTreeMap::from([("candidate".to_string(), Value::from(label))]), status: "ok".into(), ..Row::default() };
        row.extra.insert("proxy".into(), Value::from(proxy));
        let mut map = String::new();
        match self.experiment(cores).and_then(|exp| exp.build().map(|sim| (exp, sim))) {
            Err(e) => {
                row.status = "error".into();
                row.error = Some(e.to_string().lines().next().unwrap_or_default().to_string());
            }
            Ok((exp, mut sim)) => {
                if let Some(f) = interrupt {
                    sim.set_interrupt(f.clone());
                }
                map = grid_map(sim.profile(), exp.scenario.chip());
                let m = exp.run_on(sim, &mut s40_engine::NoObserver);
                row.measured(&m);
            }
        }
        row.wall_s = t.elapsed().as_secs_f64();
        (row, map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn objectives_parse_and_bad_ones_are_named() {
        assert_eq!("steps".parse::<Objective>(), Ok(Objective::Steps));
        assert_eq!("steps=1,relays=0.5".parse::<Objective>(), Ok(Objective::Mix { steps: 1.0, energy: 0.0, relays: 0.5 }));
        assert!("speed".parse::<Objective>().unwrap_err().contains("`speed`"));
        assert!("steps=1,energi=2".parse::<Objective>().unwrap_err().contains("`energi` is not a figure"));
        assert!("steps=-1".parse::<Objective>().unwrap_err().contains("must be a number >= 0, not `-1`"));
        assert!("steps=0".parse::<Objective>().unwrap_err().contains("at least one weight"));
    }

    #[test]
    fn scores_rank_by_the_objective_and_failures_last() {
        let m = |steps, mj, relays| Some(Metrics { steps, mj_per_frame: mj, relays, ..Metrics::default() });
        let runs = [m(100, 2.0, 0), m(90, 3.0, 2), None];
        let s = Objective::Steps.scores(&runs);
        assert!(s[1] < s[0] && s[2].is_none());
        let e = Objective::Energy.scores(&runs);
        assert!(e[0] < e[1]);
        let r = Objective::Relays.scores(&runs);
        assert!(r[0] < r[1]);
    }
}
