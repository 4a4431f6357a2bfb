//! `s40 regress`: run every scenario that pins expectations and compare.
//!
//! The goldens live in `scenarios/goldens.json`, one record per scenario
//! file: steps, opcodes, event fingerprint, a checksum of the output words
//! and the opcodes of every core. They are recorded from real runs with
//! `s40 regress --bless`. Scenarios that need `../shared/data` are skipped,
//! with a printed reason, when it is absent. A change of the per-core counts
//! names the cores and by how much each moved.

use crate::commands::{out, Failure};
use anyhow::{bail, Context, Result};
use s40_mapping::Folder;
use s40_scenarios::{Experiment, Inputs, Kinds};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The scenarios `s40 regress` runs, relative to the repository root.
pub const SCENARIOS: [&str; 42] = [
    "scenarios/demo/run.json",
    "scenarios/demo/placement.json",
    "scenarios/demo/placement-relays.json",
    "scenarios/stereo/sad-synthetic.json",
    "scenarios/stereo/ssd-synthetic.json",
    "scenarios/stereo/sad-synthetic-wta.json",
    "scenarios/stereo/sad-synthetic-wta-unrolled.json",
    "scenarios/stereo/sad-synthetic-wta-lean.json",
    "scenarios/stereo/sad-synthetic-wta-stream.json",
    "scenarios/stereo/sad-synthetic-wta-sad.json",
    "scenarios/stereo/ssd-synthetic-wta.json",
    "scenarios/stereo/ssd-synthetic-wta-lean.json",
    "scenarios/stereo/ssd-synthetic-wta-stream.json",
    "scenarios/stereo/ssd-synthetic-wta-ssd.json",
    "scenarios/stereo/sad-synthetic-3fps.json",
    "scenarios/stereo/sad-synthetic-wta-25fps.json",
    "scenarios/stereo/sad-synthetic-wta-27fps.json",
    "scenarios/stereo/sad-tsukuba.json",
    "scenarios/stereo/ssd-tsukuba.json",
    "scenarios/stereo/sad-tsukuba-wta.json",
    "scenarios/stereo/ssd-tsukuba-wta.json",
    "scenarios/stereo/oa-stripes-synthetic.json",
    "scenarios/stereo/oa-stripes-synthetic-lean.json",
    "scenarios/stereo/oa-stripes-synthetic-stream.json",
    "scenarios/stereo/oa-stripes-synthetic-sad.json",
    "scenarios/stereo/oa-tiles-synthetic.json",
    "scenarios/stereo/oa-stripes-tsukuba.json",
    "scenarios/stereo/oa-tiles-tsukuba.json",
    "scenarios/stereo/sad-synthetic-4stripes.json",
    "scenarios/stereo/sad-synthetic-4stripes-lean.json",
    "scenarios/stereo/sad-synthetic-4stripes-stream.json",
    "scenarios/stereo/sad-synthetic-4stripes-sad.json",
    "scenarios/stereo/sad-synthetic-4frames-sad.json",
    "scenarios/stereo/sad-synthetic-4frames-sad-180fps.json",
    "scenarios/stereo/sad-tsukuba-4stripes.json",
    "scenarios/stereo/sad-synthetic-vga.json",
    "scenarios/stereo/sad-tsukuba-bands.json",
    "scenarios/stereo/sad-synthetic-deep32.json",
    "scenarios/stereo/sad-tsukuba-deep32.json",
    "scenarios/stereo/sad-synthetic-deep64.json",
    "scenarios/stereo/sad-synthetic-deep64-pack.json",
    "scenarios/stereo/sad-adirondack-12chips.json",
];

