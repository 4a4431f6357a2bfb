//! Configuring a placement for a frame: ring segments' lengths and rounds for the width, the PEs' cost, constants, camera and UART rates.

use super::{invalid, OaParams, RING_WORDS};
use crate::error::ScenarioError;
use crate::gray::Gray;
use crate::reference::Cost;
use s40_mapping::Placement;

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
pub(super) fn ring_capacity(p: &Placement) -> usize {
    p.roles_of_kind("camera-in").map(|cam| ring_of(p, cam).len() * RING_WORDS).min().unwrap_or(0)
}

/// Set ring lengths, the cost and the camera streams in the placement.
/// Roles are found by their `kind`: `camera-in` (in pairs, a left and a
/// right camera core on each chip that builds its own columns, each heading
/// a row ring of `ring` segments, walked from its `head` port along each
/// segment's `out` port, however those links are routed), `pe`, `feed`,
/// `dout` and `pack` (these, and the `camera-in` roles, given the cost as
/// constant `sq`, 1 for SSD, which a program that does not need it ignores:
/// so one placement serves both costs), and for obstacle avoidance `white`,
/// `obavoid` and `min-stripe`.
pub(super) fn configure(file: &str, p: &mut Placement, cost: Cost, (left, right): (&Gray, &Gray), fps: Option<f64>, oa: Option<OaParams>) -> Result<(), ScenarioError> {
    let width = left.width;
    let cams: Vec<String> = p.roles_of_kind("camera-in").map(str::to_string).collect();
    if cams.len() < 2 || !cams.len().is_multiple_of(2) {
        return Err(invalid(file, "roles", format!("the stereo scenario needs roles of kind `camera-in` in pairs (a left and a right, on each chip that builds its own columns), found {}", cams.len())));
    }
    let mut lens: Vec<(String, usize)> = vec![];
    for cam in &cams {
        let ring = ring_of(p, cam);
        let n = ring.len();
        if n == 0 || width > n * RING_WORDS || width < n {
            return Err(invalid(
                file,
                &format!("roles.{cam}.ports.head"),
                format!(
                    "an image {width} pixels wide does not fit the row ring of {n} segments: it holds {} to {} pixels{}",
                    n,
                    n * RING_WORDS,
                    if width > n * RING_WORDS { "; a wider frame splits into column bands over a board (`\"board\"` and `\"split\": \"bands\"`, the scenario's error then says how many chips)" } else { "" }
                ),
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
    for kind in ["pe", "feed", "dout", "camera-in", "pack"] {
        set_all(p, kind, "sq", cost.pe_constant())?;
    }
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
