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
//! the board, a part of the frame to each copy, with the overlap its window
//! and disparity range need ([`parts`]): a one-chip placement takes a chip a
//! part, one on a board of its own as many chips as that board has (the
//! scenario's board must have a multiple of them, joined the same way):
//!
//! * `"split": "stripes"`: horizontal stripes, frame-parallel; each stripe
//!   reads 2 rows more above and below than it gives (the 3x3 window's row
//!   above, and the row-end wrap of the stream), so the stitched depth map
//!   is the whole frame's, pixel for pixel;
//! * `"split": "bands"`: column bands, for frames wider than a chip's row
//!   ring; a band reads D columns more on its left (the disparity range and
//!   the window) and one more on its right. Every band is bit-exact against
//!   the reference of its own view; the stitched map equals the whole
//!   frame's reference except where the whole-frame chip's window wraps
//!   into the neighbouring row (columns x < D and x = W−1), which no band
//!   reproduces, and which are border pixels anyway.

use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::{self, Cost};
use crate::synthetic;
use crate::experiment::{status, Inputs};
use s40_engine::{ChipReport, Finished, NoObserver, Observer, SimError, Simulation};
use s40_reports::run_summary::Summary;
use s40_mapping::{InputFile, LoadedRun, Placement, ProgramSource, Relative};
use s40_reports::{group, FigureRow};
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Words a ring segment's buffer can hold (64 minus its 9 words of code).
pub const RING_WORDS: usize = 55;

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct ScenarioFile {
    version: u32,
    kind: String,
    name: String,
    placement: String,
    cost: Cost,
    input: Input,
    #[serde(default)]
    camera_fps: Option<f64>,
    #[serde(default)]
    paper: Paper,
    #[serde(default)]
    oa: Option<OaParams>,
    #[serde(default)]
    board: Option<String>,
    #[serde(default)]
    split: Option<SplitKind>,
    #[serde(default)]
    disparities: Option<usize>,
}

/// How a board splits the frame over its chips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SplitKind {
    /// Horizontal stripes, a part each (frame-parallel).
    Stripes,
    /// Column bands, a part each (frames wider than a chip holds).
    Bands,
}

/// A rectangle of the frame: columns `x0..x1`, rows `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Rect {
    /// First column.
    pub x0: usize,
    /// Past the last column.
    pub x1: usize,
    /// First row.
    pub y0: usize,
    /// Past the last row.
    pub y1: usize,
}

impl Rect {
    fn width(&self) -> usize {
        self.x1 - self.x0
    }

    fn height(&self) -> usize {
        self.y1 - self.y0
    }
}

/// One part of a split frame: a chip, or a placement's own board of chips.
#[derive(Debug)]
pub struct Part {
    /// Its first chip's name, which prefixes its roles and devices.
    pub chip: String,
    /// The chips it takes (one, or as many as its placement's own board has).
    pub chips: Vec<String>,
    /// What the chip reads: its view of the frame.
    pub view: Rect,
    /// The depth pixels it gives the frame.
    pub out: Rect,
    /// The view's left and right images.
    pub left: Gray,
    /// See `left`.
    pub right: Gray,
    /// The part alone (on one chip, or its placement's own board): the same
    /// programs and view, for comparing a board's simulation with its
    /// parts' one by one.
    pub alone: LoadedRun,
}

/// The parts of a `width` x `height` frame split `kind` over `chips` chips
/// (module docs, "Boards") for `disparities` disparities; `Err` says why it
/// cannot be split so, `ring` being the most columns a chip's row ring holds.
pub fn parts(kind: SplitKind, (width, height): (usize, usize), chips: usize, disparities: usize, ring: usize) -> Result<Vec<Rect>, String> {
    let outs = outputs(kind, (width, height), chips, disparities);
    match kind {
        SplitKind::Stripes => {
            if height < 3 * chips {
                return Err(format!("{height} rows cannot be cut into {chips} stripes of at least 3 rows"));
            }
            Ok(outs.iter().map(|o| Rect { y0: o.y0.saturating_sub(2), y1: (o.y1 + 2).min(height), ..*o }).collect())
        }
        SplitKind::Bands => {
            let most = (chips * ring).saturating_sub((chips - 1) * (disparities + 1));
            if width > most {
                return Err(format!(
                    "{width} columns do not fit {chips} bands: a chip's row ring holds {ring}, with {} columns of overlap between bands the board holds at most {most}",
                    disparities + 1
                ));
            }
            if outs.iter().any(|o| o.x1 <= o.x0) {
                return Err(format!("{width} columns are too few for {chips} bands of {disparities} disparities: a band would give no column"));
            }
            let views: Vec<Rect> = outs
                .iter()
                .map(|o| Rect { x0: if o.x0 == 0 { 0 } else { o.x0 - disparities }, x1: if o.x1 == width { width } else { o.x1 + 1 }, ..*o })
                .collect();
            if views.iter().any(|v| v.width() > ring) {
                return Err(format!(
                    "{width} columns do not fit {chips} bands: a chip's row ring holds {ring}, with {} columns of overlap between bands the board holds at most {most}",
                    disparities + 1
                ));
            }
            if views.iter().any(|v| v.width() < disparities + 2) {
                return Err(format!("{width} columns cut into {chips} bands leave a band narrower than the {} columns {disparities} disparities need", disparities + 2));
            }
            Ok(views)
        }
    }
}

/// The depth pixels each chip gives the frame: stripes of equal height;
/// bands whose views (with their overlap) are of equal width, so that a
/// board holds the widest frame its row rings can.
fn outputs(kind: SplitKind, (width, height): (usize, usize), chips: usize, disparities: usize) -> Vec<Rect> {
    let share = |total: usize, k: usize| (k * total / chips, (k + 1) * total / chips);
    match kind {
        SplitKind::Stripes => (0..chips)
            .map(|k| {
                let (a, b) = share(height, k);
                Rect { x0: 0, x1: width, y0: a, y1: b }
            })
            .collect(),
        SplitKind::Bands => {
            // Band k's view starts D columns before its first output column
            // (band 0's at 0) and ends one past its last (the last band's at
            // W); views of equal width cover W + (chips - 1)(D + 1) columns.
            let total = width + (chips - 1) * (disparities + 1);
            let mut start = 0;
            let mut out = vec![];
            for k in 0..chips {
                let (a, b) = share(total, k);
                let view_start = if k == 0 { 0 } else { start - disparities.min(start) };
                let end = if k + 1 == chips { width } else { (view_start + (b - a)).saturating_sub(1).clamp(start, width) };
                out.push(Rect { x0: start, x1: end, y0: 0, y1: height });
                start = end;
            }
            out
        }
    }
}

