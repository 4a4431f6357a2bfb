//! `s40 sweep`: a sweep's table from real runs, shards merged into the same
//! table, resuming, failed runs as rows, bad sweep files refused, and a job
//! array on a real Slurm (skipped, saying so, where none runs; `.ci/run`
//! starts one and sets `S40_REQUIRE_SLURM=1` so that there it must run).

use crate::support::s40;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tree(name: &str) -> PathBuf {
    crate::support::tree(&format!("sweep-{name}"))
}

const SPEC: &str = r#"{ "version": 1, "base": "../stereo/sad-synthetic.json",
  "axes": { "placement": "../stereo/placement*.json",
            "profile": ["s40c18", "s40c18-db001"],
            "scene": [{ "synthetic": { "width": 48, "height": 12 } }] } }"#;

fn spec(d: &Path, name: &str, text: &str) -> String {
    std::fs::write(d.join("scenarios/sweeps").join(name), text).unwrap();
    format!("scenarios/sweeps/{name}")
}

/// The CSV without its last column (wall seconds, which differ run to run).
fn table(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("sweep.csv")).unwrap().lines().map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string()).collect()
}

#[test]
fn a_sweep_tables_every_run_and_shards_merge_to_the_same_table() {
    let d = tree("local");
    let f = spec(&d, "s.json", SPEC);
    let (code, out, err) = s40(&["sweep", &f, "--out", "all", "-j", "2"], &d);
    assert_eq!(code, 7, "placement-oa*.json have no depth sink, placement-wta-ssd.json is for SSD alone, a 48-pixel frame too narrow for 64 disparities: their runs fail, the sweep goes on: {out}{err}");
    let rows = table(&d.join("all"));
    assert_eq!(rows.len(), 1 + 28, "{rows:#?}");
    assert!(rows[0].starts_with("id,placement,profile,scene,scene_height,scene_width,status,error,steps,fps,mw,pct_of_max,mj_per_frame,words_moved,relays,relay_tax_pct"), "{}", rows[0]);
    flat_rows_name_the_csv_columns(&d.join("all"));
    let ok: Vec<&String> = rows.iter().filter(|r| r.contains(",ok,")).collect();
    assert_eq!(ok.len(), 14, "{rows:#?}");
    assert_eq!(ok.iter().filter(|r| r.contains("placement-deep32.json")).count(), 2, "a board placement sweeps like any: {rows:#?}");
    for deep in ["placement-deep64.json", "placement-deep64-pack.json"] {
        assert_eq!(rows.iter().filter(|r| r.contains(deep) && r.contains("64 disparities need at least 66x3")).count(), 2, "{rows:#?}");
    }
    assert!(ok.iter().all(|r| r.contains(",true")), "every ok run is bit-exact: {ok:#?}");
    assert_eq!(rows.iter().filter(|r| r.contains("placement-oa.json") && r.contains(",error,")).count(), 2, "{rows:#?}");
    assert_eq!(rows.iter().filter(|r| r.contains("placement-wta-ssd.json") && r.contains(",error,") && r.contains("only for `sq` = 1")).count(), 2, "{rows:#?}");
    for name in ["sweep.jsonl", "sweep.md", "pareto.png", "pareto.svg", "axis-placement.png", "axis-profile.svg", "sweep.meta.json"] {
        assert!(d.join("all").join(name).is_file(), "{name}");
    }
    assert!(!d.join("all/axis-scene.png").exists(), "one value: no axis chart");
    // Two shards, merged: the same table.
    for i in 0..2 {
        let (code, _, _) = s40(&["sweep", &f, "--out", &format!("part{i}"), "--shard", &format!("{i}/2")], &d);
        assert_eq!(code, 7);
    }
    let (code, out, err) = s40(&["sweep", "merge", "part0", "part1", "--out", "merged", "--metric", "fps"], &d);
    assert_eq!(code, 7, "{out}{err}");
    assert_eq!(table(&d.join("merged")), rows);
    // The axis charts name their figure; --metric picks it; several runs at a value show their spread.
    let svg = |p: &str| std::fs::read_to_string(d.join(p)).unwrap();
    assert!(svg("all/axis-profile.svg").contains("by profile (mean over the other axes, bars from min to max)"), "{}", svg("all/axis-profile.svg"));
    let fps = svg("merged/axis-profile.svg");
    assert!(fps.contains("runs per second [fps] by profile") && fps.contains(", 7 runs"), "{fps}");
    let md = |p: &str| std::fs::read_to_string(d.join(p).join("sweep.md")).unwrap().lines().take(3).collect::<Vec<_>>().join("\n");
    assert_eq!(md("merged"), md("all"), "the same head: sweep file and hash");
    assert_eq!(std::fs::read_to_string(d.join("merged/missing.txt")).unwrap(), "", "a whole table lacks no row");
    // One of the two shards alone is not the sweep: its missing runs are named, exit 9.
    let (code, out, err) = s40(&["sweep", "merge", "part0", "--out", "half"], &d);
    assert_eq!(code, 9, "{out}{err}");
    let missing = std::fs::read_to_string(d.join("half/missing.txt")).unwrap();
    assert_eq!(missing.lines().count(), 14, "{missing}");
    for line in missing.lines() {
        let (id, settings) = line.split_once('\t').unwrap();
        assert!(settings.starts_with("placement=placement") && settings.contains("profile=s40c18"), "id, then settings: {line}");
        assert!(out.contains(&format!("{id} missing")) && out.contains(settings), "{missing}\n{out}");
        assert!(table(&d.join("part1")).iter().any(|r| r.starts_with(id)), "{missing}");
    }
    assert!(err.contains("14 of 28 runs have no row") && err.lines().count() == 1, "{err}");
    // Again: every row is there, nothing runs; the table stays.
    let (_, out, _) = s40(&["sweep", &f, "--out", "all"], &d);
    assert!(out.contains("28 of 28 runs done"), "{out}");
    assert_eq!(table(&d.join("all")), rows);
    // A folder of another sweep file is refused unless --fresh.
    let g = spec(&d, "t.json", &SPEC.replace("\"width\": 48", "\"width\": 50"));
    let (code, _, err) = s40(&["sweep", &g, "--out", "all"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("holds rows of another sweep"), "{err}");
    // The same file grown by a scene: the rows it had are reused, the new runs run.
    std::fs::write(d.join(&f), SPEC.replace("\"height\": 12 } }]", "\"height\": 12 } }, { \"synthetic\": { \"width\": 36, \"height\": 12 } }]")).unwrap();
    let (code, out, err) = s40(&["sweep", &f, "--out", "all"], &d);
    assert_eq!(code, 7, "{out}{err}");
    assert!(out.contains("56 of 56 runs done (28 ran, 28 reused from the folder)"), "{out}");
    let grown = table(&d.join("all"));
    assert_eq!(grown.len(), 1 + 56);
    assert!(rows[1..].iter().all(|r| grown.contains(r)), "the rows it had are there, unchanged");
}

/// An object's keys in the order written.
struct Keys(Vec<String>);

impl<'de> serde::Deserialize<'de> for Keys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Keys, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Keys;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Keys, A::Error> {
                let mut keys = vec![];
                while let Some((k, _)) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                    keys.push(k);
                }
                Ok(Keys(keys))
            }
        }
        d.deserialize_map(V)
    }
}

