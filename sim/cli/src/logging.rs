//! Logging through `tracing`, each line stamped with the simulation time of
//! the event being handled (not the wall clock).

use s40_engine::{Observer, SimEvent};
use std::sync::atomic::{AtomicU64, Ordering};
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::time::FormatTime;
use tracing_subscriber::EnvFilter;

/// Simulation time of the event being logged, ps.
static SIM_PS: AtomicU64 = AtomicU64::new(0);

/// Prints the current simulation time instead of the wall clock.
#[derive(Debug, Clone, Copy)]
struct SimTime;

impl FormatTime for SimTime {
    fn format_time(&self, w: &mut Writer<'_>) -> std::fmt::Result {
        write!(w, "t={:>12} ps", SIM_PS.load(Ordering::Relaxed))
    }
}

/// Install the subscriber: warnings by default, more with each `-v`;
/// `RUST_LOG` (e.g. `s40_cli=trace`) overrides.
pub fn init(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_timer(SimTime).with_writer(std::io::stderr).try_init();
}

/// Sets the log clock to `ps` (for messages about the run as a whole).
pub fn set_time(ps: u64) {
    SIM_PS.store(ps, Ordering::Relaxed);
}

/// Logs every engine event at trace level (`-vvv`).
#[derive(Debug, Default)]
pub struct TraceEvents;

impl Observer for TraceEvents {
    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, core, request } => {
                set_time(time.0);
                tracing::trace!(target: "s40::engine", core = core.0, ?request, "suspend");
            }
            SimEvent::Transfer { done, from, to, value, .. } => {
                set_time(done.0);
                tracing::trace!(target: "s40::engine", ?from, ?to, %value, "transfer");
            }
        }
    }
}
