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
//! The placement's ring segments (roles running `ring.fs`, found by walking
//! each camera core's `head` … `tail` chain) get `len`/`rounds` that split the
//! image width over the segments, and the PEs (`pe.fs`) get `sq` for the cost.

use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::{self, Cost};
use crate::synthetic;
use s40_engine::{ChipReport, NoObserver, Observer, SimError};
use s40_mapping::{load_placement, LoadedRun, ProgramSource};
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
}

/// The scenario's images.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Input {
    /// Made in code.
    Synthetic {
        /// Width.
        width: usize,
        /// Height.
        height: usize,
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
}

fn invalid(file: &str, key: &str, message: String) -> ScenarioError {
    ScenarioError::Invalid { file: file.to_string(), key: key.to_string(), message }
}

/// True when `text` is a stereo scenario file.
pub fn is_stereo(text: &str) -> bool {
    serde_json::from_str::<Value>(text).ok().and_then(|v| v.get("kind").cloned()) == Some(Value::from("stereo"))
}

/// Load scenario `file` (text `text`); images are read from disk relative to
/// `base` (or `data_dir` for file inputs), programs and the placement through
/// `files`.
pub fn load(file: &str, text: &str, base: &Path, data_dir: Option<&Path>, files: &dyn ProgramSource) -> Result<StereoScenario, ScenarioError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let s: ScenarioFile = serde_path_to_error::deserialize(de).map_err(|e| ScenarioError::Schema {
        file: file.to_string(),
        path: e.path().to_string(),
        message: e.inner().to_string(),
    })?;
    if s.version != 1 {
        return Err(invalid(file, "version", format!("version {} is not supported (1 is)", s.version)));
    }
    if s.kind != "stereo" {
        return Err(invalid(file, "kind", format!("`{}` is not a scenario kind (stereo is)", s.kind)));
    }
    let (left, right, truth, mask, reference) = match &s.input {
        Input::Synthetic { width, height } => {
            if *width > 4096 || *height > 4096 {
                return Err(invalid(file, "input.synthetic", "at most 4096 x 4096".into()));
            }
            let scene = synthetic::default_scene(*width, *height);
            (scene.left, scene.right, Some((scene.disparity, 1)), None, None)
        }
        Input::Files { dir, left, right, ground_truth, scale, mask, reference } => {
            let dir: PathBuf = data_dir.map(Path::to_path_buf).unwrap_or_else(|| base.join(dir));
            let read = |name: &str| Gray::read(&dir.join(name));
            let l = read(left)?;
            let r = read(right)?;
            let gt = ground_truth.as_deref().map(read).transpose()?.map(|g| (g, *scale));
            let m = mask.as_deref().map(read).transpose()?;
            let rf = reference.as_deref().map(read).transpose()?.map(|g| (g, *scale));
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
    let min_width = reference::DISPARITIES + 2;
    if left.width < min_width || left.height < 3 {
        return Err(invalid(
            file,
            "input",
            format!("{}x{} is too small: the 3x3 window and 16 disparities need at least {min_width}x3", left.width, left.height),
        ));
    }
    let ptext = files.read(&s.placement).map_err(|e| invalid(file, "placement", format!("cannot read {}: {e}", s.placement)))?;
    let ptext = configure(&s.placement, &ptext, left.width, s.cost, &left, &right, s.camera_fps)?;
    let run = load_placement(&s.placement, &ptext, files)?;
    Ok(StereoScenario { name: s.name, cost: s.cost, left, right, truth, mask, reference, run, paper: s.paper, camera_fps: s.camera_fps })
}

/// Set ring lengths, the PE cost and the camera streams in the placement.
fn configure(file: &str, text: &str, width: usize, cost: Cost, left: &Gray, right: &Gray, fps: Option<f64>) -> Result<String, ScenarioError> {
    let mut v: Value = serde_json::from_str(text).map_err(|e| invalid(file, "", e.to_string()))?;
    let roles = v.get("roles").and_then(Value::as_object).cloned().unwrap_or_default();
    let program = |r: &str| roles.get(r).and_then(|x| x.get("program")).and_then(Value::as_str).unwrap_or("").to_string();
    let port = |r: &str, p: &str| roles.get(r).and_then(|x| x.get("ports")).and_then(|x| x.get(p)).and_then(Value::as_str).map(str::to_string);
    let mut lens: Vec<(String, usize)> = vec![];
    for cam in roles.keys().filter(|r| program(r).ends_with("camin.fs")) {
        let mut ring = vec![];
        let mut at = port(cam, "head");
        while let Some(seg) = at.filter(|s| s != cam && ring.len() < roles.len()) {
            ring.push(seg.clone());
            at = port(&seg, "out");
        }
        let n = ring.len();
        if n == 0 || width > n * RING_WORDS || width < n {
            return Err(invalid(
                file,
                &format!("roles.{cam}.ports.head"),
                format!("an image {width} pixels wide does not fit the row ring of {n} segments: it holds {} to {} pixels", n, n * RING_WORDS),
            ));
        }
        for (k, seg) in ring.iter().enumerate() {
            lens.push((seg.clone(), width / n + usize::from(k < width % n)));
        }
    }
    let roles = v.get_mut("roles").and_then(Value::as_object_mut).ok_or_else(|| invalid(file, "roles", "missing".into()))?;
    for (seg, len) in lens {
        if let Some(c) = roles.get_mut(&seg).and_then(|r| r.as_object_mut()) {
            c.insert("constants".into(), serde_json::json!({ "len": len, "rounds": len - 1 }));
        }
    }
    for r in roles.values_mut() {
        if r.get("program").and_then(Value::as_str).is_some_and(|p| p.ends_with("pe.fs")) {
            if let Some(c) = r.get_mut("constants").and_then(Value::as_object_mut) {
                c.insert("sq".into(), cost.pe_constant().into());
            }
        }
    }
    let rate = fps.map(|f| (left.width * left.height) as f64 * 8.0 * f);
    let devices = v.get_mut("devices").and_then(Value::as_object_mut).ok_or_else(|| invalid(file, "devices", "missing".into()))?;
    for (name, img) in [("left-camera", left), ("right-camera", right)] {
        let d = devices.get_mut(name).and_then(Value::as_object_mut).ok_or_else(|| invalid(file, &format!("devices.{name}"), "the stereo scenario needs this camera".into()))?;
        d.insert("words".into(), img.pixels.iter().map(|&p| Value::from(p)).collect());
        if let Some(r) = rate {
            d.insert("rate-bps".into(), r.into());
        }
    }
    if !devices.contains_key("depth") {
        return Err(invalid(file, "devices.depth", "the stereo scenario needs this sink".into()));
    }
    Ok(v.to_string())
}

impl StereoScenario {
    /// Run one frame.
    pub fn run<O: Observer>(&self, obs: &mut O) -> Result<StereoResult, ScenarioError> {
        let mut sim = self.run.builder.clone().build().map_err(|source| ScenarioError::Build { file: "placement".into(), source })?;
        let result = sim.run(obs);
        let report = sim.report();
        let (w, h) = (self.left.width, self.left.height);
        let (words, stop): (Vec<u8>, _) = match result {
            Ok(f) => (
                f.sinks.iter().find(|s| s.name == "depth").map(|s| s.words.iter().map(|(_, w)| w.get() as u8).collect()).unwrap_or_default(),
                None,
            ),
            Err(e) => (vec![], Some(e)),
        };
        let expect = reference::stream(&self.left, &self.right, self.cost);
        let mismatches = expect.iter().zip(&words).filter(|(a, b)| a != b).count() + expect.len().abs_diff(words.len());
        Ok(StereoResult { report, depth: reference::depth(&words, w, h), mismatches, outputs: words.len(), stop })
    }

    /// Run one frame without observing events.
    pub fn run_plain(&self) -> Result<StereoResult, ScenarioError> {
        self.run(&mut NoObserver)
    }
}
