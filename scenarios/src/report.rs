//! Report runs: an [`Experiment`] run with its report folder, one call for
//! `s40 run --report` ([`run_with_report`]) and one for a sweep's
//! `--report-each` ([`write_report_folder`]).
//!
//! ```text
//!   Simulation ─run (engine asked for; utilisation, each core's latest transfer, the caller's observer)─► Measured
//!        builder ─run again on the reference engine to the window's end (trace.json, trace.vcd)──────────┤
//!                  open suspended slices closed from each core's latest transfer ◄────────────────────────┘
//!   Measured ─► write_outputs: the kind's files, summary.txt/.md/.json, roles/links/cores.csv,
//!               heatmap, power, ports (utilisation, activity with a trace), report.html
//! ```
//!
//! The trace writers need events in global time order, which only the
//! reference engine gives, so every figure, table and plot comes from the
//! whole run on the engine asked for and only the trace window is run again.
//! Every file is written atomically into a [`ReportDir`] the caller claimed;
//! files an earlier run left that this one does not write are removed.

use crate::error::ScenarioError;
use crate::experiment::{status, table_roles, Experiment, Measured};
use s40_engine::{Engine, Observer, Picos, SimError, Simulation};
use s40_reports::heatmap::Theme;
use s40_reports::html::Picture;
use s40_reports::plots::Utilisation;
use s40_reports::trace::{ChromeTrace, LastTransfers, Tracks};
use s40_reports::vcd::Vcd;
use s40_reports::write::{ReportDir, Stream, TempFile};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use thiserror::Error;

/// What a report run writes beyond the run's own figures.
#[derive(Clone, Copy, Debug)]
pub struct ReportOptions {
    /// The trace window, in steps: from, to (to not included).
    pub trace_steps: (u64, u64),
    /// Each trace file stops once it reaches this many bytes (counted before compression).
    pub trace_max_bytes: u64,
    /// Write `trace.json.gz` instead of `trace.json`.
    pub trace_gz: bool,
    /// Colours of the heatmap and the activity map.
    pub theme: Theme,
    /// Record the run's graph and write its critical path: summary lines,
    /// `critical-path.csv` and `critical-path.png/.svg`.
    pub critical_path: bool,
}

/// Why a report could not be written. Nothing of the report is left.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A report file could not be written (a full disk, a folder taken).
    #[error("cannot write output: {0}")]
    Output(std::io::Error),
    /// The trace window starts after the run's end.
    #[error("--trace-from {from}: the run ended at step {}, so the trace window holds nothing; nothing written", s40_reports::group(*steps))]
    EmptyWindow {
        /// The window's first step.
        from: u64,
        /// The run's steps.
        steps: u64,
    },
    /// Interrupted while only the trace was being written.
    #[error("interrupted while writing the trace; nothing written")]
    Interrupted,
    /// The trace window's run could not be built.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A picture or a table could not be made.
    #[error("{0}")]
    Picture(String),
}

/// Where a trace file stopped at its size limit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceCut {
    /// `trace.json`, `trace.json.gz` or `trace.vcd`.
    pub file: &'static str,
    /// The step it stops at.
    pub step: u64,
}

fn output(e: std::io::Error) -> ReportError {
    ReportError::Output(e)
}

/// A track name per core: "core role", or "core (idle)".
pub fn tracks(exp: &Experiment) -> Tracks {
    let chip = exp.scenario.chip();
    let grid = chip.builder.board_shape();
    let cores = grid
        .ids()
        .map(|id| match chip.roles.iter().find(|r| r.core == id) {
            Some(r) => format!("{} {}", grid.name(id), r.role),
            None => format!("{} (idle)", grid.name(id)),
        })
        .collect();
    Tracks { title: exp.scenario.title(), cores, devices: chip.builder.devices().iter().map(|d| d.name.clone()).collect(), grid: grid.clone() }
}

