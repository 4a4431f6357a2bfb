//! Report runs: an [`Experiment`] run with its report folder, one call for
//! `s40 run --report` ([`run_with_report`]) and one for a sweep's
//! `--report-each` ([`write_report_folder`]).
//!
//! ```text
//!   Simulation ─run (engine asked for; utilisation, each core's latest transfer, the caller's observer)─► Measured
//!        builder ─direct engine to the window, reference engine through it (trace.json, trace.vcd)───────┤
//!                  open suspended slices closed from each core's latest transfer ◄────────────────────────┘
//!   Measured ─► write_outputs: the kind's files, summary.txt/.md/.json, roles/links/cores.csv,
//!               heatmap, power, ports (utilisation, activity with a trace), report.html
//! ```
//!
//! The trace writers need events in global time order, which only the
//! reference engine gives, so every figure, table and plot comes from the
//! whole run on the engine asked for and only the trace window is run again:
//! after the run, or, when the window is given in steps and the options
//! allow two threads, beside it from the start, its result the same.
//! Every file is written atomically into a [`ReportDir`] the caller claimed;
//! files an earlier run left that this one does not write are removed.

use crate::error::ScenarioError;
use crate::document::{Latency, LinkLatency};
use crate::experiment::{status, table_roles, Experiment, Measured};
use s40_engine::{ChipBuilder, Engine, Finished, Observer, Picos, SimError, Simulation};
use s40_reports::heatmap::Theme;
use s40_reports::html::Picture;
use s40_reports::plots::Utilisation;
use s40_reports::tables::LatencyRow;
use s40_reports::noc::{Distribution, NocRecord, NocStats};
use s40_reports::trace::{ChromeTrace, Counters, LastTransfers, Tracks};
use s40_reports::vcd::Vcd;
use s40_reports::write::{ReportDir, Stream, TempFile};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use thiserror::Error;

/// Which stretch of the run the trace covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TraceWindow {
    /// Steps from, to (not included).
    Steps(u64, u64),
    /// A stereo frame's rows from, to (not included): from the first camera
    /// word of the first row into the chip to the last depth word of the
    /// last row out (on a board, the rows of the first chip's band).
    Rows(usize, usize),
    /// [`DEFAULT_TRACE_STEPS`] steps: for stereo from the start of row 2,
    /// when every row ring holds a row and the whole chain works; else from
    /// the start.
    Default,
}

/// The default trace window's length, steps.
pub const DEFAULT_TRACE_STEPS: u64 = 20_000;

/// The statistics a report run gathers beyond the engine's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StatsOptions {
    /// Time series in windows of this many steps (`series-cores.csv`,
    /// `series-links.csv`); the trace's counter tracks use it as their bin too.
    pub window_steps: Option<u64>,
    /// Steps left out at the start of latencies and time series.
    pub warmup_steps: u64,
}

