//! A sweep's rows and the tables made of them.
//!
//! A [`Row`] is one run's result; on disk it is flat, one JSON object a line
//! in `sweep.jsonl` with exactly the columns of `sweep.csv` (pandas reads
//! either with one call): `id`, the settings as columns, `status`, `error`
//! (a string, empty when none), the metrics, the kind's figures, `inputs`,
//! `wall_s`. Every column name is snake_case: an axis `camera-fps` is the
//! column `camera_fps`, `scenario.oa.near` is `scenario_oa_near`; an
//! object-valued setting is spread over columns, its leaves as
//! `AXIS_KEY` and a one-key object (`{"synthetic": {...}}`) naming its kind
//! in `AXIS` itself (`scene = synthetic`, `scene_width = 384`). Paths are
//! relative to the folder the tables are in.
//!
//! The columns do not give the settings back exactly (a path rebased, an
//! object spread), so the settings of record are in `sweep.meta.json`
//! ([`Meta`]: every run's id and settings, and the folders its paths are
//! relative to); a row read back takes them from there by id.

use super::Sweep;
use crate::experiment::Metrics;
use s40_engine::ChipProfile;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

/// A cell of `sweep.md` in column `head`: figures written for people; ids,
/// digests and settings as they are.
fn md_cell(head: &str, c: &str) -> String {
    let c = if figures().contains(&head) { rounded(c) } else { c.to_string() };
    c.replace('|', "\\|")
}

/// A figure for people, in `sweep.md` and every chart alike.
fn rounded(c: &str) -> String {
    match c.parse::<f64>() {
        Ok(x) if x.is_finite() && (c.contains('.') || x.abs() >= 1000.0) => s40_reports::figure(x),
        _ => c.to_string(),
    }
}

/// One run's row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Row {
    /// The run's id.
    pub id: String,
    /// Its settings, axis by axis.
    pub settings: BTreeMap<String, Value>,
    /// A digest of the files the run read ([`Sweep::digest`]).
    pub inputs: String,
    /// `ok`, `error` (not loaded or built), `deadlock`, `step-limit`, `trap`,
    /// `interrupted`, `mismatch`.
    pub status: String,
    /// The one-line error, when not `ok`.
    pub error: Option<String>,
    /// The figures, when the run ran.
    pub metrics: Option<Metrics>,
    /// Figures of the scenario's kind.
    pub extra: BTreeMap<String, Value>,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
}

impl Row {
    /// Take the figures, kind figures, status and one-line error of `m`, from its document.
    pub fn measured(&mut self, m: &crate::experiment::Measured) {
        self.metrics = Some(Metrics::of(&m.doc));
        self.extra.extend(m.doc.results.table());
        self.status = m.doc.status.clone();
        self.error = m.doc.error.clone();
    }

    /// The row's columns and values, in table order, paths as `paths` has them.
    fn columns(&self, paths: &Paths<'_>) -> Vec<(String, Value)> {
        let mut c = vec![("id".to_string(), Value::from(self.id.clone()))];
        c.extend(paths.settings(&self.settings));
        c.push(("status".into(), self.status.clone().into()));
        c.push(("error".into(), self.error.clone().unwrap_or_default().into()));
        if let Some(Value::Object(m)) = self.metrics.as_ref().map(|m| serde_json::to_value(m).unwrap_or_default()) {
            c.extend(METRICS.iter().filter_map(|k| m.get(*k).map(|v| (k.to_string(), v.clone()))));
        }
        c.extend(self.extra.iter().map(|(k, v)| (k.clone(), v.clone())));
        c.push(("inputs".into(), self.inputs.clone().into()));
        c.push(("wall_s".into(), self.wall_s.into()));
        c
    }

    /// The row as one flat JSON line (no newline), columns in table order;
    /// paths relative to `out`, the folder the line goes into.
    pub fn line(&self, meta: &Meta, out: &Path) -> String {
        json_line(&self.columns(&Paths::new(meta, out)))
    }

