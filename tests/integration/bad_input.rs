//! Bad input against the `s40` binary: one table row a case.
//!
//! A row names the files to make in a fresh temporary folder (text, bytes, a
//! folder, a FIFO, or a copy of a repository file), the arguments, the exit
//! code and the words the message must contain. The binary runs in that
//! folder, so paths in arguments and messages are relative. For every row the
//! table checks:
//!
//! * the exit code (README: 0 success, 1 output failure, 2 bad input,
//!   3 deadlock, 4 step limit, 5 trap); the binary never panics (no exit code
//!   101, no `panicked` on stderr) and never hangs (it is killed after 10 s);
//! * a failure prints exactly one stderr line, starting with `error: `, that
//!   contains the row's words: the file, the key path, the bad value (a
//!   deadlock report is several lines by design, and only its first line is
//!   checked);
//! * refused input (codes 1 and 2) prints nothing on stdout;
//! * a success (code 0) prints its words on stdout and nothing on stderr;
//! * afterwards the folder holds exactly the files the row made: a refused
//!   `--report DIR` creates no DIR, and no temporary file is left anywhere.
//!
//! Every failing row is listed with what the binary did before the test fails.
//! A FIFO row is skipped, with a note, where `mkfifo` is missing.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long one run may take before it counts as hung.
const HANG: Duration = Duration::from_secs(10);