/// What a report run writes beyond the run's own figures.
#[derive(Clone, Copy, Debug)]
pub struct ReportOptions {
    /// The trace window.
    pub trace: TraceWindow,
    /// Latency and time-series statistics.
    pub stats: StatsOptions,
    /// Each trace file stops once it reaches this many bytes (counted before compression).
    pub trace_max_bytes: u64,
    /// Write `trace.json.gz` instead of `trace.json`.
    pub trace_gz: bool,
    /// Colours of the heatmap and the activity map.
    pub theme: Theme,
    /// Record the run's graph and write its critical path: summary lines,
    /// `critical-path.csv` and `critical-path.png/.svg`.
    pub critical_path: bool,
    /// Threads the report may take: with two or more, a trace window given
    /// in steps (known before the run) is run again on a thread of its own
    /// beside the whole run, rather than after it.
    pub threads: usize,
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
    /// `--trace-rows` on a run without frame rows, or past them.
    #[error("--trace-rows {from}..{to}: {why}; nothing written")]
    Rows {
        /// The first row asked for.
        from: usize,
        /// The end row asked for.
        to: usize,
        /// What the run has.
        why: String,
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

/// A track name per core: "chip:core role" ("core role" on a lone chip), or "core (idle)".
pub fn tracks(exp: &Experiment) -> Tracks {
    let chip = exp.scenario.chip();
    let grid = chip.builder.board_shape();
    let role = |id| chip.roles.iter().find(|r| r.core == id);
    let cores = grid
        .ids()
        .map(|id| match role(id) {
            Some(r) => format!("{} {}", grid.name(id), r.role),
            None => format!("{} (idle)", grid.name(id)),
        })
        .collect();
    let programmed = grid.ids().map(|id| role(id).is_some()).collect();
    Tracks { title: exp.scenario.title(), cores, programmed, devices: chip.builder.devices().iter().map(|d| d.name.clone()).collect(), grid: grid.clone() }
}

/// A VCD scope name per core: its role (without a board's chip prefix), or `coreN` when idle.
fn scopes(exp: &Experiment) -> Vec<String> {
    let chip = exp.scenario.chip();
    let grid = chip.builder.board_shape();
    grid.ids()
        .map(|id| match chip.roles.iter().find(|r| r.core == id) {
            Some(r) => r.role.rsplit('/').next().unwrap_or(&r.role).to_string(),
            None => format!("core{}", grid.local(id)),
        })
        .collect()
}

/// The trace writers, streaming into temporary files that vanish if the run fails.
struct TraceWriters {
    trace: ChromeTrace<Stream>,
    vcd: Vcd<std::io::BufWriter<std::fs::File>>,
    json_file: TempFile,
    vcd_file: TempFile,
    trace_name: &'static str,
    /// Why a window that starts late replayed from step 0, not from a cut.
    uncut: Option<String>,
}

impl TraceWriters {
    fn start(dir: &ReportDir, o: &ReportOptions, (a, b): (u64, u64), exp: &Experiment) -> Result<TraceWriters, ReportError> {
        let trace_name = if o.trace_gz { "trace.json.gz" } else { "trace.json" };
        let json_file = dir.temp(trace_name).map_err(output)?;
        let vcd_file = dir.temp("trace.vcd").map_err(output)?;
        let profile = exp.scenario.chip().builder.profile();
        let step_ps = profile.step_ps;
        let (from, to) = (Picos(a.saturating_mul(step_ps)), Picos(b.saturating_mul(step_ps)));
        let tracks = tracks(exp);
        let grid = tracks.grid.clone();
        // The counters' bin: the statistics window, or a 200th of the trace window.
        let bin = o.stats.window_steps.unwrap_or((b - a).div_ceil(200)).max(1).saturating_mul(step_ps);
        let cores = profile.grid.columns as f64 * profile.grid.rows as f64;
        let counters = Counters { bin: Picos(bin), active_mw: profile.max_power_mw / cores.max(1.0), suspended_mw: profile.suspended_nw * 1e-6 };
        let stream = Stream::new(json_file.handle().map_err(output)?, o.trace_gz);
        let trace = ChromeTrace::new(stream, (from, to), tracks, Some(counters), o.trace_max_bytes);
        let vcd = Vcd::new(std::io::BufWriter::new(vcd_file.handle().map_err(output)?), (from, to), &scopes(exp), grid, o.trace_max_bytes);
        Ok(TraceWriters { trace, vcd, json_file, vcd_file, trace_name, uncut: None })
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
/// then the trace window again on the reference engine (beside the run, on
/// a second thread, when `o.threads` allows it and the window is given in
/// steps), and write the whole report into `dir`. A run stopped early (deadlock, step limit, Ctrl-C)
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
    let grid_len = sim.board().len();
    // A window in steps is known before the run: on a second thread its
    // replay needs nothing of the whole run, and runs beside it.
    let beside = match o.trace {
        TraceWindow::Steps(a, b) if o.threads > 1 => Some((a, b)),
        _ => None,
    };
    let chip = || (exp.scenario.chip().builder.clone(), exp.scenario.chip().file.clone());
    std::thread::scope(|scope| {
        let early = match beside {
            Some(steps) => {
                let writers = TraceWriters::start(dir, o, steps, exp)?;
                let (chip, flag) = (chip(), interrupt.clone());
                let limit = chip.0.limit();
                Some(scope.spawn(move || replay(chip, writers, steps, limit, flag)))
            }
            None => None,
        };
        // The whole run on the engine asked for: the utilisation, each core's
        // latest transfer and the statistics take events in any order.
        let window = o.stats.window_steps.map(|w| Picos(w.max(1).saturating_mul(step)));
        let noc = NocStats::new(grid_len, step, window, Picos(o.stats.warmup_steps.saturating_mul(step)));
        let mut whole = (watch, ((Utilisation::new(grid_len, Picos(step * 100)), LastTransfers::new(grid_len)), noc));
        let (mut m, graph) = match o.critical_path {
            true => exp.run_recorded(sim, &mut whole),
            false => (exp.run_on(sim, &mut whole), None),
        };
        let (_, ((util, last), noc)) = whole;
        let replayed = early.map(|h| h.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)));
        let (steps, said) = trace_window(o.trace, &m)?;
        if steps.0 >= m.report.steps && m.stop.is_none() {
            return Err(ReportError::EmptyWindow { from: steps.0, steps: m.report.steps });
        }
        let (mut writers, replayed) = match replayed {
            Some(r) => r?,
            None => replay(chip(), TraceWriters::start(dir, o, steps, exp)?, steps, m.report.steps, interrupt)?,
        };
        if matches!(replayed, Err(SimError::Interrupted { .. })) && !matches!(m.stop, Some(SimError::Interrupted { .. })) {
            return Err(ReportError::Interrupted);
        }
        writers.trace.close_at_window_end(|c, since| last.moves_after(c, since));
        writers.trace.close_counters(Picos(m.report.end_ps));
        let (trace_name, uncut) = (writers.trace_name, writers.uncut.take());
        let cuts = writers.finish(step)?;
        m.summary.lines.push(("trace".to_string(), format!("steps {} to {}{said}", s40_reports::group(steps.0), s40_reports::group(steps.1))));
        if let Some(why) = uncut {
            m.summary.lines.push(("trace".to_string(), format!("replayed from step 0, not from a cut at the window's start: {why}")));
        }
        let mb = o.trace_max_bytes >> 20;
        m.summary.lines.extend(cuts.iter().map(|c| ("trace".to_string(), format!("{} stops at step {}, where it reached --trace-max {mb} MB", c.file, s40_reports::group(c.step)))));
        if !cuts.is_empty() {
            m.doc.trace_cut_at_step = Some(cuts.iter().map(|c| (c.file.to_string(), c.step)).collect());
        }
        let record = noc.finish(Picos(m.report.end_ps));
        statistics(exp, &mut m, record, o.stats)?;
        if let (Some(g), None) = (graph, &m.stop) {
            explain(exp, &mut m, &g)?;
        }
        write_outputs(dir, exp, &m, Some((util, trace_name)), o.theme)?;
        Ok((m, cuts))
    })
}

/// Run the trace window `steps` of the chip `builder` (from `file`) again
/// on the reference engine into `writers`: to the window's end when the run
/// goes past it (`run_steps`: the run's steps, or before the run the
/// builder's step limit), else to the run's end. A window that starts late
/// replays from a cut at its start ([`Simulation::cut_at`]: the direct
/// engine up to it), its writers given each core's state there; where a run
/// cannot be cut there (a SerDes word met before the window crosses into
/// it, a run the direct engine hands over, a trap), from step 0.
fn replay((builder, file): (ChipBuilder, String), mut writers: TraceWriters, steps: (u64, u64), run_steps: u64, interrupt: Option<Arc<AtomicBool>>) -> Result<(TraceWriters, Result<Finished, SimError>), ReportError> {
    let mut window = builder.engine(Engine::Reference);
    if steps.1 < run_steps {
        window = window.step_limit(steps.1);
    }
    let from = Picos(steps.0.saturating_mul(window.profile().step_ps));
    let build = || {
        let mut sim = window.clone().build().map_err(|error| ScenarioError::Map(s40_mapping::MapError::Build { file: file.clone(), error }))?;
        if let Some(flag) = &interrupt {
            sim.set_interrupt(flag.clone());
        }
        Ok::<_, ReportError>(sim)
    };
    let mut replay = build()?;
    if steps.0 > 0 {
        match replay.cut_at(from) {
            Ok(cores) => {
                writers.trace.start_from(&cores);
                writers.vcd.start_from(&cores);
            }
            Err(_) if interrupt.as_ref().is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) => {
                return Ok((writers, Err(SimError::Interrupted { time: from })));
            }
            Err(why) => {
                writers.uncut = Some(why);
                replay = build()?;
            }
        }
    }
    let mut pair = (writers.trace, writers.vcd);
    let replayed = replay.run(&mut pair);
    (writers.trace, writers.vcd) = pair;
    Ok((writers, replayed))
}

