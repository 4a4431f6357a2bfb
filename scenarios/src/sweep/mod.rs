//! Sweeps: many runs of one base file, one per combination of axis values,
//! each measured into a row; the rows as JSON lines, CSV, a Markdown table
//! and plots.
//!
//! ```json
//! { "version": 1, "base": "stereo/sad-synthetic-wta.json",
//!   "axes": { "placement": ["stereo/placement.json", "stereo/placement-wta.json"],
//!             "profile": ["s40c18", "s40c18-db001"],
//!             "camera-fps": [25, 27],
//!             "scene": [{ "synthetic": { "width": 96, "height": 24 } }],
//!             "scenario.oa.near": [8, 9],
//!             "placement.roles.pe3.core": [19, 43] } }
//! ```
//!
//! Paths are relative to the sweep file; `placement` and `profile` also take
//! a glob (`"stereo/placement*.json"`). `camera-fps`, `scene` (the scenario's
//! `input`) and `scenario.KEY` set keys of a scenario base; `placement.KEY`
//! sets keys of the placement, whether the base is a scenario or a placement.
//! The runs are the product of the axes in the order written, or `runs`, an
//! explicit list of settings. Each run's id is a hash of its settings, so it
//! stays the same however the sweep is sliced, and the sweep's own hash is
//! of every run's id: shards of one sweep carry the same hash.
//!
//! [`Sweep::execute`] runs on `jobs` threads; every finished row reaches the
//! caller at once (the CLI appends it to `sweep.jsonl`). [`rows`] owns the
//! rows, the meta file and the tables people read from them.

mod rows;

pub use rows::{cell, figures, label, read_rows, short, snake, write_tables, Charts, Meta, MetaRun, Row, RunIndex};

use crate::experiment::{Experiment, Inputs, Kinds};
use s40_engine::ChipProfile;
use s40_engine::json::KeyError;
use s40_mapping::{FileKind, Folder, InputFile};
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct SpecFile {
    version: u32,
    base: String,
    #[serde(default)]
    axes: Ordered,
    #[serde(default)]
    runs: Vec<BTreeMap<String, Value>>,
    #[serde(default)]
    step_limit: Option<u64>,
}

/// A JSON object's entries in the order the file writes them (the axes'
/// product runs in that order).
#[derive(Debug, Default)]
struct Ordered(Vec<(String, Value)>);

