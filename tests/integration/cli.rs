//! The binary: bad input gives one clear line and exit code 2; the demo runs.

use std::process::Command;

fn s40(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_s40")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("s40-cli-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const PASS: &str = ": main in b! out a! begin @b ! again";

fn run_file(cores: &str, devices: &str) -> String {
    format!(r#"{{ "version": 1, "cores": [{cores}], "devices": [{devices}] }}"#)
}

/// Exit code 2 and exactly one line on stderr that contains `needle`.
fn bad(args: &[&str], needle: &str) {
    let (code, out, err) = s40(args);
    assert_eq!(code, 2, "stderr: {err}");
    assert!(out.is_empty(), "nothing on stdout: {out}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

#[test]
fn demo_runs_with_no_arguments() {
    let (code, out, _) = s40(&["run", "--demo"]);
    assert_eq!(code, 0);
    assert!(out.contains("status   finished at step"), "{out}");
    assert!(out.contains("sink `sums`: 100 words"), "{out}");
}

#[test]
fn malformed_json_names_the_key() {
    let d = temp_dir("json");
    write(&d, "p.fs", PASS);
    let f = write(&d, "r.json", &run_file(r#"{ "core": "zero", "role": "x", "program": "p.fs" }"#, ""));
    bad(&["run", &f], "`cores[0].core`: invalid type: string \"zero\"");
    let f = write(&d, "r2.json", &run_file(r#"{ "core": 0, "role": "x", "program": "p.fs", "colour": 1 }"#, ""));
    bad(&["run", &f], "`cores[0].colour`: unknown field `colour`");
    let f = write(&d, "r3.json", "{ \"version\": 1, ");
    bad(&["run", &f], "r3.json");
}

#[test]
fn bad_programs() {
    let d = temp_dir("prog");
    let f = write(&d, "u.fs", "dup frob");
    bad(&["asm", &f], "u.fs:1:5: unknown word `frob`");
    let f = write(&d, "n.fs", "300000");
    bad(&["asm", &f], "n.fs:1:1: number 300000 does not fit 18 bits");
    let big: String = (0..71).map(|i| format!("{i} ,\n")).collect();
    let f = write(&d, "pe.fs", &big);
    bad(&["asm", &f], "pe.fs: needs 71 words, a core has 64");
    bad(&["asm", &d.join("missing.fs").display().to_string()], "cannot read");
}

#[test]
fn bad_devices_and_files() {
    let d = temp_dir("dev");
    write(&d, "p.fs", PASS);
    let core = r#"{ "core": 9, "role": "x", "program": "p.fs", "ports": { "in": "west", "out": "east" } }"#;
    let f = write(&d, "inner.json", &run_file(core, r#"{ "name": "cam", "kind": "source", "core": 9, "side": "west" }"#));
    bad(&["run", &f], "device `cam`: core 9 (x1,y1) is an inner core");
    let f = write(&d, "inward.json", &run_file(core, r#"{ "name": "cam", "kind": "source", "core": 0, "side": "east" }"#));
    bad(&["run", &f], "device `cam`: the east side of core 0 (x0,y0) faces another core");
    let f = write(&d, "missing.json", &run_file(r#"{ "core": 0, "role": "x", "program": "nope.fs" }"#, ""));
    bad(&["run", &f], "`cores[0].program`: cannot read nope.fs");
    bad(&["run", &d.join("absent.json").display().to_string()], "cannot read");
}

#[test]
fn deadlock_and_step_limit_have_their_own_exit_codes() {
    let d = temp_dir("stop");
    write(&d, "r.fs", ": main in b! @b");
    write(&d, "spin.fs", ": main begin again");
    let f = write(&d, "dl.json", &run_file(r#"{ "core": 5, "role": "r", "program": "r.fs", "ports": { "in": "east" } }"#, ""));
    let (code, _, err) = s40(&["run", &f]);
    assert_eq!(code, 3, "{err}");
    assert!(err.starts_with("error: deadlock: 1 core(s) can never move"), "{err}");
    let f = write(&d, "sl.json", &run_file(r#"{ "core": 5, "role": "s", "program": "spin.fs" }"#, ""));
    let (code, out, err) = s40(&["run", &f, "--step-limit", "500"]);
    assert_eq!(code, 4, "{err}");
    assert!(out.contains("stopped: step limit"), "{out}");
}

/// An error from a library below (assembler, file read) is printed once, not
/// once more as its own cause.
#[test]
fn nested_errors_print_once() {
    let d = temp_dir("nested");
    write(&d, "p.fs", ": main frob");
    let f = write(&d, "r.json", &run_file(r#"{ "core": 0, "role": "x", "program": "p.fs" }"#, ""));
    let (_, _, err) = s40(&["run", &f]);
    assert_eq!(err.matches("unknown word `frob`").count(), 1, "{err}");
    let f = write(&d, "r2.json", r#"{ "version": 1, "profile": "nope.json", "cores": [] }"#);
    let (_, _, err) = s40(&["run", &f]);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    let scenario = format!("{}/scenarios/stereo/sad-synthetic-wta.json", env!("CARGO_MANIFEST_DIR"));
    let (_, _, err) = s40(&["run", &scenario, "--step-limit", "999999999999"]);
    assert_eq!(err.matches("is past what one run can simulate").count(), 1, "{err}");
}

/// A step limit past the run's horizon is refused in one line before any
/// report file is written, for a stereo scenario and for a run file.
#[test]
fn a_refused_step_limit_writes_no_report() {
    let d = temp_dir("horizon");
    let root = env!("CARGO_MANIFEST_DIR");
    for (i, file) in ["scenarios/stereo/sad-synthetic-wta.json", "scenarios/demo/run.json"].iter().enumerate() {
        let rep = d.join(format!("rep{i}"));
        let args = ["run", &format!("{root}/{file}"), "--step-limit", "999999999999", "--report", &rep.display().to_string()];
        bad(&args, "step limit 999999999999 is past what one run can simulate: at most 175921860444 steps");
        assert!(!rep.exists(), "{file}: {} was created", rep.display());
    }
}

#[test]
fn asm_listing_and_disasm_round_trip() {
    let d = temp_dir("asm");
    let f = write(&d, "p.fs", PASS);
    let (code, out, _) = s40(&["asm", &f, "--port", "in=right", "--port", "out=left"]);
    assert_eq!(code, 0);
    assert!(out.contains("of 64 words, entry 0x00"), "{out}");
    let (_, words, _) = s40(&["asm", &f, "--port", "in=right", "--port", "out=left", "--words"]);
    let wf = write(&d, "w.txt", &words);
    let (code, text, _) = s40(&["disasm", &wf]);
    assert_eq!(code, 0);
    let back = write(&d, "back.fs", &text);
    let (_, words2, _) = s40(&["asm", &back, "--words"]);
    assert_eq!(words, words2);
}

fn copy_tree(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

#[test]
fn regress_fails_on_a_changed_step_count_and_passes_after_bless() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let d = temp_dir("regress");
    copy_tree(&root.join("scenarios/demo"), &d.join("scenarios/demo"));
    copy_tree(&root.join("programs"), &d.join("programs"));
    std::fs::copy(root.join("scenarios/goldens.json"), d.join("scenarios/goldens.json")).unwrap();
    let dir = d.display().to_string();
    let (code, out, err) = s40(&["regress", "--root", &dir, "--only", "demo"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("no changes"), "{out}");
    // One more opcode in the square stage changes the step count.
    let sq = d.join("programs/demo/square.fs");
    let text = std::fs::read_to_string(&sq).unwrap().replace("drop drop a", "drop drop dup drop a");
    std::fs::write(&sq, text).unwrap();
    let (code, out, err) = s40(&["regress", "--root", &dir, "--only", "demo"]);
    assert_eq!(code, 6, "a change has its own exit code: {out}{err}");
    assert!(out.contains("scenarios/demo/run.json") && out.contains("steps"), "{out}");
    assert!(err.contains("expectation(s) changed"), "{err}");
    let (code, _, _) = s40(&["regress", "--root", &dir, "--only", "demo", "--bless"]);
    assert_eq!(code, 0);
    let (code, out, _) = s40(&["regress", "--root", &dir, "--only", "demo"]);
    assert_eq!(code, 0, "{out}");
}