    /// A row from one of its lines; the settings come from the meta file's
    /// runs (`runs`, [`Meta::index`]), so a run not among them is refused.
    pub fn parse(line: &str, runs: &RunIndex<'_>) -> Result<Row, String> {
        let mut m: Map<String, Value> = serde_json::from_str(line).map_err(|e| e.to_string())?;
        let mut text = |k: &str| match m.remove(k) {
            Some(Value::String(s)) => Ok(s),
            Some(other) => Err(format!("`{k}` is {other}, not a string")),
            None => Err(format!("no `{k}`")),
        };
        let id = text("id")?;
        let status = text("status")?;
        let error = Some(text("error")?).filter(|e| !e.is_empty());
        let inputs = text("inputs")?;
        let run = runs.0.get(id.as_str()).ok_or_else(|| format!("run {id} is not one of the sweep's"))?;
        let wall_s = m.remove("wall_s").and_then(|v| v.as_f64()).ok_or("no `wall_s` number")?;
        let metrics = if m.contains_key("steps") {
            let fields: Map<String, Value> = METRICS.iter().filter_map(|k| m.remove(*k).map(|v| (k.to_string(), v))).collect();
            Some(serde_json::from_value(Value::Object(fields)).map_err(|e| format!("metrics: {e}"))?)
        } else {
            None
        };
        for (k, _) in flat_settings(&run.settings, &[], &|_, _, v| v.clone()) {
            m.remove(&k);
        }
        Ok(Row { id, settings: run.settings.clone(), inputs, status, error, metrics, extra: m.into_iter().collect(), wall_s })
    }
}

/// The metric columns, in table order.
const METRICS: [&str; 8] = ["steps", "fps", "mw", "pct_of_max", "mj_per_frame", "words_moved", "relays", "relay_tax_pct"];

/// The figures an axis chart can show (`--metric`): the metric columns, the
/// stereo and obstacle-avoidance figures, and the run's wall-clock time.
pub fn figures() -> Vec<&'static str> {
    METRICS.iter().chain(crate::document::Results::FIGURES.iter()).chain(["wall_s"].iter()).copied().collect()
}

/// What a figure is, for a chart's axis.
fn figure_name(key: &str) -> String {
    let known = match key {
        "steps" => "steps per frame or run",
        "fps" => "frames or runs per second",
        "mw" => "power (mW)",
        "pct_of_max" => "power (% of max)",
        "mj_per_frame" => "energy per frame or run (mJ)",
        "words_moved" => "words moved",
        "relays" => "relay cores",
        "relay_tax_pct" => "relays' share of energy (%)",
        "wall_s" => "wall-clock time (s)",
        _ => "",
    };
    if known.is_empty() { key.to_string() } else { format!("{known} [{key}]") }
}

/// How a leaf of a setting becomes its cell: (its axis, the keys above it, its value) to the cell's value.
type Rebase<'a> = dyn Fn(&str, &[&str], &Value) -> Value + 'a;

/// Settings as columns, the axes in `order` first: see the module's docs.
/// `value` sees each leaf (its axis, the keys above it) and gives the cell's value.
fn flat_settings(settings: &BTreeMap<String, Value>, order: &[String], value: &Rebase<'_>) -> Vec<(String, Value)> {
    fn spread(out: &mut Vec<(String, Value)>, axis: &str, name: String, keys: &mut Vec<String>, v: &Value, value: &Rebase<'_>) {
        match v {
            Value::Object(o) if o.len() == 1 && o.values().all(Value::is_object) => {
                let (kind, inner) = o.iter().next().unwrap_or_else(|| unreachable!("one key"));
                out.push((name.clone(), Value::from(kind.clone())));
                keys.push(kind.clone());
                spread(out, axis, name, keys, inner, value);
                keys.pop();
            }
            Value::Object(o) => {
                for (k, inner) in o {
                    keys.push(k.clone());
                    spread(out, axis, format!("{name}_{}", snake(k)), keys, inner, value);
                    keys.pop();
                }
            }
            Value::Array(_) => out.push((name, Value::from(v.to_string()))),
            leaf => out.push((name, value(axis, &keys.iter().map(String::as_str).collect::<Vec<_>>(), leaf))),
        }
    }
    let mut out = vec![];
    for (axis, v) in order.iter().filter_map(|a| settings.get_key_value(a)).chain(settings.iter().filter(|(a, _)| !order.contains(a))) {
        spread(&mut out, axis, snake(axis), &mut vec![], v, value);
    }
    out
}

