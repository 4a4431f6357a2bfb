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
//! caller at once (the CLI appends it to `sweep.jsonl`). [`write_tables`]
//! writes the files people read from the rows.

use crate::experiment::{Experiment, Inputs, Kinds, Metrics};
use s40_engine::ChipProfile;
use s40_engine::json::KeyError;
use s40_mapping::{FileKind, Folder, InputFile};
use serde::{Deserialize, Serialize};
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

/// A value as a table cell: strings bare, everything else as JSON.
pub fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// A value, short, for labels and chart axes: a file's name without its
/// folder, a synthetic scene as `WxH`, a file scene by its left view.
pub fn short(v: &Value) -> String {
    let scene = |v: &Value| match (v.pointer("/synthetic/width"), v.pointer("/synthetic/height"), v.pointer("/files/left")) {
        (Some(w), Some(h), _) => Some(format!("{w}x{h}")),
        (_, _, Some(l)) => Some(cell(l)),
        _ => None,
    };
    let c = scene(v).unwrap_or_else(|| cell(v));
    c.rsplit('/').next().unwrap_or(&c).to_string()
}

/// The settings of a run, short: `placement=placement-wta.json profile=s40c18`.
pub fn label(settings: &BTreeMap<String, Value>) -> String {
    settings.iter().map(|(k, v)| format!("{}={}", k.rsplit('.').next().unwrap_or(k), short(v))).collect::<Vec<_>>().join(" ")
}

/// A table cell for people: numbers to four significant digits.
fn rounded(c: &str) -> String {
    match c.parse::<f64>() {
        Ok(0.0) => "0".into(),
        Ok(x) if c.contains('.') && x.is_finite() => s40_reports::four_digits(x, 6),
        _ => c.to_string(),
    }
}

/// One run's row.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The run's id.
    pub id: String,
    /// Its settings, axis by axis.
    pub settings: BTreeMap<String, Value>,
    /// A digest of the files the run read ([`Sweep::digest`]).
    #[serde(default)]
    pub inputs: String,
    /// `ok`, `error` (not loaded or built), `deadlock`, `step-limit`, `trap`,
    /// `interrupted`, `mismatch`.
    pub status: String,
    /// The one-line error, when not `ok`; a string column in the tables
    /// either way (empty when none).
    #[serde(default, serialize_with = "error_column", deserialize_with = "error_cell")]
    pub error: Option<String>,
    /// The figures, when the run ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Metrics>,
    /// Figures of the scenario's kind.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub extra: BTreeMap<String, Value>,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
}

fn error_column<S: serde::Serializer>(e: &Option<String>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(e.as_deref().unwrap_or(""))
}

fn error_cell<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    let e: Option<String> = Deserialize::deserialize(d)?;
    Ok(e.filter(|e| !e.is_empty()))
}

impl Row {
    /// Take the figures, kind figures, status and one-line error of `m`, from its document.
    pub fn measured(&mut self, m: &crate::experiment::Measured) {
        self.metrics = Some(Metrics::of(&m.doc));
        self.extra.extend(m.doc.results.table());
        self.status = m.doc.status.clone();
        self.error = m.doc.error.clone();
    }
}

/// The metric columns, in table order.
const METRICS: [&str; 8] = ["steps", "fps", "mw", "pct_of_max", "mj_per_frame", "words_moved", "relays", "relay_tax_pct"];

