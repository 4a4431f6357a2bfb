//! The subcommands: load, check, run, print.

use crate::args::{Cli, Command, SweepCommand};
use crate::embedded::{Embedded, DEFAULT_NAME, DEFAULT_SCENARIO, DEMO_NAME, DEMO_RUN};
use crate::logging::{set_time, TraceEvents};
use anyhow::{bail, Context, Result};
use s40_asm::{assemble_with, disassemble, parse_number, AsmOptions, Symbols};
use s40_engine::{ChipProfile, DeviceKind, Engine, NoObserver, Observer, Picos, SimError};
use s40_isa::{Opcode, PortSet, Word};
use s40_mapping::{grid_map, Folder, ProgramSource};
use s40_scenarios::{Experiment, Inputs, Kinds, Measured};
use s40_reports::plots::Utilisation;
use s40_reports::trace::LastTransfers;
use s40_reports::write::{ReportDir, TempFile};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::io::Write;
use std::path::{Path, PathBuf};

/// How a command failed beyond bad input and the engine's own stops; each
/// has its exit code ([`crate::exit_code`]).
#[derive(Debug, thiserror::Error)]
pub enum Failure {
    /// Writing output (stdout or a report file) failed: exit code 1.
    #[error("cannot write output: {0}")]
    Output(std::io::Error),
    /// The output differs from the reference: exit code 6.
    #[error("{0}")]
    Mismatch(String),
    /// `s40 regress`: a pinned expectation changed: exit code 8.
    #[error("{0}")]
    Changed(String),
    /// A sweep ran, but some of its runs failed (their rows say why): exit code 7.
    #[error("{0}")]
    RunsFailed(String),
    /// A sweep was stopped by Ctrl-C or SIGTERM: exit code 130.
    #[error("{0}")]
    Interrupted(String),
}

/// Print `text` on stdout; a failed write (a full disk, a closed pipe) is an
/// [`Failure::Output`], never a panic.
pub fn out(text: &str) -> Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes()).and_then(|_| o.flush()).map_err(|e| Failure::Output(std::io::Error::new(e.kind(), format!("stdout: {e}"))).into())
}

/// Run the parsed command.
pub fn dispatch(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run { file, demo, data, placement, report, trace_from, trace_to, trace_max, trace_gz, theme, json, profile, step_limit, engine } => {
            let trace = (trace_from.unwrap_or(0), trace_to.unwrap_or(20_000));
            let traced = trace_from.is_some() || trace_to.is_some();
            let opts = RunOpts { json, profile, step_limit, engine: engine.into(), verbose: cli.verbose, data, placement, report, trace, trace_max_bytes: trace_max.saturating_mul(1 << 20), trace_gz, theme };
            check_trace_window(&opts)?;
            if traced && opts.report.is_none() {
                bail!("--trace-from and --trace-to need --report DIR: the trace is written into the report folder");
            }
            run(file.as_deref(), demo, &opts)
        }
        Command::Asm { file, constants, ports, words, fix_hazards } => asm(&file, &constants, &ports, words, fix_hazards),
        Command::Disasm { file } => disasm(&file),
        Command::Check { file, data } => check(&file, data.as_deref()),
        Command::Regress { bless, root, only, jobs, engine } => {
            let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
            crate::regress::regress(&root, bless, only.as_deref(), jobs, engine.into())
        }
        Command::Isa => out(&isa_table()),
        Command::Place(a) => crate::place::place(&a),
        Command::Sweep { merge: Some(SweepCommand::Merge { dirs, out }), .. } => crate::sweep::merge(&dirs, &out),
        Command::Sweep { merge: None, spec, out, jobs, fresh, report_each, shard, slurm, shards, partition, time, wait } => {
            let Some(spec) = spec else { bail!("s40 sweep: give a sweep file, or `s40 sweep merge DIR... --out DIR`") };
            let slurm = slurm.then_some(crate::sweep::SlurmOpts { shards, partition, time, wait });
            crate::sweep::sweep(&spec, &crate::sweep::SweepOpts { out, jobs, fresh, report_each, shard, slurm })
        }
    }
}