/// A key as a column name: `camera-fps` is `camera_fps`, `scenario.oa.near` is `scenario_oa_near`.
pub fn snake(key: &str) -> String {
    key.replace(['-', '.'], "_")
}

/// Where a sweep's paths are relative to, and where the tables go.
struct Paths<'a> {
    meta: &'a Meta,
    out: PathBuf,
}

impl<'a> Paths<'a> {
    fn new(meta: &'a Meta, out: &Path) -> Paths<'a> {
        Paths { meta, out: std::path::absolute(out).unwrap_or_else(|_| out.to_path_buf()) }
    }

    /// `p`, relative to `from`, as the tables' folder sees it.
    fn rebase(&self, from: &Path, p: &str) -> Value {
        let full = s40_mapping::files::tidy(&from.join(p));
        Value::from(pathdiff::diff_paths(&full, &self.out).unwrap_or(full).display().to_string())
    }

    fn settings(&self, settings: &BTreeMap<String, Value>) -> Vec<(String, Value)> {
        let meta = self.meta;
        flat_settings(settings, &meta.axes, &|axis, keys, v| match (axis, keys, v.as_str()) {
            ("placement", [], Some(p)) => self.rebase(&meta.sweep_dir, p),
            ("profile", [], Some(p)) if !ChipProfile::builtin_names().any(|n| n == p) => self.rebase(&meta.sweep_dir, p),
            ("scene", ["files", _], Some(p)) => self.rebase(&meta.base_dir, p),
            _ => v.clone(),
        })
    }
}

/// Columns as one flat JSON object, in their order.
fn json_line(cols: &[(String, Value)]) -> String {
    let body: Vec<String> = cols.iter().map(|(k, v)| format!("{}:{v}", Value::from(k.as_str()))).collect();
    format!("{{{}}}", body.join(","))
}

/// The table of the rows' `columns` ([`Row::columns`]): a header and one row
/// of cells per run; a value of a `settings` column `brief` is a file by its
/// name only.
fn table(columns: &[Vec<(String, Value)>], settings: &std::collections::BTreeSet<String>, brief: bool) -> (Vec<String>, Vec<Vec<String>>) {
    let mut head: Vec<String> = vec![];
    for c in columns {
        // A column missing from the rows before takes its place after the
        // last column they share with this row.
        let mut at = 0;
        for (k, _) in c {
            match head.iter().position(|h| h == k) {
                Some(i) => at = i + 1,
                None => {
                    head.insert(at, k.clone());
                    at += 1;
                }
            }
        }
    }
    let body = columns
        .iter()
        .map(|c| {
            head.iter()
                .map(|h| match c.iter().find(|(k, _)| k == h) {
                    Some((_, Value::String(s))) if brief && settings.contains(h) => s.rsplit('/').next().unwrap_or(s).to_string(),
                    Some((_, v)) => cell(v),
                    None => String::new(),
                })
                .collect()
        })
        .collect();
    (head, body)
}

/// One run of a sweep, in its meta file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetaRun {
    /// The run's id.
    pub id: String,
    /// Its settings, axis by axis, as the sweep file gives them.
    pub settings: BTreeMap<String, Value>,
}

/// What `sweep.meta.json` says: which sweep and which slice of it a folder
/// holds, every run's settings, and the folders their paths are relative to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    /// The sweep file.
    pub sweep: String,
    /// The sweep's hash.
    pub hash: String,
    /// Axis names.
    pub axes: Vec<String>,
    /// Every run, in order.
    pub runs: Vec<MetaRun>,
    /// The shard, `[i, n]`.
    pub shard: [usize; 2],
    /// The folder the sweep's placement and profile paths are relative to.
    pub sweep_dir: PathBuf,
    /// The folder a scene's file paths are relative to (the base file's).
    pub base_dir: PathBuf,
}