/// The trace writers, streaming into temporary files that vanish if the run fails.
struct TraceWriters {
    trace: ChromeTrace<Stream>,
    vcd: Vcd<std::io::BufWriter<std::fs::File>>,
    json_file: TempFile,
    vcd_file: TempFile,
    trace_name: &'static str,
}

impl TraceWriters {
    fn start(dir: &ReportDir, o: &ReportOptions, step_ps: u64, tracks: Tracks) -> Result<TraceWriters, ReportError> {
        let trace_name = if o.trace_gz { "trace.json.gz" } else { "trace.json" };
        let json_file = dir.temp(trace_name).map_err(output)?;
        let vcd_file = dir.temp("trace.vcd").map_err(output)?;
        let (a, b) = o.trace_steps;
        let (from, to) = (Picos(a.saturating_mul(step_ps)), Picos(b.saturating_mul(step_ps)));
        let (names, grid) = (tracks.cores.clone(), tracks.grid.clone());
        let stream = Stream::new(json_file.handle().map_err(output)?, o.trace_gz);
        let trace = ChromeTrace::new(stream, from, to, tracks, o.trace_max_bytes);
        let vcd = Vcd::new(std::io::BufWriter::new(vcd_file.handle().map_err(output)?), from, to, &names, grid, o.trace_max_bytes);
        Ok(TraceWriters { trace, vcd, json_file, vcd_file, trace_name })
    }

    /// Close the streams and commit them; where each stopped at its size limit.
    fn finish(self, step_ps: u64) -> Result<Vec<TraceCut>, ReportError> {
        let cuts = [(self.trace_name, self.trace.cut_at()), ("trace.vcd", self.vcd.cut_at())]
            .into_iter()
            .filter_map(|(file, cut)| cut.map(|at| TraceCut { file, step: at.0 / step_ps.max(1) }))
            .collect();
        let named = |name: &str, e: std::io::Error| ReportError::Output(std::io::Error::new(e.kind(), format!("{name}: {e}")));
        self.trace.finish().and_then(Stream::close).map_err(|e| named(self.trace_name, e))?;
        self.vcd.finish().map_err(|e| named("trace.vcd", e))?;
        self.json_file.commit().map_err(output)?;
        self.vcd_file.commit().map_err(output)?;
        Ok(cuts)
    }
}

/// Run `sim` (built from `exp`) to its end with `watch` seeing every event,
/// then the trace window again on the reference engine, and write the whole
/// report into `dir`. A run stopped early (deadlock, step limit, Ctrl-C)
/// writes its partial report; one stopped while only its trace was being
/// written writes nothing. Returns what the run measured and where a trace
/// stopped at its size limit (also in the summary and the document).
pub fn run_with_report<O: Observer>(
    exp: &Experiment,
    sim: Simulation,
    dir: &ReportDir,
    o: &ReportOptions,
    watch: &mut O,
    interrupt: Option<Arc<AtomicBool>>,
) -> Result<(Measured, Vec<TraceCut>), ReportError> {
    let step = sim.profile().step_ps;
    let mut writers = TraceWriters::start(dir, o, step, tracks(exp))?;
    let grid_len = sim.board().len();
    // The whole run on the engine asked for: the utilisation and each
    // core's latest transfer take events in any order.
    let mut whole = (watch, (Utilisation::new(grid_len, Picos(step * 100)), LastTransfers::new(grid_len)));
    let (mut m, graph) = match o.critical_path {
        true => exp.run_recorded(sim, &mut whole),
        false => (exp.run_on(sim, &mut whole), None),
    };
    let (_, (util, last)) = whole;
    if o.trace_steps.0 >= m.report.steps && m.stop.is_none() {
        return Err(ReportError::EmptyWindow { from: o.trace_steps.0, steps: m.report.steps });
    }
    let mut window = exp.scenario.chip().builder.clone().engine(Engine::Reference);
    if o.trace_steps.1 < m.report.steps {
        window = window.step_limit(o.trace_steps.1);
    }
    let mut replay = window.build().map_err(|error| ScenarioError::Map(s40_mapping::MapError::Build { file: exp.scenario.chip().file.clone(), error }))?;
    if let Some(flag) = interrupt {
        replay.set_interrupt(flag);
    }
    let mut pair = (writers.trace, writers.vcd);
    let replayed = replay.run(&mut pair);
    if matches!(replayed, Err(SimError::Interrupted { .. })) && !matches!(m.stop, Some(SimError::Interrupted { .. })) {
        return Err(ReportError::Interrupted);
    }
    (writers.trace, writers.vcd) = pair;
    writers.trace.close_at_window_end(|c, since| last.moves_after(c, since));
    let trace_name = writers.trace_name;
    let cuts = writers.finish(step)?;
    let mb = o.trace_max_bytes >> 20;
    m.summary.lines.extend(cuts.iter().map(|c| ("trace".to_string(), format!("{} stops at step {}, where it reached --trace-max {mb} MB", c.file, s40_reports::group(c.step)))));
    if !cuts.is_empty() {
        m.doc.trace_cut_at_step = Some(cuts.iter().map(|c| (c.file.to_string(), c.step)).collect());
    }
    if let (Some(g), None) = (graph, &m.stop) {
        explain(exp, &mut m, &g)?;
    }
    write_outputs(dir, exp, &m, Some((util, trace_name)), o.theme)?;
    Ok((m, cuts))
}

