//! Scenarios: what s40 runs, with their inputs and the figures they report.
//!
//! | module | owns |
//! | --- | --- |
//! | [`gray`] | [`Gray`] images: PGM/PNG in and out (the `image` crate) |
//! | [`synthetic`] | stereo pairs made in code, with their true disparity |
//! | [`reference`] | the chip's stereo computation in plain Rust, bit for bit |
//! | [`experiment`] | [`Experiment`]: every kind of run, load → build → run → measure; the [`Scenario`] trait |
//! | [`stereo`] | the stereo scenario: placement, cameras, run, depth map, figures |
//! | [`error`] | [`ScenarioError`] |
//!
//! ```text
//!   scenario.json ─► StereoScenario ─► images (synthetic or files) ─► camera words
//!                        │ placement.json (constants set for the image width and cost)
//!                        ▼
//!                  Simulation::run ─► depth sink ─► depth map ══ reference::depth (bit-exact)
//!                        └─► ChipReport ─► figures beside the paper's Tables 1 and 2
//! ```
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod error;
pub mod experiment;
pub mod gray;
pub mod reference;
pub mod stereo;
pub mod synthetic;

pub use error::ScenarioError;
pub use experiment::{Experiment, Inputs, Kinds, Measured, PlainRun, Scenario};
pub use gray::Gray;
