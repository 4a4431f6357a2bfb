//! The `s40` command line, the top layer: it parses arguments, calls the
//! libraries below it and prints. The binary's `main` only calls [`main`].
//! It sits at the root of the workspace, above `scenarios`, `reports`,
//! `mapping` and `sim`, so every dependency between the top folders points
//! down (the machine in `sim/` knows nothing of what runs on it).
//!
//! | module | owns |
//! | --- | --- |
//! | [`args`] | clap definitions (raw arguments, no loading) |
//! | [`commands`] | each subcommand: load, check, run, print |
//! | [`debug`] | `s40 debug` (a session from a terminal, a file or stdin), `s40 replay`, what `run --record` and `--dump-on-stop` write |
//! | [`regress`] | `s40 regress`: pinned expectations of every scenario |
//! | [`place`] | `s40 place`: placement search, candidates run in full, best placement written |
//! | [`sweep`] | `s40 sweep`: runs, shards, Slurm job arrays, `merge` |
//! | [`logging`] | tracing setup, log lines stamped with simulation time |
//! | [`embedded`] | the demo built into the binary |
//!
//! Errors are `anyhow` here and only here; [`exit_code`] maps the library
//! errors inside them to the documented exit codes.
//!
//! ```text
//!   args (clap) ─► commands::dispatch ─► InputFile::parse ─► s40_scenarios::Experiment: load ─► build ─► run (observers) ─► Measured
//!                        │                                                                                               │
//!                        ├─ --report: s40_scenarios::report::run_with_report (the run, the trace window, the folder) ◄┤
//!                        ├─ sweep: s40_scenarios::sweep (runs, rows, tables) ◄───────────────────────────────────────────┤
//!                        └─ prints Measured.summary or the RunDocument (--json) ◄─────────────────────────────────────────┘
//! ```
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod args;
pub mod commands;
pub mod debug;
pub mod embedded;
pub mod logging;
pub mod place;
pub mod regress;
pub mod sweep;

use s40_engine::SimError;
use std::io::Write;
use std::process::ExitCode;

/// Exit code: success.
pub const EXIT_OK: u8 = 0;
/// Exit code: an internal failure (a bug) or an output write failure.
pub const EXIT_FAILURE: u8 = 1;
/// Exit code: bad input (arguments, JSON, programs, placement, files).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code: the run deadlocked.
pub const EXIT_DEADLOCK: u8 = 3;
/// Exit code: the run reached its step limit.
pub const EXIT_STEP_LIMIT: u8 = 4;
/// Exit code: a core trapped (undefined I/O address, ROM write).
pub const EXIT_TRAP: u8 = 5;
/// Exit code: the output differs from the reference (a depth map).
pub const EXIT_MISMATCH: u8 = 6;
/// Exit code: `s40 regress` found a pinned expectation changed.
pub const EXIT_CHANGED: u8 = 8;
/// Exit code: a sweep finished, but some of its runs failed (their rows say why).
pub const EXIT_RUNS_FAILED: u8 = 7;
/// Exit code: a sweep's table lacks the rows of some of its runs.
pub const EXIT_ROWS_MISSING: u8 = 9;
/// Exit code: interrupted by Ctrl-C, SIGTERM or SIGHUP (the summary printed
/// is partial).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The exit code for an error.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    match e.downcast_ref::<SimError>() {
        Some(SimError::Deadlock(_)) => EXIT_DEADLOCK,
        Some(SimError::StepLimit { .. }) => EXIT_STEP_LIMIT,
        Some(SimError::Trap { .. }) => EXIT_TRAP,
        Some(SimError::Interrupted { .. }) => EXIT_INTERRUPTED,
        Some(_) => EXIT_FAILURE,
        None => match e.downcast_ref::<commands::Failure>() {
            Some(commands::Failure::Output(_)) => EXIT_FAILURE,
            Some(commands::Failure::Mismatch(_)) => EXIT_MISMATCH,
            Some(commands::Failure::Changed(_)) => EXIT_CHANGED,
            Some(commands::Failure::RunsFailed(_)) => EXIT_RUNS_FAILED,
            Some(commands::Failure::RowsMissing(_)) => EXIT_ROWS_MISSING,
            Some(commands::Failure::Interrupted(_)) => EXIT_INTERRUPTED,
            None => EXIT_BAD_INPUT,
        },
    }
}

/// A refusal of the arguments as one line: clap's message and its tip, if
/// it has one (its usage and help pointer dropped).
fn one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| l.starts_with("error:") || l.starts_with("tip:"));
    let first = lines.next().unwrap_or("error: bad arguments").to_string();
    lines.fold(first, |acc, tip| format!("{acc}; {tip}")) + " (--help lists the options)"
}

/// Parse arguments, run, print any error as one message, return the exit code.
pub fn main() -> ExitCode {
    let args = match <args::Cli as clap::Parser>::try_parse() {
        Ok(a) => a,
        // Help and version go out as clap writes them.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::from(EXIT_OK);
        }
        // `s40` alone: the help, as a refusal.
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = writeln!(std::io::stderr(), "{}", e.render());
            return ExitCode::from(EXIT_BAD_INPUT);
        }
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "{}", one_line(&e));
            return ExitCode::from(EXIT_BAD_INPUT);
        }
    };
    logging::init(args.verbose);
    match commands::dispatch(args) {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(e) => {
            // No panic when stderr is closed or full.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            ExitCode::from(exit_code(&e))
        }
    }
}