fn crop(img: &Gray, r: Rect) -> Gray {
    let mut g = Gray::new(r.width(), r.height());
    for y in 0..r.height() {
        for x in 0..r.width() {
            g.pixels[y * r.width() + x] = img.at(r.x0 + x, r.y0 + y);
        }
    }
    g
}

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
    /// A frame split over a board's chips: how, and each chip's part
    /// (empty for a frame on one placement).
    pub split: Option<SplitKind>,
    /// See `split`.
    pub parts: Vec<Part>,
    /// The board file, for summaries.
    pub board: Option<String>,
    /// A split frame whole on the placement as it is (one chip, or the
    /// placement's own board), when it fits: the speedup's baseline, run
    /// with each frame on the profile and engine the board ran.
    pub one_chip: Option<LoadedRun>,
}

/// What one frame gave.
#[derive(Debug)]
pub struct StereoResult {
    /// The chip's counters.
    pub report: ChipReport,
    /// The depth map (disparities).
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
}

fn invalid(file: &str, key: &str, message: String) -> ScenarioError {
    ScenarioError::Key(s40_engine::json::KeyError::new(file, key, message))
}

/// Load scenario `file` (text `text`); images are read from disk relative to
/// `base` (or `data_dir` for file inputs), programs and the placement through
/// `files`.
pub fn load(file: &str, text: &str, base: &Path, data_dir: Option<&Path>, files: &dyn ProgramSource) -> Result<StereoScenario, ScenarioError> {
    load_inputs(&InputFile::parse(file, text.to_string())?, Inputs { files, base, data: data_dir, placement_keys: &[] })
}

