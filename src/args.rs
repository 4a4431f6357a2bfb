//! Command-line arguments (clap derive). Validation of their contents happens
//! when the commands load files, not here.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Examples:
  s40 run                              stereo SAD on a built-in synthetic 384x288 pair
  s40 run scenarios/stereo/sad-tsukuba.json --report out/   Tsukuba; depth map, heatmap, trace in out/
  s40 run scenarios/demo/run.json      run a run file
  s40 run scenarios/demo/run.json --json --profile s40c18-db001
  s40 asm programs/demo/square.fs --port in=right --port out=left
  s40 check scenarios/demo/placement.json   roles on the grid, links, relays
  s40 disasm words.txt                 words (hex) back to source
  s40 isa                              the opcode table

Exit codes:
  0 success   1 internal or output failure   2 bad input
  3 deadlock  4 step limit reached           5 a core trapped
  6 the output differs from the reference
  7 a sweep ran, but some of its runs failed (or no placement candidate ran ok)
  8 s40 regress: a pinned expectation changed
  130 interrupted (Ctrl-C, SIGTERM; the summary is partial)";

/// Which engine runs the chip (see the s40-engine crate docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineArg {
    /// Rendezvous from the two local clocks, no global queue.
    Direct,
    /// Every arrival through one time-ordered queue.
    Reference,
}

impl From<EngineArg> for s40_engine::Engine {
    fn from(e: EngineArg) -> s40_engine::Engine {
        match e {
            EngineArg::Direct => s40_engine::Engine::Direct,
            EngineArg::Reference => s40_engine::Engine::Reference,
        }
    }
}

