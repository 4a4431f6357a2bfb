//! Scenarios: what s40 runs, with their inputs and the figures they report.
//!
//! | module | owns |
//! | --- | --- |
//! | [`gray`] | [`Gray`] images: PGM/PNG in and out (the `image` crate) |
//! | [`synthetic`] | stereo pairs made in code, with their true disparity |
//! | [`reference`](mod@reference) | the chip's stereo computation in plain Rust, bit for bit |
//! | [`document`] | [`RunDocument`]: the run document's types, and its JSON Schema |
//! | [`experiment`] | [`Experiment`]: every kind of run, load → build → run → measure; the [`Scenario`] trait |
//! | [`stereo`] | the stereo scenario: placement, cameras, run, depth map, figures |
//! | [`report`] | report runs: a run with its report folder (the trace window replayed on the reference engine), one call |
//! | [`place`] | placement search, measured: probe, anneal, the best candidates run in full |
//! | [`sweep`] | sweeps: runs over axes, rows, tables and plots, shards |
//! | [`error`] | [`ScenarioError`] |
//!
//! ```text
//!   scenario.json ─► Experiment::load ─► kind ─► StereoScenario (stereo, oa) | your Scenario
//!   placement.json / run.json ───────────────► PlainRun
//!        │ stereo: images (synthetic or files) ─► camera words; Placement typed:
//!        │   ring lengths, PE cost, constants, device rates set by role kind
//!        ▼
//!   Experiment::build ─► Simulation ─run(observers)─► Scenario::measure ─► Measured
//!        depth sink ─► depth map ══ reference::depth (bit-exact)       │ figures beside the paper's
//!                                                                       ▼ Summary (rendered by s40-reports)
//! ```
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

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