/// [`load`] of a parsed scenario, with the placement's keys set from
/// `inputs` before it is configured.
pub fn load_inputs(input: &InputFile, inputs: Inputs<'_>) -> Result<StereoScenario, ScenarioError> {
    let Inputs { files, base, data: data_dir, placement_keys } = inputs;
    let file = input.name.as_str();
    // The kind first: the schema's complaints only make sense for a known one.
    match input.get("kind") {
        Some(Value::String(k)) if k == "stereo" || k == "oa" => {}
        Some(other) => return Err(invalid(file, "kind", format!("{other} is not a scenario kind (\"stereo\" and \"oa\" are)"))),
        None => return Err(invalid(file, "kind", "missing: a scenario says its kind (\"stereo\" or \"oa\")".into())),
    }
    let s: ScenarioFile = input.typed()?;
    if s.version != 1 {
        return Err(invalid(file, "version", format!("version {} is not supported (1 is)", s.version)));
    }
    let oa = match s.kind.as_str() {
        "oa" => Some(s.oa.unwrap_or_default()),
        _ => None,
    };
    if let Some(fps) = s.camera_fps {
        // A frame must arrive within the 2^48 ps (281 s) a run can simulate.
        if !(1.0 / 281.0..=1e6).contains(&fps) {
            return Err(invalid(file, "camera-fps", format!("{fps}: a camera rate is 1/281 (a frame within the 281 s a run can simulate) to 1,000,000 frames a second")));
        }
    }
    if let Input::Files { reference_scale: Some(0), .. } = &s.input {
        return Err(invalid(file, "input.files.reference-scale", "0: the reference map's scale is 1 or more (disparity x scale)".into()));
    }
    if let Input::Files { scale: 0, .. } = &s.input {
        return Err(invalid(file, "input.files.scale", "0: the ground truth's scale is 1 or more (disparity x scale)".into()));
    }
    let (left, right, truth, mask, reference) = match &s.input {
        Input::Synthetic { width, height, scene } => {
            if *width > 4096 || *height > 4096 {
                return Err(invalid(file, "input.synthetic", "at most 4096 x 4096".into()));
            }
            let scene = match scene.as_deref() {
                None => synthetic::default_scene(*width, *height),
                Some(name) => synthetic::named_scene(name, *width, *height).ok_or_else(|| {
                    invalid(file, "input.synthetic.scene", format!("unknown scene `{name}` (known: {})", synthetic::SCENES.join(", ")))
                })?,
            };
            (scene.left, scene.right, Some((scene.disparity, 1)), None, None)
        }
        Input::Files { dir, left, right, ground_truth, scale, mask, reference, reference_scale } => {
            let dir: PathBuf = data_dir.map(Path::to_path_buf).unwrap_or_else(|| if dir == "." { base.to_path_buf() } else { base.join(dir) });
            let read = |key: &str, name: &str| {
                Gray::read(&dir.join(name)).map_err(|e| match e {
                    ScenarioError::Image { path, message, .. } => ScenarioError::Image { path, message, at: Some((file.to_string(), format!("input.files.{key}"))) },
                    other => other,
                })
            };
            let l = read("left", left)?;
            let r = read("right", right)?;
            let gt = ground_truth.as_deref().map(|n| read("ground-truth", n)).transpose()?.map(|g| (g, *scale));
            let m = mask.as_deref().map(|n| read("mask", n)).transpose()?;
            let rf = reference.as_deref().map(|n| read("reference", n)).transpose()?.map(|g| (g, reference_scale.unwrap_or(*scale).max(1)));
            for (name, img) in [("ground-truth", gt.as_ref().map(|g| &g.0)), ("mask", m.as_ref()), ("reference", rf.as_ref().map(|g| &g.0))] {
                if let Some(img) = img {
                    if (img.width, img.height) != (l.width, l.height) {
                        return Err(invalid(file, &format!("input.files.{name}"), format!("{}x{} does not match the left view's {}x{}", img.width, img.height, l.width, l.height)));
                    }
                }
            }
            (l, r, gt, m, rf)
        }
    };
    if (left.width, left.height) != (right.width, right.height) {
        return Err(invalid(
            file,
            "input",
            format!("left is {}x{} but right is {}x{}: the views must be the same size", left.width, left.height, right.width, right.height),
        ));
    }
    let ptext = files.read(&s.placement).map_err(|e| invalid(file, "placement", format!("cannot read {}: {e}", s.placement)))?;
    let mut placement = Placement::parse(&s.placement, &ptext)?;
    for (key, value) in placement_keys {
        placement.set_key(&s.placement, key, value.clone())?;
    }
    let disparities = placement.roles_of_kind("pe").count();
    if disparities == 0 {
        return Err(invalid(&s.placement, "roles", "the stereo scenario needs a PE chain: roles of kind `pe`, one a disparity".into()));
    }
    if let Some(d) = s.disparities {
        if d != disparities {
            let on = placement.board_file().map(|b| format!(" on board {b}")).unwrap_or_default();
            return Err(invalid(
                file,
                "disparities",
                match d > disparities {
                    true => format!("{d} disparities: the placement's PE chain{on} has {disparities} PEs, one a disparity; a deeper search needs a longer chain, continued over SerDes onto more chips"),
                    false => format!("{d} disparities: the placement's PE chain{on} has {disparities} PEs, one a disparity; a shallower search needs a placement with {d} PEs"),
                },
            ));
        }
    }
    let min_width = disparities + 2;
    if left.width < min_width || left.height < 3 {
        return Err(invalid(
            file,
            "input",
            format!("{}x{} is too small: the 3x3 window and {disparities} disparities need at least {min_width}x3", left.width, left.height),
        ));
    }
    if oa.is_some() && (left.width < 373 || left.height % 4 != 0) {
        return Err(invalid(
            file,
            "input",
            format!("{}x{}: obstacle avoidance needs a width of at least 373 (12 stripes 31 apart) and a height that is a multiple of 4 (4 bands)", left.width, left.height),
        ));
    }
    // The placement's program paths are relative to the placement file.
    let placement_files = Relative::to(files, &s.placement);
    let (run, parts, one_chip) = match (&s.board, s.split) {
        (None, None) => {
            configure(&s.placement, &mut placement, s.cost, (&left, &right), s.camera_fps, oa)?;
            (placement.load(&s.placement, &placement_files)?, vec![], None)
        }
        (Some(_), None) => return Err(invalid(file, "split", "missing: a scenario that names a board says how to split the frame over it (\"stripes\" or \"bands\")".into())),
        (None, Some(_)) => return Err(invalid(file, "board", "missing: a split frame needs a board to split it over".into())),
        (Some(board), Some(kind)) => {
            if oa.is_some() {
                return Err(invalid(file, "split", "obstacle avoidance runs on one chip: its stripes and bands count the whole frame".into()));
            }
            let btext = files.read(board).map_err(|e| invalid(file, "board", format!("cannot read {board}: {e}")))?;
            let spec = s40_mapping::BoardSpec::parse(board, &btext, &Relative::to(files, board))?;
            let chips = spec.board.chips.clone();
            // A placement on a board of its own takes that many chips a part.
            let own_board = match placement.board_file() {
                Some(b) => {
                    let text = placement_files.read(b).map_err(|e| invalid(&s.placement, "board", format!("cannot read {b}: {e}")))?;
                    Some(s40_mapping::BoardSpec::parse(b, &text, &Relative::to(&placement_files, b))?)
                }
                None => None,
            };
            let own: Vec<String> = own_board.as_ref().map(|b| b.board.chips.clone()).unwrap_or_default();
            let per_part = own.len().max(1);
            if chips.len() % per_part != 0 {
                return Err(invalid(
                    file,
                    "board",
                    format!("{board} has {} chips, but each part of the split takes the {per_part} of {}: the board needs a multiple of {per_part}", chips.len(), s.placement),
                ));
            }
            let n = chips.len() / per_part;
            // Each part's chips must be joined as the placement's own board joins its.
            if let Some(ob) = &own_board {
                let big = &spec.board;
                for k in 0..n {
                    for (x, y) in ob.board.links() {
                        let at = |e: s40_engine::CoreId| big.global(k * per_part + ob.board.chip_of(e), ob.board.local(e));
                        let (bx, by) = (at(x), at(y));
                        if !big.links().any(|l| l == (bx, by) || l == (by, bx)) {
                            return Err(invalid(
                                file,
                                "board",
                                format!(
                                    "{board} does not join {} and {} by SerDes, as {} joins {} and {}: part {} of the split takes chips {}",
                                    big.name(bx),
                                    big.name(by),
                                    ob.file,
                                    ob.board.name(x),
                                    ob.board.name(y),
                                    k + 1,
                                    chips[k * per_part..(k + 1) * per_part].join(", ")
                                ),
                            ));
                        }
                    }
                }
            }
            let ring = ring_capacity(&placement);
            let outs = outputs(kind, (left.width, left.height), n, disparities);
            let views = parts(kind, (left.width, left.height), n, disparities, ring)
                .map_err(|m| invalid(file, "input", format!("{}x{} on {board} ({n} parts of {per_part} chip(s)): {m}", left.width, left.height)))?;
            let mut parts = vec![];
            let mut copies = vec![];
            for (k, (group, view)) in chips.chunks(per_part).zip(views).enumerate() {
                let (l, r) = (crop(&left, view), crop(&right, view));
                let mut p = placement.clone();
                configure(&s.placement, &mut p, s.cost, (&l, &r), s.camera_fps, None)?;
                let alone = p.load(&s.placement, &placement_files)?;
                let prefix = group[0].clone();
                copies.push(s40_mapping::BoardPart { prefix: prefix.clone(), chips: group.to_vec(), own: own.clone(), placement: p });
                parts.push(Part { chip: prefix, chips: group.to_vec(), view, out: outs[k], left: l, right: r, alone });
            }
            let board_rel = relative_to(base, board, &s.placement);
            let merged = Placement::on_board(&s.placement, &board_rel, copies)?;
            let one_chip = match left.width <= ring {
                true => {
                    let mut p = placement.clone();
                    configure(&s.placement, &mut p, s.cost, (&left, &right), s.camera_fps, None)?;
                    Some(p.load(&s.placement, &placement_files)?)
                }
                false => None,
            };
            (merged.load(&s.placement, &placement_files)?, parts, one_chip)
        }
    };
    let cost_steps = cost_steps(s.cost, files);
    Ok(StereoScenario {
        name: s.name,
        cost: s.cost,
        left,
        right,
        truth,
        mask,
        reference,
        run,
        paper: s.paper,
        camera_fps: s.camera_fps,
        cost_steps,
        oa,
        disparities,
        split: s.split,
        parts,
        board: s.board,
        one_chip,
    })
}

