//! One way through for every kind of run: load → build → run → measure →
//! report. `s40 run`, `s40 check`, `s40 regress` and the frame benchmark all
//! go through [`Experiment`]; what differs between kinds of run lives behind
//! the [`Scenario`] trait.
//!
//! ```text
//!   InputFile ─load─► Experiment { Scenario } ─build─► Simulation ─run(observers)─► Result<Finished, SimError>
//!                   │ chip(): LoadedRun (builder, roles, relays, links)              │
//!                   │ chip_mut(): profile, step limit                                 ▼
//!                   └──────────────── measure(sim, result) ─► Measured { RunDocument, figures, Summary, output, files }
//! ```
//!
//! The file arrives parsed ([`InputFile`]: read and parsed once, by the
//! caller); [`Experiment::load`] dispatches on its kind and the loader types
//! it. This module knows no scenario kind: each kind registers itself
//! ([`crate::stereo::register`] adds `stereo` and `oa` to [`Kinds::builtin`]).
//!
//! Files are resolved against the file that names them: a scenario's
//! placement against the scenario, the placement's programs against the
//! placement ([`s40_mapping::Relative`]).
//!
//! A scenario file names its kind (`"kind": "stereo"`); run files and
//! placements have none and are [`PlainRun`]s. A new kind is a type that
//! implements [`Scenario`] (its `measure` builds the [`RunDocument`] from
//! [`DocParts`]), registered in a [`Kinds`] table:
//!
//! ```text
//!   impl Scenario for MyKind { fn kind() -> &'static str { "my-kind" } fn load(..) .. fn measure(..) .. }
//!   let kinds = Kinds::builtin().with::<MyKind>();
//! ```

use crate::document::{DocParts, Results, RunDocument};
use crate::error::ScenarioError;
use s40_engine::{ChipProfile, Finished, Observer, SimError, Simulation, SinkLog};
use s40_mapping::{load_any, FileKind, InputFile, LoadedRun, ProgramSource};
use s40_reports::run_summary::{self, Summary, TableRole};
use s40_reports::FigureRow;
use std::path::Path;

/// Where a scenario's files come from.
#[derive(Clone, Copy)]
pub struct Inputs<'a> {
    /// Programs, placements and profiles, relative to the scenario file.
    pub files: &'a dyn ProgramSource,
    /// The scenario's folder, for images.
    pub base: &'a Path,
    /// A folder that replaces the scenario's image folder (`--data`).
    pub data: Option<&'a Path>,
    /// Values to set in the placement by key path before it is loaded
    /// (`roles.pe3.core`), as a sweep's axes give them.
    pub placement_keys: &'a [(String, serde_json::Value)],
}

impl<'a> Inputs<'a> {
    /// Files relative to `base`, no image folder, no placement keys.
    pub fn new(files: &'a dyn ProgramSource, base: &'a Path) -> Inputs<'a> {
        Inputs { files, base, data: None, placement_keys: &[] }
    }
}

impl std::fmt::Debug for Inputs<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Inputs {{ base: {:?}, data: {:?} }}", self.base, self.data)
    }
}

/// A kind of run: how to load it, the chip it runs on, what it measures.
pub trait Scenario: std::fmt::Debug {
    /// The `kind` scenario files of this kind give.
    fn kind() -> &'static str
    where
        Self: Sized;