fn read(path: &Path) -> Result<String> {
    s40_mapping::files::read_text(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Options of `s40 run`.
#[derive(Debug)]
struct RunOpts {
    json: bool,
    profile: Option<String>,
    step_limit: Option<u64>,
    engine: s40_engine::Engine,
    verbose: u8,
    data: Option<PathBuf>,
    placement: Option<PathBuf>,
    report: Option<PathBuf>,
    trace: (u64, u64),
    trace_max_bytes: u64,
    trace_gz: bool,
    theme: s40_reports::heatmap::Theme,
}

/// The trace writers of a report folder, streaming into temporary files
/// that [`finish_report_obs`] renames (and that vanish if the run fails).
type Trace = s40_reports::trace::ChromeTrace<s40_reports::write::Stream>;
type Vcd = s40_reports::vcd::Vcd<std::io::BufWriter<std::fs::File>>;

fn core_names(grid: &s40_engine::Board, roles: &[s40_mapping::RoleInfo]) -> Vec<String> {
    grid.ids()
        .map(|id| match roles.iter().find(|r| r.core == id) {
            Some(r) => format!("{} {}", grid.name(id), r.role),
            None => format!("{} (idle)", grid.name(id)),
        })
        .collect()
}

/// Set on Ctrl-C (SIGINT), SIGTERM or SIGHUP; the handler is installed on
/// first use. The engine looks at it often enough to stop within
/// milliseconds, whatever the cores are doing.
pub(crate) fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed));
        flag
    })
    .clone()
}

/// Progress on stderr (indicatif draws nothing when stderr is not a
/// terminal): a bar with percentage, rate and ETA when the run's length can
/// be estimated (paced sources: the last word's time), else a spinner with
/// the simulated step.
#[derive(Debug)]
struct Progress {
    bar: indicatif::ProgressBar,
    events: u64,
    step_ps: u64,
    /// The estimated end, in steps.
    estimate: Option<u64>,
    /// The latest step seen: the direct engine hands out events of
    /// different cores out of time order, so a sample can be behind.
    step: u64,
}

impl Progress {
    fn new(step_ps: u64, devices: &[s40_engine::DeviceSetup]) -> Progress {
        let step_ps = step_ps.max(1);
        let estimate = devices
            .iter()
            .filter_map(|d| match &d.kind {
                DeviceKind::Source { words, interval, start } if interval.0 > 0 && !words.is_empty() => {
                    Some(start.0.saturating_add(interval.0.saturating_mul(words.len() as u64 - 1)) / step_ps)
                }
                _ => None,
            })
            .max()
            .filter(|&e| e > 0);
        let bar = match estimate {
            Some(e) => {
                let style = indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% of about {human_len} steps ({elapsed} so far), ETA {eta}, {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
                indicatif::ProgressBar::new(e).with_style(style)
            }
            None => indicatif::ProgressBar::new_spinner(),
        };
        bar.set_message("starting");
        Progress { bar, events: 0, step_ps, estimate, step: 0 }
    }

    /// Show the step and event count (every 2^18 events).
    #[cold]
    fn show(&mut self, event: &s40_engine::SimEvent) {
        let t = match *event {
            s40_engine::SimEvent::Suspend { time, .. } => time,
            s40_engine::SimEvent::Transfer { start, .. } => start,
        };
        self.step = self.step.max(t.0 / self.step_ps);
        let step = self.step;
        match self.estimate {
            Some(e) => {
                self.bar.set_position(step.min(e));
                self.bar.set_message(format!("{} events", s40_reports::group(self.events)));
            }
            None => {
                self.bar.set_message(format!("step {}, {} events", s40_reports::group(step), s40_reports::group(self.events)));
                self.bar.tick();
            }
        }
    }
}

impl Observer for Progress {
    #[inline]
    fn on_event(&mut self, event: &s40_engine::SimEvent) {
        self.events += 1;
        if self.events.is_multiple_of(1 << 18) {
            self.show(event);
        }
    }

    fn any_order(&self) -> bool {
        true
    }

