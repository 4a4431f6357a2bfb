//! One way through for every kind of run: load → build → run → measure →
//! report. `s40 run`, `s40 check`, `s40 regress` and the frame benchmark all
//! go through [`Experiment`]; what differs between kinds of run lives behind
//! the [`Scenario`] trait.
//!
//! ```text
//!   file ─load─► Experiment { Scenario } ─build─► Simulation ─run(observers)─► Result<Finished, SimError>
//!                   │ chip(): LoadedRun (builder, roles, relays, links)              │
//!                   │ chip_mut(): profile, step limit                                 ▼
//!                   └──────────────────────────── measure(sim, result) ─► Measured { figures, Summary, output, files }
//! ```
//!
//! Files are resolved against the file that names them: a scenario's
//! placement against the scenario, the placement's programs against the
//! placement ([`s40_mapping::Relative`]).
//!
//! A scenario file names its kind (`"kind": "stereo"`); run files and
//! placements have none and are [`PlainRun`]s. A new kind is a type that
//! implements [`Scenario`], registered in a [`Kinds`] table:
//!
//! ```text
//!   impl Scenario for MyKind { fn kind() -> &'static str { "my-kind" } fn load(..) .. fn measure(..) .. }
//!   let kinds = Kinds::builtin().with::<MyKind>();
//! ```

use crate::error::ScenarioError;
use crate::stereo::{self, StereoScenario};
use crate::Gray;
use s40_engine::{ChipProfile, Finished, Observer, SimError, Simulation, SinkLog};
use s40_mapping::{file_kind, load_any, FileKind, LoadedRun, ProgramSource};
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

    /// Load scenario `file` (text `text`).
    fn load(file: &str, text: &str, inputs: Inputs<'_>) -> Result<Self, ScenarioError>
    where
        Self: Sized;

    /// What titles call it.
    fn title(&self) -> String;

    /// The chip: its builder, roles, relays and links.
    fn chip(&self) -> &LoadedRun;

    /// The chip, to change its profile or step limit before it is built.
    fn chip_mut(&mut self) -> &mut LoadedRun;

    /// The figures of a run that ended with `result` on `sim`.
    fn measure(&self, file: &str, sim: &Simulation, result: Result<Finished, SimError>) -> Measured;
}

/// What a run measured, ready to print and to write.
#[derive(Debug)]
pub struct Measured {
    /// The chip's counters.
    pub report: s40_engine::ChipReport,
    /// How the run stopped early, if it did.
    pub stop: Option<SimError>,
    /// Why the output is wrong, if it is (against the reference).
    pub mismatch: Option<String>,
    /// The figures beside the paper's (summary.md's table).
    pub figures: Vec<FigureRow>,
    /// What the run prints.
    pub summary: Summary,
    /// What `--json` prints.
    pub json: serde_json::Value,
    /// The words the run produced, for checksums (sink words, a depth map).
    pub output: Vec<u32>,
    /// Extra report files, by name (a depth map, an obstacle chart).
    pub files: Vec<(String, Vec<u8>)>,
}