/// s40: a discrete-event simulator of a SEAforth 40C18-class many-core chip.
#[derive(Debug, Parser)]
#[command(name = "s40", version, about = "s40: a discrete-event simulator of a SEAforth 40C18-class many-core chip", after_help = AFTER_HELP)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv every transfer); RUST_LOG overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario, placement or run file (default: stereo SAD on a built-in synthetic pair).
    #[command(after_help = "Examples:\n  s40 run\n  s40 run scenarios/stereo/sad-tsukuba.json --report out/\n  s40 run scenarios/stereo/ssd-tsukuba.json --data ../shared/data/stereo\n  s40 run --demo\n  s40 run scenarios/demo/run.json --json --profile s40c18-db001")]
    Run {
        /// The file; without it, the built-in stereo scenario runs.
        file: Option<PathBuf>,
        /// Run the built-in four-core demo pipeline instead.
        #[arg(long, conflicts_with = "file")]
        demo: bool,
        /// Folder of a stereo scenario's image files (replaces the scenario's `dir`).
        #[arg(long)]
        data: Option<PathBuf>,
        /// Run a scenario on this placement instead of its own (one `s40 place` wrote, say).
        #[arg(long, value_name = "FILE", requires = "file")]
        placement: Option<PathBuf>,
        /// Write the report here: report.html (everything on one page), summary.md/.json/.txt,
        /// cores/links/roles.csv, heatmap, activity, utilisation, power and ports as PNG and SVG,
        /// trace.json and trace.vcd, and for stereo the depth map (depth.pgm/.png, depth-map.png).
        #[arg(long, value_name = "DIR")]
        report: Option<PathBuf>,
        /// First step of the trace window (needs --report). Without a window, 20,000 steps: for stereo from the start of row 2, when every row ring holds a row; else from step 0.
        #[arg(long)]
        trace_from: Option<u64>,
        /// End of the trace window, in steps (default 20,000 after its start; traces of whole frames are gigabytes; needs --report).
        #[arg(long)]
        trace_to: Option<u64>,
        /// Trace a stereo frame's rows A to B (B not included), as A..B: from the first camera word of row A into the chip to the last depth word of row B-1 out (needs --report).
        #[arg(long, value_name = "A..B", value_parser = rows, conflicts_with_all = ["trace_from", "trace_to"])]
        trace_rows: Option<(usize, usize)>,
        /// Time series of each core's activity and each link's words in windows of this many steps: series-cores.csv and series-links.csv, and the bin of the trace's counter tracks (needs --report).
        #[arg(long, value_name = "STEPS", value_parser = clap::value_parser!(u64).range(1..))]
        stats_window: Option<u64>,
        /// Leave the first STEPS steps out of the latency distributions and the time series (needs --report).
        #[arg(long, value_name = "STEPS")]
        warmup: Option<u64>,
        /// Stop trace.json and trace.vcd once each reaches this many MB (the run goes on; the cut is reported).
        #[arg(long, value_name = "MB", default_value_t = 512)]
        trace_max: u64,
        /// Write the trace gzip-compressed, as trace.json.gz (Perfetto opens it as it is).
        #[arg(long)]
        trace_gz: bool,
        /// The heatmap's look: dark (the default) or light (for print).
        #[arg(long, default_value = "dark")]
        theme: s40_reports::heatmap::Theme,
        /// Print the report as JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Override the run file's chip profile (a built-in name or a JSON file).
        #[arg(long)]
        profile: Option<String>,
        /// Override the run file's step limit.
        #[arg(long)]
        step_limit: Option<u64>,
        /// What a core does at a `+` or `+*` right after an opcode that changed S, T or P9 (the F18A carry timing hazard): off, warn (count them in the summary; the profiles' default) or trap (stop there, naming core, role and file:line:col); overrides the profile's `hazards`.
        #[arg(long, value_parser = hazards)]
        hazards: Option<s40_engine::HazardCheck>,
        /// The engine: direct (the default, fast) or reference (the
        /// time-ordered queue the direct one is checked against).
        #[arg(long, default_value = "direct")]
        engine: EngineArg,
        /// Threads for a board on the direct engine, a group of chips each
        /// (a split frame's parts whole); the result is the one-thread result.
        /// One thread with --report, --record, --dump-on-stop, --critical-path,
        /// --what-if or -vvv, which watch the run's events (with --report, a
        /// trace window given in steps runs again on a second thread beside it).
        #[arg(short = 'j', long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        threads: u16,
        /// Record the run's happens-before graph and print its critical path
        /// (by kind, role and link), the roles without slack, and every role's
        /// sensitivity (the frame time with its opcode costs at 0.5 and 0.9).
        #[arg(long)]
        critical_path: bool,
        /// A what-if, NAME=FACTOR (repeatable): a factor on the time of a role
        /// (`pe3`; `pe*` for every role starting `pe`; on a board, every chip's unless
        /// named `a/pe3`), a core (`core:12`,
        /// `core:b:12`), `serdes` (a SerDes word) or `camera` (between a
        /// camera's words); the frame time estimated from the recorded graph.
        #[arg(long = "what-if", value_name = "NAME=FACTOR")]
        what_if: Vec<String>,
        /// With --what-if: also rerun with the changed costs and print the difference.
        #[arg(long)]
        verify: bool,
        /// Record every port access of every core into this file, for
        /// `s40 replay` and `s40 debug --replay` (gzip, a few bytes an access).
        #[arg(long, value_name = "REC")]
        record: Option<PathBuf>,
        /// When the run stops on a deadlock, a trap, the step limit or Ctrl-C,
        /// write every core's state to DUMP.json and DUMP.txt.
        #[arg(long, value_name = "DUMP")]
        dump_on_stop: Option<PathBuf>,
    },
    /// Assemble a program and print its listing and size.
    #[command(after_help = "Examples:\n  s40 asm programs/relay.fs --port in=right --port out=left\n  s40 asm pe.fs --const width=384 --words")]
    Asm {
        /// The program.
        file: PathBuf,
        /// A constant, NAME=VALUE (repeatable).
        #[arg(long = "const", value_name = "NAME=VALUE")]
        constants: Vec<String>,
        /// A symbolic port, NAME=PORT with PORT a port name or address (repeatable).
        #[arg(long = "port", value_name = "NAME=PORT")]
        ports: Vec<String>,
        /// Print only the words, one hex word a line (what `s40 disasm` reads).
        #[arg(long)]
        words: bool,
        /// Put a `.` before every `+` or `+*` that follows an opcode changing
        /// S or T in the same word (the F18A timing hazard; warned about otherwise).
        #[arg(long)]
        fix_hazards: bool,
    },
    /// Disassemble hex words (whitespace-separated) into source the assembler reads back.
    Disasm {
        /// The file of hex words.
        file: PathBuf,
    },
    /// Check a placement, run file or scenario and print the grid map, roles, links and relays.
    #[command(after_help = "Examples:\n  s40 check scenarios/demo/placement.json\n  s40 check scenarios/stereo/sad-tsukuba.json --data ../shared/data/stereo")]
    Check {
        /// The placement, run file or scenario.
        file: PathBuf,
        /// Folder of a stereo scenario's image files (replaces the scenario's `dir`).
        #[arg(long)]
        data: Option<PathBuf>,
    },
    /// Run every scenario with pinned expectations (scenarios/goldens.json) and report changes.
    #[command(after_help = "Examples:\n  s40 regress\n  s40 regress --bless    record the current values")]
    Regress {
        /// Record the current values as the goldens.
        #[arg(long)]
        bless: bool,
        /// The repository root.
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// Only scenarios whose path contains this text.
        #[arg(long, value_name = "TEXT")]
        only: Option<String>,
        /// Leave out scenarios whose path contains this text (repeatable).
        #[arg(long, value_name = "TEXT")]
        skip: Vec<String>,
        /// Scenarios at once (default: every core).
        #[arg(short, long)]
        jobs: Option<usize>,
        /// The engine: direct (the default) or reference (the goldens hold on both).
        #[arg(long, default_value = "direct")]
        engine: EngineArg,
        /// Threads for each board scenario on the direct engine (the goldens
        /// hold on any number).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=256))]
        threads: u16,
    },
    /// Stop a run and look inside: breakpoints on steps, source lines, RAM
    /// words, stores and links; stepping; every core's state (`help` inside).
    #[command(after_help = "Examples:\n  s40 debug scenarios/demo/run.json\n  s40 debug scenarios/stereo/sad-synthetic-wta.json --commands session.txt\n  printf 'break pe3 pe.fs:34\\nc\\nshow\\n' | s40 debug scenarios/stereo/sad-synthetic-wta.json --json\n  s40 debug --replay frame.rec --role pe3")]
    Debug {
        /// The run file, placement or scenario (not with --replay).
        #[arg(required_unless_present = "replay", conflicts_with = "replay")]
        file: Option<PathBuf>,
        /// Read the commands from this file (default: the terminal, or stdin when it is not one).
        #[arg(long, value_name = "FILE")]
        commands: Option<PathBuf>,
        /// Answer each command with one JSON object a line.
        #[arg(long)]
        json: bool,
        /// Folder of a stereo scenario's image files.
        #[arg(long)]
        data: Option<PathBuf>,
        /// Run a scenario on this placement instead of its own.
        #[arg(long, value_name = "FILE")]
        placement: Option<PathBuf>,
        /// Override the chip profile.
        #[arg(long)]
        profile: Option<String>,
        /// Override the step limit.
        #[arg(long)]
        step_limit: Option<u64>,
        /// Debug one core of this recording, run alone against its traffic.
        #[arg(long, value_name = "REC")]
        replay: Option<PathBuf>,
        /// With --replay: the core, by role.
        #[arg(long, requires = "replay")]
        role: Option<String>,
        /// With --replay: the core, by number (`b:12` on a board).
        #[arg(long, requires = "replay")]
        core: Option<String>,
        /// With --replay: take the core's program from this run file or scenario (a changed program).
        #[arg(long, value_name = "FILE", requires = "replay")]
        with: Option<PathBuf>,
    },
    /// Run one core of a recording (`s40 run --record`) alone against its
    /// traffic: the same opcodes, steps and words as in the full run, or
    /// where a changed program's traffic departs from it.
    #[command(
        after_help = "Examples:\n  s40 run scenarios/stereo/sad-synthetic-wta.json --record frame.rec\n  s40 replay frame.rec --role pe3\n  s40 replay frame.rec --role pe3 --with my-changed-scenario.json",
        group(clap::ArgGroup::new("which").required(true).args(["role", "core"]))
    )]
    Replay {
        /// The recording.
        recording: PathBuf,
        /// The core, by role.
        #[arg(long)]
        role: Option<String>,
        /// The core, by number (`b:12` on a board).
        #[arg(long, conflicts_with = "role")]
        core: Option<String>,
        /// Take the core's program from this run file or scenario (a changed program).
        #[arg(long, value_name = "FILE")]
        with: Option<PathBuf>,
        /// Print the result as JSON.
        #[arg(long)]
        json: bool,
        /// Folder of a stereo scenario's image files (for --with).
        #[arg(long)]
        data: Option<PathBuf>,
    },
    /// Print the opcode table.
    Isa,
    /// Print the JSON Schema of the run document (`--json`, `summary.json`),
    /// as `scenarios/run-document.schema.json` holds it.
    Schema,
    /// Search placements: free roles get cores by simulated annealing on a
    /// probe run's traffic, the best candidates run in full.
    #[command(
        after_help = "Examples:\n  s40 place scenarios/stereo/sad-synthetic-wta.json --free all --out place/\n  s40 place scenarios/stereo/sad-synthetic-wta.json --placement my-free-roles.json --objective energy\n  s40 place scenarios/demo/placement.json --free square --objective relays --seed 7"
    )]
    Place(PlaceArgs),
    /// Run a sweep: every combination of its axes (placements, profiles, rates,
    /// scenes, keys), in parallel, into one table and plots; `sweep merge` joins shards.
    #[command(
        args_conflicts_with_subcommands = true,
        after_help = "Examples:\n  s40 sweep scenarios/sweeps/mappings.json --out sweep/\n  s40 sweep S.json --out part0 --shard 0/2\n  s40 sweep merge part0 part1 --out sweep/\n  s40 sweep S.json --out sweep/ --slurm --shards 4 --wait"
    )]
    Sweep {
        /// `merge`, or nothing to run a sweep file.
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// The sweep file.
        spec: Option<PathBuf>,
        /// The results folder (sweep.jsonl, sweep.csv, sweep.md, plots).
        #[arg(long, default_value = "sweep")]
        out: PathBuf,
        /// Runs at once (default: every core).
        #[arg(short, long)]
        jobs: Option<usize>,
        /// Start over instead of skipping the runs already in the folder.
        #[arg(long)]
        fresh: bool,
        /// Keep each run's full report folder too (OUT/runs/ID).
        #[arg(long)]
        report_each: bool,
        /// Run only slice I of N (default from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT).
        #[arg(long, value_name = "I/N")]
        shard: Option<String>,
        /// Submit the sweep to Slurm as a job array, one task a shard.
        #[arg(long)]
        slurm: bool,
        /// Shards (array tasks) for --slurm.
        #[arg(long, default_value_t = 4)]
        shards: usize,
        /// Slurm partition.
        #[arg(long)]
        partition: Option<String>,
        /// Slurm time limit per task (e.g. 00:10:00).
        #[arg(long)]
        time: Option<String>,
        /// With --slurm: wait for the array to end (the job id is printed at
        /// submission), then merge the shards into OUT.
        #[arg(long)]
        wait: bool,
        /// With --slurm: CPUs a task (its runs at once, unless -j says otherwise).
        #[arg(long, value_name = "N")]
        cpus_per_task: Option<u32>,
        /// With --slurm: memory a task (as sbatch takes it: 4G, 500M).
        #[arg(long)]
        mem: Option<String>,
        /// With --slurm: the account to charge.
        #[arg(long)]
        account: Option<String>,
        /// With --slurm: the quality of service.
        #[arg(long)]
        qos: Option<String>,
        /// With --slurm: another `#SBATCH` line for the script, as `--sbatch=--constraint=avx2` (repeatable).
        #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
        sbatch: Vec<String>,
        /// List the runs (id and settings) and their count, and run nothing.
        #[arg(long)]
        dry_run: bool,
        /// Refuse a sweep of more runs than this (counted before any is made).
        #[arg(long, default_value_t = s40_scenarios::sweep::MAX_RUNS)]
        max_runs: usize,
        /// The figure of the axis charts, a column of sweep.csv; by default the one of steps, mw and mj_per_frame the axis moves most.
        #[arg(long, value_parser = metric)]
        metric: Option<String>,
    },
}