impl<'de> Deserialize<'de> for Ordered {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Ordered, D::Error> {
        struct Entries;
        impl<'de> serde::de::Visitor<'de> for Entries {
            type Value = Ordered;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object of axes, { \"name\": [values] }")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Ordered, A::Error> {
                let mut out = vec![];
                while let Some(e) = m.next_entry::<String, Value>()? {
                    out.push(e);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(Entries)
    }
}

/// The scenario key a named axis sets.
fn scenario_key(axis: &str) -> Option<&str> {
    match axis {
        "camera-fps" => Some("camera-fps"),
        "scene" => Some("input"),
        "placement" => Some("placement"),
        other => other.strip_prefix("scenario."),
    }
}

/// What a sweep hands each finished run to, beside its row (to keep its
/// report, say).
pub type Keep<'a> = dyn Fn(&RunSpec, &Experiment, &crate::experiment::Measured) + Sync + 'a;

/// The named axes; any other axis is `scenario.KEY` or `placement.KEY`.
const AXES: [&str; 4] = ["placement", "profile", "camera-fps", "scene"];

/// One run of a sweep: its settings, axis by axis.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// A hash of the settings (12 hex digits).
    pub id: String,
    /// Axis name to value.
    pub settings: BTreeMap<String, Value>,
}

/// A loaded sweep.
#[derive(Debug)]
pub struct Sweep {
    /// The sweep file, as errors name it.
    pub file: String,
    /// Its folder: paths in it are relative to this.
    pub dir: PathBuf,
    /// The base file.
    pub base: PathBuf,
    /// Axis names, in the order the file gives them.
    pub axes: Vec<String>,
    /// Every run, in product order.
    pub runs: Vec<RunSpec>,
    /// A hash of every run's id.
    pub hash: String,
    step_limit: Option<u64>,
    /// What the base file is, read once (or why it could not be told).
    base_kind: Result<FileKind, String>,
}

/// FNV-1a of `text`, 64 bits, as 12 hex digits: short ids that stay put.
pub fn hash(text: &str) -> String {
    hash_bytes(text.bytes())
}

/// [`hash`] of any bytes.
pub fn hash_bytes(bytes: impl IntoIterator<Item = u8>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:012x}", h >> 16)
}

fn key_err(file: &str, key: impl Into<String>, message: impl Into<String>) -> KeyError {
    KeyError::new(file, key, message)
}

/// Most runs a sweep may have unless asked for more (`--max-runs`).
pub const MAX_RUNS: usize = 100_000;

impl Sweep {
    /// Load the sweep file `path` (text `text`) and work out its runs: at
    /// most `max_runs`, counted before any is made.
    pub fn load(path: &Path, text: &str, max_runs: usize) -> Result<Sweep, KeyError> {
        let file = path.display().to_string();
        let spec: SpecFile = s40_engine::json::parse(&file, text)?;
        if spec.version != 1 {
            return Err(key_err(&file, "version", format!("version {} is not supported (1 is)", spec.version)));
        }
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let base = s40_mapping::files::tidy(&dir.join(&spec.base));
        if !base.is_file() {
            return Err(key_err(&file, "base", format!("no such file: {}", base.display())));
        }
        let mut axes: Vec<(String, Vec<Value>)> = vec![];
        for (name, values) in &spec.axes.0 {
            let key = format!("axes.{name}");
            check_axis(&file, &key, name)?;
            if let Some((other, _)) = axes.iter().find(|(o, _)| scenario_key(o).is_some() && scenario_key(o) == scenario_key(name)) {
                return Err(key_err(&file, key, format!("sets the same key as `axes.{other}`")));
            }
            if let Some((other, _)) = axes.iter().find(|(o, _)| snake(o) == snake(name)) {
                return Err(key_err(&file, key, format!("is the table column `{}`, as `axes.{other}` is", snake(name))));
            }
            let values = match values {
                Value::String(pattern) if name == "placement" || name == "profile" => glob(&file, &key, &dir, pattern)?,
                Value::Array(v) if v.is_empty() => return Err(key_err(&file, key, "an axis needs at least one value")),
                Value::Array(v) => v.clone(),
                _ => return Err(key_err(&file, key, "an axis is a list of values (placement and profile also take a glob)")),
            };
            for (i, v) in values.iter().enumerate() {
                check_value(&file, &format!("{key}[{i}]"), &dir, name, v)?;
            }
            axes.push((name.clone(), values));
        }
        let count = axes.iter().try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()));
        if count.is_none_or(|n| n > max_runs) {
            let sizes: Vec<String> = axes.iter().map(|(n, v)| format!("{n} {}", v.len())).collect();
            let n = count.map_or("more than 2^64".to_string(), |n| s40_reports::group(n as u64));
            return Err(key_err(&file, "axes", format!("{n} runs ({}), past the limit of {}: --max-runs raises it", sizes.join(" x "), s40_reports::group(max_runs as u64))));
        }
        if spec.runs.len() > max_runs {
            return Err(key_err(&file, "runs", format!("{} runs, past the limit of {}: --max-runs raises it", s40_reports::group(spec.runs.len() as u64), s40_reports::group(max_runs as u64))));
        }
        let base_input = s40_mapping::files::read_text(&base)
            .map_err(|e| e.to_string())
            .and_then(|text| InputFile::parse(&base.display().to_string(), text).map_err(|e| e.to_string()));
        if let Ok(i) = &base_input {
            if i.get("base").is_some() {
                return Err(key_err(&file, "base", format!("{} is a sweep file; a sweep's base is a scenario, placement or run file", spec.base)));
            }
            let scenario_axis = axes.iter().map(|(n, _)| n.as_str()).chain(spec.runs.iter().flat_map(|r| r.keys().map(String::as_str))).find(|n| *n != "placement" && scenario_key(n).is_some());
            if let (Some(name), false) = (scenario_axis, i.kind() == FileKind::Scenario) {
                return Err(key_err(&file, format!("axes.{name}"), format!("sets a key of a scenario, but the base {} is a {} file", spec.base, if i.kind() == FileKind::Placement { "placement" } else { "run" })));
            }
        }
        let settings: Vec<BTreeMap<String, Value>> = match (axes.is_empty(), spec.runs.is_empty()) {
            (false, false) => return Err(key_err(&file, "runs", "give `axes` or `runs`, not both")),
            (true, true) => vec![BTreeMap::new()],
            (false, true) => product(&axes),
            (true, false) => {
                for (i, r) in spec.runs.iter().enumerate() {
                    for (name, v) in r {
                        let key = format!("runs[{i}].{name}");
                        check_axis(&file, &key, name)?;
                        check_value(&file, &key, &dir, name, v)?;
                    }
                }
                spec.runs.clone()
            }
        };
        let names: Vec<String> = if axes.is_empty() {
            settings.iter().flat_map(|s| s.keys().cloned()).collect::<std::collections::BTreeSet<_>>().into_iter().collect()
        } else {
            axes.iter().map(|(n, _)| n.clone()).collect()
        };
        let runs: Vec<RunSpec> = settings
            .into_iter()
            .map(|s| RunSpec { id: hash(&serde_json::to_string(&s).unwrap_or_default()), settings: s })
            .collect();
        let mut seen = std::collections::HashSet::new();
        if let Some(r) = runs.iter().find(|r| !seen.insert(r.id.clone())) {
            return Err(key_err(&file, "axes", format!("two runs have the same settings ({})", label(&r.settings))));
        }
        let hash = hash(&(spec.base.clone() + &runs.iter().map(|r| r.id.as_str()).collect::<Vec<_>>().join(",")));
        let base_kind = base_input.map(|i| i.kind());
        Ok(Sweep { file, dir, base, axes: names, runs, hash, step_limit: spec.step_limit, base_kind })
    }

    /// The runs of shard `i` of `n` (every n-th, from the i-th).
    pub fn shard(&self, i: usize, n: usize) -> Vec<&RunSpec> {
        self.runs.iter().enumerate().filter(|(k, _)| k % n.max(1) == i).map(|(_, r)| r).collect()
    }

    /// A digest of every file run `r` reads (its base after the overrides,
    /// placement, programs, profile): a row is reused only while it matches.
    pub fn digest(&self, r: &RunSpec) -> String {
        self.experiment(r).map(|(_, d)| d).unwrap_or_else(|e| hash(&e))
    }

    /// The experiment one run builds, and the digest of what it read.
    fn experiment(&self, r: &RunSpec) -> Result<(Experiment, String), String> {
        let mut base = self.base.clone();
        let mut scenario_keys: Vec<(String, Value)> = vec![];
        let mut placement_keys: Vec<(String, Value)> = vec![];
        let mut profile = None;
        for (name, v) in &r.settings {
            match name.as_str() {
                "placement" => {
                    let p = self.dir.join(v.as_str().unwrap_or_default());
                    match self.base_kind.clone()? {
                        FileKind::Scenario => scenario_keys.push(("placement".into(), absolute(&p).display().to_string().into())),
                        _ => base = p,
                    }
                }
                "profile" => profile = v.as_str().map(str::to_string),
                "camera-fps" => scenario_keys.push(("camera-fps".into(), v.clone())),
                "scene" => scenario_keys.push(("input".into(), v.clone())),
                other => match (other.strip_prefix("scenario."), other.strip_prefix("placement.")) {
                    (Some(k), _) => scenario_keys.push((k.into(), v.clone())),
                    (_, Some(k)) => placement_keys.push((k.into(), v.clone())),
                    _ => {}
                },
            }
        }
        let name = base.display().to_string();
        let text = s40_mapping::files::read_text(&base).map_err(|e| format!("cannot read {name}: {e}"))?;
        let mut noted = text.clone();
        let mut input = InputFile::parse(&name, text).map_err(|e| e.to_string())?;
        if !scenario_keys.is_empty() {
            if input.kind() != FileKind::Scenario {
                return Err(format!("{name}: `{}` sets a scenario key, but this is not a scenario", scenario_keys[0].0));
            }
            for (k, value) in scenario_keys {
                set_path(input.value_mut(), &k, value);
            }
            noted = input.value().to_string();
        }
        let folder = base.parent().map(Path::to_path_buf).unwrap_or_default();
        let files = Recording { files: Folder { base: folder.clone() }, read: Mutex::new(noted) };
        let inputs = Inputs { placement_keys: &placement_keys, ..Inputs::new(&files, &folder) };
        let mut exp = Experiment::load(&input, inputs, &Kinds::builtin()).map_err(|e| e.to_string())?;
        if let Some(p) = profile {
            let profiles = Recording { files: Folder { base: self.dir.clone() }, read: Mutex::new(String::new()) };
            let profile = s40_mapping::load_profile(&self.file, &p, &profiles).map_err(|e| e.to_string())?;
            files.note(&p, &profiles.read.into_inner().unwrap_or_else(|e| e.into_inner()));
            exp.set_profile(profile).map_err(|e| e.to_string())?;
        }
        if let Some(n) = self.step_limit {
            exp.set_step_limit(n);
        }
        let digest = hash(&files.read.into_inner().unwrap_or_else(|e| e.into_inner()));
        Ok((exp, digest))
    }

    /// Run `r` and measure it into a row; a run that cannot be loaded or
    /// built is a row too, with its error. `keep` sees every run that ran.
    pub fn run_one(&self, r: &RunSpec, interrupt: Option<&Arc<AtomicBool>>, keep: Option<&Keep<'_>>) -> Row {
        let t = std::time::Instant::now();
        let mut row = Row { id: r.id.clone(), settings: r.settings.clone(), status: "ok".into(), ..Row::default() };
        let built = self.experiment(r).and_then(|(exp, digest)| {
            row.inputs = digest;
            exp.build().map(|sim| (exp, sim)).map_err(|e| e.to_string())
        });
        match built {
            Err(e) => {
                if row.inputs.is_empty() {
                    row.inputs = hash(&e);
                }
                row.status = "error".into();
                row.error = Some(first_line(&e));
            }
            Ok((exp, mut sim)) => {
                if let Some(f) = interrupt {
                    sim.set_interrupt(f.clone());
                }
                let m = exp.run_on(sim, &mut s40_engine::NoObserver);
                if let Some(k) = keep {
                    k(r, &exp, &m);
                }
                row.measured(&m);
            }
        }
        row.wall_s = t.elapsed().as_secs_f64();
        row
    }

    /// Run `runs` on `jobs` threads; `done` hears of every row as it is
    /// finished. Once `interrupt` is set, no new run starts, and the runs
    /// under way stop with status `interrupted`.
    pub fn execute(&self, runs: &[&RunSpec], jobs: usize, interrupt: Option<&Arc<AtomicBool>>, done: &(dyn Fn(&Row) + Sync), keep: Option<&Keep<'_>>) -> Vec<Row> {
        let next = AtomicUsize::new(0);
        let rows: Mutex<Vec<(usize, Row)>> = Mutex::new(vec![]);
        std::thread::scope(|s| {
            for _ in 0..jobs.clamp(1, runs.len().max(1)) {
                s.spawn(|| loop {
                    if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(r) = runs.get(k) else { break };
                    let row = self.run_one(r, interrupt, keep);
                    done(&row);
                    rows.lock().unwrap_or_else(|e| e.into_inner()).push((k, row));
                });
            }
        });
        let mut rows = rows.into_inner().unwrap_or_else(|e| e.into_inner());
        rows.sort_by_key(|(k, _)| *k);
        rows.into_iter().map(|(_, r)| r).collect()
    }
}

