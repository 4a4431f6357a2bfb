//! What is built into the binary, so `s40 run` works on a fresh machine with
//! no arguments and no data: the stereo SAD scenario on a synthetic 384x288
//! pair (`scenarios/stereo/sad-synthetic.json`) with its placement and
//! programs, and the four-stage demo pipeline (`s40 run --demo`).

use s40_mapping::ProgramSource;

/// Name the default scenario is reported under.
pub const DEFAULT_NAME: &str = "built-in scenarios/stereo/sad-synthetic.json";
/// The default scenario.
pub const DEFAULT_SCENARIO: &str = include_str!("../scenarios/stereo/sad-synthetic.json");
/// Name the demo's run file is reported under.
pub const DEMO_NAME: &str = "built-in scenarios/demo/run.json";
/// The demo's run file.
pub const DEMO_RUN: &str = include_str!("../scenarios/demo/run.json");

const FILES: [(&str, &str); 9] = [
    ("../../programs/relay.fs", include_str!("../programs/relay.fs")),
    ("../../programs/demo/square.fs", include_str!("../programs/demo/square.fs")),
    ("../../programs/demo/accumulate.fs", include_str!("../programs/demo/accumulate.fs")),
    ("placement.json", include_str!("../scenarios/stereo/placement.json")),
    ("../../programs/stereo/ring.fs", include_str!("../programs/stereo/ring.fs")),
    ("../../programs/stereo/camin.fs", include_str!("../programs/stereo/camin.fs")),
    ("../../programs/stereo/pe.fs", include_str!("../programs/stereo/pe.fs")),
    ("../../programs/stereo/min.fs", include_str!("../programs/stereo/min.fs")),
    ("../../programs/stereo/dout.fs", include_str!("../programs/stereo/dout.fs")),
];

/// Reads the built-in files.
#[derive(Debug, Clone, Copy)]
pub struct Embedded;

impl ProgramSource for Embedded {
    fn read(&self, path: &str) -> std::io::Result<String> {
        FILES
            .iter()
            .find(|(p, _)| *p == path)
            .map(|(_, text)| text.to_string())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "not built into the binary"))
    }
}