/// The critical path of `m`'s run from its graph `g`: lines in the
/// summary, its table and its picture among the report's files.
fn explain(exp: &Experiment, m: &mut Measured, g: &s40_engine::Graph) -> Result<(), ReportError> {
    let chip = exp.scenario.chip();
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    let (lines, path) = crate::analysis::explain(chip, &m.report, g, threads);
    m.summary.lines.extend(lines);
    let shares = crate::analysis::shares(chip, &m.report, &path);
    let title = format!("{} (path: {})", exp.scenario.title(), path.kinds());
    let (png, svg) = s40_reports::plots::critical_path(&title, &shares).map_err(|e| ReportError::Picture(format!("plot: {e}")))?;
    m.files.push(("critical-path.csv".into(), path.csv(chip, &m.report).into_bytes()));
    m.files.push(("critical-path.png".into(), png));
    m.files.push(("critical-path.svg".into(), svg.into_bytes()));
    let board = chip.builder.board_shape();
    if !board.is_board() {
        let relays: Vec<s40_engine::CoreId> = chip.relays.iter().map(|x| x.core).collect();
        let (png, svg) = s40_reports::heatmap::with_path(&m.report, board.grid, &format!("{}: the critical path in yellow, wider for a larger share (cores from 0.5 %, links from 0.1 % of it)", exp.scenario.title()), &relays, Theme::Dark, &crate::analysis::overlay(&path))
            .map_err(|e| ReportError::Picture(format!("heatmap: {e}")))?;
        m.files.push(("critical-path-heatmap.png".into(), png));
        m.files.push(("critical-path-heatmap.svg".into(), svg.into_bytes()));
    }
    Ok(())
}

/// A run's report folder without traces (what `s40 sweep --report-each`
/// keeps of every run), claimed at `path`.
pub fn write_report_folder(path: &Path, exp: &Experiment, m: &Measured) -> Result<(), ReportError> {
    let dir = ReportDir::claim(path).map_err(output)?;
    write_outputs(&dir, exp, m, None, Theme::Dark)
}

/// The report's title: the scenario's, with its file and how it stopped.
fn title(exp: &Experiment, m: &Measured) -> String {
    let status = status(m.stop.as_ref());
    match (&m.stop, exp.scenario.title()) {
        (None, t) if t == exp.file => t,
        (None, t) => format!("{t} ({})", exp.file),
        (Some(_), t) if t == exp.file => format!("{t}, {status}"),
        (Some(_), t) => format!("{t} ({}), {status}", exp.file),
    }
}