/// `--trace-rows` checked before the run: a run without frame rows, or rows
/// past the frame, are refused without running (a run that stops early can
/// still lack them; the report says so then).
pub fn check_trace_rows(exp: &Experiment, w: TraceWindow) -> Result<(), ReportError> {
    let TraceWindow::Rows(from, to) = w else { return Ok(()) };
    rows_of((from, to), exp.scenario.frame_rows().unwrap_or(0))
}

/// Rows `from..to` of a frame of `rows` rows (0: a run without frame rows), or why not.
fn rows_of((from, to): (usize, usize), rows: usize) -> Result<(), ReportError> {
    let why = match rows {
        0 => "this run has no frame rows (a stereo run's depth stream has)".to_string(),
        n if from >= to || to > n => format!("the frame has rows 0..{n} (the first chip's band on a board)"),
        _ => return Ok(()),
    };
    Err(ReportError::Rows { from, to, why })
}

/// The trace window in steps, and what it covers, for the summary.
fn trace_window(w: TraceWindow, m: &Measured) -> Result<((u64, u64), String), ReportError> {
    let step = m.report.step_ps.max(1);
    let rows = &m.row_times;
    match w {
        TraceWindow::Steps(a, b) => Ok(((a, b), String::new())),
        TraceWindow::Rows(from, to) => {
            rows_of((from, to), rows.len())?;
            let start = rows[from..to].iter().map(|r| r.0).min().unwrap_or(0) / step;
            let end = rows[from..to].iter().map(|r| r.1).max().unwrap_or(0).div_ceil(step) + 1;
            Ok(((start, end.max(start + 1)), format!(" (rows {from} to {}: the first camera word in to the last depth word out)", to - 1)))
        }
        TraceWindow::Default if rows.len() > 2 => {
            let start = rows[2].0 / step;
            Ok(((start, start + DEFAULT_TRACE_STEPS), " (from row 2's first camera word, when every row ring holds a row; --trace-rows or --trace-from/--trace-to choose)".to_string()))
        }
        TraceWindow::Default => Ok(((0, DEFAULT_TRACE_STEPS), String::new())),
    }
}