/// `path` (relative to the scenario's folder `base`) as a path relative to
/// the folder of `placement` (also relative to `base`, or absolute).
fn relative_to(base: &Path, path: &str, placement: &str) -> String {
    let target = base.join(path);
    let from = base.join(placement);
    let dir = from.parent().unwrap_or(base);
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    pathdiff::diff_paths(abs(&target), abs(dir)).unwrap_or_else(|| abs(&target)).display().to_string()
}

/// The segments of the row ring `cam` heads, in order: walked from its
/// `head` port along each segment's `out` port.
fn ring_of(p: &Placement, cam: &str) -> Vec<String> {
    let nroles = p.roles().count();
    let mut ring: Vec<String> = vec![];
    let mut at = p.peer(cam, "head");
    while let Some(seg) = at.filter(|s| *s != cam && ring.len() < nroles) {
        ring.push(seg.to_string());
        at = p.peer(seg, "out");
    }
    ring
}

/// The most columns the placement's row rings hold (the shorter ring's).
fn ring_capacity(p: &Placement) -> usize {
    p.roles_of_kind("camera-in").map(|cam| ring_of(p, cam).len() * RING_WORDS).min().unwrap_or(0)
}

/// Set ring lengths, the PE cost and the camera streams in the placement.
/// Roles are found by their `kind`: `camera-in` (two, each heading a row
/// ring of `ring` segments, walked from its `head` port along each
/// segment's `out` port, however those links are routed), `pe`, and for
/// obstacle avoidance `white`, `obavoid` and `min-stripe`.
fn configure(file: &str, p: &mut Placement, cost: Cost, (left, right): (&Gray, &Gray), fps: Option<f64>, oa: Option<OaParams>) -> Result<(), ScenarioError> {
    let width = left.width;
    let cams: Vec<String> = p.roles_of_kind("camera-in").map(str::to_string).collect();
    if cams.len() != 2 {
        return Err(invalid(file, "roles", format!("the stereo scenario needs two roles of kind `camera-in` (one a camera), found {}", cams.len())));
    }
    let mut lens: Vec<(String, usize)> = vec![];
    for cam in &cams {
        let ring = ring_of(p, cam);
        let n = ring.len();
        if n == 0 || width > n * RING_WORDS || width < n {
            return Err(invalid(
                file,
                &format!("roles.{cam}.ports.head"),
                format!("an image {width} pixels wide does not fit the row ring of {n} segments: it holds {} to {} pixels", n, n * RING_WORDS),
            ));
        }
        for (k, seg) in ring.into_iter().enumerate() {
            lens.push((seg, width / n + usize::from(k < width % n)));
        }
    }
    for (seg, len) in lens {
        p.set_constant(file, &seg, "len", len as i64)?;
        p.set_constant(file, &seg, "rounds", len as i64 - 1)?;
    }
    let set_all = |p: &mut Placement, kind: &str, name: &str, value: i64| -> Result<(), ScenarioError> {
        let roles: Vec<String> = p.roles_of_kind(kind).map(str::to_string).collect();
        roles.iter().try_for_each(|r| p.set_constant(file, r, name, value)).map_err(Into::into)
    };
    set_all(p, "pe", "sq", cost.pe_constant())?;
    if let Some(oa) = oa {
        set_all(p, "white", "near", oa.near as i64)?;
        set_all(p, "obavoid", "rows", (left.height / 4) as i64 - 1)?;
        set_all(p, "obavoid", "tail", width as i64 - 373)?;
        set_all(p, "min-stripe", "tiles", oa.tiles as i64)?;
    }
    let rate = fps.map(|f| (left.width * left.height) as f64 * 8.0 * f);
    for (name, img) in [("left-camera", left), ("right-camera", right)] {
        match p.device_is_source(name) {
            Some(true) => {}
            Some(false) => return Err(invalid(file, &format!("devices.{name}.kind"), "a camera is a source, not a sink".into())),
            None => return Err(invalid(file, &format!("devices.{name}"), "the stereo scenario needs this camera".into())),
        }
        p.set_source(file, name, img.pixels.iter().map(|&v| v as i64).collect(), rate)?;
    }
    match oa {
        None if p.device_is_source("depth").is_none() => Err(invalid(file, "devices.depth", "the stereo scenario needs this sink".into())),
        Some(_) if p.device_is_source("uart").is_none() => Err(invalid(file, "devices.uart", "the obstacle-avoidance scenario needs this sink".into())),
        None if p.device_is_source("depth") == Some(true) => Err(invalid(file, "devices.depth.kind", "the depth map's device is a sink, not a source".into())),
        Some(_) if p.device_is_source("uart") == Some(true) => Err(invalid(file, "devices.uart.kind", "the UART to the host is a sink, not a source".into())),
        Some(oa) => Ok(p.set_rate(file, "uart", oa.uart_bps, 10)?),
        None => Ok(()),
    }
}

