//! The stereo kinds (`stereo`, `oa`) as a [`Scenario`]: a frame measured
//! into its depth map or steering values, the kind's [`Results`], its
//! pictures, and the run document.

use super::{accuracy, figure_rows, interior_vs_reference, load_inputs, pixel_checks, steering, summary, StereoResult, StereoScenario};
use crate::document::{DocParts, Latency, Results, RunDocument};
use crate::error::ScenarioError;
use crate::experiment::{Inputs, Kinds, Measured, Scenario};
use crate::gray::Gray;
use s40_engine::{Finished, SimError, Simulation};
use s40_mapping::{InputFile, LoadedRun};

/// `kinds` with the stereo kinds: `stereo` and `oa` (obstacle avoidance,
/// the same scenario with its `oa` parameters).
pub fn register(kinds: Kinds) -> Kinds {
    kinds.with::<StereoScenario>().with_name::<StereoScenario>("oa")
}

impl Scenario for StereoScenario {
    fn kind() -> &'static str {
        "stereo"
    }

    fn load(input: &InputFile, inputs: Inputs<'_>) -> Result<StereoScenario, ScenarioError> {
        load_inputs(input, inputs)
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

    fn frame_rows(&self) -> Option<usize> {
        self.oa.is_none().then(|| self.first_band().1)
    }

    fn set_cache_dir(&mut self, dir: std::path::PathBuf) {
        self.cache_dir = Some(dir);
    }

    /// A split frame's one-chip baseline runs on its own thread beside the
    /// board (module `baseline`).
    fn start(&self, sim: &Simulation) {
        self.start_baseline(sim);
    }

    fn measure(&self, file: &str, sim: &Simulation, result: Result<Finished, SimError>) -> Measured {
        let r = self.result_of(sim, result);
        let (output, files) = match &r.oa_values {
            Some(v) => (v.clone(), self.obstacle_pictures(v)),
            None => (r.depth.pixels.iter().map(|&p| p as u32).collect(), self.depth_pictures(&r)),
        };
        let interior = if r.stop.is_none() && self.oa.is_none() { interior_vs_reference(self, &r.depth) } else { None };
        let mismatch = match (r.stop.is_none() && r.mismatches > 0, interior) {
            (true, _) => Some(match self.oa {
                Some(_) => format!("the obstacle-avoidance values differ from the reference in {} words", r.mismatches),
                None => format!("the depth map differs from the reference in {} words", r.mismatches),
            }),
            (false, Some((d, n))) if d > 0 => Some(format!(
                "the depth map's interior differs from the shared reference map in {d} of {n} pixels{}",
                super::figures::seeming_reference_scale(self)
                    .map(|g| format!("; every value of the reference map is a multiple of {g}: is its scale {g} (`reference-scale`)?"))
                    .unwrap_or_default()
            )),
            _ => None,
        };
        let figures = figure_rows(self, &r);
        let mut doc = RunDocument::new(DocParts {
            file,
            title: &self.name,
            kind: if self.oa.is_some() { "oa" } else { "stereo" },
            chip: &self.run,
            report: &r.report,
            stop: r.stop.as_ref(),
            mismatch: mismatch.as_deref(),
            figures: &figures,
            results: self.results(&r, interior),
            sinks: &sim.sinks(),
            chips: &r.chips,
        });
        let pixel_latency = self.pixel_latency(sim);
        let (width, height) = self.first_band();
        let row_times = pixel_latency[..(width * height).min(pixel_latency.len())]
            .chunks(width.max(1))
            .map(|row| row.iter().fold((u64::MAX, 0), |(a, b), &(out, lat)| (a.min(out - lat), b.max(out))))
            .collect();
        if let Some(pixel) = Latency::pixels(&pixel_latency, r.report.step_ps, 0) {
            doc.latency = Some(Latency { pixel: Some(pixel), links: vec![], warmup_steps: 0 });
        }
        Measured { chips: r.chips.clone(), figures, summary: summary(file, self, &r), doc, output, files, mismatch, report: r.report, stop: r.stop, pixel_latency, row_times }
    }
}

impl StereoScenario {
    /// The frame's width and height, or on a board the first chip's band's.
    fn first_band(&self) -> (usize, usize) {
        self.parts.first().map_or((self.left.width, self.left.height), |p| (p.view.x1 - p.view.x0, p.view.y1 - p.view.y0))
    }