/// The latency distributions and time series of `record` into `m`: the
/// document's `latency`, summary lines, and the files `latency.csv`,
/// `latency-histogram.csv`, `latency.png/.svg` and with windows
/// `series-cores.csv` and `series-links.csv`.
fn statistics(exp: &Experiment, m: &mut Measured, record: NocRecord, o: StatsOptions) -> Result<(), ReportError> {
    let step = m.report.step_ps.max(1);
    let tracks = tracks(exp);
    let links: Vec<LinkLatency> = record
        .links
        .iter()
        .filter_map(|((from, to), counts)| Some(LinkLatency { writer: tracks.peer(*from), reader: tracks.peer(*to), latency: Distribution::of(counts)? }))
        .collect();
    let pixel = Latency::pixels(&m.pixel_latency, step, o.warmup_steps.saturating_mul(step));
    let mut rows: Vec<LatencyRow<'_>> = pixel.iter().map(|d| LatencyRow { what: "pixel", writer: "camera", reader: "depth", dist: d }).collect();
    rows.extend(links.iter().map(|l| LatencyRow { what: "link", writer: &l.writer, reader: &l.reader, dist: &l.latency }));
    let csv = |e: String| ReportError::Picture(format!("csv: {e}"));
    let mut files = vec![("latency.csv".to_string(), s40_reports::tables::latency(&rows).map_err(csv)?), ("latency-histogram.csv".to_string(), s40_reports::tables::latency_histogram(&rows).map_err(csv)?)];
    let from = if o.warmup_steps > 0 { format!(", after a warm-up of {} steps", s40_reports::group(o.warmup_steps)) } else { String::new() };
    let mut pooled = s40_reports::noc::Counts::new();
    for c in record.links.values() {
        for (v, n) in c {
            *pooled.entry(*v).or_default() += n;
        }
    }
    let pooled = Distribution::of(&pooled);
    let pictured = match (&pixel, &pooled) {
        (Some(d), _) => Some(("camera to depth map, each pixel", d)),
        (None, Some(d)) => Some(("each word from its writer's arrival to the transfer, every link", d)),
        _ => None,
    };
    if let Some((what, d)) = pictured {
        let (png, svg) = s40_reports::plots::latency(&exp.scenario.title(), &format!("{what}{from}"), d).map_err(|e| ReportError::Picture(format!("plot: {e}")))?;
        files.push(("latency.png".into(), png));
        files.push(("latency.svg".into(), svg.into_bytes()));
    }
    let said = |d: &Distribution| format!("p50 {}, p90 {}, p99 {}, max {} steps", s40_reports::group(d.p50), s40_reports::group(d.p90), s40_reports::group(d.p99), s40_reports::group(d.max));
    if let Some(d) = &pixel {
        m.summary.lines.push(("latency".into(), format!("camera to depth map: {} over {} pixels{from}", said(d), s40_reports::group(d.count))));
    }
    if let (Some(d), Some(worst)) = (&pooled, links.iter().max_by_key(|l| (l.latency.p99, l.latency.count))) {
        m.summary.lines.push(("latency".into(), format!("words from writer to transfer: {} over {} links; the slowest at p99: {} -> {}, {}", said(d), links.len(), worst.writer, worst.reader, said(&worst.latency))));
    }
    if let Some(s) = &record.series {
        let chip = exp.scenario.chip();
        let board = chip.builder.board_shape();
        let at = (m.report.end_ps, step);
        files.push(("series-cores.csv".into(), s40_reports::tables::series_cores(s, at, &table_roles(chip), board).map_err(csv)?));
        files.push(("series-links.csv".into(), s40_reports::tables::series_links(s, at, &|(a, b)| (tracks.peer(*a), tracks.peer(*b))).map_err(csv)?));
        if s.of_windows > s.windows {
            let width = s.window_ps / step;
            m.summary.lines.push((
                "series".into(),
                format!("series-*.csv hold the first {} of the run's {} windows of {} steps (at most {}); a wider --stats-window covers the run", s40_reports::group(s.windows as u64), s40_reports::group(s.of_windows as u64), s40_reports::group(width), s40_reports::group(s40_reports::noc::MAX_WINDOWS as u64)),
            ));
        }
    }
    m.files.extend(files);
    if pixel.is_some() || !links.is_empty() {
        m.doc.latency = Some(Latency { pixel, links, warmup_steps: o.warmup_steps });
    }
    Ok(())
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
    files.extend(m.files.iter().map(|(n, _)| (n.clone(), describe(n).to_string())));
    let page = s40_reports::html::page(&s40_reports::html::Page { title: &title, facts: &m.summary.lines, figures: &m.figures, pictures, tables, files });
    dir.write("report.html", page.as_bytes()).map_err(output)?;
    let mut written: Vec<&str> = m.files.iter().map(|(n, _)| n.as_str()).collect();
    if traced {
        written.extend([trace_name, "trace.vcd", "utilisation.png", "utilisation.svg", "activity.png", "activity.svg"]);
    }
    remove_stale(dir, &written)
}

/// What a file of `Measured::files` is, for the page's list.
fn describe(name: &str) -> &'static str {
    match name {
        n if n.starts_with("critical-path") => "the critical path (--critical-path)",
        n if n.starts_with("latency") => "latency distributions: camera to depth map, each link's words",
        n if n.starts_with("series") => "time series in windows of --stats-window steps",
        _ => "written by the scenario",
    }
}

/// Report files only some runs write (traces, the kind's own pictures).
const OPTIONAL_FILES: [&str; 23] = [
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
    "latency.csv",
    "latency-histogram.csv",
    "latency.png",
    "latency.svg",
    "series-cores.csv",
    "series-links.csv",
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