impl StereoScenario {
    /// The chip, built and checked. A caller that writes output builds first
    /// (so bad settings are refused before anything is written) and runs it
    /// with [`StereoScenario::run_on`].
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        Ok(self.run.build()?)
    }

    /// Build the chip and run one frame.
    pub fn run<O: Observer>(&self, obs: &mut O) -> Result<StereoResult, ScenarioError> {
        Ok(self.run_on(self.build()?, obs))
    }

    /// Run one frame on `sim`, a chip from [`StereoScenario::build`].
    pub fn run_on<O: Observer>(&self, mut sim: Simulation, obs: &mut O) -> StereoResult {
        let result = sim.run(obs);
        self.result_of(&sim, result)
    }

    /// What the frame that ended with `result` on `sim` gave, against the reference.
    pub fn result_of(&self, sim: &Simulation, result: Result<Finished, SimError>) -> StereoResult {
        let report = sim.report();
        let chips = sim.chip_reports();
        let (w, h) = (self.left.width, self.left.height);
        let sink = if self.oa.is_some() { "uart" } else { "depth" };
        let (sinks, stop) = match result {
            Ok(f) => (f.sinks, None),
            Err(e) => (vec![], Some(e)),
        };
        let words_of = |name: &str| -> Vec<u32> { sinks.iter().find(|s| s.name == name).map(|s| s.words.iter().map(|(_, w)| w.get()).collect()).unwrap_or_default() };
        if !self.parts.is_empty() {
            let mut depth = Gray::new(w, h);
            let (mut mismatches, mut outputs, mut expected) = (0, 0, 0);
            let mut part_done_ps = vec![];
            for part in &self.parts {
                let name = format!("{}/depth", part.chip);
                part_done_ps.push(sinks.iter().find(|s| s.name == name).and_then(|s| s.words.last()).map_or(0, |(t, _)| t.0));
                let words = words_of(&name);
                let expect = reference::stream(&part.left, &part.right, self.cost, self.disparities);
                mismatches += expect.iter().zip(&words).filter(|(a, b)| **a as u32 != **b).count() + expect.len().abs_diff(words.len());
                outputs += words.len();
                expected += expect.len();
                let (vw, vh) = (part.view.x1 - part.view.x0, part.view.y1 - part.view.y0);
                let got = reference::depth(&words.iter().map(|&v| v as u8).collect::<Vec<_>>(), vw, vh);
                for y in part.out.y0..part.out.y1 {
                    for x in part.out.x0..part.out.x1 {
                        depth.pixels[y * w + x] = got.at(x - part.view.x0, y - part.view.y0);
                    }
                }
            }
            let whole_frame = stop.is_none().then(|| {
                let whole = reference::depth(&reference::stream(&self.left, &self.right, self.cost, self.disparities), w, h);
                let differ: Vec<usize> = (0..w * h).filter(|&i| whole.pixels[i] != depth.pixels[i]).collect();
                let border = differ.iter().filter(|&&i| i % w < self.disparities || i % w == w - 1).count();
                (differ.len(), border, w * h)
            });
            // The baseline: the same placement on the whole frame, with the
            // board run's profile, engine and interrupt flag.
            let one_chip_steps = self.one_chip.as_ref().filter(|_| stop.is_none()).and_then(|c| {
                let mut base = c.builder.clone().with_profile(sim.profile().clone()).ok()?.engine(sim.engine()).build().ok()?;
                if let Some(flag) = sim.interrupt_flag() {
                    base.set_interrupt(flag);
                }
                base.run(&mut NoObserver).ok()?;
                Some(base.report().steps)
            });
            return StereoResult { report, depth, mismatches, outputs, stop, oa_values: None, expected, chips, whole_frame, one_chip_steps, part_done_ps };
        }
        let words = words_of(sink);
        let expect = reference::stream(&self.left, &self.right, self.cost, self.disparities);
        let expect: Vec<u32> = match self.oa {
            Some(oa) => reference::obstacle_values(&expect, w, h, oa.near, oa.tiles),
            None => expect.iter().map(|&d| d as u32).collect(),
        };
        let mismatches = expect.iter().zip(&words).filter(|(a, b)| a != b).count() + expect.len().abs_diff(words.len());
        let (depth, oa_values) = match self.oa {
            Some(_) => (Gray::new(w, h), Some(words.clone())),
            None => (reference::depth(&words.iter().map(|&v| v as u8).collect::<Vec<_>>(), w, h), None),
        };
        StereoResult { report, depth, mismatches, outputs: words.len(), stop, oa_values, expected: expect.len(), chips, whole_frame: None, one_chip_steps: None, part_done_ps: vec![] }
    }

    /// Run one frame without observing events.
    pub fn run_plain(&self) -> Result<StereoResult, ScenarioError> {
        self.run(&mut NoObserver)
    }
}

/// Steps of one cost sequence on a PE, measured by running the PE program's
/// `cost` word on a core: the fewest and most over both signs of L − R, plus
/// the 6 steps around each call in the column loop (`@+ inv + .`, `call`,
/// and the `+` into the column sum). The paper's counts are 19 (absolute) and
/// 56 (squared).
pub fn cost_steps(cost: Cost, files: &dyn ProgramSource) -> Option<(u64, u64)> {
    let src = files.read("../../programs/stereo/pe.fs").ok()?;
    let mut syms = s40_asm::Symbols::default();
    for (k, v) in [("j", 0), ("sq", cost.pe_constant()), ("fwd", 1), ("wta", 0)] {
        syms.constants.insert(k.into(), v);
    }
    for p in ["rin", "lin", "succ"] {
        syms.ports.insert(p.into(), s40_isa::Port::Right.addr());
    }
    let prog = s40_asm::assemble("pe.fs", &src, &syms).ok()?;
    let entry = *prog.labels.get("cost")?;
    let costs = s40_core::CostTable::from_classes([s40_core::Picos(1); 4], [s40_core::Femtojoules(0); 4]);
    let steps = |x: i64| {
        // T = x = L + ~R; the return address (R's reset value) points into I/O
        // space, so the core stops at the fetch after `;`.
        let mut image = prog.image();
        let start = image.len();
        image.push(s40_isa::Bundle::new(&[s40_isa::Opcode::FetchP, s40_isa::Opcode::Jump], entry as u32).ok()?.emit());
        image.push(s40_isa::Word::from_i64(x)?);
        let mut core = s40_core::Core::with_program(&image, start as u16);
        let mut now = s40_core::Picos(0);
        let mut counts = [0u64; 32];
        let _ = core.run(&costs, &mut now, s40_core::Picos(10_000), &mut counts);
        Some(counts.iter().sum::<u64>() - 2 + 6)
    };
    let (a, b) = (steps(-10)?, steps(10)?);
    Some((a.min(b), a.max(b)))
}

