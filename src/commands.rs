//! The subcommands: load, check, run, print.

use crate::args::{Cli, Command, SweepCommand};
use crate::embedded::{Embedded, DEFAULT_NAME, DEFAULT_SCENARIO, DEMO_NAME, DEMO_RUN};
use crate::logging::{set_time, TraceEvents};
use anyhow::{bail, Context, Result};
use s40_asm::{assemble_with, disassemble, parse_number, AsmOptions, Symbols};
use s40_engine::{ChipProfile, DeviceKind, NoObserver, Observer};
use s40_isa::{Opcode, PortSet, Word};
use s40_mapping::{grid_map, FileKind, Folder, InputFile, ProgramSource};
use s40_engine::Picos;
use s40_scenarios::analysis::WhatIf;
use s40_scenarios::{Experiment, Inputs, Kinds};
use s40_reports::write::ReportDir;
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
    /// A sweep's table lacks rows of some of its runs (a shard not merged,
    /// an array task that never ran): exit code 9.
    #[error("{0}")]
    RowsMissing(String),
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
        Command::Run { file, demo, data, placement, report, trace_from, trace_to, trace_rows, stats_window, warmup, trace_max, trace_gz, theme, json, profile, step_limit, hazards, engine, threads, critical_path, what_if, verify, record, dump_on_stop } => {
            use s40_scenarios::report::{TraceWindow, DEFAULT_TRACE_STEPS};
            let trace = match (trace_from, trace_to, trace_rows) {
                (_, _, Some((a, b))) => TraceWindow::Rows(a, b),
                (None, None, None) => TraceWindow::Default,
                (a, b, None) => TraceWindow::Steps(a.unwrap_or(0), b.unwrap_or(a.unwrap_or(0).saturating_add(DEFAULT_TRACE_STEPS))),
            };
            let stats = s40_scenarios::report::StatsOptions { window_steps: stats_window, warmup_steps: warmup.unwrap_or(0) };
            let traced = trace_from.is_some() || trace_to.is_some() || trace_rows.is_some() || stats_window.is_some() || warmup.is_some();
            let what_if = what_if.iter().map(|w| w.parse()).collect::<Result<Vec<WhatIf>, _>>()?;
            let analysis = (critical_path || !what_if.is_empty()).then_some(Analysis { critical_path, what_if, verify });
            if verify && analysis.as_ref().is_none_or(|a| a.what_if.is_empty()) {
                bail!("--verify reruns a --what-if: give one");
            }
            if analysis.as_ref().is_some_and(|a| !a.what_if.is_empty()) && (json || report.is_some()) {
                bail!("--what-if prints its own summary: it does not go with --json or --report (run those separately)");
            }
            if critical_path && json {
                bail!("--critical-path prints its own summary: it does not go with --json (with --report it goes into the report folder)");
            }
            if (record.is_some() || dump_on_stop.is_some()) && (report.is_some() || analysis.is_some()) {
                bail!("--record and --dump-on-stop go with a plain run: not with --report, --critical-path or --what-if (run those separately)");
            }
            let opts = RunOpts { json, profile, step_limit, hazards, engine: engine.into(), threads: threads.into(), verbose: cli.verbose, data, placement, report, trace, stats, trace_max_bytes: trace_max.saturating_mul(1 << 20), trace_gz, theme, analysis, record, dump_on_stop };
            check_trace_window(&opts)?;
            if traced && opts.report.is_none() {
                bail!("--trace-from, --trace-to, --trace-rows, --stats-window and --warmup need --report DIR: the trace and the statistics are written into the report folder");
            }
            run(file.as_deref(), demo, &opts)
        }
        Command::Asm { file, constants, ports, words, fix_hazards } => asm(&file, &constants, &ports, words, fix_hazards),
        Command::Disasm { file } => disasm(&file),
        Command::Check { file, data } => check(&file, data.as_deref()),
        Command::Regress { bless, root, only, skip, jobs, engine, threads } => {
            let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
            let choice = crate::regress::Choice { only: only.as_deref(), skip: &skip };
            crate::regress::regress(&root, bless, choice, jobs, (engine.into(), threads.into()))
        }
        Command::Debug { file, commands, json, data, placement, profile, step_limit, replay, role, core, with } => {
            let opts = crate::debug::DebugOpts { file, commands, json, data, placement, profile, step_limit };
            match replay {
                Some(rec) => crate::debug::debug_replay(&rec, &crate::debug::Pick { role, core, with }, &opts),
                None => crate::debug::debug(&opts),
            }
        }
        Command::Replay { recording, role, core, with, json, data } => crate::debug::replay(&recording, &crate::debug::Pick { role, core, with }, json, data.as_deref()),
        Command::Isa => out(&isa_table()),
        Command::Schema => out(&s40_scenarios::document::json_schema()),
        Command::Place(a) => crate::place::place(&a),
        Command::Sweep { merge: Some(SweepCommand::Merge { dirs, out, metric }), .. } => crate::sweep::merge(&dirs, &out, metric.as_deref()),
        Command::Sweep { merge: None, spec, out, jobs, fresh, report_each, shard, slurm, shards, partition, time, wait, cpus_per_task, mem, account, qos, sbatch, dry_run, max_runs, metric } => {
            let Some(spec) = spec else { bail!("s40 sweep: give a sweep file, or `s40 sweep merge DIR... --out DIR`") };
            let asked = cpus_per_task.is_some() || mem.is_some() || account.is_some() || qos.is_some() || !sbatch.is_empty() || wait || partition.is_some() || time.is_some();
            if asked && !slurm {
                bail!("--wait, --partition, --time, --cpus-per-task, --mem, --account, --qos and --sbatch go with --slurm");
            }
            let slurm = slurm.then_some(crate::sweep::SlurmOpts { shards, partition, time, wait, cpus_per_task, mem, account, qos, sbatch });
            crate::sweep::sweep(&spec, &crate::sweep::SweepOpts { out, jobs, fresh, report_each, shard, slurm, dry_run, max_runs, metric })
        }
    }
}