    fn restart(&mut self) {
        self.events = 0;
        self.step = 0;
        self.bar.reset();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// The report observers: Perfetto trace, VCD, utilisation bins.
type ReportObs = (Trace, (Vcd, Utilisation));

/// The files the trace observers stream into.
#[derive(Debug)]
struct Streams {
    json: TempFile,
    vcd: TempFile,
    /// The trace's file name: `trace.json`, or `trace.json.gz`.
    trace_name: &'static str,
}

fn start_report_obs(dir: &ReportDir, o: &RunOpts, step_ps: u64, tracks: s40_reports::trace::Tracks) -> Result<(ReportObs, Streams)> {
    let trace_name = if o.trace_gz { "trace.json.gz" } else { "trace.json" };
    let json = dir.temp(trace_name).map_err(Failure::Output)?;
    let vcd = dir.temp("trace.vcd").map_err(Failure::Output)?;
    let (a, b) = o.trace;
    let (from, to) = (Picos(a.saturating_mul(step_ps)), Picos(b.saturating_mul(step_ps)));
    let (names, grid) = (tracks.cores.clone(), tracks.grid.clone());
    let stream = s40_reports::write::Stream::new(json.handle().map_err(Failure::Output)?, o.trace_gz);
    let t = s40_reports::trace::ChromeTrace::new(stream, from, to, tracks, o.trace_max_bytes);
    let v = s40_reports::vcd::Vcd::new(std::io::BufWriter::new(vcd.handle().map_err(Failure::Output)?), from, to, &names, grid, o.trace_max_bytes);
    Ok(((t, (v, Utilisation::new(names.len(), Picos(step_ps * 100)))), Streams { json, vcd, trace_name }))
}

/// Close the trace streams and commit them; the utilisation bins, the
/// trace's file name, and where each trace file stopped at its size limit.
fn finish_report_obs(obs: ReportObs, streams: Streams, step_ps: u64, max_bytes: u64) -> Result<(Utilisation, &'static str, Vec<(&'static str, u64)>)> {
    let (t, (v, u)) = obs;
    let cuts: Vec<(&'static str, u64)> =
        [(streams.trace_name, t.cut_at()), ("trace.vcd", v.cut_at())].into_iter().filter_map(|(name, cut)| cut.map(|at| (name, at.0 / step_ps.max(1)))).collect();
    for (name, at) in &cuts {
        let _ = writeln!(
            std::io::stderr(),
            "note: {name} stops at step {at}, where it reached --trace-max {} MB; narrow --trace-from/--trace-to or raise --trace-max",
            max_bytes >> 20
        );
    }
    let named = |name: &str, e: std::io::Error| Failure::Output(std::io::Error::new(e.kind(), format!("{name}: {e}")));
    t.finish().and_then(s40_reports::write::Stream::close).map_err(|e| named(streams.trace_name, e))?;
    v.finish().map_err(|e| named("trace.vcd", e))?;
    streams.json.commit().map_err(Failure::Output)?;
    streams.vcd.commit().map_err(Failure::Output)?;
    Ok((u, streams.trace_name, cuts))
}

/// Write summary.md/.json, the heatmap and the plots; the pictures, for the page.
fn write_report(
    dir: &ReportDir,
    (title, m): (&str, &Measured),
    grid: &s40_engine::Board,
    (roles, relays): (&[s40_mapping::RoleInfo], &[s40_mapping::Relay]),
    util: Option<Utilisation>,
    theme: s40_reports::heatmap::Theme,
) -> Result<Vec<(String, s40_reports::html::Picture)>> {
    let roles: Vec<s40_reports::summary::CoreRole> = roles
        .iter()
        .map(|x| s40_reports::summary::CoreRole { core: x.core.0, name: grid.name(x.core), role: x.role.clone(), program: x.program.clone() })
        .collect();
    let relays: Vec<s40_engine::CoreId> = relays.iter().map(|x| x.core).collect();
    let (figures, r) = (&m.figures, &m.report);
    let facts = &m.summary.lines;
    write_file(dir, "summary.md", s40_reports::summary::markdown(title, facts, figures, r, &roles).as_bytes())?;
    // The run document, as `--json` prints it (README, "Run documents").
    write_file(dir, "summary.json", (serde_json::to_string_pretty(&m.json)? + "\n").as_bytes())?;
    let heat = |e: String| anyhow::anyhow!("heatmap: {e}");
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
    write_file(dir, "heatmap.png", &png)?;
    write_file(dir, "heatmap.svg", svg.as_bytes())?;
    let mut pictures = vec![("heatmap".to_string(), s40_reports::html::Picture::Svg(svg))];
    let plot = |e: String| anyhow::anyhow!("plot: {e}");
    let mut plots = vec![
        ("power", s40_reports::plots::power(title, r, &roles).map_err(plot)?),
        ("ports", s40_reports::plots::ports(title, r, grid, &roles).map_err(plot)?),
    ];
    if let Some(u) = util {
        let u = u.finish(Picos(r.end_ps));
        plots.push(("utilisation", s40_reports::plots::utilisation(title, r, &u, &roles).map_err(plot)?));
        plots.push(("activity", s40_reports::plots::activity_map(title, r.step_ps, &u, &roles, theme).map_err(plot)?));
    }
    for (name, (png, svg)) in plots {
        write_file(dir, &format!("{name}.png"), &png)?;
        write_file(dir, &format!("{name}.svg"), svg.as_bytes())?;
        pictures.push((name.to_string(), s40_reports::html::Picture::Svg(svg)));
    }
    Ok(pictures)
}

fn load_profile(p: &str) -> Result<ChipProfile> {
    Ok(if ChipProfile::builtin_names().any(|n| n == p) {
        ChipProfile::builtin(p)?
    } else {
        let text = s40_mapping::files::read_text(Path::new(p)).map_err(s40_mapping::not_a_profile).with_context(|| format!("--profile: cannot read {p}"))?;
        ChipProfile::from_json(p, &text)?
    })
}

/// Write a report file atomically; the error names the path.
pub(crate) fn write_file(dir: &ReportDir, name: &str, bytes: &[u8]) -> Result<()> {
    dir.write(name, bytes).map_err(|e| Failure::Output(e).into())
}

/// Take the report folder, if one was asked for. Done after the chip is
/// built, so refused input writes nothing.
fn claim_report(o: &RunOpts) -> Result<Option<ReportDir>> {
    o.report.as_deref().map(|d| ReportDir::claim(d).map_err(|e| Failure::Output(e).into())).transpose()
}

/// Check the trace window before anything runs.
fn check_trace_window(o: &RunOpts) -> Result<()> {
    let (a, b) = o.trace;
    if a >= b {
        bail!("--trace-from {a} is not before --trace-to {b}: the trace window would be empty");
    }
    Ok(())
}

/// The file `s40 run` or `s40 check` was given (or the built-in one), read.
struct Input {
    name: String,
    text: String,
    files: Box<dyn ProgramSource>,
    base: PathBuf,
}

fn input(file: Option<&Path>, demo: bool) -> Result<Input> {
    Ok(match file {
        Some(path) => {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            Input { name: path.display().to_string(), text: read(path)?, files: Box::new(Folder { base: base.clone() }), base }
        }
        None if demo => Input { name: DEMO_NAME.to_string(), text: DEMO_RUN.to_string(), files: Box::new(Embedded), base: PathBuf::new() },
        None => Input { name: DEFAULT_NAME.to_string(), text: DEFAULT_SCENARIO.to_string(), files: Box::new(Embedded), base: PathBuf::new() },
    })
}

fn load(i: &Input, data: Option<&Path>) -> Result<Experiment> {
    let inputs = Inputs { data, ..Inputs::new(i.files.as_ref(), &i.base) };
    Ok(Experiment::load(&i.name, &i.text, inputs, &Kinds::builtin())?)
}

/// `i` with its scenario's placement replaced by `placement`.
fn with_placement(mut i: Input, placement: &Path) -> Result<Input> {
    if s40_mapping::file_kind(&i.name, &i.text)? != s40_mapping::FileKind::Scenario {
        bail!("--placement replaces a scenario's placement, but {} is not a scenario", i.name);
    }
    if !placement.is_file() {
        bail!("--placement {}: no such file", placement.display());
    }
    i.text = s40_scenarios::experiment::on_placement(&i.name, &i.text, placement)?;
    Ok(i)
}

fn run(file: Option<&Path>, demo: bool, o: &RunOpts) -> Result<()> {
    let mut i = input(file, demo)?;
    if let Some(p) = &o.placement {
        i = with_placement(i, p)?;
    }
    let mut exp = load(&i, o.data.as_deref())?;
    if let Some(p) = &o.profile {
        exp.set_profile(load_profile(p)?)?;
    }
    if let Some(n) = o.step_limit {
        exp.set_step_limit(n);
    }
    exp.set_engine(o.engine);
    // Built before the report folder is taken, so refused input writes nothing.
    let mut sim = exp.build()?;
    let chip = exp.scenario.chip();
    if let Some(d) = chip.builder.devices().iter().find(|d| matches!(&d.kind, DeviceKind::Source { words, .. } if words.is_empty())) {
        bail!(
            "{}: device `{}` is a source with no words, so nothing would run; a scenario fills this placement's inputs: run a scenario file that names it",
            i.name,
            d.name
        );
    }
    sim.set_interrupt(interrupt_flag());
    let report_dir = claim_report(o)?;
    let step = sim.profile().step_ps;
    let grid = sim.board().clone();
    crate::logging::set_step(step);
    tracing::info!(
        target: "s40::run",
        "{}: {} on profile {}, {}, {}",
        i.name,
        plural(chip.roles.len() - chip.relays.len(), "role"),
        sim.profile().name,
        plural(chip.relays.len(), "relay"),
        plural(chip.builder.devices().len(), "device")
    );
    for r in &chip.roles {
        tracing::debug!(target: "s40::run", "core {}: {} from {}, {} of 64 words", grid.label(r.core), r.role, r.program, r.words);
    }
    for l in &chip.links {
        tracing::debug!(target: "s40::run", "link {} through cores {}", l.name, l.path.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(" "));
    }
    let tracks = || s40_reports::trace::Tracks {
        title: exp.scenario.title(),
        cores: core_names(&grid, &chip.roles),
        devices: chip.builder.devices().iter().map(|d| d.name.clone()).collect(),
        grid: grid.clone(),
    };
    let mut traced = None;
    let m = match &report_dir {
        Some(dir) => {
            let (obs, streams) = start_report_obs(dir, o, step, tracks())?;
            let (trace, (vcd, util)) = obs;
            // The whole run on the engine asked for: the utilisation and each
            // core's latest transfer take events in any order.
            let mut whole = (Progress::new(step, chip.builder.devices()), (util, LastTransfers::new(grid.len())));
            let mut m = exp.run_on(sim, &mut whole);
            if o.trace.0 >= m.report.steps && m.stop.is_none() {
                bail!("--trace-from {}: the run ended at step {}, so the trace window holds nothing; nothing written", o.trace.0, s40_reports::group(m.report.steps));
            }
            // The trace writers need events in time order: the run again on
            // the reference engine, to the window's end.
            let mut window = chip.builder.clone().engine(Engine::Reference);
            if o.trace.1 < m.report.steps {
                window = window.step_limit(o.trace.1);
            }
            let mut replay = window.build()?;
            replay.set_interrupt(interrupt_flag());
            let mut writers = (trace, vcd);
            let replayed = replay.run(&mut writers);
            // A run stopped by Ctrl-C writes its partial report, traces as far as they got;
            // one stopped while only its trace was being written writes nothing.
            if matches!(replayed, Err(SimError::Interrupted { .. })) && !matches!(m.stop, Some(SimError::Interrupted { .. })) {
                return Err(Failure::Interrupted("interrupted while writing the trace; nothing written".into()).into());
            }
            let (mut trace, vcd) = writers;
            let (_, (util, last)) = whole;
            trace.close_at_window_end(|c, since| last.moves_after(c, since));
            let (util, name, cuts) = finish_report_obs((trace, (vcd, util)), streams, step, o.trace_max_bytes)?;
            traced = Some((util, name));
            m
                .summary
                .lines
                .extend(cuts.iter().map(|(file, at)| ("trace".to_string(), format!("{file} stops at step {}, where it reached --trace-max {} MB", s40_reports::group(*at), o.trace_max_bytes >> 20))));
            if !cuts.is_empty() {
                m.json["trace_cut_at_step"] = cuts.iter().map(|(file, at)| (file.to_string(), serde_json::Value::from(*at))).collect::<serde_json::Map<_, _>>().into();
            }
            m
        }
        None if o.verbose >= 3 => {
            exp.run_on(sim, &mut TraceEvents(tracks()))
        }
        None => exp.run_on(sim, &mut (Progress::new(step, chip.builder.devices()), NoObserver)),
    };
    set_time(m.report.end_ps);
    tracing::info!(target: "s40::run", "{}: {} steps, {} opcodes, {} words moved, {:.2} mW, fingerprint {}, engine {}", s40_scenarios::experiment::status(m.stop.as_ref()), s40_reports::group(m.report.steps), s40_reports::group(m.report.ops), s40_reports::group(m.report.transfers), m.report.power_mw, m.report.fingerprint, m.report.engine);
    let text = m.summary.text();
    if let Some(dir) = &report_dir {
        write_outputs(dir, &exp, &m, traced, o.theme)?;
    }
    out(&if o.json { serde_json::to_string_pretty(&m.json)? + "\n" } else { text })?;
    if let Some(dir) = &report_dir {
        let _ = writeln!(std::io::stderr(), "report written to {} (open report.html)", dir.path().display());
    }
    match (m.stop, m.mismatch) {
        (Some(e), _) => Err(e.into()),
        (None, Some(why)) => Err(Failure::Mismatch(why).into()),
        (None, None) => Ok(()),
    }
}

/// A run's report folder without traces (what `s40 sweep --report-each`
/// keeps of every run).
pub(crate) fn write_run_report(path: &Path, exp: &Experiment, m: &Measured) -> Result<()> {
    let dir = ReportDir::claim(path).map_err(Failure::Output)?;
    write_outputs(&dir, exp, m, None, s40_reports::heatmap::Theme::Dark)
}

/// Everything a report folder gets from a measured run: the kind's own
/// files, the summary, the figures, the pictures.
fn write_outputs(dir: &ReportDir, exp: &Experiment, m: &Measured, traced: Option<(Utilisation, &str)>, theme: s40_reports::heatmap::Theme) -> Result<()> {
    let (util, trace_name) = match traced {
        Some((u, name)) => (Some(u), name),
        None => (None, ""),
    };
    for (name, bytes) in &m.files {
        write_file(dir, name, bytes)?;
    }
    write_file(dir, "summary.txt", m.summary.text().as_bytes())?;
    let status = s40_scenarios::experiment::status(m.stop.as_ref());
    let title = match (&m.stop, exp.scenario.title()) {
        (None, t) if t == exp.file => t,
        (None, t) => format!("{t} ({})", exp.file),
        (Some(_), t) if t == exp.file => format!("{t}, {status}"),
        (Some(_), t) => format!("{t} ({}), {status}", exp.file),
    };
    let chip = exp.scenario.chip();
    let traced = util.is_some();
    let tables = write_tables(dir, m, chip)?;
    let mut pictures = write_report(dir, (&title, m), chip.builder.board_shape(), (&chip.roles, &chip.relays), util, theme)?;
    for (name, bytes) in &m.files {
        let stem = name.rsplit_once('.').map_or(name.as_str(), |(s, _)| s).to_string();
        match name.rsplit_once('.').map(|(_, e)| e) {
            Some("svg") => pictures.push((stem, s40_reports::html::Picture::Svg(String::from_utf8_lossy(bytes).into_owned()))),
            Some("png") if !m.files.iter().any(|(n, _)| n == &format!("{stem}.svg")) => pictures.push((stem, s40_reports::html::Picture::Png(bytes.clone()))),
            _ => {}
        }
    }
    let mut files: Vec<(String, String)> = vec![];
    if traced {
        files.push((trace_name.into(), "Chrome trace: open it in ui.perfetto.dev or chrome://tracing".into()));
        files.push(("trace.vcd".into(), "value-change dump: open it in GTKWave".into()));
    }
    files.push(("summary.json".into(), "the run document (schema s40-run/1)".into()));
    files.push(("summary.md".into(), "this summary as Markdown".into()));
    files.extend(tables.iter().map(|(n, _)| (n.clone(), "CSV".to_string())));
    files.extend(m.files.iter().map(|(n, _)| (n.clone(), "written by the scenario".to_string())));
    let page = s40_reports::html::page(&s40_reports::html::Page { title: &title, facts: &m.summary.lines, figures: &m.figures, pictures, tables, files });
    write_file(dir, "report.html", page.as_bytes())?;
    // Files an earlier run left in this folder that this one does not write
    // would mix two runs: they go.
    let mut written: Vec<&str> = m.files.iter().map(|(n, _)| n.as_str()).collect();
    if traced {
        written.extend([trace_name, "trace.vcd", "utilisation.png", "utilisation.svg", "activity.png", "activity.svg"]);
    }
    for stale in OPTIONAL_FILES.iter().filter(|f| !written.contains(f)) {
        let path = dir.path().join(stale);
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|e| Failure::Output(std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))))?;
        }
    }
    Ok(())
}