/// The figures of one frame, beside the paper's (Tables 1 and 2).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Figures {
    /// Steps per frame.
    pub steps: u64,
    /// Frame time, seconds.
    pub seconds: f64,
    /// Frames per second.
    pub fps: f64,
    /// Average power, mW.
    pub mw: f64,
    /// Power as % of the maximum.
    pub pct: f64,
    /// Each camera's data rate at this frame rate, Mbit/s (8 bits a pixel).
    pub input_mbps: f64,
    /// The depth stream's data rate, Mbit/s (8 bits a pixel).
    pub output_mbps: f64,
    /// Executed opcodes per second, millions.
    pub mops: f64,
    /// GOPs per watt (MOPs / mW).
    pub gops_per_w: f64,
    /// Pixel-disparities per second, millions.
    pub mpds: f64,
    /// Steps per depth pixel.
    pub steps_per_pixel: f64,
    /// Time per depth pixel, ns.
    pub ns_per_pixel: f64,
}

impl StereoResult {
    /// The figures, for a `width` x `height` frame of `disparities` disparities.
    pub fn figures(&self, width: usize, height: usize, disparities: usize) -> Figures {
        let r = &self.report;
        let px = (width * height) as f64;
        let fps = if r.seconds > 0.0 { 1.0 / r.seconds } else { 0.0 };
        let mops = r.ops as f64 * fps / 1e6;
        Figures {
            steps: r.steps,
            seconds: r.seconds,
            fps,
            mw: r.power_mw,
            pct: r.power_pct_of_max,
            input_mbps: px * 8.0 * fps / 1e6,
            output_mbps: px * 8.0 * fps / 1e6,
            mops,
            gops_per_w: if r.power_mw > 0.0 { mops / r.power_mw } else { 0.0 },
            mpds: px * disparities as f64 * fps / 1e6,
            steps_per_pixel: r.steps as f64 / px,
            ns_per_pixel: r.seconds * 1e9 / px,
        }
    }
}

/// Bad pixels and pixels counted.
pub type Rate = (usize, usize);

/// Bad-pixel rates against the scenario's truth: over all known pixels and
/// over the mask.
pub fn accuracy(s: &StereoScenario, depth: &Gray) -> Option<(Rate, Option<Rate>)> {
    let (truth, scale) = s.truth.as_ref()?;
    let all = reference::bad_pixels(depth, truth, *scale, None);
    let masked = s.mask.as_ref().map(|m| reference::bad_pixels(depth, truth, *scale, Some(m)));
    Some((all, masked))
}

/// Each pixel of `depth` against the scenario's truth (the rule of
/// [`reference::bad_pixels`]); `None` without truth.
pub fn pixel_checks(s: &StereoScenario, depth: &Gray) -> Option<Vec<s40_reports::plots::PixelCheck>> {
    use s40_reports::plots::PixelCheck;
    let (truth, scale) = s.truth.as_ref()?;
    let scale = *scale as i32;
    Some(
        depth
            .pixels
            .iter()
            .zip(&truth.pixels)
            .map(|(&d, &t)| match t {
                0 => PixelCheck::Unknown,
                t if (d as i32 * scale - t as i32).abs() > scale => PixelCheck::Bad,
                _ => PixelCheck::Good,
            })
            .collect(),
    )
}

/// Interior pixels (max(18, D) ≤ x < W−18, 18 ≤ y < H−18: left of D the
/// disparity range runs off the frame, where matchers differ) where the
/// depth map differs from the scenario's reference map: (differing, compared).
pub fn interior_vs_reference(s: &StereoScenario, depth: &Gray) -> Option<(usize, usize)> {
    let (rf, scale) = s.reference.as_ref()?;
    let (w, h) = (depth.width, depth.height);
    let mut diff = 0;
    let mut n = 0;
    for y in 18..h.saturating_sub(18) {
        for x in s.disparities.max(18)..w.saturating_sub(18) {
            n += 1;
            if depth.at(x, y) as u32 * *scale as u32 != rf.at(x, y) as u32 {
                diff += 1;
            }
        }
    }
    Some((diff, n))
}

fn pct(a: usize, b: usize) -> f64 {
    if b == 0 { 0.0 } else { a as f64 * 100.0 / b as f64 }
}

