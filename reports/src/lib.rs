//! What people read: the summary of a run in the paper's columns, the
//! activity heatmap like the paper's Figures 6 and 9, and traces.
//!
//! | module | owns |
//! | --- | --- |
//! | [`run_summary`] | [`run_summary::Summary`]: what a run prints (text, and JSON through serde) |
//! | [`summary`] | `summary.md` / `summary.json`: figures beside the paper's, per-core and per-role rows |
//! | [`heatmap`] | `heatmap.png` / `.svg`: the grid coloured by activity, arrows by words moved |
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
pub mod plots;
pub mod run_summary;
pub mod summary;
mod text;
pub mod trace;
pub mod vcd;
pub mod write;

/// One row of a figures table: name, our value, the paper's (if the scenario names it).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FigureRow {
    /// What is measured.
    pub name: String,
    /// Our figure, formatted.
    pub ours: String,
    /// The paper's, formatted.
    pub paper: Option<String>,
}

/// Thousands separators: 24988679 → "24,988,679".
pub fn group(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