/// Everything a report folder gets from a measured run: the kind's own
/// files, the summary, the figures, the pictures, the page.
fn write_outputs(dir: &ReportDir, exp: &Experiment, m: &Measured, traced: Option<(Utilisation, &'static str)>, theme: Theme) -> Result<(), ReportError> {
    let (util, trace_name) = match traced {
        Some((u, name)) => (Some(u), name),
        None => (None, ""),
    };
    for (name, bytes) in &m.files {
        dir.write(name, bytes).map_err(output)?;
    }
    dir.write("summary.txt", m.summary.text().as_bytes()).map_err(output)?;
    let title = title(exp, m);
    let traced = util.is_some();
    let tables = write_tables(dir, exp, m)?;
    let mut pictures = write_pictures(dir, exp, (&title, m), util, theme)?;
    for (name, bytes) in &m.files {
        let stem = name.rsplit_once('.').map_or(name.as_str(), |(s, _)| s).to_string();
        match name.rsplit_once('.').map(|(_, e)| e) {
            Some("svg") => pictures.push((stem, Picture::Svg(String::from_utf8_lossy(bytes).into_owned()))),
            Some("png") if !m.files.iter().any(|(n, _)| n == &format!("{stem}.svg")) => pictures.push((stem, Picture::Png(bytes.clone()))),
            _ => {}
        }
    }
    let mut files: Vec<(String, String)> = vec![];
    if traced {
        files.push((trace_name.into(), "Chrome trace: open it in ui.perfetto.dev or chrome://tracing".into()));
        files.push(("trace.vcd".into(), "value-change dump: open it in GTKWave".into()));
    }
    files.push(("summary.json".into(), format!("the run document (schema {})", crate::document::DOC_SCHEMA)));
    files.push(("summary.md".into(), "this summary as Markdown".into()));
    files.extend(tables.iter().map(|(n, _)| (n.clone(), "CSV".to_string())));
    files.extend(m.files.iter().map(|(n, _)| (n.clone(), if n.starts_with("critical-path") { "the critical path (--critical-path)" } else { "written by the scenario" }.to_string())));
    let page = s40_reports::html::page(&s40_reports::html::Page { title: &title, facts: &m.summary.lines, figures: &m.figures, pictures, tables, files });
    dir.write("report.html", page.as_bytes()).map_err(output)?;
    let mut written: Vec<&str> = m.files.iter().map(|(n, _)| n.as_str()).collect();
    if traced {
        written.extend([trace_name, "trace.vcd", "utilisation.png", "utilisation.svg", "activity.png", "activity.svg"]);
    }
    remove_stale(dir, &written)
}

/// Report files only some runs write (traces, the kind's own pictures).
const OPTIONAL_FILES: [&str; 17] = [
    "trace.json",
    "trace.json.gz",
    "trace.vcd",
    "utilisation.png",
    "utilisation.svg",
    "activity.png",
    "activity.svg",
    "depth.pgm",
    "depth.png",
    "depth-map.png",
    "obstacles.png",
    "obstacles.svg",
    "critical-path.csv",
    "critical-path.png",
    "critical-path.svg",
    "critical-path-heatmap.png",
    "critical-path-heatmap.svg",
];

/// Files an earlier run left in this folder that this one does not write
/// would mix two runs: they go.
fn remove_stale(dir: &ReportDir, written: &[&str]) -> Result<(), ReportError> {
    for stale in OPTIONAL_FILES.iter().filter(|f| !written.contains(f)) {
        let path = dir.path().join(stale);
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|e| ReportError::Output(std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))))?;
        }
    }
    Ok(())
}