/// The figures beside the paper's, as table rows (Tables 1 and 2, or 3 and 4
/// for obstacle avoidance).
pub fn figure_rows(s: &StereoScenario, r: &StereoResult) -> Vec<s40_reports::FigureRow> {
    if s.oa.is_some() {
        return oa_rows(s, r);
    }
    let (w, h) = (s.left.width, s.left.height);
    let f = r.figures(w, h, s.disparities);
    let p = &s.paper;
    let mut rows = vec![
        FigureRow::new("steps per frame", "steps_per_frame", f.steps as f64, p.steps.map(|x| x as f64), 0),
        FigureRow::new("frame time (ms)", "frame_time_ms", f.seconds * 1e3, p.fps.map(|x| 1e3 / x), 2).paper_as(|x| format!("{x:.1}")),
        FigureRow::new("fps", "fps", f.fps, p.fps, 2),
        FigureRow::new("power (mW)", "power_mw", f.mw, p.mw, 2),
        FigureRow::new("power (% of max)", "power_pct_of_max", f.pct, p.pct, 2),
        FigureRow::new("energy per frame (mJ)", "energy_per_frame_mj", r.report.energy_j * 1e3, p.mw.zip(p.fps).map(|(mw, fps)| mw / fps), 3).paper_as(|x| format!("{x:.3}")),
        FigureRow::new("input, each camera (Mbit/s)", "input_each_camera_mbps", f.input_mbps, p.input_mbps, 2),
        FigureRow::new("output (Mbit/s)", "output_mbps", f.output_mbps, p.output_mbps, 2),
        FigureRow::new("sustained (MOPs)", "sustained_mops", f.mops, p.mops, 2),
        FigureRow::new("GOPs/W", "gops_per_w", f.gops_per_w, p.gops_per_w, 2),
        FigureRow::new("MPDS", "mpds", f.mpds, p.mpds, 2),
        // The paper's frames are Tsukuba's 384x288, whatever this frame is.
        FigureRow::new("steps per pixel", "steps_per_pixel", f.steps_per_pixel, p.steps.map(|x| x as f64 / (384.0 * 288.0)), 1).paper_as(|x| format!("{x:.1}")),
        FigureRow::new("ns per pixel", "ns_per_pixel", f.ns_per_pixel, p.ns_per_pixel, 1).paper_as(|x| format!("{x} (hw)")),
    ];
    if r.chips.len() > 1 {
        let serdes: u64 = r.chips.iter().map(|c| c.serdes_words).sum();
        rows.push(FigureRow::new("chips", "chips", r.chips.len() as f64, None, 0));
        rows.push(FigureRow::new("SerDes words per frame", "serdes_words_per_frame", serdes as f64, None, 0));
    }
    if let Some(one) = r.one_chip_steps {
        let speedup = if f.steps > 0 { one as f64 / f.steps as f64 } else { 0.0 };
        let label = match s.parts.first().map_or(1, |p| p.chips.len()) {
            1 => "speedup over one chip".to_string(),
            k => format!("speedup over one part ({k} chips)"),
        };
        rows.push(FigureRow::new(&label, "speedup_over_one_chip", speedup, p.speedup, 2));
    }
    if let Some((lo, hi)) = s.cost_steps {
        let (label, key) = if s.cost == Cost::Sad { ("abs. difference (steps)", "abs_difference_steps") } else { ("sq. difference (steps)", "sq_difference_steps") };
        let mut row = FigureRow::new(label, key, lo as f64, p.cost_steps.map(|x| x as f64), 0);
        if hi != lo {
            row.ours = format!("{lo}-{hi}");
            row.value_max = Some(hi as f64);
        }
        rows.push(row);
    }
    rows
}

/// The host's side of obstacle avoidance: the winner stripe (0-based) the
/// chip sent, and, with tiles, the host's own winner over the 3 lower bands
/// (the top band, where a bridge would be, ignored), both as stripe and heading.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Steering {
    /// The chip's winner stripe, 0-based.
    pub stripe: usize,
    /// Its heading, fraction of the field of view (negative = left).
    pub heading: f64,
    /// With tiles: the host's winner ignoring the top band, and its heading.
    pub lower: Option<(usize, f64)>,
}

/// What the host makes of the UART values; `None` when there are none.
pub fn steering(s: &StereoScenario, values: &[u32]) -> Option<Steering> {
    let oa = s.oa?;
    let w = s.left.width;
    let stripe = *values.last()? as usize;
    let lower = if oa.tiles && values.len() == 49 {
        let bands: Vec<[u32; reference::STRIPES]> = values[12..48].chunks(12).map(|c| std::array::from_fn(|k| c[k])).collect();
        let k = reference::winner(&bands);
        Some((k, reference::heading(k, w)))
    } else {
        None
    };
    (stripe < reference::STRIPES).then(|| Steering { stripe, heading: reference::heading(stripe, w), lower })
}

fn oa_rows(s: &StereoScenario, r: &StereoResult) -> Vec<s40_reports::FigureRow> {
    let f = r.figures(s.left.width, s.left.height, s.disparities);
    let p = &s.paper;
    let values = r.oa_values.as_ref().map_or(0, Vec::len) as f64;
    vec![
        FigureRow::new("steps per maneuver", "steps_per_maneuver", f.steps as f64, p.steps.map(|x| x as f64), 0),
        FigureRow::new("maneuvers/s", "maneuvers_per_s", f.fps, p.fps, 2),
        FigureRow::new("power (mW)", "power_mw", f.mw, p.mw, 2),
        FigureRow::new("power (% of max)", "power_pct_of_max", f.pct, p.pct, 2),
        FigureRow::new("input, each camera (Mbit/s)", "input_each_camera_mbps", f.input_mbps, p.input_mbps, 2),
        FigureRow::new("steering data (bit/s)", "steering_data_bps", (values * 10.0 * f.fps).round(), p.steering_bps, 0).paper_as(|x| format!("{x}")),
    ]
}

/// The summary: the frame, exactness, accuracy, and the figures beside the paper's.
pub fn summary(file: &str, s: &StereoScenario, r: &StereoResult) -> Summary {
    if s.oa.is_some() {
        return oa_summary(file, s, r);
    }
    let (w, h) = (s.left.width, s.left.height);
    let mut o = Summary::default();
    o.line("scenario", format!("{} ({file})", s.name));
    o.line("frame", format!("{w}x{h}, {} disparities, 3x3 window, {}, profile {}", s.disparities, s.cost.name(), r.report.profile));
    o.line("run", format!("{}; {} cores programmed, {} words moved", status(r.stop.as_ref()), s.run.roles.len(), group(r.report.transfers)));
    board_lines(&mut o, s, r);
    if r.stop.is_some() {
        o.line("exact", "not applicable: the frame did not finish");
    } else {
        o.line(
            "exact",
            format!(
                "{} of {} depth words equal the reference ({})",
                group(r.outputs.min(r.expected).saturating_sub(r.mismatches) as u64),
                group(r.expected as u64),
                if r.mismatches == 0 && r.outputs == r.expected { "bit-exact" } else { "MISMATCH" }
            ),
        );
        if let Some((differ, border, n)) = r.whole_frame {
            let line = match (differ, border) {
                (0, _) => format!("the stitched depth map equals the whole frame's reference in all {} pixels", group(n as u64)),
                (d, b) if d == b => format!(
                    "the stitched depth map differs from the whole frame's reference in {} of {} pixels, all in the border columns where the whole frame's stream wraps (x < {}, x = {})",
                    group(d as u64), group(n as u64), s.disparities, w - 1
                ),
                (d, b) => format!("the stitched depth map differs from the whole frame's reference in {} of {} pixels, {} of them off the border columns (MISMATCH)", group(d as u64), group(n as u64), group((d - b) as u64)),
            };
            o.line("whole", line);
        }
        if let Some((all, masked)) = accuracy(s, &r.depth) {
            let mut line = format!("bad pixels (|d - truth| > 1): {:.2}% of {} known", pct(all.0, all.1), group(all.1 as u64));
            if let Some(m) = masked {
                line += &format!(", {:.2}% of {} non-occluded", pct(m.0, m.1), group(m.1 as u64));
            }
            o.line("accuracy", line);
        }
        if let Some((d, n)) = interior_vs_reference(s, &r.depth) {
            o.line("interior", format!("{} of {} pixels differ from the shared reference map", group(d as u64), group(n as u64)));
        }
    }
    o.figures = figure_rows(s, r);
    o.blocks.push("\nMOPs here count executed opcodes; the paper's come from an operation count of the algorithm.\n".into());
    o
}