/// The table: a header and one row of cells per run; axis values in full,
/// or `brief` (as [`short`] gives them).
pub fn table(axes: &[String], rows: &[Row], brief: bool) -> (Vec<String>, Vec<Vec<String>>) {
    let mut extra: Vec<String> = rows.iter().flat_map(|r| r.extra.keys().cloned()).collect();
    extra.sort();
    extra.dedup();
    let mut head = vec!["id".to_string()];
    head.extend(axes.iter().cloned());
    head.extend(["status", "error"].map(String::from));
    head.extend(METRICS.map(String::from));
    head.extend(extra.iter().cloned());
    head.push("wall_s".into());
    let body = rows
        .iter()
        .map(|r| {
            let mut c = vec![r.id.clone()];
            c.extend(axes.iter().map(|a| r.settings.get(a).map(if brief { short } else { cell }).unwrap_or_default()));
            c.push(r.status.clone());
            c.push(r.error.clone().unwrap_or_default());
            let m = r.metrics.as_ref().map(|m| serde_json::to_value(m).unwrap_or_default());
            c.extend(METRICS.iter().map(|k| m.as_ref().and_then(|m| m.get(*k)).map(cell).unwrap_or_default()));
            c.extend(extra.iter().map(|k| r.extra.get(k).map(cell).unwrap_or_default()));
            c.push(format!("{:.3}", r.wall_s));
            c
        })
        .collect();
    (head, body)
}

/// What `sweep.meta.json` says: which sweep and which slice of it a folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub struct Meta {
    /// The sweep file.
    pub sweep: String,
    /// The sweep's hash.
    pub hash: String,
    /// Axis names.
    pub axes: Vec<String>,
    /// Every run's id, in order.
    pub runs: Vec<String>,
    /// The shard, `[i, n]`.
    pub shard: [usize; 2],
}

impl Meta {
    /// The meta of `sweep`'s shard `i` of `n`.
    pub fn of(sweep: &Sweep, shard: [usize; 2]) -> Meta {
        Meta { sweep: sweep.file.clone(), hash: sweep.hash.clone(), axes: sweep.axes.clone(), runs: sweep.runs.iter().map(|r| r.id.clone()).collect(), shard }
    }
}

/// The rows in `jsonl`, one a line; a line that does not parse (the last
/// line of a run that was killed while writing it) is dropped.
pub fn read_rows(jsonl: &str) -> Vec<Row> {
    jsonl.lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
}