pub(crate) fn read(path: &Path) -> Result<String> {
    s40_mapping::files::read_text(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Options of `s40 run`.
#[derive(Debug)]
struct RunOpts {
    json: bool,
    profile: Option<String>,
    step_limit: Option<u64>,
    hazards: Option<s40_engine::HazardCheck>,
    engine: s40_engine::Engine,
    /// Threads for a board on the direct engine.
    threads: usize,
    verbose: u8,
    data: Option<PathBuf>,
    placement: Option<PathBuf>,
    report: Option<PathBuf>,
    trace: s40_scenarios::report::TraceWindow,
    stats: s40_scenarios::report::StatsOptions,
    trace_max_bytes: u64,
    trace_gz: bool,
    theme: s40_reports::heatmap::Theme,
    analysis: Option<Analysis>,
    /// Record every port access here (`s40 replay` reads it).
    record: Option<PathBuf>,
    /// On a bad stop, write every core's state to these files (.json, .txt).
    dump_on_stop: Option<PathBuf>,
}

/// What `--critical-path` and `--what-if` ask of a run.
#[derive(Debug)]
struct Analysis {
    critical_path: bool,
    what_if: Vec<WhatIf>,
    verify: bool,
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
/// the simulated step. It takes no events, only the engine's now-and-then
/// times ([`Observer::on_progress`]).
#[derive(Debug)]
pub(crate) struct Progress {
    bar: indicatif::ProgressBar,
    /// Times told so far.
    told: u64,
    step_ps: u64,
    /// The estimated end, in steps.
    estimate: Option<u64>,
    /// The latest step seen: the direct engine runs its cores apart, so a
    /// time told can be behind an earlier one.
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
                let style = indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% of about {human_len} steps ({elapsed} so far), ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
                indicatif::ProgressBar::new(e).with_style(style)
            }
            None => indicatif::ProgressBar::new_spinner(),
        };
        if estimate.is_none() {
            bar.set_message("starting");
        }
        Progress { bar, told: 0, step_ps, estimate, step: 0 }
    }

    /// A spinner that turns on its own, for a board that may run on up to
    /// `threads` threads (which tell no observer anything).
    fn threaded(step_ps: u64, threads: usize) -> Progress {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.set_message(format!("running, up to {threads} threads"));
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        Progress { bar, told: 0, step_ps: step_ps.max(1), estimate: None, step: 0 }
    }
}

impl Observer for Progress {
    fn on_event(&mut self, _: &s40_engine::SimEvent) {}

    fn any_order(&self) -> bool {
        true
    }

    fn restart(&mut self) {
        self.told = 0;
        self.step = 0;
        self.bar.reset();
    }

    fn ignores_events(&self) -> bool {
        true
    }