/// A board's lines: how the frame is split, each chip's figures, the SerDes links.
fn board_lines(o: &mut Summary, s: &StereoScenario, r: &StereoResult) {
    if r.chips.len() < 2 {
        return;
    }
    let board = s.run.builder.board_shape();
    let per_part = s.parts.first().map_or(1, |p| p.chips.len());
    let each = if per_part == 1 { "a chip each".to_string() } else { format!("{per_part} chips each, the PE chain over them") };
    let how = match s.split {
        Some(SplitKind::Stripes) => format!("{} horizontal stripes, {each}", s.parts.len()),
        Some(SplitKind::Bands) => format!("{} column bands, {each}", s.parts.len()),
        None => format!("the PE chain over {} chips", board.chips.len()),
    };
    o.line("board", format!("{} chips ({}), {how}", board.chips.len(), board.chips.join(", ")));
    for (k, c) in r.chips.iter().enumerate() {
        // A part's view, on its first chip's line.
        let first = k % per_part == 0;
        let part = match (s.parts.get(k / per_part).filter(|_| first), r.part_done_ps.get(k / per_part)) {
            (Some(p), Some(done)) => format!(
                ", view {}x{} at ({},{}), its last depth word at step {}",
                p.view.x1 - p.view.x0,
                p.view.y1 - p.view.y0,
                p.view.x0,
                p.view.y0,
                group(done / r.report.step_ps.max(1))
            ),
            _ => String::new(),
        };
        let busy = c.cores.iter().filter(|x| x.role.is_some()).count();
        o.line(
            &format!("chip {}", c.chip.clone().unwrap_or_default()),
            format!(
                "{} cores programmed, {:.1} mW ({:.1}% of max), {:.3} mJ a frame{part}",
                busy,
                c.power_mw,
                c.power_pct_of_max,
                c.energy_j * 1e3,
            ),
        );
    }
    let step = r.report.step_ps.max(1);
    for (a, b) in board.links() {
        let words: u64 = [a, b]
            .iter()
            .map(|&end| {
                let port = board.port_of(end, board.serdes_side(end)).name().to_string();
                r.report.cores[end.0 as usize].words_by_port.get(&port).map_or(0, |w| w.words_out)
            })
            .sum();
        let busy_ps = words * s.run.builder.profile().serdes_word().0;
        if words == 0 {
            o.line("SerDes", format!("{} - {}: unused", board.name(a), board.name(b)));
            continue;
        }
        o.line(
            "SerDes",
            format!(
                "{} - {}: {} words, {} steps on the wire ({:.1}% of the frame)",
                board.name(a),
                board.name(b),
                group(words),
                group(busy_ps / step),
                if r.report.end_ps > 0 { busy_ps as f64 * 100.0 / r.report.end_ps as f64 } else { 0.0 }
            ),
        );
    }
}

fn oa_summary(file: &str, s: &StereoScenario, r: &StereoResult) -> Summary {
    let (w, h) = (s.left.width, s.left.height);
    let oa = s.oa.unwrap_or_default();
    let mut o = Summary::default();
    o.line("scenario", format!("{} ({file})", s.name));
    o.line(
        "frame",
        format!(
            "{w}x{h}, {} depth, obstacle avoidance: 12 stripes, white = disparity >= {}, {}",
            s.cost.name(),
            oa.near,
            if oa.tiles { "4x12 tiles" } else { "winner only" }
        ),
    );
    o.line("run", format!("{}; {} cores programmed", status(r.stop.as_ref()), s.run.roles.len()));
    let values = r.oa_values.clone().unwrap_or_default();
    let want = if oa.tiles { 49 } else { 1 };
    if r.stop.is_some() {
        o.line("exact", "not applicable: the run did not finish");
    } else {
        o.line(
            "exact",
            format!(
                "{} of {want} UART values equal the reference ({})",
                values.len() - r.mismatches.min(values.len()),
                if r.mismatches == 0 && values.len() == want { "bit-exact" } else { "MISMATCH" }
            ),
        );
    }
    if oa.tiles && values.len() == 49 {
        o.line("tiles", "white pixels per tile, top band first:");
        for band in values[..48].chunks(12) {
            o.line("", band.iter().map(|v| format!("{v:>5}")).collect::<String>());
        }
    }
    if let Some(st) = steering(s, &values) {
        o.line("steer", format!("winner stripe {} of 12: heading {:+.3} of the field of view ({:+.1}/12)", st.stripe + 1, st.heading, st.heading * 12.0));
        if let Some((k, hd)) = st.lower {
            o.line("host", format!("ignoring the top band: stripe {} of 12, heading {:+.3} ({:+.1}/12)", k + 1, hd, hd * 12.0));
        }
    }
    o.figures = oa_rows(s, r);
    o
}