type Loader = fn(&str, &str, Inputs<'_>) -> Result<Box<dyn Scenario>, ScenarioError>;

/// The scenario kinds a loader knows, by `kind`.
#[derive(Clone, Debug)]
pub struct Kinds(Vec<(&'static str, Loader)>);

impl Kinds {
    /// The built-in kinds: `stereo` and `oa`.
    pub fn builtin() -> Kinds {
        Kinds(vec![]).with::<StereoScenario>().with_name::<StereoScenario>("oa")
    }

    /// Add kind `S`.
    pub fn with<S: Scenario + 'static>(self) -> Kinds {
        self.with_name::<S>(S::kind())
    }

    fn with_name<S: Scenario + 'static>(mut self, name: &'static str) -> Kinds {
        self.0.push((name, |file, text, inputs| Ok(Box::new(S::load(file, text, inputs)?))));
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
    /// Load `file` (text `text`): a scenario of one of `kinds`, a placement
    /// or a run file.
    pub fn load(file: &str, text: &str, inputs: Inputs<'_>, kinds: &Kinds) -> Result<Experiment, ScenarioError> {
        let scenario: Box<dyn Scenario> = match file_kind(file, text)? {
            FileKind::Scenario => {
                let kind = s40_engine::json::object(file, text)?.get("kind").cloned().unwrap_or_default();
                let loader = kind.as_str().and_then(|k| kinds.find(k)).ok_or_else(|| {
                    let known: Vec<String> = kinds.names().iter().map(|n| format!("\"{n}\"")).collect();
                    ScenarioError::Key(s40_engine::json::KeyError::new(file, "kind", format!("{kind} is not a scenario kind ({} are)", known.join(", "))))
                })?;
                loader(file, text, inputs)?
            }
            FileKind::Placement | FileKind::Run => Box::new(PlainRun { chip: load_any(file, text, inputs.files)? }),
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

    /// Build the chip; a refusal names the file. Nothing has run.
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        Ok(self.scenario.chip().build()?)
    }

    /// Run `sim` (from [`Experiment::build`]) to its end with `obs` watching, and measure it.
    pub fn run_on<O: Observer>(&self, mut sim: Simulation, obs: &mut O) -> Measured {
        let result = sim.run(obs);
        self.scenario.measure(&self.file, &sim, result)
    }

    /// Build and run with no observer.
    pub fn run(&self) -> Result<Measured, ScenarioError> {
        Ok(self.run_on(self.build()?, &mut s40_engine::NoObserver))
    }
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

    fn load(file: &str, text: &str, inputs: Inputs<'_>) -> Result<PlainRun, ScenarioError> {
        Ok(PlainRun { chip: load_any(file, text, inputs.files)? })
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
        let sinks: Vec<SinkLog> = sim.sinks();
        let (stop, undelivered) = match result {
            Ok(f) => (None, f.undelivered),
            Err(e) => (Some(e), vec![]),
        };
        let status = status(stop.as_ref());
        let mut summary = Summary::default();
        run_summary::run_lines(&mut summary, file, &status, &report);
        summary.blocks.push(run_summary::core_table(&report, &table_roles(&self.chip), &sinks, &undelivered));
        let json = run_summary::run_json(file, &status, &report, &sinks);
        let output = sinks.iter().flat_map(|s| s.words.iter().map(|(_, w)| w.get())).collect();
        Measured { report, stop, mismatch: None, figures: vec![], summary, json, output, files: vec![] }
    }
}

impl Scenario for StereoScenario {
    fn kind() -> &'static str {
        "stereo"
    }

    fn load(file: &str, text: &str, inputs: Inputs<'_>) -> Result<StereoScenario, ScenarioError> {
        stereo::load(file, text, inputs.base, inputs.data, inputs.files)
    }

    fn title(&self) -> String {
        self.name.clone()
    }

    fn chip(&self) -> &LoadedRun {
        &self.run
    }

    fn chip_mut(&mut self) -> &mut LoadedRun {
        &mut self.run
    }

    fn measure(&self, file: &str, sim: &Simulation, result: Result<Finished, SimError>) -> Measured {
        let r = self.result_of(sim, result);
        let (w, h) = (self.left.width, self.left.height);
        let json = serde_json::json!({
            "scenario": file, "name": self.name, "figures": r.figures(w, h), "paper": self.paper,
            "bit-exact": r.mismatches == 0 && r.outputs == w * h, "report": r.report,
        });
        let mut files = vec![];
        let output = match &r.oa_values {
            Some(v) => {
                if !v.is_empty() {
                    let tiles = (v.len() == 49).then(|| &v[..48]);
                    let totals: Vec<u32> = match tiles {
                        Some(t) => (0..12).map(|k| (0..4).map(|b| t[12 * b + k]).sum()).collect(),
                        None => vec![0; 12],
                    };
                    let winner = *v.last().unwrap_or(&0) as usize;
                    if let Ok((png, svg)) = s40_reports::plots::obstacles(&self.name, tiles, &totals, winner) {
                        files.push(("obstacles.png".to_string(), png));
                        files.push(("obstacles.svg".to_string(), svg.into_bytes()));
                    }
                }
                v.clone()
            }
            None => {
                let scaled = Gray { pixels: r.depth.pixels.iter().map(|d| d.saturating_mul(16)).collect(), ..r.depth.clone() };
                files.push(("depth.pgm".to_string(), scaled.pgm()));
                files.push(("depth.png".to_string(), scaled.png()));
                r.depth.pixels.iter().map(|&p| p as u32).collect()
            }
        };
        let mismatch = (r.stop.is_none() && r.mismatches > 0).then(|| match self.oa {
            Some(_) => format!("the obstacle-avoidance values differ from the reference in {} words", r.mismatches),
            None => format!("the depth map differs from the reference in {} words", r.mismatches),
        });
        Measured {
            figures: stereo::figure_rows(self, &r),
            summary: stereo::summary(file, self, &r),
            json,
            output,
            files,
            mismatch,
            report: r.report,
            stop: r.stop,
        }
    }
}
