//! What people read: the summary of a run in the paper's columns, the
//! activity heatmap like the paper's Figures 6 and 9, and traces.
//!
//! | module | owns |
//! | --- | --- |
//! | [`run_summary`] | [`run_summary::Summary`]: what a run prints (text, and JSON through serde) |
//! | [`summary`] | `summary.md`: figures beside the paper's, per-core and per-role rows (`summary.json` is the run document, built by the scenarios) |
//! | [`html`] | `report.html`: the folder as one self-contained page (inline SVG, tables from the CSVs) |
//! | [`tables`] | `cores.csv`, `links.csv`, `roles.csv` |
//! | [`heatmap`] | `heatmap.png` / `.svg`: the grid coloured by activity, arrows by words moved |
//! | [`noc`] | latency distributions (links, camera to depth) and time series of activity and words in windows |
//! | [`plots`] | `utilisation`, `power`, `ports` (PNG and SVG): activity over time, mW by role and core, waits by port |
//! | `text` | the bundled font, captions shrunk to fit |
//! | [`trace`] | `trace.json`: Chrome/Perfetto trace of a window of the run, written as it runs |
//! | [`vcd`] | `trace.vcd`: core states and the words they read, for GTKWave |
//! | [`write`](mod@write) | atomic file writes (temporary file, then rename) |
//!
//! Reports read the engine's [`s40_engine::ChipReport`] and event stream;
//! they never look inside the engine.
//!
//! ```text
//!   Simulation ─SimEvent─► trace::ChromeTrace, vcd::Vcd, plots::Utilisation   (observers, during the run)
//!   ChipReport + FigureRow + run_summary::Summary ─► summary.md/.json, heatmap, power, ports, utilisation
//!   sweep rows ─► plots::pareto, plots::sweep_axis                      write::ReportDir: one run's folder, atomic files
//! ```
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod heatmap;
pub mod html;
pub mod noc;
pub mod plots;
pub mod run_summary;
pub mod summary;
pub mod tables;
mod text;
pub mod trace;
pub mod vcd;
pub mod write;

/// One row of a figures table: name, our value, the paper's (if the scenario
/// names it), each as text for people and as a number for tools.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct FigureRow {
    /// What is measured, for people: "steps per frame".
    pub name: String,
    /// The same for tools, the unit in it: `steps_per_frame`, `power_mw`.
    pub key: String,
    /// Our figure, formatted.
    pub ours: String,
    /// The paper's, formatted.
    pub paper: Option<String>,
    /// Our figure (the low end, for a range).
    pub value: f64,
    /// The high end, for a figure that is a range ("9-10").
    pub value_max: Option<f64>,
    /// The paper's figure.
    pub paper_value: Option<f64>,
}

impl FigureRow {
    /// Row `name` (`key` for tools): our `value` with `decimals`, the
    /// paper's as the paper gives it; with 0 decimals, both with thousands
    /// separators.
    pub fn new(name: &str, key: &str, value: f64, paper: Option<f64>, decimals: usize) -> FigureRow {
        let (ours, paper_text) = match decimals {
            0 => (group(value.round() as u64), paper.map(|x| group(x.round() as u64))),
            d => (format!("{value:.d$}"), paper.map(|x| format!("{x}"))),
        };
        FigureRow { name: name.into(), key: key.into(), ours, paper: paper_text, value, value_max: None, paper_value: paper }
    }

    /// The paper's figure written as `f` writes it.
    pub fn paper_as(mut self, f: impl Fn(f64) -> String) -> FigureRow {
        self.paper = self.paper_value.map(f);
        self
    }
}

/// `x` to four significant digits, with at most `max_decimals` decimals:
/// 2.5901 → "2.590", 9.99997 → "10.00", 0.00007197 → "0.00007197" (with 8 or more).
pub fn four_digits(x: f64, max_decimals: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let decimals = |x: f64| (3 - x.abs().log10().floor() as i32).clamp(0, max_decimals as i32) as usize;
    // Rounding can carry into the next power of ten (9.99997 to 10.000):
    // the digits are counted again on the rounded value.
    let d = decimals(x);
    let r: f64 = format!("{x:.d$}").parse().unwrap_or(x);
    let d = if r == 0.0 { d } else { decimals(r).min(d) };
    format!("{x:.d$}")
}

/// A figure as every table and chart shows it: thousands grouped from 1,000
/// up, else four significant digits.
pub fn figure(v: f64) -> String {
    if v.abs() >= 1000.0 {
        let g = group(v.abs().round() as u64);
        if v < 0.0 { format!("-{g}") } else { g }
    } else {
        four_digits(v, 6)
    }
}

/// Thousands separators (the engine's, which its messages use too).
pub use s40_engine::stats::group;

#[cfg(test)]
mod tests {
    #[test]
    fn four_significant_digits_after_rounding() {
        assert_eq!(super::four_digits(9.99997, 6), "10.00");
        assert_eq!(super::four_digits(2.5901, 6), "2.590");
        assert_eq!(super::four_digits(0.00007197, 8), "0.00007197");
        assert_eq!(super::figure(9.99997), "10.00");
        assert_eq!(super::figure(20339935.0), "20,339,935");
        assert_eq!(super::figure(-1234.4), "-1,234");
    }
}