    /// Load scenario `input` (a scenario file of this kind, parsed).
    fn load(input: &InputFile, inputs: Inputs<'_>) -> Result<Self, ScenarioError>
    where
        Self: Sized;

    /// What titles call it.
    fn title(&self) -> String;

    /// The chip: its builder, roles, relays and links.
    fn chip(&self) -> &LoadedRun;

    /// The chip, to change its profile or step limit before it is built.
    fn chip_mut(&mut self) -> &mut LoadedRun;

    /// The rows of the frame a run streams (a stereo depth stream's; on a
    /// board, the first chip's band), for `--trace-rows`; `None` for a run
    /// without frame rows.
    fn frame_rows(&self) -> Option<usize> {
        None
    }

    /// Keep figures that cost a run of their own (a split frame's one-chip
    /// baseline) in `dir`, by what they are made of.
    fn set_cache_dir(&mut self, _dir: std::path::PathBuf) {}

    /// Called just before `sim` runs: work of the scenario's own that the
    /// run does not feed (a split frame's one-chip baseline) may start here,
    /// on another thread, for [`Scenario::measure`] to collect.
    fn start(&self, _sim: &Simulation) {}

    /// The figures of a run that ended with `result` on `sim`.
    fn measure(&self, file: &str, sim: &Simulation, result: Result<Finished, SimError>) -> Measured;
}

/// What a run measured, ready to print and to write.
#[derive(Debug)]
pub struct Measured {
    /// The chip's counters (a board's, all chips together).
    pub report: s40_engine::ChipReport,
    /// Each chip's counters, cores numbered on their chip (one report, the
    /// same as `report`, for a lone chip).
    pub chips: Vec<s40_engine::ChipReport>,
    /// How the run stopped early, if it did.
    pub stop: Option<SimError>,
    /// Why the output is wrong, if it is (against the reference).
    pub mismatch: Option<String>,
    /// The figures beside the paper's (summary.md's table).
    pub figures: Vec<FigureRow>,
    /// What the run prints.
    pub summary: Summary,
    /// The run document: what `--json` prints and `summary.json` holds.
    pub doc: RunDocument,
    /// The words the run produced, for checksums (sink words, a depth map).
    pub output: Vec<u32>,
    /// Extra report files, by name (a depth map, an obstacle chart).
    pub files: Vec<(String, Vec<u8>)>,
    /// Stereo: each depth word's time out and its latency from camera to
    /// depth map, ps ([`crate::document::Latency::pixels`]).
    pub pixel_latency: Vec<(u64, u64)>,
    /// Stereo: each frame row (of the first chip's band on a board), the
    /// time its first camera word went in and its last depth word came out, ps.
    pub row_times: Vec<(u64, u64)>,
}

/// The numbers every run gives, for tables: units in the names. A run is
/// a frame for stereo; of a board whose parts take whole frames, steps,
/// rate and energy are a frame's share of the run.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    /// Steps of a run (a frame, for stereo).
    pub steps: u64,
    /// Runs a second at the chip's speed (frames per second).
    pub fps: f64,
    /// Average power, mW.
    pub mw: f64,
    /// Average power, % of the profile's maximum.
    pub pct_of_max: f64,
    /// Energy of a run (a frame), mJ.
    pub mj_per_frame: f64,
    /// Words moved in a run (a frame).
    pub words_moved: u64,
    /// Relay cores the mapper placed.
    pub relays: usize,
    /// The relays' share of the chip's energy, %.
    pub relay_tax_pct: f64,
}

impl Metrics {
    /// The numbers of a run, from its document.
    pub fn of(doc: &RunDocument) -> Metrics {
        let c = &doc.chip;
        let frames = doc.results.frames.unwrap_or(1).max(1);
        Metrics {
            steps: (c.steps + frames / 2) / frames,
            fps: if c.seconds > 0.0 { frames as f64 / c.seconds } else { 0.0 },
            mw: c.power_mw,
            pct_of_max: c.power_pct_of_max,
            mj_per_frame: c.energy_j * 1e3 / frames as f64,
            words_moved: (c.words_moved + frames / 2) / frames,
            relays: c.relays,
            relay_tax_pct: c.relay_tax_pct,
        }
    }
}

type Loader = fn(&InputFile, Inputs<'_>) -> Result<Box<dyn Scenario>, ScenarioError>;

/// The scenario kinds a loader knows, by `kind`.
#[derive(Clone, Debug)]
pub struct Kinds(Vec<(&'static str, Loader)>);

impl Kinds {
    /// No kinds: only placements and run files load.
    pub fn none() -> Kinds {
        Kinds(vec![])
    }

    /// The built-in kinds, each registered by its own module: `stereo` and
    /// `oa` ([`crate::stereo::register`]).
    pub fn builtin() -> Kinds {
        crate::stereo::register(Kinds::none())
    }

    /// Add kind `S`.
    pub fn with<S: Scenario + 'static>(self) -> Kinds {
        self.with_name::<S>(S::kind())
    }

    /// Add kind `S` under another name (a kind whose files differ only in their parameters).
    pub fn with_name<S: Scenario + 'static>(mut self, name: &'static str) -> Kinds {
        self.0.push((name, |input, inputs| Ok(Box::new(S::load(input, inputs)?))));
        self
    }

    /// The kind names, for messages.
    pub fn names(&self) -> Vec<&'static str> {
        self.0.iter().map(|(n, _)| *n).collect()
    }

    fn find(&self, name: &str) -> Option<Loader> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, l)| *l)
    }
}

/// A loaded run of any kind, and the file it came from.
#[derive(Debug)]
pub struct Experiment {
    /// The file, as errors and titles name it.
    pub file: String,
    /// What runs.
    pub scenario: Box<dyn Scenario>,
}