/// Report files only some runs write (traces, the kind's own pictures).
const OPTIONAL_FILES: [&str; 12] = [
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
];

/// Write roles.csv, links.csv and cores.csv; their names and bytes, in that order.
fn write_tables(dir: &ReportDir, m: &Measured, chip: &s40_mapping::LoadedRun) -> Result<Vec<(String, Vec<u8>)>> {
    let profile = chip.builder.profile();
    let roles = s40_scenarios::experiment::table_roles(chip);
    let links: Vec<s40_reports::tables::LinkRow> = chip
        .links
        .iter()
        .map(|l| s40_reports::tables::LinkRow { name: l.name.clone(), writer: l.ends.0.clone(), reader: l.ends.1.clone(), path: l.path.clone() })
        .collect();
    let table = |e: String| anyhow::anyhow!("csv: {e}");
    let tables = vec![
        ("roles.csv".to_string(), s40_reports::tables::roles(&m.report, &roles).map_err(table)?),
        ("links.csv".to_string(), s40_reports::tables::links(&m.report, chip.builder.board_shape(), (profile.classes.memory.ps, profile.serdes_word().0), &links).map_err(table)?),
        ("cores.csv".to_string(), s40_reports::tables::cores(&m.report, &roles, chip.builder.board_shape()).map_err(table)?),
    ];
    for (name, bytes) in &tables {
        write_file(dir, name, bytes)?;
    }
    Ok(tables)
}

