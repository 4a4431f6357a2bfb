//! Loading a stereo scenario: the file's schema, its checks, the images, the placement configured for them (on one chip, or copied over a board's parts).

use super::configure::configure;
use super::run::cost_steps;
use super::split::{SplitKind, over_board, Frame};
use super::{invalid, Input, OaParams, Paper, StereoScenario, SLOWEST_CAMERA_FPS};
use crate::error::ScenarioError;
use crate::experiment::Inputs;
use crate::gray::Gray;
use crate::reference::Cost;
use crate::synthetic;
use s40_mapping::{InputFile, Placement, ProgramSource, Relative};
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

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
    let oa = check_settings(file, &s)?;
    let views = read_views(file, &s.input, base, data_dir)?;
    let ptext = files.read(&s.placement).map_err(|e| invalid(file, "placement", format!("cannot read {}: {e}", s.placement)))?;
    let mut placement = Placement::parse(&s.placement, &ptext)?;
    for (key, value) in placement_keys {
        placement.set_key(&s.placement, key, value.clone())?;
    }
    let disparities = check_chain(file, &s, &placement, &views.left, oa)?;
    // The placement's program paths are relative to the placement file.
    let placement_files = Relative::to(files, &s.placement);
    let (run, parts, one_chip) = match (&s.board, s.split) {
        (None, None) => {
            configure(&s.placement, &mut placement, s.cost, (&views.left, &views.right), s.camera_fps, oa)?;
            (placement.load(&s.placement, &placement_files)?, vec![], None)
        }
        (Some(_), None) => return Err(invalid(file, "split", "missing: a scenario that names a board says how to split the work over it (\"stripes\", \"bands\" or \"frames\")".into())),
        (None, Some(_)) => return Err(invalid(file, "board", "missing: a split frame needs a board to split it over".into())),
        (Some(board), Some(kind)) => {
            if oa.is_some() {
                return Err(invalid(file, "split", "obstacle avoidance runs on one chip: its 12 stripes count the whole frame, which no board's split gives it".into()));
            }
            let frame = Frame { placement_file: &s.placement, placement: &placement, cost: s.cost, camera_fps: s.camera_fps, disparities, left: &views.left, right: &views.right };
            let split = over_board(file, (board, kind), &frame, base, files)?;
            (split.run, split.parts, split.one_chip)
        }
    };
    Ok(StereoScenario {
        name: s.name,
        cost: s.cost,
        left: views.left,
        right: views.right,
        truth: views.truth,
        mask: views.mask,
        reference: views.reference,
        run,
        paper: s.paper,
        camera_fps: s.camera_fps,
        cost_steps: cost_steps(s.cost, files),
        oa,
        disparities,
        split: s.split,
        parts,
        board: s.board,
        one_chip,
        baseline: Default::default(),
        cache_dir: None,
    })
}

/// The scenario's own settings checked: its version, the camera rate and
/// the maps' scales; the obstacle-avoidance parameters of an `oa` scenario.
fn check_settings(file: &str, s: &ScenarioFile) -> Result<Option<OaParams>, ScenarioError> {
    if s.version != 1 {
        return Err(invalid(file, "version", format!("version {} is not supported (1 is)", s.version)));
    }
    if let Some(fps) = s.camera_fps {
        if !(SLOWEST_CAMERA_FPS..=1e6).contains(&fps) {
            return Err(invalid(file, "camera-fps", format!("{fps}: a camera rate is 1/281 (a frame within the 281 s a run can simulate) to 1,000,000 frames a second")));
        }
    }
    if let Input::Files { reference_scale: Some(0), .. } = &s.input {
        return Err(invalid(file, "input.files.reference-scale", "0: the reference map's scale is 1 or more (disparity x scale)".into()));
    }
    if let Input::Files { scale: 0, .. } = &s.input {
        return Err(invalid(file, "input.files.scale", "0: the ground truth's scale is 1 or more (disparity x scale)".into()));
    }
    Ok(match s.kind.as_str() {
        "oa" => Some(s.oa.unwrap_or_default()),
        _ => None,
    })
}

/// A scenario's images: the pair, and what the depth map is checked against.
struct Views {
    left: Gray,
    right: Gray,
    truth: Option<(Gray, u8)>,
    mask: Option<Gray>,
    reference: Option<(Gray, u8)>,
}

/// The images of `input`: made in code, or read from the scenario's folder
/// under `base` (`data_dir` instead, when given); every map the size of the
/// left view, both views the same size.
fn read_views(file: &str, input: &Input, base: &Path, data_dir: Option<&Path>) -> Result<Views, ScenarioError> {
    let views = match input {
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
            Views { left: scene.left, right: scene.right, truth: Some((scene.disparity, 1)), mask: None, reference: None }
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
            Views { left: l, right: r, truth: gt, mask: m, reference: rf }
        }
    };
    let (left, right) = (&views.left, &views.right);
    if (left.width, left.height) != (right.width, right.height) {
        return Err(invalid(
            file,
            "input",
            format!("left is {}x{} but right is {}x{}: the views must be the same size", left.width, left.height, right.width, right.height),
        ));
    }
    Ok(views)
}

/// The disparities the placement's PE chain searches, checked against the
/// scenario's `disparities` and against the frame `left` (and what
/// obstacle avoidance needs of it).
fn check_chain(file: &str, s: &ScenarioFile, placement: &Placement, left: &Gray, oa: Option<OaParams>) -> Result<usize, ScenarioError> {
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
    if oa.is_some() && (left.width < 373 || !left.height.is_multiple_of(4)) {
        return Err(invalid(
            file,
            "input",
            format!("{}x{}: obstacle avoidance needs a width of at least 373 (12 stripes 31 apart) and a height that is a multiple of 4 (4 bands)", left.width, left.height),
        ));
    }
    Ok(disparities)
}
