//! A frame's figures: the paper's columns, accuracy against ground truth, the interior against the shared reference map, obstacle avoidance's steering.

use super::{StereoResult, StereoScenario};
use crate::gray::Gray;
use crate::reference::{self, Cost};
use s40_reports::FigureRow;

/// The figures of one frame, beside the paper's (Tables 1 and 2); of a run
/// that gave several frames ([`StereoResult::frames`]), a frame's share.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Figures {
    /// Steps per frame.
    pub steps: u64,
    /// Frame time, seconds: a frame every so long.
    pub seconds: f64,
    /// A frame's latency, seconds: from its first pixel in to its last
    /// depth word out (the frame time, but when parts take turns at frames).
    pub latency_seconds: f64,
    /// Frames the run gave, which share its steps, time and energy.
    pub frames: usize,
    /// Energy per frame, mJ.
    pub energy_mj: f64,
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
        let frames = self.frames.max(1);
        let seconds = r.seconds / frames as f64;
        let fps = if r.seconds > 0.0 { 1.0 / seconds } else { 0.0 };
        let mops = if r.seconds > 0.0 { r.ops as f64 / r.seconds / 1e6 } else { 0.0 };
        Figures {
            steps: (r.steps + frames as u64 / 2) / frames as u64,
            seconds,
            latency_seconds: r.seconds,
            frames,
            energy_mj: r.energy_j * 1e3 / frames as f64,
            fps,
            mw: r.power_mw,
            pct: r.power_pct_of_max,
            input_mbps: px * 8.0 * fps / 1e6,
            output_mbps: px * 8.0 * fps / 1e6,
            mops,
            gops_per_w: if r.power_mw > 0.0 { mops / r.power_mw } else { 0.0 },
            mpds: px * disparities as f64 * fps / 1e6,
            steps_per_pixel: r.steps as f64 / frames as f64 / px,
            ns_per_pixel: seconds * 1e9 / px,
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

/// [`accuracy`] over the pixels a 3x3 window and D disparities decide:
/// D <= x < W-1, 1 <= y < H-1. Left of D the disparity range runs off the
/// frame, and on the border rows and last column the window does: matchers
/// (and a split's parts, whose borders fall elsewhere) differ there, so this
/// rate does not depend on how a board splits the frame.
pub fn accuracy_decidable(s: &StereoScenario, depth: &Gray) -> Option<(Rate, Option<Rate>)> {
    let (truth, scale) = s.truth.as_ref()?;
    let (w, h, d) = (depth.width, depth.height, s.disparities);
    let decided = |x: usize, y: usize| x >= d && x + 1 < w && y >= 1 && y + 1 < h;
    let all = reference::bad_pixels_where(depth, truth, *scale, None, decided);
    let masked = s.mask.as_ref().map(|m| reference::bad_pixels_where(depth, truth, *scale, Some(m), decided));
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

/// The scale the reference map seems to have, when it is not the one given:
/// the greatest common divisor of its interior values, when above 1 (a map
/// saved as disparity x 16 has every value a multiple of 16).
pub fn seeming_reference_scale(s: &StereoScenario) -> Option<u32> {
    let (rf, scale) = s.reference.as_ref()?;
    let gcd = |mut a: u32, mut b: u32| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let (w, h) = (rf.width, rf.height);
    let mut g = 0;
    for y in 18..h.saturating_sub(18) {
        for x in s.disparities.max(18)..w.saturating_sub(18) {
            g = gcd(g, u32::from(rf.at(x, y)));
        }
    }
    (g > 1 && g != u32::from(*scale)).then_some(g)
}

pub(super) fn pct(a: usize, b: usize) -> f64 {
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
        FigureRow::new("energy per frame (mJ)", "energy_per_frame_mj", f.energy_mj, p.mw.zip(p.fps).map(|(mw, fps)| mw / fps), 3).paper_as(|x| format!("{x:.3}")),
        FigureRow::new("input, each camera (Mbit/s)", "input_each_camera_mbps", f.input_mbps, p.input_mbps, 2),
        FigureRow::new("output (Mbit/s)", "output_mbps", f.output_mbps, p.output_mbps, 2),
        FigureRow::new("sustained (MOPs)", "sustained_mops", f.mops, p.mops, 2),
        FigureRow::new("GOPs/W", "gops_per_w", f.gops_per_w, p.gops_per_w, 2),
        FigureRow::new("MPDS", "mpds", f.mpds, p.mpds, 2),
        // The paper's frames are Tsukuba's 384x288, whatever this frame is.
        FigureRow::new("steps per pixel", "steps_per_pixel", f.steps_per_pixel, p.steps.map(|x| x as f64 / (384.0 * 288.0)), 1).paper_as(|x| format!("{x:.1}")),
        FigureRow::new("ns per pixel", "ns_per_pixel", f.ns_per_pixel, p.ns_per_pixel, 1).paper_as(|x| format!("{x} (hw)")),
    ];
    if f.frames > 1 {
        rows.insert(2, FigureRow::new("frame latency (ms)", "frame_latency_ms", f.latency_seconds * 1e3, None, 2));
    }
    if r.chips.len() > 1 {
        let serdes: u64 = r.chips.iter().map(|c| c.serdes_words).sum();
        rows.push(FigureRow::new("chips", "chips", r.chips.len() as f64, None, 0));
        rows.push(FigureRow::new("SerDes words per frame", "serdes_words_per_frame", serdes as f64 / f.frames as f64, None, 0));
    }
    if let Some(one) = r.one_chip_steps {
        let speedup = if r.report.steps > 0 { one as f64 * f.frames as f64 / r.report.steps as f64 } else { 0.0 };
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

pub(super) fn oa_rows(s: &StereoScenario, r: &StereoResult) -> Vec<s40_reports::FigureRow> {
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
