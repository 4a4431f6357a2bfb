//! The built-in demo: a run file and its programs compiled into the binary,
//! so `s40 run` works on a fresh machine with no arguments.
//!
//! The demo is the four-stage pipeline of `scenarios/demo/run.json`: a source
//! of the numbers 1..=100, then relay, square (eighteen `+*` steps), running
//! sum and relay to a sink.

use s40_mapping::ProgramSource;

/// Name the demo's run file is reported under.
pub const DEMO_NAME: &str = "scenarios/demo/run.json (built in)";
/// The demo's run file.
pub const DEMO_RUN: &str = include_str!("../../../scenarios/demo/run.json");

const FILES: [(&str, &str); 3] = [
    ("../../programs/relay.fs", include_str!("../../../programs/relay.fs")),
    ("../../programs/demo/square.fs", include_str!("../../../programs/demo/square.fs")),
    ("../../programs/demo/accumulate.fs", include_str!("../../../programs/demo/accumulate.fs")),
];

/// Reads the demo's programs from the binary.
#[derive(Debug, Clone, Copy)]
pub struct Embedded;

impl ProgramSource for Embedded {
    fn read(&self, path: &str) -> std::io::Result<String> {
        FILES
            .iter()
            .find(|(p, _)| *p == path)
            .map(|(_, text)| text.to_string())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "not built into the demo"))
    }
}
