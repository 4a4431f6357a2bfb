//! The stereo scenario: the placement with its constants set for the image
//! and the cost, the cameras streaming the pair, the depth map from the sink,
//! the reference beside it, and the figures of the paper's Tables 1 and 2.
//!
//! ```json
//! { "version": 1, "kind": "stereo", "name": "SAD, synthetic 384x288",
//!   "placement": "placement.json", "cost": "sad",
//!   "input": { "synthetic": { "width": 384, "height": 288 } },
//!   "paper": { "steps": 24988679, "fps": 25, "mw": 75 } }
//! ```
//!
//! `input` is `synthetic` (made in code, see [`crate::synthetic`]) or `files`
//! (`dir`, `left`, `right`, optional `ground-truth` (scaled by `scale`),
//! `mask` and `reference`; `dir` is relative to the scenario and can be
//! replaced on the command line). `camera-fps`, when given, limits each camera
//! to W·H·8 bits × fps; without it the cameras keep up with the chip.
//!
//! The placement's ring segments (roles of kind `ring`, found by walking each
//! `camera-in` role's `head` … `tail` chain) get `len`/`rounds` that split the
//! image width over the segments, and the PEs (kind `pe`) get `sq` for the
//! cost. The placement's program paths are relative to the placement file.
//!
//! # Boards
//!
//! A placement on a board (its `board` key) may continue the PE chain over
//! SerDes onto more chips: the frame then has as many disparities as the
//! placement has roles of kind `pe` (`disparities`, when given, must agree).
//! A scenario that names a `board` and a `split` copies its placement onto
//! the board, a part of the work to each copy (a part of the frame, with the
//! overlap its window and disparity range need, or a whole frame;
//! [`parts`]): a one-chip placement takes a chip a
//! part, one on a board of its own as many chips as that board has (the
//! scenario's board must have a multiple of them, joined the same way):
//!
//! * `"split": "stripes"`: horizontal stripes of one frame; each stripe
//!   reads 2 rows more above and below than it gives (the 3x3 window's row
//!   above, and the row-end wrap of the stream), so the stitched depth map
//!   is the whole frame's, pixel for pixel;
//! * `"split": "bands"`: column bands, for frames wider than a chip's row
//!   ring; a band reads D columns more on its left (the disparity range and
//!   the window) and one more on its right. Every band is bit-exact against
//!   the reference of its own view; the stitched map equals the whole
//!   frame's reference except where the whole-frame chip's window wraps
//!   into the neighbouring row (columns x < D and x = W−1), which no band
//!   reproduces, and which are border pixels anyway;
//! * `"split": "frames"`: whole frames, a part each (frame-parallel): the
//!   parts take turns at a stream's frames, so the board gives as many
//!   frames as it has parts in the time one part takes one. Each part is
//!   given the scenario's pair (a scenario names one), and each is bit-exact
//!   against the whole frame's reference. The figures are a frame's: the
//!   steps, time and energy of the run over its frames, the fps its frames
//!   over its time, and a frame's latency beside them (the time of the run:
//!   a frame is as late as on one part). `camera-fps` is the stream's rate:
//!   each part's cameras deliver every n-th frame, at that rate over n.
//!
//! | module | owns |
//! | --- | --- |
//! | `load` | the scenario file: its schema and checks, the images, the placement configured (one chip, or split over a board) |
//! | `configure` | a placement set for a frame: ring segments' lengths and rounds, the PEs' cost, camera and UART rates |
//! | `split` | work split over a board's chips: a frame's stripes or bands, or whole frames; each part's view and output, the parts' copies merged |
//! | `run` | a frame run: the depth map from the sink against the reference, a split frame stitched |
//! | `baseline` | a split frame's one-chip baseline: run beside the board, its steps cached by inputs |
//! | `figures` | the paper's columns, accuracy against ground truth, the interior against the shared map, steering |
//! | `summary` | what a stereo or obstacle-avoidance run prints |
//! | `measure` | the kinds `stereo` and `oa` as a [`Scenario`](crate::Scenario): results, pictures, the run document; [`register`] |