/// Files read through it, and everything they said, for a digest of a run's inputs.
struct Recording {
    files: Folder,
    read: Mutex<String>,
}

impl Recording {
    fn note(&self, path: &str, text: &str) {
        let mut r = self.read.lock().unwrap_or_else(|e| e.into_inner());
        r.push_str(path);
        r.push('\0');
        r.push_str(text);
    }
}

impl s40_mapping::ProgramSource for Recording {
    fn read(&self, path: &str) -> std::io::Result<String> {
        let text = self.files.read(path)?;
        self.note(path, &text);
        Ok(text)
    }
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

fn check_axis(file: &str, key: &str, name: &str) -> Result<(), KeyError> {
    let keyed = |prefix: &str| name.strip_prefix(prefix).is_some_and(|k| !k.is_empty());
    if AXES.contains(&name) || keyed("scenario.") || keyed("placement.") {
        Ok(())
    } else {
        Err(key_err(file, key, format!("unknown axis `{name}` (axes: {}, scenario.KEY, placement.KEY)", AXES.join(", "))))
    }
}

fn check_value(file: &str, key: &str, dir: &Path, name: &str, v: &Value) -> Result<(), KeyError> {
    match name {
        "placement" => match v.as_str() {
            Some(p) if dir.join(p).is_file() => Ok(()),
            Some(p) => Err(key_err(file, key, format!("no such file: {}", s40_mapping::files::tidy(&dir.join(p)).display()))),
            None => Err(key_err(file, key, "a placement is a file name")),
        },
        "profile" => match v.as_str() {
            Some(p) if ChipProfile::builtin_names().any(|n| n == p) || dir.join(p).is_file() => Ok(()),
            Some(p) => Err(key_err(file, key, format!("`{p}` is neither a built-in profile nor a file"))),
            None => Err(key_err(file, key, "a profile is a built-in name or a file name")),
        },
        "camera-fps" if !v.is_number() => Err(key_err(file, key, "a camera rate is a number of frames a second")),
        "scene" if !v.is_object() => Err(key_err(file, key, "a scene is a scenario input, { \"synthetic\": ... } or { \"files\": ... }")),
        _ => Ok(()),
    }
}

/// Files matching `pattern` under `dir`, as paths relative to it, sorted.
fn glob(file: &str, key: &str, dir: &Path, pattern: &str) -> Result<Vec<Value>, KeyError> {
    let full = dir.join(pattern);
    let paths = ::glob::glob(&full.to_string_lossy()).map_err(|e| key_err(file, key, format!("`{pattern}`: {e}")))?;
    let mut out: Vec<String> = paths
        .filter_map(Result::ok)
        .filter(|p| p.is_file())
        .map(|p| p.strip_prefix(dir).map(Path::to_path_buf).unwrap_or(p).display().to_string())
        .collect();
    out.sort();
    if out.is_empty() {
        return Err(key_err(file, key, format!("`{pattern}` matches no file")));
    }
    Ok(out.into_iter().map(Value::from).collect())
}

/// Every combination of the axes' values, the first axis slowest.
fn product(axes: &[(String, Vec<Value>)]) -> Vec<BTreeMap<String, Value>> {
    let mut out = vec![BTreeMap::new()];
    for (name, values) in axes {
        out = out
            .into_iter()
            .flat_map(|s| {
                values.iter().map(move |v| {
                    let mut s = s.clone();
                    s.insert(name.clone(), v.clone());
                    s
                })
            })
            .collect();
    }
    out
}

/// Set `path` (dot-separated keys) in `v`, making objects on the way.
fn set_path(v: &mut Value, path: &str, value: Value) {
    let mut at = v;
    for key in path.split('.') {
        if !at.is_object() {
            *at = Value::Object(serde_json::Map::new());
        }
        at = at.as_object_mut().map(|o| o.entry(key).or_insert(Value::Null)).unwrap_or_else(|| unreachable!("made an object above"));
    }
    *at = value;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_runs_the_first_axis_slowest() {
        let axes = vec![("a".to_string(), vec![Value::from(1), Value::from(2)]), ("b".to_string(), vec![Value::from("x"), Value::from("y")])];
        let p = product(&axes);
        let got: Vec<String> = p.iter().map(label).collect();
        assert_eq!(got, ["a=1 b=x", "a=1 b=y", "a=2 b=x", "a=2 b=y"]);
    }

    #[test]
    fn set_path_makes_objects_on_the_way() {
        let mut v = serde_json::json!({ "oa": { "tiles": true } });
        set_path(&mut v, "oa.near", 8.into());
        set_path(&mut v, "camera-fps", 25.into());
        assert_eq!(v, serde_json::json!({ "oa": { "tiles": true, "near": 8 }, "camera-fps": 25 }));
    }
}