impl Meta {
    /// The meta of `sweep`'s shard `i` of `n`.
    pub fn of(sweep: &Sweep, shard: [usize; 2]) -> Meta {
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        Meta {
            sweep: sweep.file.clone(),
            hash: sweep.hash.clone(),
            axes: sweep.axes.clone(),
            runs: sweep.runs.iter().map(|r| MetaRun { id: r.id.clone(), settings: r.settings.clone() }).collect(),
            shard,
            sweep_dir: abs(&sweep.dir),
            base_dir: abs(sweep.base.parent().unwrap_or(Path::new(""))),
        }
    }

    /// This shard's runs, in order.
    pub fn shard_runs(&self) -> impl Iterator<Item = &MetaRun> {
        self.runs.iter().enumerate().filter(|(k, _)| k % self.shard[1].max(1) == self.shard[0]).map(|(_, r)| r)
    }

    /// The ids of this shard's runs, in order.
    pub fn shard_ids(&self) -> impl Iterator<Item = &str> {
        self.shard_runs().map(|r| r.id.as_str())
    }

    /// Every run by id, for reading rows back ([`Row::parse`]).
    pub fn index(&self) -> RunIndex<'_> {
        RunIndex(self.runs.iter().map(|r| (r.id.as_str(), r)).collect())
    }
}

/// A sweep's runs by id ([`Meta::index`]).
#[derive(Debug)]
pub struct RunIndex<'a>(std::collections::HashMap<&'a str, &'a MetaRun>);

/// The rows in `jsonl`, one a line; a line that does not parse (the last
/// line of a run that was killed while writing it) is dropped.
pub fn read_rows(jsonl: &str, meta: &Meta) -> Vec<Row> {
    let runs = meta.index();
    jsonl.lines().filter_map(|l| Row::parse(l, &runs).ok()).collect()
}

/// What the tables show beyond the rows.
#[derive(Clone, Copy, Debug, Default)]
pub struct Charts<'a> {
    /// The figure of every axis chart (one of [`figures`]); by default, the
    /// one of steps, power and energy the axis moves most.
    pub metric: Option<&'a str>,
}

/// One bar of an axis chart: the runs at one value of the axis.
fn bar(label: String, values: &[f64]) -> s40_reports::plots::AxisBar {
    let (min, max) = values.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    s40_reports::plots::AxisBar { label, mean: values.iter().sum::<f64>() / values.len().max(1) as f64, min, max, runs: values.len() }
}

/// A figure of a row, by column name.
fn figure_of(r: &Row, key: &str) -> Option<f64> {
    match key {
        "wall_s" => Some(r.wall_s),
        _ => r
            .metrics
            .as_ref()
            .and_then(|m| serde_json::to_value(m).ok())
            .and_then(|m| m.get(key).and_then(Value::as_f64))
            .or_else(|| r.extra.get(key).and_then(Value::as_f64)),
    }
}