    /// Each depth word's time out and its latency, ps: from the first of
    /// its pixel's two camera words into the chip (the k-th word of each
    /// camera; the stream has one depth word a pixel) to the k-th depth
    /// word out; on a board, each chip's band on its own. None for
    /// obstacle avoidance, whose UART words are not per pixel.
    fn pixel_latency(&self, sim: &Simulation) -> Vec<(u64, u64)> {
        if self.oa.is_some() {
            return vec![];
        }
        let prefixes: Vec<String> = if self.parts.is_empty() { vec![String::new()] } else { self.parts.iter().map(|p| format!("{}/", p.chip)).collect() };
        let mut out = vec![];
        for p in prefixes {
            let (l, r) = (sim.device_words(&format!("{p}left-camera")), sim.device_words(&format!("{p}right-camera")));
            for (k, (t, _)) in sim.device_words(&format!("{p}depth")).iter().enumerate() {
                let Some(first) = l.get(k).into_iter().chain(r.get(k)).map(|(at, _)| *at).min() else { break };
                out.push((t.0, t.0.saturating_sub(first.0)));
            }
        }
        out
    }
}

impl StereoScenario {
    /// The obstacle chart of the UART values `v` (tiles, when sent, and the winner).
    fn obstacle_pictures(&self, v: &[u32]) -> Vec<(String, Vec<u8>)> {
        if v.is_empty() {
            return vec![];
        }
        let tiles = (v.len() == 49).then(|| &v[..48]);
        let totals: Vec<u32> = match tiles {
            Some(t) => (0..12).map(|k| (0..4).map(|b| t[12 * b + k]).sum()).collect(),
            None => vec![0; 12],
        };
        let winner = *v.last().unwrap_or(&0) as usize;
        match s40_reports::plots::obstacles(&self.name, tiles, &totals, winner) {
            Ok((png, svg)) => vec![("obstacles.png".to_string(), png), ("obstacles.svg".to_string(), svg.into_bytes())],
            Err(_) => vec![],
        }
    }

    /// The depth map as PGM and PNG (disparity x 256/D: x16 for 16
    /// disparities, x4 for 64), and in colour with its checks when the frame finished.
    fn depth_pictures(&self, r: &StereoResult) -> Vec<(String, Vec<u8>)> {
        let scale = (256 / self.disparities.max(1)).clamp(1, 16) as u8;
        let scaled = Gray { pixels: r.depth.pixels.iter().map(|d| d.saturating_mul(scale)).collect(), ..r.depth.clone() };
        let mut files = vec![("depth.pgm".to_string(), scaled.pgm()), ("depth.png".to_string(), scaled.png())];
        if r.stop.is_none() {
            let checks = pixel_checks(self, &r.depth);
            let (w, h) = (r.depth.width, r.depth.height);
            let disparities = self.disparities.min(255) as u8;
            if let Ok(png) = s40_reports::plots::depth_figure(&format!("{}: depth", self.name), (w, h), &r.depth.pixels, disparities, checks.as_deref()) {
                files.push(("depth-map.png".to_string(), png));
            }
        }
        files
    }

    /// The kind's results of frame `r`; `interior`: the interior's pixels
    /// that differ from the shared reference map, and those compared.
    fn results(&self, r: &StereoResult, interior: Option<(usize, usize)>) -> Results {
        let mut results = Results::default();
        if r.stop.is_none() {
            results.bit_exact = Some(r.mismatches == 0);
        }
        results.frames = (r.frames > 1).then_some(r.frames as u64);
        match &r.oa_values {
            Some(v) => {
                if let Some(st) = steering(self, v) {
                    results.oa_winner_stripe = Some(st.stripe as u64 + 1);
                    results.oa_heading = Some(st.heading);
                    if let Some((k, hd)) = st.lower {
                        results.oa_lower_winner_stripe = Some(k as u64 + 1);
                        results.oa_lower_heading = Some(hd);
                    }
                }
                results.oa_values = Some(v.clone());
            }
            None if r.stop.is_none() => {
                if let Some(((bad, n), masked)) = accuracy(self, &r.depth) {
                    results.bad_pct = Some(bad as f64 * 100.0 / n.max(1) as f64);
                    if let Some((b, m)) = masked {
                        results.bad_nonocc_pct = Some(b as f64 * 100.0 / m.max(1) as f64);
                    }
                }
                if let Some(((bad, n), masked)) = super::figures::accuracy_decidable(self, &r.depth) {
                    results.bad_decidable_pct = Some(bad as f64 * 100.0 / n.max(1) as f64);
                    if let Some((b, m)) = masked {
                        results.bad_nonocc_decidable_pct = Some(b as f64 * 100.0 / m.max(1) as f64);
                    }
                }
            }
            None => {}
        }
        let expected = match (self.oa, &r.oa_values) {
            (Some(_), None) => 0,
            (Some(o), Some(_)) => {
                if o.tiles {
                    49
                } else {
                    1
                }
            }
            (None, _) => r.expected,
        };
        if r.stop.is_none() {
            results.words_expected = Some(expected as u64);
            results.words_exact = Some(r.outputs.min(expected).saturating_sub(r.mismatches) as u64);
        }
        if let Some((d, n)) = interior {
            results.interior_px_differing = Some(d as u64);
            results.interior_px = Some(n as u64);
        }
        results
    }
}
