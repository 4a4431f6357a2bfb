//! Scenarios: what s40 runs, with their inputs and the figures they report.
//!
//! | module | owns |
//! | --- | --- |
//! | [`gray`] | [`Gray`] images: PGM/PNG in and out (the `image` crate) |
//! | [`synthetic`] | stereo pairs made in code, with their true disparity |
//! | [`reference`](mod@reference) | the chip's stereo computation in plain Rust, bit for bit |
//! | [`analysis`] | why a run takes its time: the critical path by kind, role, core and link, slack, exact what-if estimates, each role's sensitivity |
//! | [`document`] | [`RunDocument`]: the run document's types, and its JSON Schema |
//! | [`experiment`] | [`Experiment`]: every kind of run, load → build → run → measure; the [`Scenario`] trait |
//! | [`stereo`] | the stereo kinds (`stereo`, `oa`), a module each for loading, configuring a placement, splits over a board, running, figures, summary, measuring |
//! | [`report`] | report runs: a run with its report folder (the trace window replayed on the reference engine), one call |
//! | [`place`] | placement search, measured: probe, anneal, the best candidates run in full |
//! | [`sweep`] | sweeps: runs over axes, rows, tables and plots, shards |
//! | [`error`] | [`ScenarioError`] |
//!
//! ```text
//!   file ─InputFile::parse (once)─► Experiment::load ─► kind ─► StereoScenario (stereo, oa) | your Scenario
//!   placement.json / run.json ─────────────────────────────────► PlainRun
//!        │ stereo: images (synthetic or files) ─► camera words; Placement typed:
//!        │   ring lengths, PE cost, constants, device rates set by role kind
//!        ▼
//!   Experiment::build ─► Simulation ─run(observers)─► Scenario::measure ─► Measured { RunDocument, Summary, files }
//!        depth sink ─► depth map ══ reference::depth (bit-exact)       │ figures beside the paper's
//!                                                                       ▼ report::run_with_report: the report folder
//! ```
//!
//! The layers, each using only those below it: `sim/` (isa → asm → core →
//! engine: the machine), `mapping/` (files to a chip), `reports/` (what
//! people read, from the engine's counters and events), `scenarios/` (this
//! crate: kinds of run, the run document, report runs, sweeps, placement
//! search), and the `s40` binary at the top (`src/`: arguments, calls,
//! printing, exit codes).
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod analysis;
pub mod document;
pub mod error;
pub mod experiment;
pub mod gray;
pub mod place;
pub mod reference;
pub mod report;
pub mod stereo;
pub mod sweep;
pub mod synthetic;

pub use document::RunDocument;
pub use error::ScenarioError;
pub use experiment::{Experiment, Inputs, Kinds, Measured, Metrics, PlainRun, Scenario};
pub use gray::Gray;