/// `sweep.jsonl` is flat: each line's keys are columns of `sweep.csv`, in
/// its order, every key snake_case; a row that ran has every column; a path
/// is relative to the folder and names a file there.
fn flat_rows_name_the_csv_columns(dir: &Path) {
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for line in std::fs::read_to_string(dir.join("sweep.jsonl")).unwrap().lines() {
        let Keys(keys) = serde_json::from_str(line).unwrap();
        let row: serde_json::Map<String, serde_json::Value> = serde_json::from_str(line).unwrap();
        assert!(keys.iter().all(|k| head.contains(&k.as_str())), "every key is a column: {line}");
        assert!(keys.windows(2).all(|w| head.iter().position(|h| *h == w[0]) < head.iter().position(|h| *h == w[1])), "in the CSV's order: {line}");
        assert!(row.keys().all(|k| k.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')), "snake_case: {line}");
        assert!(row["error"].is_string(), "{line}");
        if row["status"] == "ok" {
            assert_eq!(keys, head, "a row that ran has every column");
        }
        let placement = row["placement"].as_str().unwrap();
        assert!(!placement.contains("sweeps/..") && dir.join(placement).is_file(), "{placement} from {}", dir.display());
        assert!(row["scene"] == "synthetic" && row["scene_width"].is_u64(), "the scene as columns: {line}");
    }
}

#[test]
fn a_torn_row_is_run_again() {
    let d = tree("torn");
    let f = spec(&d, "s.json", &SPEC.replace("../stereo/placement*.json", "../stereo/placement-wta.json"));
    let (code, _, err) = s40(&["sweep", &f, "--out", "o"], &d);
    assert_eq!(code, 0, "{err}");
    let jsonl = d.join("o/sweep.jsonl");
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let first = text.lines().next().unwrap();
    // A crash mid-write leaves half a line: it is dropped and its run done again.
    std::fs::write(&jsonl, format!("{first}\n{}", &text.lines().nth(1).unwrap()[..20])).unwrap();
    let (code, out, _) = s40(&["sweep", &f, "--out", "o"], &d);
    assert_eq!(code, 0);
    assert!(out.contains("2 of 2 runs done (1 ran, 1 reused from the folder), 2 ok"), "{out}");
    assert!(!out.contains("shard 0/1"), "an unsharded sweep names no shard: {out}");
    assert_eq!(std::fs::read_to_string(&jsonl).unwrap().lines().count(), 2);
}

#[test]
fn bad_sweeps_are_refused_in_one_line() {
    let d = tree("bad");
    let thousand: Vec<String> = (0..1000).map(|i| i.to_string()).collect();
    let huge = format!(r#"{{ "version": 1, "base": "../stereo/sad-synthetic.json", "axes": {{ "scenario.a": [{0}], "scenario.b": [{0}], "scenario.c": [{0}] }} }}"#, thousand.join(","));
    let cases: [(&str, &str, &str); 10] = [
        ("axis.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "colour": [1] } }"#, "`axes.colour`: unknown axis `colour`"),
        ("empty.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "profile": [] } }"#, "`axes.profile`: an axis needs at least one value"),
        ("missing.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "placement": ["../stereo/nope.json"] } }"#, "`axes.placement[0]`: no such file: scenarios/stereo/nope.json"),
        ("glob.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "placement": "../none*.json" } }"#, "matches no file"),
        ("base.json", r#"{ "version": 1, "base": "../nope.json" }"#, "`base`: no such file: scenarios/nope.json"),
        ("both.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "profile": ["s40c18"] }, "runs": [{}] }"#, "give `axes` or `runs`, not both"),
        ("syntax.json", r#"{ "version": 1, "base": "#, "not valid JSON"),
        ("huge.json", &huge, "`axes`: 1,000,000,000 runs (scenario.a 1000 x scenario.b 1000 x scenario.c 1000), past the limit of 100,000: --max-runs raises it"),
        ("nested.json", r#"{ "version": 1, "base": "axis.json" }"#, "`base`: axis.json is a sweep file"),
        ("keyed.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "camera-fps": [25] } }"#, "`axes.camera-fps`: sets a key of a scenario, but the base ../demo/run.json is a run file"),
    ];
    for (name, text, needle) in cases {
        let f = spec(&d, name, text);
        let (code, out, err) = s40(&["sweep", &f, "--out", "o"], &d);
        assert_eq!((code, out.as_str()), (2, ""), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(err.contains(needle) && err.contains(name), "{name}: `{needle}` not in {err}");
        assert!(!d.join("o").exists(), "{name}: nothing written");
    }
    let f = spec(&d, "ok.json", r#"{ "version": 1, "base": "../demo/run.json" }"#);
    let (code, _, err) = s40(&["sweep", &f, "--shard", "3/3"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--shard 3/3"), "{err}");
    for i in 0..2 {
        let spec_text = format!(r#"{{ "version": 1, "base": "../demo/run.json", "axes": {{ "profile": ["s40c18"{}] }} }}"#, if i == 1 { r#", "s40c18-db001""# } else { "" });
        let f = spec(&d, &format!("m{i}.json"), &spec_text);
        let (code, _, err) = s40(&["sweep", &f, "--out", &format!("m{i}")], &d);
        assert_eq!(code, 0, "{err}");
    }
    let (code, _, err) = s40(&["sweep", "merge", "m0", "m1", "--out", "mm"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shards of different sweeps do not merge"), "{err}");
    assert!(!d.join("mm").exists());
    // --dry-run lists the runs and writes nothing.
    let (code, out, err) = s40(&["sweep", "scenarios/sweeps/m1.json", "--out", "dry", "--dry-run"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("m1.json): 2 runs") && out.lines().filter(|l| l.contains("profile=")).count() == 2, "{out}");
    assert!(!d.join("dry").exists());
}

/// A shard folder with a torn or foreign row, shards of different counts,
/// one shard twice: each is refused in one line naming the file and line.
#[test]
fn merge_takes_only_whole_shards_of_one_sweep() {
    let d = tree("merge");
    let f = spec(&d, "s.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "profile": ["s40c18", "s40c18-db001", "s40c18"] } }"#);
    let (code, _, err) = s40(&["sweep", &f, "--out", "x"], &d);
    assert_eq!(code, 2, "{err}");
    let f = spec(&d, "s.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "scenario.x": [1, 2, 3] } }"#);
    let (code, _, err) = s40(&["sweep", &f, "--out", "x"], &d);
    assert_eq!(code, 2, "a run file takes no scenario key: {err}");
    let f = spec(&d, "s.json", r#"{ "version": 1, "base": "../demo/run.json", "axes": { "profile": ["s40c18", "s40c18-db001"] } }"#);
    for (out, shard) in [("a0", "0/2"), ("a1", "1/2"), ("b1", "1/3")] {
        let (code, _, err) = s40(&["sweep", &f, "--out", out, "--shard", shard], &d);
        assert_eq!(code, 0, "{err}");
    }
    let (code, out, err) = s40(&["sweep", "merge", "a0", "a1", "--out", "ok"], &d);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("2 of 2 runs done (merged from 2 shards)"), "{out}");
    let refused = |dirs: &[&str], want: &str| {
        let mut args = vec!["sweep", "merge"];
        args.extend(dirs);
        args.extend(["--out", "m"]);
        let (code, out, err) = s40(&args, &d);
        assert_eq!((code, out.as_str()), (2, ""), "{dirs:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(want), "`{want}` not in {err}");
        assert!(!d.join("m").exists());
    };
    refused(&["a0", "b1"], "b1 is shard 1/3 but a0 is shard 0/2");
    refused(&["a0", "a0"], "are both shard 0/2");
    let row = std::fs::read_to_string(d.join("a1/sweep.jsonl")).unwrap();
    std::fs::write(d.join("a1/sweep.jsonl"), format!("{}\n", &row[..row.len() / 2])).unwrap();
    refused(&["a0", "a1"], "a1/sweep.jsonl:1: not a row of this sweep");
    let foreign = std::fs::read_to_string(d.join("a0/sweep.jsonl")).unwrap();
    std::fs::write(d.join("a1/sweep.jsonl"), &foreign).unwrap();
    refused(&["a0", "a1"], "a1/sweep.jsonl:1: run");
}

/// Slurm answers when `sinfo` lists a node that can take jobs.
fn slurm_up() -> bool {
    Command::new("sinfo").args(["-h", "-o", "%T"]).output().is_ok_and(|o| {
        let s = String::from_utf8_lossy(&o.stdout);
        o.status.success() && ["idle", "mixed", "allocated"].iter().any(|st| s.contains(st))
    })
}

#[test]
fn a_slurm_job_array_gives_the_local_table() {
    if !slurm_up() {
        assert!(std::env::var_os("S40_REQUIRE_SLURM").is_none(), "S40_REQUIRE_SLURM is set but Slurm is not up (.ci/slurm-up.sh starts it)");
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "SKIPPED: no Slurm cluster answers `sinfo` here; .ci/slurm-up.sh starts one");
        return;
    }
    let d = tree("slurm");
    let f = spec(&d, "s.json", &SPEC.replace("\"scene\"", "\"camera-fps\": [200, 300], \"scene\""));
    let (code, out, err) = s40(&["sweep", &f, "--out", "local"], &d);
    assert_eq!(code, 7, "{out}{err}");
    let (code, out, err) = s40(&["sweep", &f, "--out", "array", "--slurm", "--shards", "4", "--wait", "--cpus-per-task", "1", "--sbatch=--comment=s40-test"], &d);
    assert_eq!(code, 7, "the same failed runs: {out}{err}");
    assert!(out.contains("submitted job array") && out.contains("4 tasks"), "{out}");
    // The job id comes at submission, before the wait.
    let submitted = out.find("submitted job array").unwrap();
    assert!(out[submitted..].contains("waiting for job array"), "{out}");
    let script = std::fs::read_to_string(d.join("array/sweep.sbatch")).unwrap();
    assert!(script.contains("#SBATCH --cpus-per-task=1\n") && script.contains("#SBATCH --comment=s40-test\n"), "{script}");
    for k in 0..4 {
        assert!(d.join(format!("array/shard-{k}/sweep.jsonl")).is_file(), "shard {k}");
    }
    assert_eq!(table(&d.join("array")), table(&d.join("local")));
    // A task that cannot write its shard (a file stands where its folder goes):
    // the merge names that shard's runs, lists them in missing.txt, exits 9.
    std::fs::create_dir_all(d.join("lost")).unwrap();
    std::fs::write(d.join("lost/shard-1"), "in the way\n").unwrap();
    let (code, out, err) = s40(&["sweep", &f, "--out", "lost", "--slurm", "--shards", "4", "--wait"], &d);
    assert_eq!(code, 9, "{out}{err}");
    assert!(out.contains("lost/shard-1: no shard"), "{out}");
    let missing = std::fs::read_to_string(d.join("lost/missing.txt")).unwrap();
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("local/sweep.meta.json")).unwrap()).unwrap();
    let shard1: Vec<&str> = meta["runs"].as_array().unwrap().iter().enumerate().filter(|(k, _)| k % 4 == 1).map(|(_, r)| r["id"].as_str().unwrap()).collect();
    assert_eq!(missing.lines().map(|l| l.split('\t').next().unwrap()).collect::<Vec<_>>(), shard1, "the runs of the task that never wrote");
    assert!(err.contains(&format!("{} of {} runs have no row", shard1.len(), meta["runs"].as_array().unwrap().len())), "{err}");
}

/// The axes run in the order written, and a row is reused only while the
/// files its run reads are unchanged.
#[test]
fn axes_keep_their_order_and_changed_inputs_run_again() {
    let d = tree("order");
    let text = r#"{ "version": 1, "base": "../stereo/sad-synthetic-wta.json",
      "axes": { "scene": [{ "synthetic": { "width": 48, "height": 12 } }, { "synthetic": { "width": 36, "height": 12 } }],
                "profile": ["s40c18", "s40c18-db001"] } }"#;
    let f = spec(&d, "o.json", text);
    let (code, _, err) = s40(&["sweep", &f, "--out", "o"], &d);
    assert_eq!(code, 0, "{err}");
    let rows = table(&d.join("o"));
    assert!(rows[0].starts_with("id,scene,scene_height,scene_width,profile,"), "{}", rows[0]);
    assert!(rows[1].contains(",synthetic,12,48,s40c18,") && rows[2].contains(",s40c18-db001,"), "the first axis runs slowest: {rows:#?}");
    // The base changes from SAD to SSD: every run is done again, with SSD's steps.
    let base = d.join("scenarios/stereo/sad-synthetic-wta.json");
    std::fs::write(&base, std::fs::read_to_string(&base).unwrap().replace("\"cost\": \"sad\"", "\"cost\": \"ssd\"")).unwrap();
    let (code, out, err) = s40(&["sweep", &f, "--out", "o"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("4 of 4 runs done (4 ran, 0 reused from the folder), 4 ok"), "{out}");
    let again = table(&d.join("o"));
    assert_ne!(again[1], rows[1], "SSD takes other steps than SAD");
    // Two axes that set one key are refused.
    let f = spec(&d, "dup.json", r#"{ "version": 1, "base": "../stereo/sad-synthetic-wta.json", "axes": { "camera-fps": [25], "scenario.camera-fps": [30] } }"#);
    let (code, _, err) = s40(&["sweep", &f, "--out", "dup"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`axes.scenario.camera-fps`: sets the same key as `axes.camera-fps`"), "{err}");
    // `check` says what a sweep file is.
    let (code, _, err) = s40(&["check", "scenarios/sweeps/o.json"], &d);
    assert_eq!(code, 2);
    assert!(err.contains("a sweep file; `s40 sweep"), "{err}");
}