fn check(path: &Path, data: Option<&Path>) -> Result<()> {
    let i = input(Some(path), false)?;
    if s40_engine::json::object(&i.name, &i.text).is_ok_and(|o| o.contains_key("base")) {
        bail!("{}: a sweep file; `s40 sweep {}` runs it (`s40 check` takes its base and placements)", i.name, i.name);
    }
    let mut exp = load(&i, data)?;
    exp.build()?;
    // Plain links say no direction: a short run shows which way words go.
    exp.set_step_limit(CHECK_STEPS);
    let observed = exp.run().ok().map(|m| m.report);
    let chip = exp.scenario.chip();
    let profile = chip.builder.profile().clone();
    let board = chip.builder.board_shape();
    let core_width = if board.is_board() { 5 } else { 3 };
    let mut s = format!(
        "{}: valid; {}, {} on profile {}\n\n",
        i.name,
        plural(chip.roles.len() - chip.relays.len(), "role"),
        plural(chip.relays.len(), "relay"),
        profile.name
    );
    s.push_str(&grid_map(&profile, chip));
    s.push_str("(`~N`: a relay on core N; `.`: a core without a program)\n");
    s.push_str("\nroles:\n");
    for r in &chip.roles {
        s.push_str(&format!("  {:<24} core {:<w$} {} ({} words)\n", r.role, board.name(r.core), r.program, r.words, w = core_width));
    }
    if !chip.links.is_empty() {
        s.push_str("links:\n");
        for l in &chip.links {
            let mut cores: Vec<String> = l.path.iter().map(|&c| board.name(c)).collect();
            let relays = l.path.len().saturating_sub(2);
            let mut name = l.name.clone();
            // `>` where the link says which way words go, or the short run saw them go.
            let sep = match (l.name.contains(" -> "), observed.as_ref().and_then(|r| written(r, board, &l.path))) {
                (true, _) => " > ",
                (false, Some((true, false))) => " > ",
                (false, Some((false, true))) => {
                    cores.reverse();
                    name = name.split(" -- ").collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join(" -- ");
                    " > "
                }
                (false, Some((true, true))) => " <> ",
                _ => " - ",
            };
            s.push_str(&format!("  {:<36} cores {}{}\n", name, cores.join(sep), if relays > 0 { format!(" ({})", plural(relays, "relay")) } else { String::new() }));
        }
        if chip.links.iter().any(|l| !l.name.contains(" -> ")) {
            s.push_str(&format!(
                "  (a plain `--` link says no direction: `>` shows the way words went in the first {} steps of a run, `-` that none moved)\n",
                s40_reports::group(CHECK_STEPS)
            ));
        }
    }
    let devices = chip.builder.devices();
    if !devices.is_empty() {
        s.push_str("devices:\n");
        for d in devices {
            let what = match &d.kind {
                DeviceKind::Source { words, interval, .. } if interval.0 > 0 => format!("source, {} words, one every {} ps", s40_reports::group(words.len() as u64), s40_reports::group(interval.0)),
                DeviceKind::Source { words, .. } => format!("source, {} words, all at once", s40_reports::group(words.len() as u64)),
                DeviceKind::Sink { interval, .. } if interval.0 > 0 => format!("sink, one word every {} ps", s40_reports::group(interval.0)),
                DeviceKind::Sink { .. } => "sink".to_string(),
            };
            s.push_str(&format!("  {:<24} core {:<w$} {:<6} {what}\n", d.name, board.name(d.core), d.side.name(), w = core_width));
        }
    }
    out(&s)
}

