//! A split frame's one-chip baseline (the speedup's yardstick): the whole
//! frame on the placement as it is, run on its own thread beside the board,
//! and its steps kept in a cache by what the run is made of, so a frame run
//! again costs the board alone.
//!
//! The cache is one small file a baseline, in the folder the scenario is
//! given ([`crate::experiment::Experiment::set_cache_dir`]; the `s40` binary
//! gives `$S40_CACHE_DIR`, else `$XDG_CACHE_HOME/s40`, else `~/.cache/s40`,
//! and `S40_CACHE_DIR=off` none). Its name is a 112-bit digest (two
//! independent hashes) of the chip as built (every program image, device
//! word, cost and setting: the builder's whole state, but the engine, which
//! gives the same steps) and of the `s40` binary (its path, size and
//! modification time), so a change to either runs the baseline again. A
//! file that cannot be read or written is a miss, never an error: the
//! figure is then computed, as without a cache. The digest is taken on the
//! baseline's own thread.

use super::StereoScenario;
use s40_engine::{ChipBuilder, Engine, NoObserver, Simulation};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The one-chip baseline running on its own thread: its steps, when it finished.
#[derive(Debug)]
pub(crate) struct Baseline {
    steps: std::thread::JoinHandle<Option<u64>>,
    stop: Arc<AtomicBool>,
}

impl StereoScenario {
    /// The one-chip baseline's builder, on the profile and engine `sim`
    /// (the board's) has; `None` when the frame does not split or fit.
    fn baseline_builder(&self, sim: &Simulation) -> Option<ChipBuilder> {
        self.one_chip.as_ref()?.builder.clone().with_profile(sim.profile().clone()).ok().map(|b| b.engine(sim.engine()))
    }

    /// Start the baseline beside the board's run on `sim`: from the cache,
    /// or on its own thread (the two share nothing), so the speedup figure
    /// costs no wall time.
    pub(crate) fn start_baseline(&self, sim: &Simulation) {
        let Some(builder) = self.baseline_builder(sim) else { return };
        // Raised when the board's run stops early (a Ctrl-C among the ways):
        // the baseline's figure is then not wanted.
        let stop = Arc::new(AtomicBool::new(false));
        let (flag, dir) = (stop.clone(), self.cache_dir.clone());
        let steps = std::thread::spawn(move || cached_or_run(builder, dir, flag));
        *self.baseline.lock().unwrap_or_else(|e| e.into_inner()) = Some(Baseline { steps, stop });
    }

    /// The baseline's steps for the board's run on `sim`, which stopped
    /// early if `stopped`: `None` then, or when the frame has no baseline.
    /// Waits for the one started beside the run, stopping it on Ctrl-C;
    /// runs it here if none was.
    pub(crate) fn baseline_steps(&self, sim: &Simulation, stopped: bool) -> Option<u64> {
        let started = self.baseline.lock().unwrap_or_else(|e| e.into_inner()).take();
        match (started, stopped) {
            (Some(b), false) => {
                while !b.steps.is_finished() {
                    if sim.interrupt_flag().is_some_and(|f| f.load(Ordering::Relaxed)) {
                        b.stop.store(true, Ordering::Relaxed);
                    }
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
                b.steps.join().ok().flatten()
            }
            (Some(b), true) => {
                b.stop.store(true, Ordering::Relaxed);
                let _ = b.steps.join();
                None
            }
            (None, false) => {
                let builder = self.baseline_builder(sim)?;
                let flag = sim.interrupt_flag().unwrap_or_default();
                cached_or_run(builder, self.cache_dir.clone(), flag)
            }
            (None, true) => None,
        }
    }
}

/// The steps the chip of `builder` takes: from its cache file in `dir`
/// when that holds them, else run (stopped when `stop` is raised) and
/// written there when the run finished.
fn cached_or_run(builder: ChipBuilder, dir: Option<PathBuf>, stop: Arc<AtomicBool>) -> Option<u64> {
    let file = dir.and_then(|d| cache_file(&d, &format!("{:?}", builder.clone().engine(Engine::Direct))));
    if let Some(steps) = file.as_ref().and_then(|f| std::fs::read_to_string(f).ok()).and_then(|t| t.trim().parse().ok()) {
        return Some(steps);
    }
    let mut base = builder.build().ok()?;
    base.set_interrupt(stop);
    let steps = base.run(&mut NoObserver).ok().map(|_| base.report().steps)?;
    if let Some(f) = file {
        remember(&f, steps);
    }
    Some(steps)
}

/// Write `steps` to `file` whole (a temporary file renamed), or not at all.
fn remember(file: &std::path::Path, steps: u64) {
    let Some(dir) = file.parent() else { return };
    let tmp = file.with_extension(format!("tmp{}", std::process::id()));
    let written = std::fs::create_dir_all(dir).and_then(|_| std::fs::write(&tmp, format!("{steps}\n"))).and_then(|_| std::fs::rename(&tmp, file));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
}

/// The cache file in `dir` of a baseline whose builder reads `built`.
fn cache_file(dir: &std::path::Path, built: &str) -> Option<PathBuf> {
    let exe = std::env::current_exe().ok()?;
    let meta = std::fs::metadata(&exe).ok()?;
    let modified = meta.modified().ok()?.duration_since(std::time::UNIX_EPOCH).ok()?.as_nanos();
    let binary = format!("{}:{}:{modified}", exe.display(), meta.len());
    let fnv = crate::sweep::hash_bytes(binary.bytes().chain(built.bytes()));
    let mut sip = std::hash::DefaultHasher::new();
    std::hash::Hash::hash(&(&binary, built), &mut sip);
    Some(dir.join("baselines").join(format!("{fnv}{:016x}.steps", std::hash::Hasher::finish(&sip))))
}