    /// Show the step, at every 16th time told (about every 65,000 cores
    /// handled or events).
    fn on_progress(&mut self, time: s40_engine::Picos) {
        self.step = self.step.max(time.0 / self.step_ps);
        self.told += 1;
        if !self.told.is_multiple_of(16) {
            return;
        }
        match self.estimate {
            Some(e) => self.bar.set_position(self.step.min(e)),
            None => {
                self.bar.set_message(format!("step {}", s40_reports::group(self.step)));
                self.bar.tick();
            }
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Why a run asked for threads (`-j`) took one, if it did: `engine` is the
/// report's, which names the threads a run took.
fn one_thread_why(o: &RunOpts, grid: &s40_engine::Board, engine: &str) -> Option<&'static str> {
    if o.threads < 2 || engine.contains("threads") {
        return None;
    }
    if o.report.is_some() && matches!(o.trace, s40_scenarios::report::TraceWindow::Steps(..)) && !grid.is_board() {
        // The trace window's replay took the second thread.
        return None;
    }
    Some(match () {
        _ if !grid.is_board() => "threads are for boards, a group of chips each",
        _ if o.report.is_some() || o.analysis.is_some() || o.record.is_some() || o.dump_on_stop.is_some() || o.verbose >= 3 => {
            "--report, --critical-path, --what-if, --record, --dump-on-stop and -vvv watch the run's events in one thread"
        }
        _ if engine.starts_with("reference (") => "the direct engine handed the run to the reference engine (the document's `engine` says why)",
        _ if engine != "direct" => "threads are for the direct engine, and this run is on the reference engine",
        _ => "a link of the placement joins all its chips (a chain over SerDes is not cut between threads)",
    })
}

/// Where `s40 run` caches figures that cost a run of their own (a split
/// frame's one-chip baseline): `$S40_CACHE_DIR` (`off`: nowhere), else
/// `$XDG_CACHE_HOME/s40`, else `~/.cache/s40`.
fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    match var("S40_CACHE_DIR") {
        Some(d) if d.as_os_str() == "off" => None,
        Some(d) => Some(d),
        None => var("XDG_CACHE_HOME").map(|x| x.join("s40")).or_else(|| var("HOME").map(|h| h.join(".cache").join("s40"))),
    }
}

pub(crate) fn load_profile(p: &str) -> Result<ChipProfile> {
    Ok(if ChipProfile::builtin_names().any(|n| n == p) {
        ChipProfile::builtin(p)?
    } else {
        let text = s40_mapping::files::read_text(Path::new(p)).map_err(s40_mapping::not_a_profile).with_context(|| format!("--profile: cannot read {p}"))?;
        ChipProfile::from_json(p, &text)?
    })
}

/// Run `sim` with its graph recorded; print the summary, then the critical
/// path and sensitivity, or the what-if estimates (and their reruns).
fn analyse(a: &Analysis, exp: &Experiment, sim: s40_engine::Simulation) -> Result<()> {
    let chip = exp.scenario.chip();
    s40_scenarios::analysis::check(chip, &a.what_if)?;
    let t0 = std::time::Instant::now();
    let (m, graph) = exp.run_recorded(sim, &mut NoObserver);
    let recorded_s = t0.elapsed().as_secs_f64();
    let graph = match (&m.stop, graph) {
        (None, Some(g)) => g,
        (Some(e), _) => bail!("{}: the run stopped ({}), so it has no end to explain or re-time; --critical-path and --what-if need a run that finishes", exp.file, e.to_string().lines().next().unwrap_or("stopped")),
        (None, None) => bail!("{}: no graph was recorded", exp.file),
    };
    let step = m.report.step_ps.max(1);
    let steps = |t: Picos| s40_reports::group(t.0.div_ceil(step));
    let mut s = m.summary.text();
    if let (Some(why), false) = (graph.inexact(), a.critical_path) {
        s += &format!("note      the estimates below are not exact: {why}; a rerun can differ\n");
    }
    s += &format!("graph     {} accesses recorded, {} MB, in {recorded_s:.2} s\n", s40_reports::group(graph.accesses() as u64), graph.bytes() >> 20);
    if a.critical_path {
        let t = std::time::Instant::now();
        let threads = std::thread::available_parallelism().map_or(1, usize::from);
        let (lines, _) = s40_scenarios::analysis::explain(chip, &m.report, &graph, threads);
        for (k, v) in lines {
            s += &format!("{k:<15} {v}\n");
        }
        s += &format!("  (path, slack and sensitivity in {:.2} s)\n", t.elapsed().as_secs_f64());
    }
    if !a.what_if.is_empty() {
        let changed = s40_scenarios::analysis::apply(chip, &a.what_if)?;
        let t = std::time::Instant::now();
        let estimate = graph.end_with(&changed.costs());
        let specs: Vec<&str> = a.what_if.iter().map(|w| w.spec.as_str()).collect();
        let gain = (estimate.0 as f64 / graph.end().0.max(1) as f64 - 1.0) * 100.0;
        s += &format!("what-if   {}: {} steps ({gain:+.2} %), estimated from the graph in {:.3} s\n", specs.join(" "), steps(estimate), t.elapsed().as_secs_f64());
        if a.verify {
            let mut rerun = changed.build().map_err(|error| s40_mapping::MapError::Build { file: chip.file.clone(), error })?;
            rerun.set_interrupt(interrupt_flag());
            let ran = rerun.run(&mut NoObserver);
            let end = rerun.report().end_ps;
            if let Err(e) = ran {
                bail!("{}: the rerun with {} stopped: {}", exp.file, specs.join(" "), e.to_string().lines().next().unwrap_or("stopped"));
            }
            let diff = end as i128 - estimate.0 as i128;
            s += &format!("  rerun   {} steps, {} ps; the estimate {}\n", steps(Picos(end)), s40_reports::group(end), if diff == 0 { "is exact".to_string() } else { format!("is off by {diff} ps") });
        }
    }
    out(&s)
}

/// The CLI's error for a report that could not be written: an output
/// failure (exit code 1), an interruption (130), or bad input.
pub(crate) fn report_error(e: s40_scenarios::report::ReportError) -> anyhow::Error {
    use s40_scenarios::report::ReportError;
    match e {
        ReportError::Output(e) => Failure::Output(e).into(),
        ReportError::Interrupted => Failure::Interrupted(e.to_string()).into(),
        e => e.into(),
    }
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
    let s40_scenarios::report::TraceWindow::Steps(a, b) = o.trace else { return Ok(()) };
    if a >= b {
        bail!("--trace-from {a} is not before --trace-to {b}: the trace window would be empty");
    }
    Ok(())
}

/// The file `s40 run` or `s40 check` was given (or the built-in one), read
/// and parsed once, and where its programs and images come from.
pub(crate) struct Input {
    pub(crate) file: InputFile,
    files: Box<dyn ProgramSource>,
    base: PathBuf,
}

pub(crate) fn input(file: Option<&Path>, demo: bool) -> Result<Input> {
    let (name, text, files, base): (String, String, Box<dyn ProgramSource>, PathBuf) = match file {
        Some(path) => {
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            (path.display().to_string(), read(path)?, Box::new(Folder { base: base.clone() }), base)
        }
        None if demo => (DEMO_NAME.to_string(), DEMO_RUN.to_string(), Box::new(Embedded), PathBuf::new()),
        None => (DEFAULT_NAME.to_string(), DEFAULT_SCENARIO.to_string(), Box::new(Embedded), PathBuf::new()),
    };
    Ok(Input { file: InputFile::parse(&name, text)?, files, base })
}

pub(crate) fn load(i: &Input, data: Option<&Path>) -> Result<Experiment> {
    let inputs = Inputs { data, ..Inputs::new(i.files.as_ref(), &i.base) };
    Ok(Experiment::load(&i.file, inputs, &Kinds::builtin())?)
}

/// `i` with its scenario's placement replaced by `placement`.
pub(crate) fn with_placement(mut i: Input, placement: &Path) -> Result<Input> {
    if i.file.kind() != FileKind::Scenario {
        bail!("--placement replaces a scenario's placement, but {} is not a scenario", i.file.name);
    }
    if !placement.is_file() {
        bail!("--placement {}: no such file", placement.display());
    }
    s40_scenarios::experiment::on_placement(&mut i.file, placement)?;
    Ok(i)
}

/// Read and load `file` (or the built-in default, or the demo) with the
/// overrides `s40 run` and `s40 debug` take.
pub(crate) fn prepare(file: Option<&Path>, demo: bool, placement: Option<&Path>, data: Option<&Path>, profile: Option<&str>, step_limit: Option<u64>) -> Result<(Input, Experiment)> {
    let mut i = input(file, demo)?;
    if let Some(p) = placement {
        i = with_placement(i, p)?;
    }
    let mut exp = load(&i, data)?;
    if let Some(p) = profile {
        exp.set_profile(load_profile(p)?)?;
    }
    if let Some(n) = step_limit {
        exp.set_step_limit(n);
    }
    Ok((i, exp))
}

fn run(file: Option<&Path>, demo: bool, o: &RunOpts) -> Result<()> {
    let (i, mut exp) = prepare(file, demo, o.placement.as_deref(), o.data.as_deref(), o.profile.as_deref(), o.step_limit)?;
    exp.set_engine(o.engine);
    // A dump is of a run on one thread (the one the debugger's tests hold);
    // a recording keeps one by itself.
    exp.set_threads(if o.dump_on_stop.is_some() { 1 } else { o.threads });
    if let Some(dir) = cache_dir() {
        exp.set_cache_dir(dir);
    }
    if let Some(h) = o.hazards {
        exp.set_hazards(h)?;
    }
    // Built before the report folder is taken, so refused input writes nothing.
    let mut sim = exp.build()?;
    let chip = exp.scenario.chip();
    if let Some(d) = chip.builder.devices().iter().find(|d| matches!(&d.kind, DeviceKind::Source { words, .. } if words.is_empty())) {
        bail!(
            "{}: device `{}` is a source with no words, so nothing would run; a scenario fills this placement's inputs: run a scenario file that names it",
            i.file.name,
            d.name
        );
    }
    sim.set_interrupt(interrupt_flag());
    if o.report.is_some() {
        s40_scenarios::report::check_trace_rows(&exp, o.trace).map_err(report_error)?;
    }
    let report_dir = claim_report(o)?;
    let step = sim.profile().step_ps;
    let grid = sim.board().clone();
    crate::logging::set_step(step);
    tracing::info!(
        target: "s40::run",
        "{}: {} on profile {}, {}, {}",
        i.file.name,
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
    let m = match &report_dir {
        Some(dir) => {
            let critical_path = o.analysis.as_ref().is_some_and(|a| a.critical_path);
            let opts = s40_scenarios::report::ReportOptions { trace: o.trace, stats: o.stats, trace_max_bytes: o.trace_max_bytes, trace_gz: o.trace_gz, theme: o.theme, critical_path, threads: o.threads };
            let mut progress = Progress::new(step, chip.builder.devices());
            let (m, cuts) = s40_scenarios::report::run_with_report(&exp, sim, dir, &opts, &mut progress, Some(interrupt_flag())).map_err(report_error)?;
            for c in &cuts {
                let _ = writeln!(
                    std::io::stderr(),
                    "note: {} stops at step {}, where it reached --trace-max {} MB; narrow --trace-from/--trace-to or raise --trace-max",
                    c.file,
                    c.step,
                    o.trace_max_bytes >> 20
                );
            }
            m
        }
        None if o.record.is_some() || o.dump_on_stop.is_some() => crate::debug::run_kept(&exp, sim, o.record.as_deref(), o.dump_on_stop.as_deref(), &mut Progress::new(step, chip.builder.devices()))?,
        None => match &o.analysis {
            Some(a) => return analyse(a, &exp, sim),
            None if o.verbose >= 3 => exp.run_on(sim, &mut TraceEvents(s40_scenarios::report::tracks(&exp))),
            None if o.threads > 1 && grid.is_board() => exp.run_on(sim, &mut Progress::threaded(step, o.threads)),
            None => exp.run_on(sim, &mut Progress::new(step, chip.builder.devices())),
        },
    };
    set_time(m.report.end_ps);
    tracing::info!(target: "s40::run", "{}: {} steps, {} opcodes, {} words moved, {:.2} mW, fingerprint {}, engine {}", s40_scenarios::experiment::status(m.stop.as_ref()), s40_reports::group(m.report.steps), s40_reports::group(m.report.ops), s40_reports::group(m.report.transfers), m.report.power_mw, m.report.fingerprint, m.report.engine);
    if let Some(why) = one_thread_why(o, &grid, &m.report.engine) {
        let _ = writeln!(std::io::stderr(), "note: -j {}: the run took one thread: {why}", o.threads);
    }
    let text = m.summary.text();
    out(&if o.json { m.doc.to_json() } else { text })?;
    if let Some(dir) = &report_dir {
        let _ = writeln!(std::io::stderr(), "report written to {} (open report.html)", dir.path().display());
    }
    match (m.stop, m.mismatch) {
        (Some(e), _) => Err(e.into()),
        (None, Some(why)) => Err(Failure::Mismatch(why).into()),
        (None, None) => Ok(()),
    }
}

fn check(path: &Path, data: Option<&Path>) -> Result<()> {
    let i = input(Some(path), false)?;
    if i.file.get("base").is_some() {
        bail!("{}: a sweep file; `s40 sweep {}` runs it (`s40 check` takes its base and placements)", i.file.name, i.file.name);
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
        i.file.name,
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