/// The files people read, from `rows` in run order: (name, bytes) for
/// `STEM.jsonl`, `STEM.csv`, `STEM.md`, `pareto.png/.svg` and
/// `axis-NAME.png/.svg` (`stem` is `sweep` for a sweep); `out` is the
/// folder they go into.
pub fn write_tables(title: &str, stem: &str, meta: &Meta, rows: &[Row], out: &Path, charts: Charts<'_>) -> Result<Vec<(String, Vec<u8>)>, String> {
    let order: BTreeMap<&str, usize> = meta.runs.iter().enumerate().map(|(k, r)| (r.id.as_str(), k)).collect();
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| order.get(r.id.as_str()).copied().unwrap_or(usize::MAX));
    let mut files = vec![];
    // Each row's columns once, for the JSON lines, the CSV and the Markdown.
    let paths = Paths::new(meta, out);
    let columns: Vec<Vec<(String, Value)>> = rows.iter().map(|r| r.columns(&paths)).collect();
    let settings = rows.iter().flat_map(|r| flat_settings(&r.settings, &[], &|_, _, v| v.clone()).into_iter().map(|(k, _)| k)).collect();
    let jsonl: String = columns.iter().map(|c| json_line(c) + "\n").collect();
    files.push((format!("{stem}.jsonl"), jsonl.into_bytes()));
    let (head, body) = table(&columns, &settings, false);
    let mut w = csv::Writer::from_writer(vec![]);
    w.write_record(&head).map_err(|e| e.to_string())?;
    for r in &body {
        w.write_record(r).map_err(|e| e.to_string())?;
    }
    files.push((format!("{stem}.csv"), w.into_inner().map_err(|e| e.to_string())?));
    let ok = rows.iter().filter(|r| r.status == "ok").count();
    let shard = meta.shard_ids().count();
    let missing = if rows.len() < shard { format!(" ({} of its runs are not here)", shard - rows.len()) } else { String::new() };
    let (head, body) = table(&columns, &settings, true);
    let mut md = format!(
        "# {title}\n\n{} runs, {ok} ok; {stem} {}, {}{missing}\n\n| {} |\n|{}\n",
        rows.len(),
        meta.hash,
        if meta.shard[1] == 1 { format!("{} runs in all", meta.runs.len()) } else { format!("shard {} of {}", meta.shard[0], meta.shard[1]) },
        head.join(" | "),
        " --- |".repeat(head.len())
    );
    for r in &body {
        md += &format!("| {} |\n", head.iter().zip(r).map(|(h, c)| md_cell(h, c)).collect::<Vec<_>>().join(" | "));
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
        let bars = |key: &str| -> Vec<s40_reports::plots::AxisBar> {
            values
                .iter()
                .map(|v| {
                    let at: Vec<&&Row> = measured.iter().filter(|r| r.settings.get(axis).map(cell).as_ref() == Some(v)).collect();
                    let shown = at.first().and_then(|r| r.settings.get(axis)).map(short).unwrap_or_default();
                    bar(shown, &at.iter().filter_map(|r| figure_of(r, key)).collect::<Vec<_>>())
                })
                .collect()
        };
        let spread = |b: &[s40_reports::plots::AxisBar]| {
            let (lo, hi) = b.iter().fold((f64::MAX, f64::MIN), |(a, c), b| (a.min(b.mean), c.max(b.mean)));
            if hi > 0.0 { (hi - lo) / hi } else { 0.0 }
        };
        // The chosen figure, or the one of steps, power and energy this axis moves most.
        let (key, bars) = match charts.metric {
            Some(k) => (k, bars(k)),
            None => ["steps", "mw", "mj_per_frame"].map(|k| (k, bars(k))).into_iter().max_by(|a, b| spread(&a.1).total_cmp(&spread(&b.1))).unwrap_or_else(|| unreachable!("three candidates")),
        };
        if bars.iter().all(|b| b.runs == 0) {
            continue;
        }
        let over = if meta.axes.len() > 1 { " (mean over the other axes, bars from min to max)" } else { "" };
        let figure = figure_name(key);
        let (png, svg) = s40_reports::plots::sweep_axis(&format!("{title}: {figure} by {axis}{over}"), &figure, &bars)?;
        let name = axis.replace(['.', '/'], "-");
        files.push((format!("axis-{name}.png"), png));
        files.push((format!("axis-{name}.svg"), svg.into_bytes()));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(settings: &[(&str, BTreeMap<String, Value>)]) -> Meta {
        Meta {
            sweep: "s.json".into(),
            hash: "h".into(),
            axes: vec![],
            runs: settings.iter().map(|(id, s)| MetaRun { id: id.to_string(), settings: s.clone() }).collect(),
            shard: [0, 1],
            sweep_dir: "/w/sweeps".into(),
            base_dir: "/w/stereo".into(),
        }
    }

    /// `error` is a string in every row, empty for a run that went well,
    /// and reads back as none.
    #[test]
    fn error_is_a_string_column() {
        let m = meta(&[("a", BTreeMap::new()), ("b", BTreeMap::new())]);
        let ok = Row { id: "a".into(), status: "ok".into(), ..Row::default() };
        let line = ok.line(&m, Path::new("/w/out"));
        assert!(line.contains("\"error\":\"\""), "{line}");
        assert_eq!(read_rows(&line, &m), [ok]);
        let bad = Row { id: "b".into(), status: "error".into(), error: Some("no".into()), ..Row::default() };
        assert_eq!(read_rows(&bad.line(&m, Path::new("/w/out")), &m), [bad]);
    }

    #[test]
    fn a_torn_last_line_is_dropped() {
        let m = meta(&[("a", BTreeMap::new())]);
        let row = Row { id: "a".into(), status: "ok".into(), ..Row::default() };
        let text = row.line(&m, Path::new("/w/out")) + "\n{\"id\": \"b\", \"sta";
        assert_eq!(read_rows(&text, &m), [row]);
    }

    /// Settings are flat columns in snake_case, a scene spread over its
    /// keys, paths relative to the tables' folder; the row reads back whole.
    #[test]
    fn a_row_is_flat_and_reads_back() {
        let settings = BTreeMap::from([
            ("placement".to_string(), Value::from("../stereo/p.json")),
            ("camera-fps".to_string(), Value::from(25)),
            ("scenario.oa.near".to_string(), Value::from(8)),
            ("scene".to_string(), serde_json::json!({ "files": { "left": "data/l.png", "scale": 16 } })),
        ]);
        let m = meta(&[("a", settings.clone())]);
        let metrics = Metrics { steps: 7, fps: 1.5, ..Metrics::default() };
        let row = Row { id: "a".into(), settings, status: "ok".into(), metrics: Some(metrics), extra: BTreeMap::from([("bad_pct".to_string(), Value::from(2.5))]), inputs: "d".into(), ..Row::default() };
        let line = row.line(&m, Path::new("/w/out"));
        let v: Map<String, Value> = serde_json::from_str(&line).unwrap();
        let keys: Vec<&str> = v.keys().map(String::as_str).collect();
        assert_eq!(
            line.split("\":").map(|k| k.rsplit('"').next().unwrap()).take(8).collect::<Vec<_>>(),
            ["id", "camera_fps", "placement", "scenario_oa_near", "scene", "scene_left", "scene_scale", "status"],
            "{line}"
        );
        assert!(keys.iter().all(|k| !k.contains(['-', '.'])), "{keys:?}");
        assert_eq!(v["placement"], "../stereo/p.json");
        assert_eq!(v["scene"], "files");
        assert_eq!(v["scene_left"], "../stereo/data/l.png");
        assert_eq!(v["steps"], 7);
        assert_eq!(Row::parse(&line, &m.index()), Ok(row));
        assert_eq!(Row::parse(&line, &meta(&[]).index()), Err("run a is not one of the sweep's".into()));
    }

    /// An id or digest of digits only is no figure: `sweep.md` writes it as it is.
    #[test]
    fn ids_and_settings_are_not_rounded() {
        assert_eq!(md_cell("id", "467174346717"), "467174346717");
        assert_eq!(md_cell("inputs", "1e10"), "1e10");
        assert_eq!(md_cell("scene_width", "1920"), "1920");
        assert_eq!(md_cell("steps", "20607769"), "20,607,769");
        assert_eq!(md_cell("fps", "9.99997"), "10.00");
    }

    #[test]
    fn a_column_one_row_lacks_is_empty_there() {
        let m = meta(&[("a", BTreeMap::new()), ("b", BTreeMap::new())]);
        let rows = [
            Row { id: "a".into(), status: "error".into(), error: Some("no".into()), ..Row::default() },
            Row { id: "b".into(), status: "ok".into(), metrics: Some(Metrics::default()), ..Row::default() },
        ];
        let paths = Paths::new(&m, Path::new("/w/out"));
        let (head, body) = table(&rows.iter().map(|r| r.columns(&paths)).collect::<Vec<_>>(), &Default::default(), false);
        assert_eq!(head[..5], ["id", "status", "error", "steps", "fps"]);
        assert_eq!(body[0][3], "");
        assert_eq!(body[1][3], "0");
    }
}