/// A figure an axis chart can show.
fn metric(name: &str) -> Result<String, String> {
    let known = s40_scenarios::sweep::figures();
    if known.contains(&name) { Ok(name.to_string()) } else { Err(format!("not a figure of the tables (figures: {})", known.join(", "))) }
}

/// `s40 place`'s arguments.
#[derive(Debug, clap::Args)]
pub struct PlaceArgs {
    /// A scenario (its placement is searched) or a placement.
    pub base: PathBuf,
    /// Search this placement instead of the scenario's own.
    #[arg(long)]
    pub placement: Option<PathBuf>,
    /// Free these roles (comma-separated, or `all`): the search chooses their cores. Roles without `core` are free anyway.
    #[arg(long, value_delimiter = ',')]
    pub free: Vec<String>,
    /// What to choose for: steps, energy, relays, critical (steps, the links weighed by the words the probe's critical path moves on them), or a mix like steps=1,energy=0.5,relays=0.1.
    #[arg(long, default_value = "steps")]
    pub objective: String,
    /// Seed of the search (same seed, same result).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Candidates simulated in full.
    #[arg(long, default_value_t = 4)]
    pub candidates: usize,
    /// Independent annealing runs.
    #[arg(long, default_value_t = 16)]
    pub restarts: usize,
    /// Moves each annealing run tries.
    #[arg(long, default_value_t = 1_000_000)]
    pub moves: u64,
    /// Steps of the probe run that counts the words on each link.
    #[arg(long, default_value_t = 2_000_000)]
    pub probe_steps: u64,
    /// Threads (default: every core).
    #[arg(short, long)]
    pub jobs: Option<usize>,
    /// Folder of a stereo scenario's image files.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// The results folder (best.json, candidate-*.json, candidates.csv/.jsonl/.md, pareto.png/.svg, axis-candidate.png/.svg, place.md).
    #[arg(long, default_value = "place")]
    pub out: PathBuf,
}

/// `s40 sweep` subcommands.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Join the rows of shard folders of one sweep into one table.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where the joined table goes.
        #[arg(long)]
        out: PathBuf,
        /// The figure of the axis charts (as `s40 sweep --metric`).
        #[arg(long, value_parser = metric)]
        metric: Option<String>,
    },
}

/// `A..B`, rows from A to B (B not included).
fn rows(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{text}`: give rows as A..B with A < B, e.g. 2..4");
    let (a, b) = text.split_once("..").ok_or_else(bad)?;
    let (a, b): (usize, usize) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if a < b { Ok((a, b)) } else { Err(bad()) }
}

/// A carry-hazard check by name.
fn hazards(name: &str) -> Result<s40_engine::HazardCheck, String> {
    s40_engine::hazard_check(name).ok_or_else(|| format!("`{name}`: give off, warn or trap"))
}