mod baseline;
mod configure;
mod figures;
mod load;
mod measure;
mod run;
mod split;
mod summary;

pub use figures::{accuracy, accuracy_decidable, figure_rows, interior_vs_reference, pixel_checks, seeming_reference_scale, steering, Figures, Rate, Steering};
pub use load::{load, load_inputs};
pub use measure::register;
pub use run::cost_steps;
pub use split::{parts, Part, Rect, SplitKind};
pub use summary::summary;

use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::Cost;
use s40_engine::{ChipReport, SimError};
use s40_mapping::LoadedRun;
use serde::Deserialize;

/// The slowest camera a scenario may have, frames a second: a frame must
/// arrive within the 2^48 ps (281 s) a run can simulate.
pub(super) const SLOWEST_CAMERA_FPS: f64 = 1.0 / 281.0;

/// Words a ring segment's buffer can hold (64 minus its 9 words of code).
pub const RING_WORDS: usize = 55;

/// Obstacle-avoidance parameters (scenario kind `oa`).
#[derive(Debug, Clone, Copy, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct OaParams {
    /// A pixel is white (near) when its disparity is at least this. Default 9.
    #[serde(default = "default_near")]
    pub near: u8,
    /// Send the 48 tile counts as well as the winner (paper section 7). Default false.
    #[serde(default)]
    pub tiles: bool,
    /// UART bit rate to the host (8N1: 10 bits a value). Default 115200.
    #[serde(default = "default_uart")]
    pub uart_bps: f64,
}

fn default_near() -> u8 {
    9
}

fn default_uart() -> f64 {
    115_200.0
}

impl Default for OaParams {
    fn default() -> Self {
        OaParams { near: default_near(), tiles: false, uart_bps: default_uart() }
    }
}

/// The scenario's images.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "kebab-case", rename_all_fields = "kebab-case", deny_unknown_fields)]
pub enum Input {
    /// Made in code.
    Synthetic {
        /// Width.
        width: usize,
        /// Height.
        height: usize,
        /// Scene: the default boxes, or a named scene ([`synthetic::named_scene`]:
        /// `clear`, `left`, `right`, `centre`, `bridge`, `near`, `deep`).
        #[serde(default)]
        scene: Option<String>,
    },
    /// Read from files.
    Files {
        /// Folder of the files, relative to the scenario.
        dir: String,
        /// Left view.
        left: String,
        /// Right view.
        right: String,
        /// Ground truth, scaled by `scale`, 0 = unknown.
        #[serde(default)]
        ground_truth: Option<String>,
        /// Scale of ground truth and reference (16 for Tsukuba).
        #[serde(default = "default_scale")]
        scale: u8,
        /// Evaluation mask (nonzero = evaluate).
        #[serde(default)]
        mask: Option<String>,
        /// A reference depth map to compare the interior with (scaled).
        #[serde(default)]
        reference: Option<String>,
        /// The reference map's scale, when not the ground truth's.
        #[serde(default)]
        reference_scale: Option<u8>,
    },
}

fn default_scale() -> u8 {
    16
}

/// The paper's figures for this configuration (any may be absent).
#[derive(Debug, Clone, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Paper {
    /// Steps per frame.
    pub steps: Option<u64>,
    /// Frames per second.
    pub fps: Option<f64>,
    /// Power, mW.
    pub mw: Option<f64>,
    /// Power, % of the maximum.
    pub pct: Option<f64>,
    /// Input data rate, Mbit/s.
    pub input_mbps: Option<f64>,
    /// Output data rate, Mbit/s.
    pub output_mbps: Option<f64>,
    /// Sustained performance, MOPs.
    pub mops: Option<f64>,
    /// GOPs per watt.
    pub gops_per_w: Option<f64>,
    /// Mega pixel-disparities per second.
    pub mpds: Option<f64>,
    /// Steps of one cost sequence (absolute or squared difference).
    pub cost_steps: Option<u64>,
    /// Hardware time per pixel, ns.
    pub ns_per_pixel: Option<f64>,
    /// Steering data rate to the host, bit/s (obstacle avoidance).
    pub steering_bps: Option<f64>,
    /// Speedup of a board over one chip (the paper's "very close to 4").
    pub speedup: Option<f64>,
}

