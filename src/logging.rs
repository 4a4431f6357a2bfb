//! Logging through `tracing`, each line stamped with the simulation time of
//! the event being handled (not the wall clock), in the profile's steps.
//! `-v` says what was loaded and how the run ended, `-vv` how each role was
//! placed and routed, `-vvv` every suspension and transfer, by core, role,
//! compass side and peer. Colour codes only on a terminal.

use s40_core::{PortRequest, ReadKind};
use s40_engine::{Endpoint, Observer, SimEvent};
use s40_reports::trace::Tracks;
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::time::FormatTime;
use tracing_subscriber::EnvFilter;

/// Simulation time of the event being logged, ps.
static SIM_PS: AtomicU64 = AtomicU64::new(0);
/// The profile's step, ps (0 until a run starts: lines then carry no time).
static STEP_PS: AtomicU64 = AtomicU64::new(0);

/// Prints the current simulation time, in steps, instead of the wall clock.
#[derive(Debug, Clone, Copy)]
struct SimTime;

impl FormatTime for SimTime {
    fn format_time(&self, w: &mut Writer<'_>) -> std::fmt::Result {
        match STEP_PS.load(Ordering::Relaxed) {
            0 => write!(w, "{:>16}", ""),
            step => write!(w, "step {:>11}", s40_reports::group(SIM_PS.load(Ordering::Relaxed) / step)),
        }
    }
}

/// Stamp log lines in steps of `ps` picoseconds from now on.
pub fn set_step(ps: u64) {
    STEP_PS.store(ps, Ordering::Relaxed);
}

/// Install the subscriber: warnings by default, more with each `-v`;
/// `RUST_LOG` (e.g. `s40=trace`) overrides.
pub fn init(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(level));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_timer(SimTime)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

/// Sets the log clock to `ps` (for messages about the run as a whole).
pub fn set_time(ps: u64) {
    SIM_PS.store(ps, Ordering::Relaxed);
}

/// Logs every engine event at trace level (`-vvv`), naming cores by id and
/// role, ports by name and compass side, and the word in hex.
#[derive(Debug)]
pub struct TraceEvents(pub Tracks);

impl TraceEvents {
    fn end(&self, e: Endpoint) -> String {
        match e {
            Endpoint::Core(c, p) => format!("{} ({} {})", self.0.cores.get(c.0 as usize).cloned().unwrap_or_default(), p.name(), self.0.grid.side_of(c, p)),
            Endpoint::Device(d) => format!("device {}", self.0.devices.get(d).cloned().unwrap_or_default()),
        }
    }

    fn request(&self, core: s40_engine::CoreId, r: PortRequest) -> String {
        let ports = |ps: s40_isa::PortSet| ps.iter().map(|p| format!("{} {}", p.name(), self.0.grid.side_of(core, p))).collect::<Vec<_>>().join(" or ");
        match r {
            PortRequest::Read { ports: ps, kind: ReadKind::Fetch } => format!("waits for code on {}", ports(ps)),
            PortRequest::Read { ports: ps, .. } => format!("waits to read {}", ports(ps)),
            PortRequest::Write { ports: ps, value } => format!("waits to write {value} to {}", ports(ps)),
            PortRequest::IoRead => "reads io".into(),
            PortRequest::IoWrite(v) => format!("writes {v} to io"),
        }
    }
}

impl Observer for TraceEvents {
    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, core, request } => {
                set_time(time.0);
                let name = self.0.cores.get(core.0 as usize).cloned().unwrap_or_default();
                tracing::trace!(target: "s40::engine", "{name} {}", self.request(core, request));
            }
            SimEvent::Transfer { start, from, to, value, .. } => {
                // Stamped when it starts, the order events are handled in.
                set_time(start.0);
                tracing::trace!(target: "s40::engine", "{} -> {}: {value}", self.end(from), self.end(to));
            }
        }
    }
}
