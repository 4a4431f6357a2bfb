//! Helpers: run files with programs held in memory, the binary, a scratch copy of the repository's scenarios.

use s40_engine::{ChipReport, Endpoint, Engine, Finished, NoObserver, Observer, Picos, SimError, SimEvent, Simulation};
use s40_mapping::{load_run, ProgramSource};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Program files held in memory.
pub struct Mem(pub HashMap<String, String>);

impl ProgramSource for Mem {
    fn read(&self, path: &str) -> std::io::Result<String> {
        self.0.get(path).cloned().ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// Build a simulation from a run file and `(name, source)` programs.
pub fn build(run: &str, programs: &[(&str, &str)]) -> Simulation {
    let files = Mem(programs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
    let loaded = load_run("test.json", run, &files).unwrap_or_else(|e| panic!("{e}"));
    loaded.builder.build().unwrap_or_else(|e| panic!("{e}"))
}

/// Collects the event stream.
#[derive(Default)]
pub struct Events(pub Vec<SimEvent>);

impl Observer for Events {
    fn on_event(&mut self, e: &SimEvent) {
        self.0.push(*e);
    }
}

impl Events {
    /// Transfers as (start, done, from, to, value).
    pub fn transfers(&self) -> Vec<(Picos, Picos, Endpoint, Endpoint, u32)> {
        self.0
            .iter()
            .filter_map(|e| match *e {
                SimEvent::Transfer { start, done, from, to, value } => Some((start, done, from, to, value.get())),
                _ => None,
            })
            .collect()
    }

    /// Times at which `core` suspended.
    pub fn suspends(&self, core: u16) -> Vec<Picos> {
        self.0
            .iter()
            .filter_map(|e| match *e {
                SimEvent::Suspend { time, core: c, .. } if c.0 == core => Some(time),
                _ => None,
            })
            .collect()
    }
}

/// Run with an event log.
///
/// Runs on both engines: `sim` on the direct one, a copy on the reference
/// one with the event log (in time order). Both must end the same way with
/// the same report, fingerprint and sink logs (see [`same_on_both`]).
pub fn run(sim: &mut Simulation) -> (Result<Finished, SimError>, Events) {
    let mut reference = sim.clone();
    reference.set_engine(Engine::Reference);
    let mut ev = Events::default();
    let want = reference.run(&mut ev);
    let got = sim.run(&mut NoObserver);
    same_on_both(&want, &reference, &got, sim);
    (got, ev)
}

/// A report with the engine's name blanked, to compare runs on two engines.
pub fn engine_blind(mut r: ChipReport) -> ChipReport {
    r.engine.clear();
    r
}

/// The reference engine's run (`want`, `reference`) and the direct one's
/// (`got`, `direct`) ended the same way and measured the same.
pub fn same_on_both(want: &Result<Finished, SimError>, reference: &Simulation, got: &Result<Finished, SimError>, direct: &Simulation) {
    assert_eq!(got, want, "the direct engine ended otherwise than the reference ({})", direct.report().engine);
    assert_eq!(direct.fingerprint(), reference.fingerprint(), "fingerprints differ");
    assert_eq!(direct.sinks(), reference.sinks());
    assert_eq!(engine_blind(direct.report()), engine_blind(reference.report()));
}

/// The cache folder every `s40` the tests start is given (`S40_CACHE_DIR`),
/// in the build's scratch folder rather than the user's.
pub fn cache_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join("s40-cache")
}

/// [`tree`] with `sad-synthetic-4stripes.json` cut to a 64x24 frame (the
/// 4-chip board in about a second).
pub fn small_stripes_tree(name: &str) -> PathBuf {
    let d = tree(name);
    let f = d.join("scenarios/stereo/sad-synthetic-4stripes.json");
    let small = std::fs::read_to_string(&f).unwrap().replace("\"width\": 384", "\"width\": 64").replace("\"height\": 288", "\"height\": 24");
    std::fs::write(&f, small).unwrap();
    d
}

/// Run the `s40` binary in `cwd`: exit code, stdout, stderr.
pub fn s40(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_s40")).args(args).current_dir(cwd).env("S40_CACHE_DIR", cache_dir()).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// A scratch folder `s40-NAME-PID` with the scenarios and programs in it, as
/// in the repository (and an empty `scenarios/sweeps`).
pub fn tree(name: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = std::env::temp_dir().join(format!("s40-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    for sub in ["scenarios/stereo", "scenarios/demo", "programs", "programs/stereo", "programs/demo"] {
        std::fs::create_dir_all(d.join(sub)).unwrap();
        for e in std::fs::read_dir(root.join(sub)).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                std::fs::copy(e.path(), d.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
    std::fs::create_dir_all(d.join("scenarios/sweeps")).unwrap();
    d
}

/// A 2x2 chip, every core I/O-capable, with DB001-like class costs so that
/// cores drift apart in time (the fuzz targets use it too).
pub const QUAD: &str = include_str!("../data/quad.json");

/// A pipeline on the 2x2 chip: source west of core 0, then 0 -> 1 -> 3 -> 2,
/// sink west of 2. Each core with the side it reads from and the side it writes to.
pub const SNAKE: [(u16, s40_engine::Side, s40_engine::Side); 4] = {
    use s40_engine::Side::{East, North, South, West};
    [(0, West, East), (1, West, North), (3, South, West), (2, East, West)]
};

/// `b` with `stages` (role, program source) on the cores of `snake` (each
/// reading its input side as `in`, writing its output side as `out`, both as
/// `both`), a source of `words` words west of the first core (one every
/// `source_ps`, from `source_ps / 3`) and a sink west of the last (one every
/// `sink_ps`); core ids are `b`'s (a board's, on a board).
pub fn pipeline(mut b: s40_engine::ChipBuilder, snake: &[(u16, s40_engine::Side, s40_engine::Side)], stages: &[(String, String)], words: usize, (source_ps, sink_ps): (u64, u64)) -> s40_engine::ChipBuilder {
    use s40_engine::{CoreId, CoreSetup, DeviceKind, DeviceSetup, Side};
    use s40_isa::{PortSet, Word};
    let shape = b.board_shape().clone();
    for (&(core, input, output), (role, src)) in snake.iter().zip(stages) {
        let id = CoreId(core);
        let (i, o) = (shape.port_of(id, input), shape.port_of(id, output));
        let mut syms = s40_asm::Symbols::default();
        syms.ports.insert("in".into(), i.addr());
        syms.ports.insert("out".into(), o.addr());
        syms.ports.insert("both".into(), PortSet::from_bits(PortSet::single(i).bits() | PortSet::single(o).bits()).addr());
        let p = s40_asm::assemble("stage.fs", src, &syms).unwrap_or_else(|e| panic!("{role}: {e}"));
        b = b.core(CoreSetup { core: id, role: role.clone(), image: p.image(), entry: p.entry, source: None });
    }
    let (first, last) = (CoreId(snake[0].0), CoreId(snake[snake.len() - 1].0));
    b.device(DeviceSetup {
        name: "in".into(),
        core: first,
        side: Side::West,
        kind: DeviceKind::Source { words: (1..=words as u32).map(|w| Word::masked(w * 7919)).collect(), interval: Picos(source_ps), start: Picos(source_ps / 3) },
    })
    .device(DeviceSetup { name: "out".into(), core: last, side: Side::West, kind: DeviceKind::Sink { interval: Picos(sink_ps) } })
}

/// Compare `text` with `tests/golden/NAME`, a file recorded from a real
/// run; `S40_BLESS=1` records it again.
pub fn golden(name: &str, text: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(name);
    if std::env::var_os("S40_BLESS").is_some() {
        std::fs::write(&path, text).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}; S40_BLESS=1 records it", path.display()));
    assert_eq!(text, want, "{name} changed; S40_BLESS=1 records it again");
}