/// The files people read, from `rows` in run order: (name, bytes) for
/// `STEM.jsonl`, `STEM.csv`, `STEM.md`, `pareto.png/.svg` and
/// `axis-NAME.png/.svg` (`stem` is `sweep` for a sweep).
pub fn write_tables(title: &str, stem: &str, meta: &Meta, rows: &[Row]) -> Result<Vec<(String, Vec<u8>)>, String> {
    let order: BTreeMap<&str, usize> = meta.runs.iter().enumerate().map(|(k, id)| (id.as_str(), k)).collect();
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| order.get(r.id.as_str()).copied().unwrap_or(usize::MAX));
    let mut files = vec![];
    let jsonl: String = rows.iter().map(|r| serde_json::to_string(r).unwrap_or_default() + "\n").collect();
    files.push((format!("{stem}.jsonl"), jsonl.into_bytes()));
    let (head, body) = table(&meta.axes, &rows, false);
    let mut w = csv::Writer::from_writer(vec![]);
    w.write_record(&head).map_err(|e| e.to_string())?;
    for r in &body {
        w.write_record(r).map_err(|e| e.to_string())?;
    }
    files.push((format!("{stem}.csv"), w.into_inner().map_err(|e| e.to_string())?));
    let ok = rows.iter().filter(|r| r.status == "ok").count();
    let shard = (0..meta.runs.len()).filter(|k| k % meta.shard[1] == meta.shard[0]).count();
    let missing = if rows.len() < shard { format!(" ({} of its runs are not here)", shard - rows.len()) } else { String::new() };
    let mut md = format!(
        "# {title}\n\n{} runs, {ok} ok; {stem} {}, {}{missing}\n\n| {} |\n|{}\n",
        rows.len(),
        meta.hash,
        if meta.shard[1] == 1 { format!("{} runs in all", meta.runs.len()) } else { format!("shard {} of {}", meta.shard[0], meta.shard[1]) },
        head.join(" | "),
        " --- |".repeat(head.len())
    );
    for r in &table(&meta.axes, &rows, true).1 {
        md += &format!("| {} |\n", r.iter().map(|c| rounded(c).replace('|', "\\|")).collect::<Vec<_>>().join(" | "));
    }
    files.push((format!("{stem}.md"), md.into_bytes()));
    let measured: Vec<&Row> = rows.iter().filter(|r| r.status == "ok" && r.metrics.is_some()).collect();
    let points: Vec<s40_reports::plots::SweepPoint> = measured
        .iter()
        .filter_map(|r| r.metrics.as_ref().map(|m| s40_reports::plots::SweepPoint { label: label(&r.settings), mj: m.mj_per_frame, steps: m.steps }))
        .collect();
    if !points.is_empty() {
        let (png, svg) = s40_reports::plots::pareto(title, &points)?;
        files.push(("pareto.png".to_string(), png));
        files.push(("pareto.svg".to_string(), svg.into_bytes()));
    }
    for axis in &meta.axes {
        let mut values: Vec<String> = vec![];
        for c in measured.iter().filter_map(|r| r.settings.get(axis).map(cell)) {
            if !values.contains(&c) {
                values.push(c);
            }
        }
        if values.len() < 2 {
            continue;
        }
        // The figure this axis moves most: the largest spread of the means.
        let means = |f: &dyn Fn(&Metrics) -> f64| -> Vec<(String, f64)> {
            values
                .iter()
                .map(|v| {
                    let at: Vec<f64> = measured.iter().filter(|r| r.settings.get(axis).map(cell).as_ref() == Some(v)).filter_map(|r| r.metrics.as_ref().map(f)).collect();
                    let shown = measured.iter().find_map(|r| r.settings.get(axis).filter(|x| &cell(x) == v)).map(short).unwrap_or_default();
                    (shown, at.iter().sum::<f64>() / at.len().max(1) as f64)
                })
                .collect()
        };
        let spread = |b: &[(String, f64)]| {
            let (lo, hi) = b.iter().fold((f64::MAX, f64::MIN), |(a, c), (_, v)| (a.min(*v), c.max(*v)));
            if hi > 0.0 { (hi - lo) / hi } else { 0.0 }
        };
        let candidates: [(&str, Vec<(String, f64)>); 3] = [
            ("steps per run", means(&|m| m.steps as f64)),
            ("power (mW)", means(&|m| m.mw)),
            ("energy per run (mJ)", means(&|m| m.mj_per_frame)),
        ];
        let (figure, bars) = candidates.iter().max_by(|a, b| spread(&a.1).total_cmp(&spread(&b.1))).map(|(f, b)| (*f, b.clone())).unwrap_or_default();
        let over = if meta.axes.len() > 1 { " (mean over the other axes)" } else { "" };
        let (png, svg) = s40_reports::plots::sweep_axis(&format!("{title}: {figure} by {axis}{over}"), figure, &bars)?;
        let name = axis.replace(['.', '/'], "-");
        files.push((format!("axis-{name}.png"), png));
        files.push((format!("axis-{name}.svg"), svg.into_bytes()));
    }
    Ok(files)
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

    /// `error` is a string in every row, empty for a run that went well,
    /// and reads back as none.
    #[test]
    fn error_is_a_string_column() {
        let ok = Row { id: "a".into(), status: "ok".into(), ..Row::default() };
        let line = serde_json::to_string(&ok).unwrap();
        assert!(line.contains("\"error\":\"\""), "{line}");
        assert_eq!(read_rows(&line), [ok]);
        let bad = Row { id: "b".into(), status: "error".into(), error: Some("no".into()), ..Row::default() };
        assert_eq!(read_rows(&serde_json::to_string(&bad).unwrap()), [bad]);
    }

    #[test]
    fn a_torn_last_line_is_dropped() {
        let row = Row { id: "a".into(), status: "ok".into(), ..Row::default() };
        let text = serde_json::to_string(&row).unwrap() + "\n{\"id\": \"b\", \"sta";
        assert_eq!(read_rows(&text), [row]);
    }
}