impl Experiment {
    /// Load `input`: a scenario of one of `kinds`, a placement or a run file.
    pub fn load(input: &InputFile, inputs: Inputs<'_>, kinds: &Kinds) -> Result<Experiment, ScenarioError> {
        let file = input.name.as_str();
        let scenario: Box<dyn Scenario> = match input.kind() {
            FileKind::Scenario => {
                let kind = input.get("kind").cloned().unwrap_or_default();
                let loader = kind.as_str().and_then(|k| kinds.find(k)).ok_or_else(|| {
                    let known: Vec<String> = kinds.names().iter().map(|n| format!("\"{n}\"")).collect();
                    ScenarioError::Key(s40_engine::json::KeyError::new(file, "kind", format!("{kind} is not a scenario kind ({} are)", known.join(", "))))
                })?;
                loader(input, inputs)?
            }
            FileKind::Placement | FileKind::Run => Box::new(PlainRun::load(input, inputs)?),
        };
        Ok(Experiment { file: file.to_string(), scenario })
    }

    /// Run on another profile of the same grid.
    pub fn set_profile(&mut self, profile: ChipProfile) -> Result<(), ScenarioError> {
        let chip = self.scenario.chip_mut();
        let b = chip.builder.clone().with_profile(profile).map_err(|error| s40_mapping::MapError::Build { file: chip.file.clone(), error })?;
        chip.builder = b;
        Ok(())
    }

    /// Stop a run past `steps` steps.
    pub fn set_step_limit(&mut self, steps: u64) {
        let chip = self.scenario.chip_mut();
        chip.builder = chip.builder.clone().step_limit(steps);
    }

    /// What every core does at a carry-hazard add (the profile's `hazards`).
    pub fn set_hazards(&mut self, check: s40_engine::HazardCheck) -> Result<(), ScenarioError> {
        let mut profile = self.scenario.chip().builder.profile().clone();
        profile.hazards = check;
        self.set_profile(profile)
    }

    /// Run on `engine`.
    pub fn set_engine(&mut self, engine: s40_engine::Engine) {
        let chip = self.scenario.chip_mut();
        chip.builder = chip.builder.clone().engine(engine);
    }

    /// Let the direct engine run a board on up to `threads` threads
    /// ([`s40_engine::ChipBuilder::threads`]), the chips a link joins on
    /// one thread ([`s40_mapping::LoadedRun::chips_joined`]): a chain over
    /// SerDes whose every word crossed threads would run slower than on one.
    /// The result is the one-thread result.
    pub fn set_threads(&mut self, threads: usize) {
        let chip = self.scenario.chip_mut();
        chip.builder = chip.builder.clone().threads(threads).thread_atoms(chip.chips_joined());
    }

    /// Keep figures that cost a run of their own in `dir` ([`Scenario::set_cache_dir`]).
    pub fn set_cache_dir(&mut self, dir: std::path::PathBuf) {
        self.scenario.set_cache_dir(dir);
    }

    /// Build the chip; a refusal names the file. Nothing has run.
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        Ok(self.scenario.chip().build()?)
    }

    /// Run `sim` (from [`Experiment::build`]) to its end with `obs` watching, and measure it.
    pub fn run_on<O: Observer>(&self, mut sim: Simulation, obs: &mut O) -> Measured {
        self.run_in(&mut sim, obs)
    }

    /// [`Experiment::run_on`], leaving `sim` to look at afterwards (its
    /// state where it stopped, a traffic log).
    pub fn run_in<O: Observer>(&self, sim: &mut Simulation, obs: &mut O) -> Measured {
        self.scenario.start(sim);
        let result = sim.run(obs);
        noted(self.scenario.measure(&self.file, sim, result))
    }

    /// Run `sim` with its happens-before graph recorded
    /// ([`Simulation::record_graph`]), measured; the graph, once it ran.
    pub fn run_recorded<O: Observer>(&self, mut sim: Simulation, obs: &mut O) -> (Measured, Option<s40_engine::Graph>) {
        sim.record_graph();
        self.scenario.start(&sim);
        let result = sim.run(obs);
        let m = noted(self.scenario.measure(&self.file, &sim, result));
        (m, sim.take_graph())
    }

    /// Build and run with no observer.
    pub fn run(&self) -> Result<Measured, ScenarioError> {
        Ok(self.run_on(self.build()?, &mut s40_engine::NoObserver))
    }
}