/// Write summary.md/.json, the heatmap and the plots; the pictures, for the page.
fn write_pictures(dir: &ReportDir, exp: &Experiment, (title, m): (&str, &Measured), util: Option<Utilisation>, theme: Theme) -> Result<Vec<(String, Picture)>, ReportError> {
    let chip = exp.scenario.chip();
    let grid = chip.builder.board_shape();
    let roles: Vec<s40_reports::summary::CoreRole> = chip
        .roles
        .iter()
        .map(|x| s40_reports::summary::CoreRole { core: x.core.0, name: grid.name(x.core), role: x.role.clone(), program: x.program.clone() })
        .collect();
    let relays: Vec<s40_engine::CoreId> = chip.relays.iter().map(|x| x.core).collect();
    let r = &m.report;
    dir.write("summary.md", s40_reports::summary::markdown(title, &m.summary.lines, &m.figures, r, &roles).as_bytes()).map_err(output)?;
    dir.write("summary.json", m.doc.to_json().as_bytes()).map_err(output)?;
    let heat = |e: String| ReportError::Picture(format!("heatmap: {e}"));
    let (png, svg) = if grid.is_board() {
        // Each chip's map, its cores and relays numbered on the chip.
        let local: Vec<Vec<s40_engine::CoreId>> =
            (0..grid.chips.len()).map(|k| relays.iter().filter(|&&c| grid.chip_of(c) == k).map(|&c| grid.local(c)).collect()).collect();
        (
            s40_reports::heatmap::board_png(&m.chips, grid.grid, title, &local, theme).map_err(heat)?,
            s40_reports::heatmap::board_svg(&m.chips, grid.grid, title, &local, theme).map_err(heat)?,
        )
    } else {
        (s40_reports::heatmap::png(r, grid.grid, title, &relays, theme).map_err(heat)?, s40_reports::heatmap::svg(r, grid.grid, title, &relays, theme).map_err(heat)?)
    };
    dir.write("heatmap.png", &png).map_err(output)?;
    dir.write("heatmap.svg", svg.as_bytes()).map_err(output)?;
    let mut pictures = vec![("heatmap".to_string(), Picture::Svg(svg))];
    let plot = |e: String| ReportError::Picture(format!("plot: {e}"));
    let mut plots = vec![("power", s40_reports::plots::power(title, r, &roles).map_err(plot)?), ("ports", s40_reports::plots::ports(title, r, grid, &roles).map_err(plot)?)];
    if let Some(u) = util {
        let u = u.finish(Picos(r.end_ps));
        plots.push(("utilisation", s40_reports::plots::utilisation(title, r, &u, &roles).map_err(plot)?));
        plots.push(("activity", s40_reports::plots::activity_map(title, r.step_ps, &u, &roles, theme).map_err(plot)?));
    }
    for (name, (png, svg)) in plots {
        dir.write(&format!("{name}.png"), &png).map_err(output)?;
        dir.write(&format!("{name}.svg"), svg.as_bytes()).map_err(output)?;
        pictures.push((name.to_string(), Picture::Svg(svg)));
    }
    Ok(pictures)
}

/// Write roles.csv, links.csv and cores.csv; their names and bytes, in that order.
fn write_tables(dir: &ReportDir, exp: &Experiment, m: &Measured) -> Result<Vec<(String, Vec<u8>)>, ReportError> {
    let chip = exp.scenario.chip();
    let profile = chip.builder.profile();
    let roles = table_roles(chip);
    let links: Vec<s40_reports::tables::LinkRow> = chip
        .links
        .iter()
        .map(|l| s40_reports::tables::LinkRow { name: l.name.clone(), writer: l.ends.0.clone(), reader: l.ends.1.clone(), path: l.path.clone() })
        .collect();
    let table = |e: String| ReportError::Picture(format!("csv: {e}"));
    let board = chip.builder.board_shape();
    let tables = vec![
        ("roles.csv".to_string(), s40_reports::tables::roles(&m.report, &roles, board).map_err(table)?),
        ("links.csv".to_string(), s40_reports::tables::links(&m.report, board, (profile.classes.memory.ps, profile.serdes_word().0), &links).map_err(table)?),
        ("cores.csv".to_string(), s40_reports::tables::cores(&m.report, &roles, board).map_err(table)?),
    ];
    for (name, bytes) in &tables {
        dir.write(name, bytes).map_err(output)?;
    }
    Ok(tables)
}