/// A loaded stereo scenario, ready to run.
#[derive(Debug)]
pub struct StereoScenario {
    /// Name.
    pub name: String,
    /// The cost.
    pub cost: Cost,
    /// Left view.
    pub left: Gray,
    /// Right view.
    pub right: Gray,
    /// True disparity (unscaled) or ground truth (scaled), with its scale.
    pub truth: Option<(Gray, u8)>,
    /// Evaluation mask.
    pub mask: Option<Gray>,
    /// Shared reference depth map (scaled) and its scale.
    pub reference: Option<(Gray, u8)>,
    /// The chip.
    pub run: LoadedRun,
    /// The paper's figures.
    pub paper: Paper,
    /// Camera frame rate limit, if any.
    pub camera_fps: Option<f64>,
    /// Steps of one cost sequence, fewest and most (see [`cost_steps`]).
    pub cost_steps: Option<(u64, u64)>,
    /// Obstacle avoidance, for scenarios of kind `oa`.
    pub oa: Option<OaParams>,
    /// Disparities searched: the PE chain's length.
    pub disparities: usize,
    /// Work split over a board's chips: how, and each chip's part (empty
    /// for a frame on one placement).
    pub split: Option<SplitKind>,
    /// See `split`.
    pub parts: Vec<Part>,
    /// The board file, for summaries.
    pub board: Option<String>,
    /// A split frame whole on the placement as it is (one chip, or the
    /// placement's own board), when it fits: the speedup's baseline, run
    /// with each frame on the profile and engine the board ran.
    pub one_chip: Option<LoadedRun>,
    /// The baseline's run under way beside the board's ([`Scenario::start`]),
    /// and the flag that stops it when its figure is not wanted.
    pub(crate) baseline: std::sync::Mutex<Option<baseline::Baseline>>,
    /// Where the baseline's steps are cached (module `baseline`); `None`: not cached.
    pub cache_dir: Option<std::path::PathBuf>,
}

/// What one frame gave.
#[derive(Debug)]
pub struct StereoResult {
    /// The chip's counters.
    pub report: ChipReport,
    /// The depth map (disparities); of whole frames a part each, the first
    /// part's (every part is given the same pair and checked on its own).
    pub depth: Gray,
    /// Output stream words that differ from the reference.
    pub mismatches: usize,
    /// Words the sink got.
    pub outputs: usize,
    /// How the run ended (`None` = finished).
    pub stop: Option<SimError>,
    /// Obstacle avoidance: what the host got over the UART (48 tile counts
    /// and the winner, or the winner).
    pub oa_values: Option<Vec<u32>>,
    /// Words the reference expects (of every chip, for a split frame).
    pub expected: usize,
    /// Each chip's counters (one, the same as `report`, for a lone chip).
    pub chips: Vec<ChipReport>,
    /// A split frame's stitched depth map against the whole frame's
    /// reference: pixels that differ, how many of them are in the border
    /// columns where the whole-frame stream wraps (module docs, "Boards"),
    /// and pixels compared.
    pub whole_frame: Option<(usize, usize, usize)>,
    /// A split frame: the steps of the whole frame on one chip of the
    /// board, when it fits one (the speedup's baseline).
    pub one_chip_steps: Option<u64>,
    /// A split frame: when each chip's last depth word arrived, ps.
    pub part_done_ps: Vec<u64>,
    /// Frames the run gave: 1, or a part each when the parts take whole
    /// frames ([`SplitKind::Frames`]) and the run finished; the figures are
    /// per frame.
    pub frames: usize,
}

pub(super) fn invalid(file: &str, key: &str, message: String) -> ScenarioError {
    ScenarioError::Key(s40_engine::json::KeyError::new(file, key, message))
}
