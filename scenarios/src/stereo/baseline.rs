//! A split frame's one-chip baseline (the speedup's yardstick): the whole
//! frame on the placement as it is, run on its own thread beside the board,
//! and its steps kept in a cache by what the run is made of, so a frame run
//! again costs the board alone.
//!
//! The cache is one small file a baseline, in the folder the scenario is
//! given ([`crate::experiment::Experiment::set_cache_dir`]; the `s40` binary
//! gives `$S40_CACHE_DIR`, else `$XDG_CACHE_HOME/s40`, else `~/.cache/s40`;
//! none, no cache). Its name is a digest of the chip as built (every program image, device
//! word, cost and setting: the builder's whole state) and of the `s40`
//! binary (its path, size and modification time), so a change to either
//! runs the baseline again. A file that cannot be read or written is a miss,
//! never an error: the figure is then computed, as without a cache.

use super::StereoScenario;
use s40_engine::{NoObserver, Simulation};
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
    /// The one-chip baseline's simulation, on the profile and engine `sim`
    /// (the board's) has, and its cache file; `None` when the frame does not
    /// split or fit.
    fn baseline_sim(&self, sim: &Simulation) -> Option<(Simulation, Option<PathBuf>)> {
        let builder = self.one_chip.as_ref()?.builder.clone().with_profile(sim.profile().clone()).ok()?.engine(sim.engine());
        let file = self.cache_dir.as_deref().and_then(|dir| cache_file(dir, &format!("{builder:?}")));
        Some((builder.build().ok()?, file))
    }

    /// Start the baseline beside the board's run on `sim`: from the cache,
    /// or on its own thread (the two share nothing), so the speedup figure
    /// costs no wall time.
    pub(crate) fn start_baseline(&self, sim: &Simulation) {
        let Some((mut base, file)) = self.baseline_sim(sim) else { return };
        // Raised when the board's run stops early (a Ctrl-C among the ways):
        // the baseline's figure is then not wanted.
        let stop = Arc::new(AtomicBool::new(false));
        base.set_interrupt(stop.clone());
        let steps = std::thread::spawn(move || cached_or_run(&mut base, file));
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
                let (mut base, file) = self.baseline_sim(sim)?;
                if let Some(flag) = sim.interrupt_flag() {
                    base.set_interrupt(flag);
                }
                cached_or_run(&mut base, file)
            }
            (None, true) => None,
        }
    }
}

/// The steps `base` takes: from `file` when it holds them, else run (and
/// written there when the run finished).
fn cached_or_run(base: &mut Simulation, file: Option<PathBuf>) -> Option<u64> {
    if let Some(steps) = file.as_ref().and_then(|f| std::fs::read_to_string(f).ok()).and_then(|t| t.trim().parse().ok()) {
        return Some(steps);
    }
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
    let key = crate::sweep::hash_bytes(binary.bytes().chain(built.bytes()));
    Some(dir.join("baselines").join(format!("{key}.steps")))
}