/// `m` with a summary line for the carry-hazard adds its cores ran, when
/// any did (the profile's `hazards` is `warn`).
fn noted(mut m: Measured) -> Measured {
    let cores: Vec<&s40_engine::CoreReport> = m.report.cores.iter().filter(|c| c.hazards > 0).collect();
    if let Some(first) = cores.first() {
        let total: u64 = cores.iter().map(|c| c.hazards).sum();
        let role = first.role.as_deref().unwrap_or("(no program)");
        let at = first.first_hazard.as_deref().unwrap_or("?");
        m.summary.lines.push((
            "hazards".into(),
            format!(
                "{} `+`/`+*` ran right after an opcode that changed S, T or P9 (the F18A carry timing hazard: a chip may add wrong) on {} cores; the first on core {} `{role}` at {at}; --hazards trap stops there",
                s40_reports::group(total),
                cores.len(),
                first.id
            ),
        ));
    }
    m
}

/// Scenario `input` with its placement replaced by `placement`, named by
/// its absolute path so it reads from anywhere. Refused for a file that is
/// not a scenario.
pub fn on_placement(input: &mut InputFile, placement: &Path) -> Result<(), ScenarioError> {
    if input.kind() != FileKind::Scenario {
        return Err(ScenarioError::Key(s40_engine::json::KeyError::new(&input.name, "placement", "a placement replaces a scenario's, but this is not a scenario")));
    }
    input.set("placement", std::path::absolute(placement).unwrap_or_else(|_| placement.to_path_buf()).display().to_string().into());
    Ok(())
}

/// The cores of `chip` as the core table lists them.
pub fn table_roles(chip: &LoadedRun) -> Vec<TableRole> {
    chip.roles
        .iter()
        .map(|r| TableRole {
            core: r.core.0,
            role: r.role.clone(),
            program: r.program.clone(),
            words: r.words,
            relay: chip.relays.iter().any(|x| x.core == r.core),
        })
        .collect()
}

/// "finished", or "stopped: " and what stopped it.
pub fn status(stop: Option<&SimError>) -> String {
    match stop {
        None => "finished".to_string(),
        Some(SimError::Deadlock(_)) => "stopped: deadlock".to_string(),
        Some(SimError::StepLimit { .. }) => "stopped: step limit".to_string(),
        Some(SimError::Interrupted { .. }) => "stopped: interrupted (partial)".to_string(),
        Some(e) => format!("stopped: {}", e.to_string().lines().next().unwrap_or("error")),
    }
}

/// A run file or placement run as it is: its figures are the chip's
/// counters and what its sinks got.
#[derive(Debug)]
pub struct PlainRun {
    /// The chip.
    pub chip: LoadedRun,
}

impl Scenario for PlainRun {
    fn kind() -> &'static str {
        "run"
    }

    fn load(input: &InputFile, inputs: Inputs<'_>) -> Result<PlainRun, ScenarioError> {
        let file = input.name.as_str();
        if inputs.placement_keys.is_empty() {
            return Ok(PlainRun { chip: load_any(input, inputs.files)? });
        }
        if input.kind() != FileKind::Placement {
            let key = &inputs.placement_keys[0].0;
            return Err(ScenarioError::Key(s40_engine::json::KeyError::new(file, key.as_str(), "a run file has no placement to set this in")));
        }
        let mut p: s40_mapping::Placement = input.typed()?;
        for (key, value) in inputs.placement_keys {
            p.set_key(file, key, value.clone())?;
        }
        Ok(PlainRun { chip: p.load(file, inputs.files)? })
    }

    fn title(&self) -> String {
        self.chip.file.clone()
    }

    fn chip(&self) -> &LoadedRun {
        &self.chip
    }

    fn chip_mut(&mut self) -> &mut LoadedRun {
        &mut self.chip
    }

    fn measure(&self, file: &str, sim: &Simulation, result: Result<Finished, SimError>) -> Measured {
        let report = sim.report();
        let chips = sim.chip_reports();
        let sinks: Vec<SinkLog> = sim.sinks();
        let (stop, undelivered) = match result {
            Ok(f) => (None, f.undelivered),
            Err(e) => (Some(e), vec![]),
        };
        let status = status(stop.as_ref());
        let mut summary = Summary::default();
        run_summary::run_lines(&mut summary, file, &status, &report);
        summary.blocks.push(run_summary::core_table(&report, &table_roles(&self.chip), &sinks, &undelivered));
        let doc = RunDocument::new(DocParts {
            file,
            title: file,
            kind: "run",
            chip: &self.chip,
            report: &report,
            stop: stop.as_ref(),
            mismatch: None,
            figures: &[],
            results: Results::default(),
            sinks: &sinks,
            chips: &chips,
        });
        let output = sinks.iter().flat_map(|s| s.words.iter().map(|(_, w)| w.get())).collect();
        Measured { report, chips, stop, mismatch: None, figures: vec![], summary, doc, output, files: vec![], pixel_latency: vec![], row_times: vec![] }
    }
}