fn checksum(words: impl Iterator<Item = u32>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        h = (h ^ w as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

fn record(doc: &s40_scenarios::RunDocument, output: String) -> Value {
    json!({
        "steps": doc.chip.steps,
        "ops": doc.chip.ops,
        "fingerprint": doc.chip.fingerprint,
        "output": output,
        "core-ops": doc.cores.iter().map(|c| c.counters.ops).collect::<Vec<_>>(),
    })
}

/// Run one scenario file and return its record, or `None` when its data is absent.
fn run_one(root: &Path, rel: &str, engine: s40_engine::Engine, threads: usize) -> Result<Option<Value>> {
    let path = root.join(rel);
    let text = s40_mapping::files::read_text(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let input = s40_mapping::InputFile::parse(rel, text)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let files = Folder { base: base.clone() };
    let inputs = Inputs::new(&files, &base);
    let mut exp = match Experiment::load(&input, inputs, &Kinds::builtin()) {
        Ok(exp) => exp,
        Err(s40_scenarios::ScenarioError::Image { path, .. }) if path.contains("shared/data") => {
            out(&format!("{rel}: SKIPPED, {path} is not present (needs ../shared/data)\n"))?;
            return Ok(None);
        }
        Err(e) => return Err(e.into()),
    };
    exp.set_engine(engine);
    exp.set_threads(threads);
    // Every pinned program is one an F18A runs as written: a carry-hazard add stops the run.
    exp.set_hazards(s40_engine::HazardCheck::Trap)?;
    let m = exp.run()?;
    reads_back(rel, &m.doc)?;
    if let Some(e) = m.stop {
        return Err(anyhow::Error::new(e).context(rel.to_string()));
    }
    if let Some(why) = m.mismatch {
        return Err(Failure::Mismatch(format!("{rel}: {why}")).into());
    }
    Ok(Some(record(&m.doc, checksum(m.output.into_iter()))))
}

/// The run document, written as JSON and read back into its types, is the
/// same value: the document holds what its schema says, no more, no less.
fn reads_back(rel: &str, doc: &s40_scenarios::RunDocument) -> Result<()> {
    let value = serde_json::to_value(doc)?;
    let back: s40_scenarios::RunDocument = serde_json::from_value(value.clone()).with_context(|| format!("{rel}: the run document does not read back into its types"))?;
    if serde_json::to_value(&back)? != value {
        bail!("{rel}: the run document changes on its way through its types");
    }
    Ok(())
}

/// Which cores' opcode counts moved, and by how much: "core 1 +2, core 5 -4".
fn core_changes(want: Option<&Value>, now: Option<&Value>) -> String {
    let counts = |v: Option<&Value>| -> Vec<i64> { v.and_then(Value::as_array).map(|a| a.iter().map(|x| x.as_i64().unwrap_or(0)).collect()).unwrap_or_default() };
    let (a, b) = (counts(want), counts(now));
    let moved: Vec<String> = (0..a.len().max(b.len()))
        .filter_map(|c| {
            let (x, y) = (a.get(c).copied().unwrap_or(0), b.get(c).copied().unwrap_or(0));
            (x != y).then(|| format!("core {c} {:+}", y - x))
        })
        .collect();
    moved.join(", ")
}

/// A scenario's record (or `None` when skipped) and its wall seconds, once it has run.
type Finished = Option<(Result<Option<Value>>, f64)>;

/// Which scenarios a regression runs: those whose path contains `only`
/// (every one when `None`), less those whose path contains any of `skip`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Choice<'a> {
    /// `--only`.
    pub only: Option<&'a str>,
    /// `--skip`, repeatable.
    pub skip: &'a [String],
}

/// Run the regression on the scenarios of `choice`; with `bless`, record
/// their goldens instead of comparing. Every scenario runs on `engine`, a
/// board on up to `threads` threads.
pub fn regress(root: &Path, bless: bool, choice: Choice, jobs: usize, (engine, threads): (s40_engine::Engine, usize)) -> Result<()> {
    let golden_path: PathBuf = root.join("scenarios/goldens.json");
    let mut goldens: serde_json::Map<String, Value> = match std::fs::read_to_string(&golden_path) {
        Ok(t) => serde_json::from_str(&t).with_context(|| format!("{}: not valid JSON", golden_path.display()))?,
        Err(_) if bless => serde_json::Map::new(),
        Err(e) => bail!("cannot read {}: {e} (record it with `s40 regress --bless`)", golden_path.display()),
    };
    let mut changes = vec![];
    let asked: Vec<&str> = SCENARIOS.into_iter().filter(|s| choice.only.is_none_or(|o| s.contains(o))).collect();
    if asked.is_empty() {
        bail!("--only {}: no scenario's path contains it (see `s40 regress` for the list)", choice.only.unwrap_or(""));
    }
    if let Some(k) = choice.skip.iter().find(|k| !asked.iter().any(|s| s.contains(k.as_str()))) {
        bail!("--skip {k}: no scenario's path contains it (see `s40 regress` for the list)");
    }
    let (chosen, skipped): (Vec<&str>, Vec<&str>) = asked.into_iter().partition(|s| !choice.skip.iter().any(|k| s.contains(k.as_str())));
    if chosen.is_empty() {
        bail!("--skip {}: no scenario is left to run", choice.skip.join(", --skip "));
    }
    for rel in &skipped {
        out(&format!("{rel}: skipped (--skip)\n"))?;
    }
    // `jobs` scenarios at once; their results are reported in list order.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Finished>> = std::sync::Mutex::new((0..chosen.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, chosen.len()) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(rel) = chosen.get(k) else { break };
                let t = std::time::Instant::now();
                let r = run_one(root, rel, engine, threads);
                results.lock().unwrap_or_else(|e| e.into_inner())[k] = Some((r, t.elapsed().as_secs_f64()));
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    for (rel, result) in chosen.iter().copied().zip(results) {
        let Some((result, secs)) = result else { continue };
        let Some(now) = result? else { continue };
        out(&format!("{rel}: {} steps ({secs:.1} s)\n", now["steps"]))?;
        match goldens.get(rel) {
            Some(want) if !bless => {
                for key in ["steps", "ops", "fingerprint", "output", "core-ops"] {
                    if want.get(key) != now.get(key) {
                        if key == "core-ops" {
                            changes.push(format!("{rel:<48} {key:<12} {}", core_changes(want.get(key), now.get(key))));
                        } else {
                            let show = |v: Option<&Value>| v.map(Value::to_string).unwrap_or("-".into());
                            changes.push(format!("{rel:<48} {key:<12} {:>20} -> {}", show(want.get(key)), show(now.get(key))));
                        }
                    }
                }
            }
            None if !bless => changes.push(format!("{rel:<48} no golden recorded")),
            _ => {}
        }
        if bless {
            goldens.insert(rel.to_string(), now);
        }
    }
    if bless {
        let text = serde_json::to_string_pretty(&Value::Object(goldens))? + "\n";
        s40_reports::write::atomic(golden_path.parent().unwrap_or(root), "goldens.json", text.as_bytes())?;
        out(&format!("recorded {}\n", golden_path.display()))?;
        return Ok(());
    }
    if changes.is_empty() {
        out("no changes\n")?;
        Ok(())
    } else {
        let mut table = format!("\n{:<48} {:<12} {:>20}    now\n", "scenario", "field", "golden");
        for c in &changes {
            table.push_str(c);
            table.push('\n');
        }
        out(&table)?;
        Err(Failure::Changed(format!("{} expectation(s) changed; `s40 regress --bless` records the new values if they are intended", changes.len())).into())
    }
}