/// Steps `s40 check` runs to see which way the plain links carry words.
const CHECK_STEPS: u64 = 200_000;

/// Whether the first and the last core of a link `path` wrote into it, in a run reported by `r`.
fn written(r: &s40_engine::ChipReport, grid: &s40_engine::Board, path: &[s40_engine::CoreId]) -> Option<(bool, bool)> {
    let wrote = |a: s40_engine::CoreId, b: s40_engine::CoreId| {
        let side = grid.side_towards(a, b)?;
        Some(r.cores[a.0 as usize].words_by_port.get(grid.port_of(a, side).name()).is_some_and(|w| w.words_out > 0))
    };
    let n = path.len();
    (n >= 2).then_some(())?;
    Some((wrote(path[0], path[1])?, wrote(path[n - 1], path[n - 2])?))
}

/// "1 relay", "2 relays".
pub(crate) fn plural(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

/// Parse `NAME=VALUE` pairs.
fn pairs<'a>(items: &'a [String], what: &str) -> Result<Vec<(&'a str, &'a str)>> {
    items
        .iter()
        .map(|s| s.split_once('=').with_context(|| format!("--{what} `{s}`: expected NAME=VALUE")))
        .collect()
}

fn asm(file: &Path, constants: &[String], ports: &[String], words: bool, fix_hazards: bool) -> Result<()> {
    let src = read(file)?;
    let mut symbols = Symbols::default();
    for (k, v) in pairs(constants, "const")? {
        let n = parse_number(v).with_context(|| format!("--const {k}={v}: `{v}` is not a number"))?;
        symbols.constants.insert(k.to_string(), n);
    }
    for (k, v) in pairs(ports, "port")? {
        let addr = PortSet::from_name(v)
            .map(PortSet::addr)
            .or_else(|| parse_number(v).and_then(|n| u16::try_from(n).ok()).filter(|&a| a <= 0x3FF))
            .with_context(|| format!("--port {k}={v}: `{v}` is not a port name or an address 0 to 0x3FF"))?;
        symbols.ports.insert(k.to_string(), addr);
    }
    let p = assemble_with(&file.display().to_string(), &src, &symbols, &AsmOptions { fix_hazards })?;
    let warnings: String = p.warnings().iter().map(|w| format!("warning: {w}\n")).collect();
    let _ = std::io::stderr().write_all(warnings.as_bytes());
    if words {
        let text: String = p.image().iter().map(|w| format!("{:05X}\n", w.get())).collect();
        out(&text)
    } else {
        out(&p.listing())
    }
}

fn disasm(file: &Path) -> Result<()> {
    let text = read(file)?;
    let mut words = vec![];
    for (n, line) in text.lines().enumerate() {
        let line = line.split('\\').next().unwrap_or("");
        for tok in line.split_whitespace() {
            let v = u32::from_str_radix(tok.trim_start_matches("0x"), 16)
                .ok()
                .and_then(Word::new)
                .with_context(|| format!("{}:{}: `{tok}` is not an 18-bit hex word", file.display(), n + 1))?;
            words.push(v);
        }
    }
    if words.is_empty() {
        bail!("{}: no words", file.display());
    }
    out(&disassemble(&words))
}

/// The opcode table, from the ISA definition.
pub fn isa_table() -> String {
    let mut s = String::from("code  name   old    class    slot3  address  effect\n");
    for op in Opcode::ALL {
        s.push_str(&format!(
            "0x{:02X}  {:<6} {:<6} {:<8} {:<6} {:<8} {}\n",
            op.code(),
            op.name(),
            op.old_name().unwrap_or(""),
            op.class().name(),
            if op.fits_slot3() { "yes" } else { "" },
            if op.takes_address() { "yes" } else { "" },
            op.summary()
        ));
    }
    s
}