/// One file of a case, by its path in the case's folder.
#[derive(Clone)]
enum Make {
    Text(String),
    Bytes(Vec<u8>),
    Folder,
    Fifo,
    /// A copy of a repository file.
    Repo(String),
    /// A copy of repository file `.0` with `.1` replaced once by `.2`.
    Edited(&'static str, &'static str, &'static str),
}

struct Case {
    name: &'static str,
    files: Vec<(String, Make)>,
    args: Vec<String>,
    code: i32,
    words: Vec<String>,
}

fn case(name: &'static str, files: Vec<(String, Make)>, args: &str, code: i32, words: &[&str]) -> Case {
    Case {
        name,
        files,
        args: args.split_whitespace().map(str::to_string).collect(),
        code,
        words: words.iter().map(|w| w.to_string()).collect(),
    }
}

fn text(path: &str, body: &str) -> (String, Make) {
    (path.to_string(), Make::Text(body.to_string()))
}

fn repo(path: &str) -> (String, Make) {
    (path.to_string(), Make::Repo(path.to_string()))
}

/// Forward every word from `in` to `out`.
fn relay() -> (String, Make) {
    text("relay.fs", "needs in\nneeds out\n: main in b! out a! begin @b ! again\n")
}

/// A run file `r.json` with these cores and devices.
fn run_file(cores: &str, devices: &str) -> (String, Make) {
    text("r.json", &format!(r#"{{ "version": 1, "cores": [{cores}], "devices": [{devices}] }}"#))
}

/// A run file with no cores.
fn empty_run() -> (String, Make) {
    text("r.json", r#"{ "version": 1, "cores": [] }"#)
}

/// A run file with one core running `program` on core 5.
fn one_core(program: &str) -> (String, Make) {
    run_file(&format!(r#"{{ "core": 5, "role": "x", "program": "{program}" }}"#), "")
}

/// A placement `p.json` with these roles and devices; relays run `relay.fs`.
fn placement(roles: &str, devices: &str) -> (String, Make) {
    text("p.json", &format!(r#"{{ "version": 1, "relay-program": "relay.fs", "roles": {{ {roles} }}, "devices": {{ {devices} }} }}"#))
}

/// Roles `a` (core 0) and `b` (core 1) passing words from source `cam` to sink `out`.
const PAIR: &str = r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "b" } },
  "b": { "core": 1, "program": "relay.fs", "ports": { "in": "a", "out": "out" } }"#;

/// The words of a source that runs.
const WORDS: &str = r#", "words": [1, 2, 3]"#;

/// The devices of [`PAIR`], `cam` with these fields (its words among them).
fn pair_devices(cam: &str) -> String {
    format!(r#""cam": {{ "kind": "source", "role": "a" {cam} }}, "out": {{ "kind": "sink", "role": "b" }}"#)
}

/// The run-file form of [`PAIR`]'s roles.
const PAIR_CORES: &str = r#"{ "core": 0, "role": "a", "program": "relay.fs", "ports": { "in": "west", "out": "east" } },
  { "core": 1, "role": "b", "program": "relay.fs", "ports": { "in": "west", "out": "south" } }"#;

/// [`PAIR_CORES`] with source `cam` west of core 0 and sink `out` south of
/// core 1, each with these extra fields.
fn pair_run(source: &str, sink: &str) -> (String, Make) {
    run_file(
        PAIR_CORES,
        &format!(
            r#"{{ "name": "cam", "kind": "source", "core": 0, "side": "west" {source} }},
  {{ "name": "out", "kind": "sink", "core": 1, "side": "south" {sink} }}"#
        ),
    )
}

/// The built-in profile `s40c18` with each `(from, to)` replaced once, as `file`.
fn profile_edited(file: &str, edits: &[(&str, &str)]) -> (String, Make) {
    let mut body = include_str!("../../sim/engine/profiles/s40c18.json").to_string();
    for (from, to) in edits {
        assert!(body.contains(from), "the profile has no `{from}`");
        body = body.replacen(from, to, 1);
    }
    text(file, &body)
}

/// `s40c18` with one piece of text replaced, as `prof.json`.
fn profile(from: &str, to: &str) -> (String, Make) {
    profile_edited("prof.json", &[(from, to)])
}

/// A profile `wide.json` named `wide` of another grid shape, cores 0 and 1
/// carrying devices.
fn other_grid(columns: u32, rows: u32) -> (String, Make) {
    let grid = format!(r#""columns": {columns}, "rows": {rows}"#);
    profile_edited(
        "wide.json",
        &[
            (r#""name": "s40c18""#, r#""name": "wide""#),
            (r#""columns": 8, "rows": 5"#, &grid),
            (r#""io-cores": [0, 1, 2, 3, 4, 5, 6, 7, 8, 15, 16, 23, 24, 31, 32, 33, 34, 35, 36, 37, 38, 39]"#, r#""io-cores": [0, 1]"#),
        ],
    )
}

/// The demo placements and run file with their programs, at their repository paths.
fn demo() -> Vec<(String, Make)> {
    ["scenarios/demo/placement.json", "scenarios/demo/placement-relays.json", "scenarios/demo/run.json", "programs/relay.fs", "programs/demo/square.fs", "programs/demo/accumulate.fs"]
        .into_iter()
        .map(repo)
        .collect()
}

/// The stereo placements and every program they use, at their repository paths.
fn stereo_tree() -> Vec<(String, Make)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut programs: Vec<String> = std::fs::read_dir(root.join("programs/stereo"))
        .unwrap()
        .map(|e| format!("programs/stereo/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    programs.sort();
    let mut files: Vec<(String, Make)> = ["scenarios/stereo/placement-wta.json", "scenarios/stereo/placement-oa.json", "programs/relay.fs"].into_iter().map(repo).collect();
    files.extend(["scenarios/stereo/board-2.json", "scenarios/stereo/board-4.json", "scenarios/stereo/placement-deep32.json"].into_iter().map(repo));
    files.extend(programs.iter().map(String::as_str).map(repo));
    files
}

/// A scenario `scenarios/stereo/s.json` of `kind` on `placement`, with
/// `input` and extra top-level fields, in the stereo tree with `beside` (paths
/// in `scenarios/stereo/`: images, placements).
fn scenario_on(kind: &str, placement: &str, input: &str, extra: &str, beside: Vec<(String, Make)>) -> Vec<(String, Make)> {
    let mut files = stereo_tree();
    files.push(text(
        "scenarios/stereo/s.json",
        &format!(r#"{{ "version": 1, "kind": {kind}, "name": "bad", "placement": "{placement}", "cost": "sad", "input": {input} {extra} }}"#),
    ));
    files.extend(beside.into_iter().map(|(name, m)| (format!("scenarios/stereo/{name}"), m)));
    files
}

/// The stereo tree and `scenarios/stereo/s.json` with this text.
fn scenario_file(body: &str) -> Vec<(String, Make)> {
    let mut files = stereo_tree();
    files.push(text("scenarios/stereo/s.json", body));
    files
}

/// A stereo scenario on `placement-wta.json`.
fn scenario(input: &str, extra: &str) -> Vec<(String, Make)> {
    scenario_on(r#""stereo""#, "placement-wta.json", input, extra, vec![])
}

/// A synthetic input of this size.
fn synthetic(width: u32, height: u32) -> String {
    format!(r#"{{ "synthetic": {{ "width": {width}, "height": {height} }} }}"#)
}

/// A file input from the scenario's folder: `left`, `right`, then extra fields.
fn files_input(left: &str, right: &str, extra: &str) -> String {
    format!(r#"{{ "files": {{ "dir": ".", "left": "{left}", "right": "{right}" {extra} }} }}"#)
}

/// A binary PGM of this size with a gradient.
fn pgm(width: usize, height: usize) -> Make {
    let mut bytes = format!("P5\n{width} {height}\n255\n").into_bytes();
    bytes.extend((0..width * height).map(|i| (i * 7 % 256) as u8));
    Make::Bytes(bytes)
}

/// A program of `n` data words.
fn long_program(n: usize) -> String {
    (0..n).map(|i| format!("{i} ,\n")).collect()
}

/// Malformed JSON, unknown keys and wrong types in run files, placements,
/// scenarios and profiles.
fn json_cases() -> Vec<Case> {
    let broken_placement = |body: &str| scenario_on(r#""stereo""#, "bp.json", &synthetic(64, 8), "", vec![text("bp.json", body)]);
    let with_profile = |p: (String, Make)| vec![empty_run(), p];
    let good_scenario = r#"{ "version": 1, "kind": "stereo", "name": "x", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 64, "height": 8 } } }"#;
    vec![
        case("run file: syntax error", vec![text("r.json", "{ \"version\": 1,\n  \"cores\": [ }")], "run r.json", 2, &["r.json", "line 2 column 14"]),
        case("check: run file syntax error", vec![text("r.json", "{ \"version\": 1,\n  \"cores\": [ }")], "check r.json", 2, &["r.json", "line 2 column 14"]),
        case("run file: trailing text", vec![text("r.json", r#"{ "version": 1, "cores": [] } xx"#)], "run r.json", 2, &["r.json", "trailing characters", "line 1 column 31"]),
        case("run file: not an object", vec![text("r.json", "[1, 2]")], "run r.json", 2, &["r.json", "JSON object"]),
        case("run file: empty", vec![text("r.json", "")], "run r.json", 2, &["r.json", "line 1 column 0"]),
        case("run file: unknown key", vec![text("r.json", r#"{ "version": 1, "cores": [], "colour": 1 }"#)], "run r.json", 2, &["r.json", "`colour`", "unknown field"]),
        case(
            "run file: core is a string",
            vec![relay(), run_file(r#"{ "core": "zero", "role": "x", "program": "relay.fs" }"#, "")],
            "run r.json",
            2,
            &["r.json", "`cores[0].core`", "invalid type: string \"zero\""],
        ),
        case("run file: version 2", vec![text("r.json", r#"{ "version": 2, "cores": [] }"#)], "run r.json", 2, &["r.json", "`version`", "version 2"]),
        case("run file: no cores", vec![text("r.json", r#"{ "version": 1 }"#)], "run r.json", 2, &["r.json", "missing field `cores`"]),
        case(
            "placement: syntax error",
            vec![relay(), text("p.json", "{ \"version\": 1, \"roles\": {\n  \"a\": { \"core\": 0, } } }")],
            "check p.json",
            2,
            &["p.json", "line 2 column 21"],
        ),
        case("placement: a key given twice", vec![text("p.json", "{ \"version\": 1, \"roles\": {\n  \"a\": { \"program\": \"x.fs\", \"program\": \"y.fs\" } } }")], "check p.json", 2, &["p.json", "`roles.a.program`", "the key `program` is given twice (line 2"]),
        case("run file: a key given twice", vec![text("r.json", "{ \"version\": 1, \"version\": 1, \"cores\": [] }")], "run r.json", 2, &["r.json", "`version`", "given twice"]),
        case("placement: trailing text", vec![text("p.json", r#"{ "version": 1, "roles": {} } }"#)], "check p.json", 2, &["p.json", "trailing characters", "line 1 column 31"]),
        case("placement of a scenario: syntax error", broken_placement("{ \"roles\": {\n "), "run scenarios/stereo/s.json", 2, &["bp.json", "line 2 column 1"]),
        case(
            "placement of a scenario: camera cores not in pairs",
            broken_placement(&std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo/placement-wta.json")).unwrap().replacen(r#""kind": "ring""#, r#""kind": "camera-in""#, 1)),
            "run scenarios/stereo/s.json",
            2,
            &["bp.json", "`roles`", "`camera-in` in pairs", "found 3"],
        ),
        case(
            "placement of a scenario: trailing text",
            broken_placement(r#"{ "version": 1, "roles": {} } }"#),
            "run scenarios/stereo/s.json",
            2,
            &["bp.json", "trailing characters", "line 1 column 31"],
        ),
        case("placement of a scenario: not an object", broken_placement("[1]"), "run scenarios/stereo/s.json", 2, &["bp.json", "JSON object"]),
        case("placement of a scenario: empty", broken_placement(""), "run scenarios/stereo/s.json", 2, &["bp.json", "line 1 column 0"]),
        case(
            "placement: unknown key of a role",
            vec![relay(), placement(r#""a": { "core": 0, "program": "relay.fs", "colour": "red" }"#, "")],
            "check p.json",
            2,
            &["p.json", "`roles.a.colour`", "unknown field"],
        ),
        case(
            "placement: unknown top-level key",
            vec![relay(), text("p.json", r#"{ "version": 1, "roles": {}, "colour": 1 }"#)],
            "check p.json",
            2,
            &["p.json", "`colour`", "unknown field"],
        ),
        case(
            "placement: core is a string",
            vec![relay(), placement(r#""a": { "core": "zero", "program": "relay.fs" }"#, "")],
            "run p.json",
            2,
            &["p.json", "`roles.a.core`", "invalid type"],
        ),
        case(
            "placement: port is a number",
            vec![relay(), placement(r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": 5 } }"#, "")],
            "check p.json",
            2,
            &["p.json", "`roles.a.ports.in`"],
        ),
        case("scenario: syntax error", scenario_file("{ \"version\": 1,\n  \"kind\": \"stereo\" \"name\": \"x\" }"), "run scenarios/stereo/s.json", 2, &["s.json", "line 2 column 20"]),
        case("scenario: trailing text", scenario_file(&format!("{good_scenario} ]")), "run scenarios/stereo/s.json", 2, &["s.json", "trailing characters"]),
        case("scenario: not an object", scenario_file(r#"["stereo"]"#), "run scenarios/stereo/s.json", 2, &["s.json", "JSON object"]),
        case("scenario: empty", scenario_file(""), "run scenarios/stereo/s.json", 2, &["s.json", "line 1 column 0"]),
        case("scenario: unknown key", scenario(&synthetic(64, 8), r#", "colour": 1"#), "run scenarios/stereo/s.json", 2, &["s.json", "`colour`", "unknown field"]),
        case(
            "scenario: width is a string",
            scenario(r#"{ "synthetic": { "width": "64", "height": 8 } }"#, ""),
            "run scenarios/stereo/s.json",
            2,
            &["s.json", "`input.synthetic.width`", "invalid type"],
        ),
        case("profile: syntax error", with_profile(text("prof.json", "{ \"version\": 1,\n  \"name\": }")), "run r.json --profile prof.json", 2, &["prof.json", "line 2 column 11"]),
        case("profile: trailing text", with_profile(profile("180000 }\n}", "180000 }\n}}")), "run r.json --profile prof.json", 2, &["prof.json", "trailing characters"]),
        case("profile: not an object", with_profile(text("prof.json", "[]")), "run r.json --profile prof.json", 2, &["prof.json", "object"]),
        case("profile: empty", with_profile(text("prof.json", "")), "run r.json --profile prof.json", 2, &["prof.json", "line 1 column 0"]),
        case("profile: unknown key", with_profile(profile("\"serdes-cores\"", "\"serdes-core\"")), "run r.json --profile prof.json", 2, &["prof.json", "`serdes-core`", "unknown field"]),
        case("profile: a SerDes word of 0 ps", with_profile(profile("\"word-ps\": 45000", "\"word-ps\": 0")), "run r.json --profile prof.json", 2, &["prof.json", "`serdes.word-ps`", "0 ps"]),
    ]
}

/// Placements the mapper refuses: names, cores, devices, links.
fn placement_cases() -> Vec<Case> {
    let with = |roles: &str, devices: &str| vec![relay(), placement(roles, devices)];
    let devices = pair_devices(WORDS);
    let apart = |a: &str, b: &str| {
        format!(
            r#""a": {{ "core": 0, "program": "relay.fs", "ports": {{ "in": "cam", "out": {a} }} }},
  "b": {{ "core": 2, "program": "relay.fs", "ports": {{ "in": {b}, "out": "out" }} }}"#
        )
    };
    vec![
        case(
            "placement: unknown peer",
            with(r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "ghost" } }"#, r#""cam": { "kind": "source", "role": "a", "words": [1] }"#),
            "run p.json",
            2,
            &["p.json", "`roles.a.ports.out`", "unknown role or device `ghost`"],
        ),
        case(
            "placement: unknown peer of a non-ASCII role",
            with(r#""左カメラ入力": { "core": 0, "program": "relay.fs", "ports": { "out": "ghost" } }"#, ""),
            "check p.json",
            2,
            &["p.json", "`roles.左カメラ入力.ports.out`", "unknown role or device `ghost`"],
        ),
        case(
            "placement: device of an unknown role",
            with(PAIR, &format!(r#"{devices}, "extra": {{ "kind": "sink", "role": "nobody" }}"#)),
            "run p.json",
            2,
            &["p.json", "`devices.extra.role`", "unknown role `nobody`"],
        ),
        case(
            "placement: a role linking to itself",
            with(r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "a" } }"#, r#""cam": { "kind": "source", "role": "a", "words": [1] }"#),
            "run p.json",
            2,
            &["p.json", "`roles.a.ports.out`", "a role cannot link to itself"],
        ),
        case(
            "placement: two roles on one core",
            with(&PAIR.replace(r#""core": 1"#, r#""core": 0"#), &devices),
            "run p.json",
            2,
            &["p.json", "`roles.b.core`", "core 0 is already taken by role `a`"],
        ),
        case(
            "placement: core outside the grid",
            with(&PAIR.replace(r#""core": 1"#, r#""core": 40"#), &devices),
            "check p.json",
            2,
            &["p.json", "`roles.b.core`", "core 40 is outside the 40-core grid"],
        ),
        case(
            "placement: device on an inner core",
            with(&PAIR.replace(r#""core": 0"#, r#""core": 9"#).replace(r#""core": 1"#, r#""core": 10"#), &devices),
            "run p.json",
            2,
            &["p.json", "`devices.cam`", "an inner core"],
        ),
        case("placement: device on an inward side", with(PAIR, &pair_devices(r#", "side": "east", "words": [1]"#)), "run p.json", 2, &["p.json", "`devices.cam.side`", "faces another core"]),
        case(
            "placement: unroutable link",
            with(
                &format!(
                    r#"{}, "c": {{ "core": 1, "program": "relay.fs" }}, "d": {{ "core": 8, "program": "relay.fs" }}"#,
                    apart(r#"{ "to": "b" }"#, r#"{ "from": "a" }"#)
                ),
                &devices,
            ),
            "run p.json",
            2,
            &["p.json", "`roles.a.ports.out`", "no free path from core 0 to core 2"],
        ),
        case(
            "placement: non-neighbours without to or from",
            with(&apart(r#""b""#, r#""a""#), &devices),
            "check p.json",
            2,
            &["p.json", "`roles.a.ports.out`", "are not neighbours", r#"{"to": "b"}"#],
        ),
        case(
            "placement: a link named on one end only",
            with(&PAIR.replace(r#""in": "a", "#, ""), &devices),
            "run p.json",
            2,
            &["p.json", "`roles.b.ports`", "no port names `a`"],
        ),
        case(
            "placement: both to and from",
            with(&PAIR.replace(r#""out": "b""#, r#""out": { "to": "b", "from": "b" }"#), &devices),
            "run p.json",
            2,
            &["p.json", "`roles.a.ports.out`", "exactly one of `to` and `from`"],
        ),
        case(
            "placement: both ends write",
            with(&apart(r#"{ "to": "b" }"#, r#"{ "to": "a" }"#), &devices),
            "run p.json",
            2,
            &["p.json", "both say they write"],
        ),
        case(
            "placement: a role and a device of one name",
            with(PAIR, &format!(r#"{devices}, "b": {{ "kind": "sink", "role": "a" }}"#)),
            "run p.json",
            2,
            &["p.json", "`roles.b`", "names both a role and a device"],
        ),
        case(
            "placement: a device no port names",
            with(PAIR, &format!(r#"{devices}, "spare": {{ "kind": "sink", "role": "a" }}"#)),
            "run p.json",
            2,
            &["p.json", "`devices.spare`", "no port of role `a` names this device"],
        ),
        case(
            "placement: a device of another role",
            with(&PAIR.replace(r#""in": "cam""#, r#""in": "out""#), &devices),
            "run p.json",
            2,
            &["p.json", "`roles.a.ports.in`", "device `out` is attached to role `b`, not `a`"],
        ),
        case(
            "placement: missing program",
            with(&PAIR.replace(r#""core": 1, "program": "relay.fs""#, r#""core": 1, "program": "nope.fs""#), &devices),
            "check p.json",
            2,
            &["p.json", "`roles.b.program`", "cannot read nope.fs"],
        ),
        case(
            "placement: missing relay program",
            vec![
                relay(),
                text(
                    "p.json",
                    &format!(r#"{{ "version": 1, "relay-program": "nope.fs", "roles": {{ {} }}, "devices": {{ {devices} }} }}"#, apart(r#"{ "to": "b" }"#, r#"{ "from": "a" }"#)),
                ),
            ],
            "run p.json",
            2,
            &["p.json", "`relay-program`", "cannot read nope.fs"],
        ),
        case(
            "placement: a source in the depth sink's place",
            scenario_on(
                r#""stereo""#,
                "src.json",
                &synthetic(64, 8),
                "",
                vec![(
                    "src.json".into(),
                    Make::Edited("scenarios/stereo/placement-wta.json", r#""depth": { "kind": "sink""#, r#""depth": { "kind": "source""#),
                )],
            ),
            "run scenarios/stereo/s.json",
            2,
            &["src.json", "`devices.depth.kind`", "sink"],
        ),
        case(
            "placement: a stereo placement run directly",
            stereo_tree(),
            "run scenarios/stereo/placement-wta.json",
            2,
            &["placement-wta.json", "`left-camera`", "run a scenario"],
        ),
    ]
}

/// Programs that do not assemble, and program paths that are not programs.
fn program_cases() -> Vec<Case> {
    let prog = |body: &str| vec![text("x.fs", body), one_core("x.fs")];
    let asm = |body: &str| vec![text("x.fs", body)];
    vec![
        case("program: over 64 words", prog(&long_program(75)), "run r.json", 2, &["x.fs", "needs 75 words, a core has 64"]),
        case("asm: over 64 words", asm(&long_program(65)), "asm x.fs", 2, &["x.fs", "needs 65 words, a core has 64"]),
        case("program: unknown word", prog(": main frob\n"), "run r.json", 2, &["x.fs:1:8", "unknown word `frob`"]),
        case("asm: unclosed begin", asm(": main begin dup\n"), "asm x.fs", 2, &["x.fs:1:8", "`begin` is never closed"]),
        case("program: unclosed begin", prog(": main begin dup\n"), "check r.json", 2, &["x.fs:1:8", "`begin` is never closed"]),
        case("asm: unclosed comment", asm(": main ( a comment\n"), "asm x.fs", 2, &["x.fs:1:8", "comment `(` is never closed"]),
        case("asm: number over 18 bits", asm(": main 262144 drop\n"), "asm x.fs", 2, &["x.fs:1:8", "number 262144 does not fit 18 bits"]),
        case("asm: number under 18 bits", asm(": main -131073 drop\n"), "asm x.fs", 2, &["x.fs:1:8", "number -131073 does not fit 18 bits"]),
        case("asm: jump 2^32", asm(": main jump 4294967296\n"), "asm x.fs", 2, &["x.fs:1:13", "jump target 4294967296", "0..=0x3FF"]),
        case("program: org 99", prog("org 99\n: main begin again\n"), "run r.json", 2, &["x.fs:1:5", "org 99 is outside RAM"]),
        case("program: a constant it needs is missing", prog("needs n\n: main n drop\n"), "run r.json", 2, &["x.fs", "`n`"]),
        case(
            "program: a constant over 18 bits",
            vec![
                text("x.fs", "needs n\n: main n drop\n"),
                run_file(r#"{ "core": 5, "role": "x", "program": "x.fs", "constants": { "n": 300000 } }"#, ""),
            ],
            "run r.json",
            2,
            &["x.fs", "300000", "18 bits"],
        ),
        case("asm: --const over 18 bits", asm("needs n\n: main n drop\n"), "asm x.fs --const n=300000", 2, &["x.fs", "300000", "18 bits"]),
        case("program: missing", vec![one_core("nope.fs")], "run r.json", 2, &["r.json", "`cores[0].program`", "cannot read nope.fs"]),
        case("program: a folder", vec![("x.fs".into(), Make::Folder), one_core("x.fs")], "run r.json", 2, &["r.json", "`cores[0].program`", "x.fs", "is a folder"]),
        case("program: /dev/zero", vec![one_core("/dev/zero")], "run r.json", 2, &["r.json", "`cores[0].program`", "/dev/zero", "not a regular file"]),
        case("program: a FIFO", vec![("x.fs".into(), Make::Fifo), one_core("x.fs")], "run r.json", 2, &["r.json", "`cores[0].program`", "x.fs", "not a regular file"]),
        case(
            "program: not UTF-8",
            vec![("x.fs".into(), Make::Bytes(b": main \xff\xfe begin again\n".to_vec())), one_core("x.fs")],
            "run r.json",
            2,
            &["r.json", "`cores[0].program`", "x.fs", "not UTF-8"],
        ),
    ]
}

/// Input paths that are not readable JSON files.
fn file_cases() -> Vec<Case> {
    vec![
        case("run file: missing", vec![], "run nope.json", 2, &["nope.json", "No such file"]),
        case("run file: a folder", vec![("folder.json".into(), Make::Folder)], "run folder.json", 2, &["folder.json", "is a folder"]),
        case("run file: /dev/zero", vec![], "run /dev/zero", 2, &["/dev/zero", "not a regular file"]),
        case("check: /dev/zero", vec![], "check /dev/zero", 2, &["/dev/zero", "not a regular file"]),
        case("run file: a FIFO", vec![("fifo.json".into(), Make::Fifo)], "run fifo.json", 2, &["fifo.json", "not a regular file"]),
        case("check: a FIFO", vec![("fifo.json".into(), Make::Fifo)], "check fifo.json", 2, &["fifo.json", "not a regular file"]),
        case(
            "run file: not UTF-8",
            vec![("r.json".into(), Make::Bytes(b"{ \"version\": 1, \"cores\": [] }\xff".to_vec()))],
            "run r.json",
            2,
            &["r.json", "not UTF-8"],
        ),
        case("asm: missing", vec![], "asm missing.fs", 2, &["missing.fs", "cannot read"]),
        case("asm: a folder", vec![("x.fs".into(), Make::Folder)], "asm x.fs", 2, &["x.fs", "is a folder"]),
        case("asm: /dev/zero", vec![], "asm /dev/zero", 2, &["/dev/zero", "not a regular file"]),
        case("disasm: a FIFO", vec![("w.txt".into(), Make::Fifo)], "disasm w.txt", 2, &["w.txt", "not a regular file"]),
    ]
}

/// Chip profiles with values no chip has, names that are none, other grids.
fn profile_cases() -> Vec<Case> {
    let on_empty = |p: (String, Make)| vec![empty_run(), p];
    let alu_ps = r#""alu":     { "ps": 1600"#;
    let alu_fj = r#""alu":     { "ps": 1600, "fj": 10000"#;
    let mut wide_demo = demo();
    wide_demo.push(other_grid(10, 4));
    let mut line_demo = demo();
    line_demo.push(other_grid(40, 1));
    let wide_run = wide_demo.clone();
    vec![
        case("profile: 0 ps", on_empty(profile(alu_ps, r#""alu":     { "ps": 0"#)), "run r.json --profile prof.json", 2, &["prof.json", "`classes.alu.ps`", "0 ps"]),
        case(
            "profile: 2^64-1 ps",
            on_empty(profile(alu_ps, r#""alu":     { "ps": 18446744073709551615"#)),
            "run r.json --profile prof.json",
            2,
            &["prof.json", "`classes.alu.ps`", "18446744073709551615"],
        ),
        case(
            "profile: 2^63 fJ",
            on_empty(profile(alu_fj, r#""alu":     { "ps": 1600, "fj": 9223372036854775808"#)),
            "run r.json --profile prof.json",
            2,
            &["prof.json", "`classes.alu.fj`", "9223372036854775808"],
        ),
        case("profile: step-ps 0", on_empty(profile(r#""step-ps": 1600"#, r#""step-ps": 0"#)), "run r.json --profile prof.json", 2, &["prof.json", "`step-ps`", "0 ps"]),
        case("profile: negative step-ps", on_empty(profile(r#""step-ps": 1600"#, r#""step-ps": -5"#)), "run r.json --profile prof.json", 2, &["prof.json", "`step-ps`", "-5"]),
        case(
            "profile: negative suspended power",
            on_empty(profile(r#""suspended-nw": 1000.0"#, r#""suspended-nw": -1.0"#)),
            "run r.json --profile prof.json",
            2,
            &["prof.json", "`suspended-nw`", "-1"],
        ),
        case(
            "profile: negative maximum power",
            on_empty(profile(r#""max-power-mw": 250.0"#, r#""max-power-mw": -250.0"#)),
            "run r.json --profile prof.json",
            2,
            &["prof.json", "`max-power-mw`", "-250"],
        ),
        case("profile: an empty grid", on_empty(profile(r#""columns": 8"#, r#""columns": 0"#)), "run r.json --profile prof.json", 2, &["prof.json", "`grid`"]),
        case(
            "profile: named by the run file, refused",
            vec![text("r.json", r#"{ "version": 1, "profile": "prof.json", "cores": [] }"#), profile(r#""step-ps": 1600"#, r#""step-ps": 0"#)],
            "run r.json",
            2,
            &["prof.json", "`step-ps`"],
        ),
        case("profile: unknown built-in name", vec![empty_run()], "run r.json --profile s40c99", 2, &["s40c99", "built-in"]),
        case(
            "profile: unknown built-in name in the run file",
            vec![text("r.json", r#"{ "version": 1, "profile": "s40c99", "cores": [] }"#)],
            "run r.json",
            2,
            &["r.json", "`profile`", "s40c99", "built-in"],
        ),
        case(
            "profile: a 10x4 grid on a placement",
            wide_demo,
            "run scenarios/demo/placement.json --profile wide.json",
            2,
            &["scenarios/demo/placement.json", "wide", "10x4", "8x5"],
        ),
        case(
            "profile: a 40x1 grid on a placement",
            line_demo,
            "run scenarios/demo/placement-relays.json --profile wide.json",
            2,
            &["scenarios/demo/placement-relays.json", "wide", "40x1", "8x5"],
        ),
        case("profile: a 10x4 grid on a run file", wide_run, "run scenarios/demo/run.json --profile wide.json", 2, &["scenarios/demo/run.json", "wide", "10x4", "8x5"]),
    ]
}

/// Step limits and trace windows no run can take.
fn limit_cases() -> Vec<Case> {
    let spinner = || vec![text("spin.fs", ": main begin again\n"), one_core("spin.fs")];
    vec![
        case(
            "step limit: past the horizon",
            spinner(),
            "run r.json --step-limit 999999999999",
            2,
            &["r.json", "step limit 999999999999 is past what one run can simulate"],
        ),
        case(
            "step limit: past the horizon, with a report",
            demo(),
            "run scenarios/demo/placement.json --step-limit 999999999999 --report rep",
            2,
            &["scenarios/demo/placement.json", "step limit 999999999999"],
        ),
        case(
            "step limit: past the horizon in the run file",
            vec![text("spin.fs", ": main begin again\n"), text("r.json", r#"{ "version": 1, "step-limit": 999999999999, "cores": [ { "core": 5, "role": "x", "program": "spin.fs" } ] }"#)],
            "run r.json",
            2,
            &["r.json", "999999999999"],
        ),
        case(
            "step limit: past the horizon on a scenario, with a report",
            scenario(&synthetic(64, 8), ""),
            "run scenarios/stereo/s.json --step-limit 999999999999 --report rep",
            2,
            &["step limit 999999999999 is past what one run can simulate"],
        ),
        case("trace: window reversed", spinner(), "run r.json --trace-from 10 --trace-to 5", 2, &["--trace-from 10", "--trace-to 5"]),
        case("trace: empty window, with a report", spinner(), "run r.json --trace-from 5 --trace-to 5 --report rep", 2, &["--trace-from 5", "--trace-to 5"]),
    ]
}

/// Devices with rates, widths and words a wire cannot carry.
fn device_cases() -> Vec<Case> {
    let pair = |cam: &str| vec![relay(), placement(PAIR, &pair_devices(cam))];
    vec![
        case("device: rate 0", vec![relay(), pair_run(r#", "words": [1], "rate-bps": 0"#, "")], "run r.json", 2, &["r.json", "`devices[0].rate-bps`", "not a positive rate"]),
        case("device: rate -1", pair(r#", "words": [1], "rate-bps": -1"#), "run p.json", 2, &["p.json", "`devices.cam.rate-bps`", "-1"]),
        case("device: rate \"fast\"", pair(r#", "words": [1], "rate-bps": "fast""#), "run p.json", 2, &["p.json", "`devices.cam.rate-bps`", "fast"]),
        case("device: sink rate 0", vec![relay(), pair_run(r#", "words": [1]"#, r#", "rate-bps": 0"#)], "run r.json", 2, &["r.json", "`devices[1].rate-bps`"]),
        case(
            "device: 0 bits per word",
            vec![relay(), pair_run(r#", "words": [1], "bits-per-word": 0"#, "")],
            "run r.json",
            2,
            &["r.json", "`devices[0].bits-per-word`", "0"],
        ),
        case("device: a word over 18 bits", pair(r#", "words": [1, 262144]"#), "run p.json", 2, &["p.json", "`devices.cam.words[1]`", "262144 does not fit 18 bits"]),
        case(
            "device: a word under 18 bits",
            vec![relay(), pair_run(r#", "words": [-131073]"#, "")],
            "run r.json",
            2,
            &["r.json", "`devices[0].words[0]`", "-131073 does not fit 18 bits"],
        ),
        case("device: a sink with words", vec![relay(), placement(PAIR, &pair_devices(WORDS).replace(r#""role": "b""#, r#""role": "b", "words": [1]"#))], "run p.json", 2, &["p.json", "`devices.out.words`", "a sink takes no words"]),
        case(
            "device: unknown kind",
            vec![relay(), placement(PAIR, r#""cam": { "kind": "tap", "role": "a" }, "out": { "kind": "sink", "role": "b" }"#)],
            "run p.json",
            2,
            &["p.json", "`devices.cam.kind`", "tap"],
        ),
        case(
            "device: unknown side",
            vec![relay(), run_file(PAIR_CORES, r#"{ "name": "cam", "kind": "source", "core": 0, "side": "up", "words": [1] }"#)],
            "run r.json",
            2,
            &["r.json", "`devices[0].side`", "up"],
        ),
        case(
            "device: on an inner core",
            vec![
                relay(),
                run_file(
                    r#"{ "core": 9, "role": "x", "program": "relay.fs", "ports": { "in": "west", "out": "east" } }"#,
                    r#"{ "name": "cam", "kind": "source", "core": 9, "side": "west", "words": [1] }"#,
                ),
            ],
            "run r.json",
            2,
            &["r.json", "device `cam`", "core 9 (x1,y1) is an inner core"],
        ),
        case(
            "device: on an inward side",
            vec![relay(), run_file(PAIR_CORES, r#"{ "name": "cam", "kind": "source", "core": 0, "side": "north", "words": [1] }"#)],
            "run r.json",
            2,
            &["r.json", "device `cam`", "the north side of core 0 (x0,y0) faces another core"],
        ),
        case("device: outside the grid", vec![relay(), run_file(PAIR_CORES, r#"{ "name": "cam", "kind": "source", "core": 40, "side": "west", "words": [1] }"#)], "run r.json", 2, &["r.json", "device `cam`", "40"]),
    ]
}

/// Stereo and obstacle-avoidance scenarios refused before they run.
fn stereo_cases() -> Vec<Case> {
    let images = |left: Make, right: Make| vec![("l.pgm".to_string(), left), ("r.pgm".to_string(), right)];
    let from_files = |extra: &str, files: Vec<(String, Make)>| scenario_on(r#""stereo""#, "placement-wta.json", &files_input("l.pgm", "r.pgm", extra), "", files);
    let fps = |v: &str| scenario(&synthetic(64, 8), &format!(r#", "camera-fps": {v}"#));
    let run = "run scenarios/stereo/s.json";
    vec![
        case("run: trace rows past the frame", scenario(&synthetic(64, 8), ""), "run scenarios/stereo/s.json --report o --trace-rows 6..9", 2, &["--trace-rows 6..9", "rows 0..8", "nothing written"]),
        case("run: trace rows reversed", scenario(&synthetic(64, 8), ""), "run scenarios/stereo/s.json --report o --trace-rows 3..1", 2, &["--trace-rows", "3..1", "A < B"]),
        case("run: trace rows not numbers", scenario(&synthetic(64, 8), ""), "run scenarios/stereo/s.json --report o --trace-rows a..b", 2, &["--trace-rows", "a..b"]),
        case("run: a stats window of 0 steps", scenario(&synthetic(64, 8), ""), "run scenarios/stereo/s.json --report o --stats-window 0", 2, &["--stats-window", "0"]),
        case("scenario: unknown kind", scenario_on(r#""mono""#, "placement-wta.json", &synthetic(64, 8), "", vec![]), run, 2, &["s.json", "`kind`", "\"mono\""]),
        case("scenario: kind is a number", scenario_on("5", "placement-wta.json", &synthetic(64, 8), "", vec![]), run, 2, &["s.json", "`kind`", "5"]),
        case(
            "scenario: unknown cost",
            scenario_file(r#"{ "version": 1, "kind": "stereo", "name": "x", "placement": "placement-wta.json", "cost": "ncc", "input": { "synthetic": { "width": 64, "height": 8 } } }"#),
            run,
            2,
            &["s.json", "`cost`", "ncc"],
        ),
        case("scenario: missing placement", scenario_on(r#""stereo""#, "nope.json", &synthetic(64, 8), "", vec![]), run, 2, &["s.json", "`placement`", "cannot read nope.json"]),
        case("scenario: scale 0", from_files(r#", "scale": 0"#, images(pgm(20, 4), pgm(20, 4))), run, 2, &["s.json", "`input.files.scale`", "0"]),
        case("scenario: missing image", from_files("", vec![("r.pgm".into(), pgm(20, 4))]), run, 2, &["s.json", "`input.files.left`", "l.pgm", "cannot read"]),
        case(
            "scenario: missing image folder given by --data",
            from_files("", images(pgm(20, 4), pgm(20, 4))),
            "run scenarios/stereo/s.json --data nowhere",
            2,
            &["nowhere", "l.pgm", "cannot read"],
        ),
        case("scenario: views of two sizes", from_files("", images(pgm(20, 4), pgm(21, 4))), run, 2, &["s.json", "`input`", "left is 20x4 but right is 21x4"]),
        case(
            "scenario: mask of another size",
            from_files(r#", "mask": "m.pgm""#, [images(pgm(20, 4), pgm(20, 4)), vec![("m.pgm".into(), pgm(5, 4))]].concat()),
            run,
            2,
            &["s.json", "`input.files.mask`", "5x4 does not match the left view's 20x4"],
        ),
        case(
            "scenario: ground truth of another size",
            from_files(r#", "ground-truth": "g.pgm""#, [images(pgm(20, 4), pgm(20, 4)), vec![("g.pgm".into(), pgm(20, 5))]].concat()),
            run,
            2,
            &["s.json", "`input.files.ground-truth`", "20x5"],
        ),
        case(
            "scenario: an image that is not PGM or PNG",
            from_files("", images(Make::Text("hello\n".into()), pgm(20, 4))),
            run,
            2,
            &["s.json", "`input.files.left`", "l.pgm", "not a PGM or PNG image"],
        ),
        case(
            "scenario: a truncated PGM",
            from_files("", images(Make::Bytes(b"P5\n20 4\n255\n\x01\x02".to_vec()), pgm(20, 4))),
            run,
            2,
            &["s.json", "`input.files.left`", "l.pgm"],
        ),
        case("scenario: 10x10, too small", scenario(&synthetic(10, 10), ""), run, 2, &["s.json", "`input`", "10x10 is too small"]),
        case("scenario: too wide for the row ring", scenario(&synthetic(400, 8), ""), run, 2, &["placement-wta.json", "`roles.lin.ports.head`", "400 pixels wide"]),
        case("scenario: over 4096 wide", scenario(&synthetic(5000, 8), ""), run, 2, &["s.json", "`input.synthetic`", "4096"]),
        case(
            "scenario: unknown scene",
            scenario(r#"{ "synthetic": { "width": 64, "height": 8, "scene": "mars" } }"#, ""),
            run,
            2,
            &["s.json", "`input.synthetic.scene`", "mars"],
        ),
        case(
            "scenario: obstacle avoidance too narrow",
            scenario_on(r#""oa""#, "placement-oa.json", &synthetic(64, 8), "", vec![]),
            run,
            2,
            &["s.json", "`input`", "64x8", "373"],
        ),
        case(
            "scenario: obstacle avoidance, height not a multiple of 4",
            scenario_on(r#""oa""#, "placement-oa.json", &synthetic(384, 6), "", vec![]),
            run,
            2,
            &["s.json", "`input`", "384x6"],
        ),
        case("scenario: camera-fps 0", fps("0"), run, 2, &["s.json", "`camera-fps`", "0"]),
        case("scenario: camera-fps 1e-300", fps("1e-300"), run, 2, &["s.json", "`camera-fps`"]),
        case("scenario: camera-fps -5", fps("-5"), run, 2, &["s.json", "`camera-fps`", "-5"]),
    ]
}

/// Runs that start and stop: deadlock, step limit, trap; report folders
/// that cannot be made.
fn outcome_cases() -> Vec<Case> {
    let spinner = || vec![text("spin.fs", ": main begin again\n"), one_core("spin.fs")];
    vec![
        case(
            "run: deadlock",
            vec![text("rd.fs", "needs in\n: main in b! @b\n"), run_file(r#"{ "core": 5, "role": "r", "program": "rd.fs", "ports": { "in": "east" } }"#, "")],
            "run r.json",
            3,
            &["error: deadlock:", "can never move"],
        ),
        case("run: step limit", spinner(), "run r.json --step-limit 500", 4, &["step limit reached: 500 steps"]),
        case("run: a trap at an undefined I/O address", vec![text("t.fs", ": main 0x100 a! @ drop\n"), one_core("t.fs")], "run r.json", 5, &["`x`", "undefined I/O address 0x100", "t.fs:1"]),
        case("run: a trap writing ROM", vec![text("t.fs", ": main 0x80 a! 1 !\n"), one_core("t.fs")], "run r.json", 5, &["`x`", "write into ROM at 0x080", "t.fs:1"]),
        case(
            "report: a regular file in its place",
            [spinner(), vec![text("out.txt", "keep me\n")]].concat(),
            "run r.json --step-limit 500 --report out.txt",
            1,
            &["out.txt"],
        ),
        case(
            "report: under a regular file",
            [spinner(), vec![text("out.txt", "keep me\n")]].concat(),
            "run r.json --step-limit 500 --report out.txt/rep",
            1,
            &["out.txt/rep"],
        ),
        case("report: refused run file", vec![text("r.json", "{")], "run r.json --report rep", 2, &["r.json", "line 1 column 1"]),
        case(
            "what-if: a run that deadlocks",
            vec![text("rd.fs", "needs in\n: main in b! @b\n"), run_file(r#"{ "core": 5, "role": "r", "program": "rd.fs", "ports": { "in": "east" } }"#, "")],
            "run r.json --what-if r=0.5",
            2,
            &["r.json", "deadlock", "--what-if need a run that finishes"],
        ),
        case("what-if: an unknown role", demo(), "run scenarios/demo/placement.json --what-if zz=0.5", 2, &["--what-if `zz=0.5`", "no role or core `zz`", "square"]),
        case("what-if: an unknown core", demo(), "run scenarios/demo/placement.json --what-if core:99=0.5", 2, &["--what-if `core:99=0.5`", "no role or core `core:99`"]),
        case("what-if: a factor of 0", demo(), "run scenarios/demo/placement.json --what-if square=0", 2, &["--what-if `square=0`", "above 0"]),
        case("what-if: a negative factor", demo(), "run scenarios/demo/placement.json --what-if square=-1", 2, &["--what-if `square=-1`", "above 0"]),
        case("what-if: a factor that is not a number", demo(), "run scenarios/demo/placement.json --what-if square=fast", 2, &["--what-if `square=fast`", "`fast` is not a number"]),
        case("what-if: no factor", demo(), "run scenarios/demo/placement.json --what-if square", 2, &["--what-if `square`", "NAME=FACTOR"]),
        case("what-if: with --report", demo(), "run scenarios/demo/placement.json --what-if square=0.5 --report rep", 2, &["--what-if", "--report"]),
        case("critical path: a run that stops at its step limit", spinner(), "run r.json --step-limit 500 --critical-path", 2, &["r.json", "step limit", "need a run that finishes"]),
    ]
}

/// `s40 asm` options and `s40 disasm` input.
fn tool_cases() -> Vec<Case> {
    let words = |body: &str| vec![text("w.txt", body)];
    vec![
        case("asm: --const not a number", vec![relay()], "asm relay.fs --const n=abc", 2, &["--const n=abc", "`abc` is not a number"]),
        case("asm: --const without =", vec![relay()], "asm relay.fs --const n", 2, &["--const `n`", "NAME=VALUE"]),
        case("asm: --port 99999", vec![relay()], "asm relay.fs --port in=99999 --port out=left", 2, &["--port in=99999", "not a port name or an address"]),
        case("asm: --port unknown name", vec![relay()], "asm relay.fs --port in=sideways --port out=left", 2, &["--port in=sideways", "not a port name"]),
        case("disasm: not hex", words("00000\nzz\n"), "disasm w.txt", 2, &["w.txt:2", "`zz`"]),
        case("disasm: over 18 bits", words("40000\n"), "disasm w.txt", 2, &["w.txt:1", "`40000`", "18-bit"]),
        case("disasm: empty", words(""), "disasm w.txt", 2, &["w.txt", "no words"]),
        case("run: trace rows of a run without frame rows", demo(), "run scenarios/demo/run.json --report o --trace-rows 0..1", 2, &["--trace-rows 0..1", "no frame rows", "nothing written"]),
        case("sweep: --metric not a figure", demo(), "sweep scenarios/demo/run.json --out o --metric speed", 2, &["--metric", "speed", "not a figure of the tables", "mj_per_frame"]),
        case("run: statistics without a report", demo(), "run scenarios/demo/run.json --stats-window 100", 2, &["--stats-window", "need --report DIR"]),
        case("run: a trace window after the run's end", demo(), "run scenarios/demo/run.json --report o --trace-from 99999999 --trace-to 100000000", 2, &["--trace-from 99999999", "ended at step", "nothing written"]),
    ]
}

/// `s40 place` on searches that cannot succeed, and its options.
fn place_cases() -> Vec<Case> {
    let many: Vec<String> = (0..41).map(|i| format!(r#""r{i}": {{ "program": "relay.fs" }}"#)).collect();
    let free_b = r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "b" } },
  "b": { "program": "relay.fs", "ports": { "in": "a", "out": "out" } }"#;
    let pinned = |a: u32, b: u32| {
        format!(
            r#""a": {{ "core": {a}, "program": "relay.fs", "ports": {{ "in": "cam", "out": "b" }} }},
  "b": {{ "core": {b}, "program": "relay.fs", "ports": {{ "in": "a", "out": "c" }} }},
  "c": {{ "program": "relay.fs", "ports": {{ "in": "b", "out": "out" }} }}"#
        )
    };
    let far = r#""a": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "b" } },
  "b": { "program": "relay.fs", "ports": { "in": "a", "out": "c" } },
  "c": { "core": 20, "program": "relay.fs", "ports": { "in": "b", "out": "out" } }"#;
    let chain_devices = r#""cam": { "kind": "source", "role": "a", "words": [1] }, "out": { "kind": "sink", "role": "c" }"#;
    let free = || vec![relay(), placement(free_b, &pair_devices(WORDS))];
    vec![
        case("place: more roles than cores", vec![relay(), placement(&many.join(", "), "")], "place p.json --out o", 2, &["p.json", "`roles`", "41 roles, but the chip has 40 cores"]),
        case("place: two roles pinned to one core", vec![relay(), placement(&pinned(0, 0), chain_devices)], "place p.json --out o", 2, &["p.json", "roles.b.core", "already pinned for role `a`"]),
        case("place: a plain link pinned apart", vec![relay(), placement(&pinned(0, 5), chain_devices)], "place p.json --out o", 2, &["p.json", "roles.a.ports.out", "pinned apart"]),
        case("place: a device role pinned inside", vec![relay(), placement(&pinned(9, 10), chain_devices)], "place p.json --out o", 2, &["p.json", "roles.a.core", "inner core", "has a device"]),
        case("place: pins further apart than their links", vec![relay(), placement(far, chain_devices)], "place p.json --out o", 2, &["p.json", "roles.c.core", "no placement can satisfy these pins"]),
        case("place: --out is a file", [free(), vec![text("o", "x")]].concat(), "place p.json --out o", 1, &["o: a file, not a folder"]),
        case("place: nothing free", vec![relay(), placement(PAIR, &pair_devices(WORDS))], "place p.json --out o", 2, &["p.json", "every role has a core", "--free"]),
        case("place: --free an unknown role", free(), "place p.json --free zz --out o", 2, &["p.json", "roles.zz", "no such role"]),
        case("place: a run file", vec![relay(), run_file(PAIR_CORES, "")], "place r.json --out o", 2, &["r.json", "a run file"]),
        case("place: --placement with a placement", free(), "place p.json --placement p.json --out o", 2, &["p.json", "--placement", "this is a placement"]),
        case("place: an unknown objective", free(), "place p.json --objective speed --out o", 2, &["--objective", "`speed`"]),
        case("place: --candidates 0", free(), "place p.json --candidates 0 --out o", 2, &["--candidates 0"]),
        case("place: a weight given twice", free(), "place p.json --objective steps=1,steps=2 --out o", 2, &["--objective", "`steps` is weighed twice"]),
        case("place: a billion restarts", free(), "place p.json --restarts 1000000000 --moves 1 --out o", 2, &["--restarts 1000000000", "at most 100,000"]),
        case("place: years of moves", free(), "place p.json --restarts 100 --moves 1000000000000000 --out o", 2, &["--restarts 100 x --moves 1000000000000000", "lower one of them"]),
        case("run: a free role", free(), "run p.json", 2, &["p.json", "roles.b.core", "missing", "s40 place"]),
        case("run: --placement on a placement", free(), "run p.json --placement p.json", 2, &["--placement", "p.json is not a scenario"]),
    ]
}

/// Input that must be taken: non-ASCII role names, the demo, a tiny frame.
fn success_cases() -> Vec<Case> {
    let unicode_roles = r#""左カメラ入力": { "core": 0, "program": "relay.fs", "ports": { "in": "cam", "out": "accumulaté" } },
  "accumulaté": { "core": 1, "program": "relay.fs", "ports": { "in": "左カメラ入力", "out": "out" } }"#;
    let unicode_devices = r#""cam": { "kind": "source", "role": "左カメラ入力", "words": [1, 2, 3] }, "out": { "kind": "sink", "role": "accumulaté" }"#;
    let unicode = || vec![relay(), placement(unicode_roles, unicode_devices)];
    vec![
        case("check: non-ASCII role names", unicode(), "check p.json", 0, &["valid", "左カメラ入力", "accumulaté"]),
        case("run: non-ASCII role names", unicode(), "run p.json", 0, &["finished", "sink `out`: 3 words"]),
        case("run: the demo run file", demo(), "run scenarios/demo/run.json", 0, &["finished", "sink `sums`: 100 words"]),
        case("run: an 18x3 synthetic frame", scenario(&synthetic(18, 3), ""), "run scenarios/stereo/s.json", 0, &["18x3", "bit-exact"]),
        case("asm: the relay", vec![relay()], "asm relay.fs --port in=right --port out=left", 0, &["of 64 words"]),
    ]
}

/// Boards: SerDes links, chips, routes, frames too wide and searches too deep.
fn board_cases() -> Vec<Case> {
    let run = "run scenarios/stereo/s.json";
    // A split of the one-chip placement over board `board`, the board file edited.
    let split = |path: &'static str, kind: &str, input: &str, edit: Option<(&'static str, &'static str)>| {
        let board = path.rsplit('/').next().unwrap_or(path);
        let mut files = scenario(input, &format!(r#", "board": "{board}", "split": "{kind}""#));
        if let Some((old, new)) = edit {
            files.retain(|(name, _)| name != path);
            files.push((path.to_string(), Make::Edited(path, old, new)));
        }
        files
    };
    let (two, four) = ("scenarios/stereo/board-2.json", "scenarios/stereo/board-4.json");
    let names: Vec<String> = (0..103).map(|i| format!(r#"{{ "name": "c{i}" }}"#)).collect();
    let big = format!(r#"{{ "version": 1, "chips": [{}] }}"#, names.join(", "));
    let stripes = |board: &'static str, edit| split(board, "stripes", &synthetic(64, 12), edit);
    let deep = |extra: &str| scenario_on(r#""stereo""#, "placement-deep32.json", &synthetic(64, 8), extra, vec![]);
    let edited_deep = |path: &'static str, old: &'static str, new: &'static str| {
        let mut files = deep("");
        files.retain(|(name, _)| name != path);
        files.push((path.to_string(), Make::Edited(path, old, new)));
        files
    };
    vec![
        case("board: a SerDes link to a core without one", stripes(two, Some(("\"b:1\"", "\"b:2\""))), run, 2, &["board-2.json", "`serdes[0][1]`", "b:2", "core 2 has no SerDes"]),
        case("board: two links on one SerDes", stripes(four, Some(("[\"b:31\", \"c:1\"]", "[\"a:31\", \"c:1\"]"))), run, 2, &["board-4.json", "`serdes[1][0]`", "a:31", "one link"]),
        case("board: a SerDes link within one chip", stripes(two, Some(("\"b:1\"", "\"a:1\""))), run, 2, &["board-2.json", "`serdes[0]`", "one chip"]),
        case("board: a SerDes link to a chip it lacks", stripes(two, Some(("\"b:1\"", "\"z:1\""))), run, 2, &["board-2.json", "`serdes[0][1]`", "no chip is named `z`"]),
        case("board: a chip on another profile", stripes(two, Some(("{ \"name\": \"b\" }", "{ \"name\": \"b\", \"profile\": \"s40c18-db001\" }"))), run, 2, &["board-2.json", "`chips[1].profile`", "s40c18-db001", "the board's profile"]),
        case(
            "board: more cores than a board may have",
            [scenario(&synthetic(64, 12), r#", "board": "big.json", "split": "stripes""#), vec![text("scenarios/stereo/big.json", &big)]].concat(),
            run,
            2,
            &["big.json", "`chips`", "103 chips of 40 cores", "at most 4096 cores"],
        ),
        case("board: a split that is a number", scenario(&synthetic(64, 12), r#", "board": "board-2.json", "split": 0"#), run, 2, &["s.json", "`split`", "invalid type: integer `0`"]),
        case("board: a split that is a list", scenario(&synthetic(64, 12), r#", "board": "board-2.json", "split": ["stripes"]"#), run, 2, &["s.json", "`split`", "invalid type: sequence"]),
        case("board: a SerDes link of three cores", stripes(two, Some(("[\"a:31\", \"b:1\"]", "[\"a:31\", \"b:1\", \"b:2\"]"))), run, 2, &["board-2.json", "`serdes[0]`", "fewer elements"]),
        case("board: two chips of one name", stripes(two, Some(("{ \"name\": \"b\" }", "{ \"name\": \"a\" }"))), run, 2, &["board-2.json", "`chips[1].name`", "two chips are named `a`"]),
        case(
            "board: a route no SerDes link gives",
            edited_deep("scenarios/stereo/board-2.json", "[[\"a:31\", \"b:1\"]]", "[]"),
            run,
            2,
            &["placement-deep32.json", "`roles.pe15.ports.succ`", "chips a and b", "no SerDes link of board-2.json joins"],
        ),
        case(
            "board: a placement on another profile than its board's",
            edited_deep("scenarios/stereo/placement-deep32.json", "\"profile\": \"s40c18\"", "\"profile\": \"s40c18-db001\""),
            run,
            2,
            &["placement-deep32.json", "`profile`", "s40c18-db001", "board board-2.json", "its board's profile"],
        ),
        case("board: a shallower search than the chain", deep(r#", "disparities": 16"#), run, 2, &["s.json", "`disparities`", "16 disparities", "32 PEs", "a placement with 16 PEs"]),
        case("board: a role on a chip the board lacks", edited_deep("scenarios/stereo/placement-deep32.json", "\"chip\": \"b\"", "\"chip\": \"q\""), run, 2, &["placement-deep32.json", "`roles.pe16.chip`", "no chip `q`"]),
        case(
            "board: a chip in a placement without a board",
            {
                let mut files = scenario(&synthetic(64, 8), "");
                files.retain(|(name, _)| name != "scenarios/stereo/placement-wta.json");
                files.push(("scenarios/stereo/placement-wta.json".into(), Make::Edited("scenarios/stereo/placement-wta.json", "\"core\": 8,", "\"chip\": \"a\", \"core\": 8,")));
                files
            },
            run,
            2,
            &["placement-wta.json", "`roles.lin.chip`", "names no `board`"],
        ),
        case("board: a frame too wide for its bands", split(two, "bands", &synthetic(1000, 8), None), run, 2, &["s.json", "`input`", "1000 columns do not fit 2 bands", "at most 753", "3 bands would hold it"]),
        case("board: too few columns for its bands", split(four, "bands", &synthetic(18, 8), None), run, 2, &["s.json", "`input`", "18 columns are too few for 4 bands"]),
        case(
            "board: a part's chips not joined as its placement's board",
            {
                let mut files = deep(r#", "board": "board-4.json", "split": "bands""#);
                files.retain(|(name, _)| name != four);
                files.push((four.to_string(), Make::Edited(four, ", [\"c:31\", \"d:1\"]", "")));
                files
            },
            run,
            2,
            &["s.json", "`board`", "board-4.json does not join c:31 and d:1", "as board-2.json joins a:31 and b:1", "part 2", "chips c, d"],
        ),
        case("board: more stripes than rows", split(four, "stripes", &synthetic(64, 10), None), run, 2, &["s.json", "`input`", "10 rows cannot be cut into 4 stripes"]),
        case("board: a search deeper than the chain", deep(r#", "disparities": 64"#), run, 2, &["s.json", "`disparities`", "64 disparities", "32 PEs"]),
        case("board: a split without a board", scenario(&synthetic(64, 8), r#", "split": "stripes""#), run, 2, &["s.json", "`board`", "missing"]),
        case("board: a board without a split", scenario(&synthetic(64, 8), r#", "board": "board-2.json""#), run, 2, &["s.json", "`split`", "missing"]),
        case(
            "board: a split whose parts do not fill the board",
            [deep(r#", "board": "board-3.json", "split": "stripes""#), vec![text("scenarios/stereo/board-3.json", r#"{ "version": 1, "chips": [{ "name": "a" }, { "name": "b" }, { "name": "c" }] }"#)]].concat(),
            run,
            2,
            &["s.json", "`board`", "board-3.json has 3 chips", "the 2 of placement-deep32.json", "a multiple of 2"],
        ),
        case("board: a missing board file", scenario(&synthetic(64, 8), r#", "board": "nope.json", "split": "stripes""#), run, 2, &["s.json", "`board`", "cannot read nope.json"]),
        case(
            "board: a frame too narrow for 32 disparities",
            scenario_on(r#""stereo""#, "placement-deep32.json", &synthetic(30, 8), "", vec![]),
            run,
            2,
            &["s.json", "`input`", "30x8 is too small", "32 disparities need at least 34x3"],
        ),
        case("place: a placement on a board", deep(""), "place scenarios/stereo/s.json --free all --out o", 2, &["placement-deep32.json", "`board`", "one chip"]),
        case("check: a placement on a board draws every chip", deep(""), "check scenarios/stereo/s.json", 0, &["valid", "chip a", "chip b", "SerDes a:31 - b:1: 1 link(s)", "b:24"]),
    ]
}

fn cases() -> Vec<Case> {
    [json_cases(), placement_cases(), program_cases(), file_cases(), profile_cases(), limit_cases(), device_cases(), stereo_cases(), outcome_cases(), tool_cases(), place_cases(), board_cases(), success_cases()]
        .into_iter()
        .flatten()
        .collect()
}

/// Make the case's files in `dir`; `false` when a FIFO cannot be made here.
fn make_files(dir: &Path, files: &[(String, Make)]) -> bool {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, make) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        match make {
            Make::Text(t) => std::fs::write(&path, t).unwrap(),
            Make::Bytes(b) => std::fs::write(&path, b).unwrap(),
            Make::Folder => std::fs::create_dir_all(&path).unwrap(),
            Make::Fifo => match Command::new("mkfifo").arg(&path).status() {
                Ok(s) if s.success() => {}
                _ => return false,
            },
            Make::Repo(from) => {
                std::fs::copy(root.join(from), &path).unwrap();
            }
            Make::Edited(from, old, new) => {
                let t = std::fs::read_to_string(root.join(from)).unwrap();
                assert!(t.contains(old), "{from} has no `{old}`");
                std::fs::write(&path, t.replacen(old, new, 1)).unwrap();
            }
        }
    }
    true
}

/// Every path under `dir`, relative, folders ending in `/`.
fn listing(dir: &Path) -> BTreeSet<String> {
    fn walk(root: &Path, at: &Path, out: &mut BTreeSet<String>) {
        for e in std::fs::read_dir(at).unwrap() {
            let e = e.unwrap();
            let rel = e.path().strip_prefix(root).unwrap().display().to_string();
            if e.file_type().unwrap().is_dir() {
                out.insert(format!("{rel}/"));
                walk(root, &e.path(), out);
            } else {
                out.insert(rel);
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// What one run of the binary did.
struct Outcome {
    /// The exit code; `None` when killed by a signal or after [`HANG`].
    code: Option<i32>,
    hung: bool,
    stdout: String,
    stderr: String,
}

/// Run `s40 args` in `dir`, killing it after [`HANG`].
fn run_s40(dir: &Path, args: &[String]) -> Outcome {
    let mut child = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir())
        .args(args)
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let drain = |pipe: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = vec![];
            if let Some(mut p) = pipe {
                let _ = p.read_to_end(&mut bytes);
            }
            String::from_utf8_lossy(&bytes).into_owned()
        })
    };
    let out = drain(child.stdout.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let err = drain(child.stderr.take().map(|p| Box::new(p) as Box<dyn Read + Send>));
    let deadline = Instant::now() + HANG;
    let (status, hung) = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break (s, false);
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            break (child.wait().unwrap(), true);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    Outcome { code: status.code(), hung, stdout: out.join().unwrap(), stderr: err.join().unwrap() }
}

/// What is wrong with `o` for case `c`; empty when it is right.
fn problems(c: &Case, o: &Outcome) -> Vec<String> {
    let mut p = vec![];
    if o.hung {
        p.push(format!("hung: killed after {} s", HANG.as_secs()));
    }
    if o.code == Some(101) || o.stderr.contains("panicked") {
        p.push("panicked".into());
    }
    if o.code != Some(c.code) {
        p.push(format!("exit code {:?}, expected {}", o.code, c.code));
    }
    if c.code == 0 {
        if o.stdout.trim().is_empty() {
            p.push("nothing on stdout".into());
        }
        if !o.stderr.is_empty() {
            p.push("stderr is not empty".into());
        }
        p.extend(c.words.iter().filter(|w| !o.stdout.contains(w.as_str())).map(|w| format!("stdout lacks `{w}`")));
        return p;
    }
    let lines: Vec<&str> = o.stderr.lines().collect();
    let first = lines.first().copied().unwrap_or("");
    if !first.starts_with("error: ") {
        p.push("stderr does not start with `error: `".into());
    }
    if c.code != 3 && lines.len() != 1 {
        p.push(format!("{} stderr lines, expected one", lines.len()));
    }
    let message = if c.code == 3 { first } else { o.stderr.as_str() };
    p.extend(c.words.iter().filter(|w| !message.contains(w.as_str())).map(|w| format!("message lacks `{w}`")));
    if (c.code == 1 || c.code == 2) && !o.stdout.is_empty() {
        p.push("stdout is not empty".into());
    }
    p
}

#[test]
fn bad_input_is_refused_in_one_line_and_leaves_nothing_behind() {
    let started = Instant::now();
    let cases = cases();
    let names: BTreeSet<&str> = cases.iter().map(|c| c.name).collect();
    assert_eq!(names.len(), cases.len(), "case names are unique");
    let base = std::env::temp_dir().join(format!("s40-bad-input-{}", std::process::id()));
    let mut failures = vec![];
    let mut skipped = 0;
    for (i, c) in cases.iter().enumerate() {
        let dir: PathBuf = base.join(i.to_string());
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        if !make_files(&dir, &c.files) {
            println!("skipped `{}`: mkfifo is not available", c.name);
            skipped += 1;
            continue;
        }
        let made = listing(&dir);
        let o = run_s40(&dir, &c.args);
        let mut p = problems(c, &o);
        let left = listing(&dir);
        p.extend(left.difference(&made).map(|f| format!("left behind: {f}")));
        p.extend(made.difference(&left).map(|f| format!("removed: {f}")));
        if !p.is_empty() {
            failures.push(format!("`{}` (s40 {}): {}\n    exit {:?}, stderr: {}", c.name, c.args.join(" "), p.join("; "), o.code, o.stderr.trim_end().replace('\n', "\n    ")));
        }
    }
    let _ = std::fs::remove_dir_all(&base);
    println!("{} cases ({skipped} skipped) in {:.1} s", cases.len(), started.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}
