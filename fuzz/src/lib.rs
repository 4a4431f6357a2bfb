//! What the s40 fuzz targets share: the repository's programs, placements and boards
//! as an in-memory [`ProgramSource`], small chip profiles, the decoding of
//! fuzz bytes into RAM words, and the run check every engine target makes
//! (the run ends one of the documented ways, the direct engine ends it as
//! the reference engine does, and a second run of the same chip gives the
//! same result).

use s40_engine::{ChipBuilder, ChipProfile, Engine, NoObserver, SimError};
use s40_isa::Word;
use s40_mapping::ProgramSource;
use std::collections::BTreeMap;

/// Programs, placements, boards and profiles by the paths run files,
/// placements and scenarios name them with (relative to `scenarios/<folder>/`).
const FILES: [(&str, &str); 23] = [
    ("../../programs/relay.fs", include_str!("../../programs/relay.fs")),
    ("../../programs/demo/accumulate.fs", include_str!("../../programs/demo/accumulate.fs")),
    ("../../programs/demo/square.fs", include_str!("../../programs/demo/square.fs")),
    ("../../programs/stereo/camin.fs", include_str!("../../programs/stereo/camin.fs")),
    ("../../programs/stereo/dout.fs", include_str!("../../programs/stereo/dout.fs")),
    ("../../programs/stereo/min.fs", include_str!("../../programs/stereo/min.fs")),
    ("../../programs/stereo/minstripe.fs", include_str!("../../programs/stereo/minstripe.fs")),
    ("../../programs/stereo/obavoid.fs", include_str!("../../programs/stereo/obavoid.fs")),
    ("../../programs/stereo/pe.fs", include_str!("../../programs/stereo/pe.fs")),
    ("../../programs/stereo/ring.fs", include_str!("../../programs/stereo/ring.fs")),
    ("../../programs/stereo/white.fs", include_str!("../../programs/stereo/white.fs")),
    ("placement.json", include_str!("../../scenarios/stereo/placement.json")),
    ("placement-wta.json", include_str!("../../scenarios/stereo/placement-wta.json")),
    ("placement-oa.json", include_str!("../../scenarios/stereo/placement-oa.json")),
    ("placement-relays.json", include_str!("../../scenarios/demo/placement-relays.json")),
    ("placement-deep32.json", include_str!("../../scenarios/stereo/placement-deep32.json")),
    ("placement-deep64.json", include_str!("../../scenarios/stereo/placement-deep64.json")),
    ("board-2.json", include_str!("../../scenarios/stereo/board-2.json")),
    ("board-4.json", include_str!("../../scenarios/stereo/board-4.json")),
    ("board-12.json", include_str!("../../scenarios/stereo/board-12.json")),
    ("s40c18.json", include_str!("../../sim/engine/profiles/s40c18.json")),
    ("one.json", ONE_CORE_PROFILE),
    ("quad.json", QUAD_PROFILE),
];

/// A profile of one core with devices on all four sides.
pub const ONE_CORE_PROFILE: &str = r#"{
  "version": 1, "name": "one", "grid": { "columns": 1, "rows": 1 },
  "io-cores": [0], "step-ps": 1600, "max-power-mw": 6.25,
  "classes": {
    "alu": { "ps": 1600, "fj": 10000 }, "memory": { "ps": 1600, "fj": 10000 },
    "control": { "ps": 1600, "fj": 10000 }, "unext": { "ps": 1600, "fj": 10000 } },
  "suspended-nw": 1000.0 }"#;

/// A 2x2 profile, every core on the edge and I/O-capable, DB001-like class
/// costs so that cores drift apart in time (shared with the engine tests).
pub const QUAD_PROFILE: &str = include_str!("../../tests/data/quad.json");

/// The repository's programs, stereo and demo placements and small profiles,
/// read by name; any other path is "not found".
#[derive(Clone, Debug)]
pub struct MemFiles {
    files: BTreeMap<String, String>,
}

impl MemFiles {
    /// Every file in [`FILES`].
    pub fn repo() -> MemFiles {
        MemFiles { files: FILES.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect() }
    }
}

impl ProgramSource for MemFiles {
    fn read(&self, path: &str) -> std::io::Result<String> {
        self.files
            .get(path)
            .cloned()
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, format!("{path}: not in the fuzz file set")))
    }
}

/// A profile from this crate's JSON; panics only if the constant is broken.
pub fn profile(text: &str) -> ChipProfile {
    ChipProfile::from_json("fuzz-profile.json", text).unwrap_or_else(|e| panic!("fuzz profile refused: {e}"))
}

/// Little-endian 18-bit words from `bytes`, three bytes a word (a short tail
/// is dropped), at most `max` words.
pub fn words(bytes: &[u8], max: usize) -> Vec<Word> {
    bytes
        .chunks_exact(3)
        .take(max)
        .map(|c| Word::masked(u32::from(c[0]) | u32::from(c[1]) << 8 | u32::from(c[2]) << 16))
        .collect()
}

/// How a run ended, in a form two runs can be compared by.
#[derive(Debug, PartialEq)]
pub struct Outcome {
    /// The run's result, or the build refusal.
    pub result: String,
    /// The event-stream fingerprint.
    pub fingerprint: u64,
    /// Words moved.
    pub transfers: u64,
    /// The chip report, printed.
    pub report: String,
}

/// Build and run the chip of `builder` once on each engine; `None` when the
/// build is refused. Panics if the engines disagree on the result, the
/// fingerprint or the report.
/// Panics if the run ends any way but finished, deadlock, step limit or trap,
/// or if a finished run's per-core times do not add up to the run's end.
pub fn run_once(builder: ChipBuilder) -> Option<Outcome> {
    let mut sim = match builder.build() {
        Ok(sim) => sim,
        Err(e) => {
            let _ = e.to_string();
            return None;
        }
    };
    let mut reference = sim.clone();
    reference.set_engine(Engine::Reference);
    let result = sim.run(&mut NoObserver);
    let want = reference.run(&mut NoObserver);
    let mut report = sim.report();
    let mut want_report = reference.report();
    assert_eq!(result, want, "the direct engine ({}) ended otherwise than the reference", report.engine);
    assert_eq!(sim.fingerprint(), reference.fingerprint(), "the engines' fingerprints differ");
    report.engine.clear();
    want_report.engine.clear();
    assert_eq!(report, want_report, "the engines' reports differ");
    match &result {
        Ok(finished) => {
            for c in &report.cores {
                assert_eq!(
                    c.active_ps + c.suspended_ps + c.idle_ps,
                    report.end_ps,
                    "core {}: active + suspended + idle is not the run's end time ({finished:?})",
                    c.id
                );
            }
        }
        Err(SimError::Deadlock(_) | SimError::StepLimit { .. } | SimError::Trap { .. }) => {}
        Err(other) => panic!("run ended neither finished, deadlocked, at the step limit nor trapped: {other:?}"),
    }
    let result = match &result {
        Ok(f) => format!("{f:?}"),
        Err(e) => format!("{e} / {e:?}"),
    };
    Some(Outcome { result, fingerprint: sim.fingerprint().0, transfers: sim.transfers(), report: format!("{report:?}") })
}

/// Run the chip of `builder` twice and require the same outcome both times.
pub fn run_twice(builder: ChipBuilder) -> Option<Outcome> {
    let first = run_once(builder.clone());
    let second = run_once(builder);
    assert_eq!(first, second, "the same chip ran two different ways");
    first
}
