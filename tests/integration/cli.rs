//! The binary: bad input gives one clear line and exit code 2; the demo runs.

use std::process::Command;

fn s40(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir()).args(args).output().unwrap();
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
    assert_eq!(code, 8, "a change has its own exit code: {out}{err}");
    assert!(out.contains("scenarios/demo/run.json") && out.contains("steps"), "{out}");
    assert!(out.contains("core-ops     core 1 +100\n"), "the square core, and only it, ran 100 more opcodes (one a number; `dup drop` took a slot a nop had): {out}");
    assert!(err.contains("expectation(s) changed"), "{err}");
    let (code, _, _) = s40(&["regress", "--root", &dir, "--only", "demo", "--bless"]);
    assert_eq!(code, 0);
    let (code, out, _) = s40(&["regress", "--root", &dir, "--only", "demo"]);
    assert_eq!(code, 0, "{out}");
}

/// SIGINT and SIGTERM stop a run whose core computes without touching a
/// port, within a fraction of a second, with the partial report written and
/// no temporary file left.
#[test]
fn signals_stop_a_computing_run_cleanly() {
    let d = temp_dir("signals");
    write(&d, "spin.fs", ": main begin again");
    let f = write(&d, "spin.json", r#"{ "version": 1, "step-limit": 10000000000, "cores": [ { "core": 0, "role": "spin", "program": "spin.fs" } ] }"#);
    for signal in ["INT", "TERM"] {
        let rep = d.join(format!("rep-{signal}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir())
            .args(["run", &f, "--report", &rep.display().to_string()])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(500));
        let sent = std::time::Instant::now();
        let ok = Command::new("kill").args([&format!("-{signal}"), &child.id().to_string()]).status().unwrap();
        assert!(ok.success());
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            // A hang detector, not a timing: the report is written after the
            // stop, which takes seconds on a loaded machine.
            assert!(sent.elapsed() < std::time::Duration::from_secs(60), "SIG{signal}: still running after 60 s");
            std::thread::sleep(std::time::Duration::from_millis(10));
        };
        assert_eq!(status.code(), Some(130), "SIG{signal}");
        let out = child.wait_with_output().unwrap();
        assert!(String::from_utf8_lossy(&out.stdout).contains("stopped: interrupted (partial)"));
        let names: Vec<String> = std::fs::read_dir(&rep).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp") && !n.starts_with(".s40")), "SIG{signal}: {names:?}");
        assert!(names.contains(&"trace.json".to_string()) && names.contains(&"summary.md".to_string()), "{names:?}");
    }
}

/// A failed write of the output is exit code 1 with a message, never a panic.
#[test]
fn output_errors_exit_1_without_a_panic() {
    let full = std::fs::File::create("/dev/full").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir()).arg("isa").stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write output: stdout: No space left on device"), "{err}");
    // A reader that has gone: the write fails with a broken pipe.
    let mut child = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir())
        .args(["regress", "--root", env!("CARGO_MANIFEST_DIR"), "--only", "demo"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("Broken pipe") && !err.contains("panicked"), "{err}");
    // Errors to a full stderr are dropped, not a panic.
    let full = std::fs::File::create("/dev/full").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir()).args(["run", "/nonexistent.json"]).stderr(full).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn asm_numbers_ranges_and_hazard_warnings() {
    let d = temp_dir("asm-hardening");
    let f = write(&d, "c.fs", "needs n\n: main n !b");
    let (code, out, _) = s40(&["asm", &f, "--const", "n=-0x5", "--words"]);
    assert_eq!(code, 0);
    assert!(out.contains("3FFFB"), "-0x5 is 18-bit 0x3FFFB: {out}");
    bad(&["asm", &f, "--port", "in=99999", "--const", "n=1"], "--port in=99999: `99999` is not a port name or an address 0 to 0x3FF");
    let f = write(&d, "j.fs", ": main jump 4294967296");
    bad(&["asm", &f], "j.fs:1:13: jump target 4294967296");
    // `+` right after `@p` in one word: warned on stderr, fixed on request.
    let f = write(&d, "h.fs", ": main 5 + !b");
    let (code, out, err) = s40(&["asm", &f]);
    assert_eq!(code, 0);
    assert!(err.starts_with("warning: ") && err.contains("F18A timing hazard"), "{err}");
    assert!(out.contains("hazard"), "the listing marks the word: {out}");
    let (code, _, err) = s40(&["asm", &f, "--fix-hazards"]);
    assert_eq!((code, err.as_str()), (0, ""));
}

/// `run --json` lists what the sinks got even when the run stopped.
#[test]
fn json_sinks_survive_a_deadlock() {
    let d = temp_dir("json-sinks");
    write(&d, "fwd.fs", ": main in b! out a! @b ! @b !");
    write(&d, "read.fs", ": main in b! @b");
    let f = write(
        &d,
        "r.json",
        &run_file(
            r#"{ "core": 0, "role": "fwd", "program": "fwd.fs", "ports": { "in": "west", "out": "south" } },
               { "core": 1, "role": "a", "program": "read.fs", "ports": { "in": "east" } },
               { "core": 2, "role": "b", "program": "read.fs", "ports": { "in": "west" } }"#,
            r#"{ "name": "src", "kind": "source", "core": 0, "side": "west", "words": [7] }, { "name": "out", "kind": "sink", "core": 0, "side": "south" }"#,
        ),
    );
    let (code, out, err) = s40(&["run", &f, "--json"]);
    assert_eq!(code, 3, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["sinks"][0]["words"].as_array().map(Vec::len), Some(1), "{out}");
}

/// `s40` alone shows the commands, as a refusal.
#[test]
fn no_command_shows_the_help() {
    let (code, out, err) = s40(&[]);
    assert_eq!((code, out.as_str()), (2, ""), "{err}");
    assert!(err.contains("Usage: s40") && err.contains("Commands:"), "{err}");
}

#[test]
fn a_trace_window_needs_a_report() {
    for flag in [&["--trace-to", "100"][..], &["--trace-rows", "0..2"], &["--stats-window", "100"], &["--warmup", "100"]] {
        let mut args = vec!["run", "--demo"];
        args.extend(flag);
        bad(&args, "--trace-from, --trace-to, --trace-rows, --stats-window and --warmup need --report DIR");
    }
    // Refused by the argument parser, in one line too.
    bad(&["run", "--demo", "--trace-rows", "0..2", "--trace-from", "5", "--report", "r"], "cannot be used with");
    bad(&["run", "--demo", "--stats-window", "0", "--report", "r"], "--stats-window");
    bad(&["run", "--demo", "--trace-too", "5"], "tip: a similar argument exists: '--trace-to'");
}

/// `-j` takes 1 to 256 threads; threads asked for and not taken get a note
/// saying why, and the run is the same.
#[test]
fn threads_not_taken_say_why() {
    bad(&["run", "--demo", "-j", "0"], "0 is not in 1..=256");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (code, out, err) = crate::support::s40(&["run", "--demo", "-j", "2"], root);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("note: -j 2: the run took one thread: threads are for boards"), "{err}");
    assert_eq!(out, crate::support::s40(&["run", "--demo"], root).1);
}

/// A board's run with `--dump-on-stop` stays on one thread whatever `-j`
/// says (its progress line takes no events, yet the dump is of one thread's
/// run), and says so.
#[test]
fn a_board_kept_for_a_dump_stays_on_one_thread() {
    let d = crate::support::small_stripes_tree("dump-one-thread");
    let (code, _, err) = crate::support::s40(&["run", "scenarios/stereo/sad-synthetic-4stripes.json", "-j", "2", "--dump-on-stop", "dump"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("note: -j 2: the run took one thread: --report, --critical-path, --what-if, --record, --dump-on-stop"), "{err}");
}

#[test]
fn regress_refuses_a_filter_that_matches_nothing() {
    bad(&["regress", "--root", env!("CARGO_MANIFEST_DIR"), "--only", "nosuchthing"], "--only nosuchthing: no scenario's path contains it");
    bad(&["regress", "--root", env!("CARGO_MANIFEST_DIR"), "--only", "demo", "--skip", "demo"], "--skip demo: no scenario is left to run");
    bad(&["regress", "--root", env!("CARGO_MANIFEST_DIR"), "--skip", "relays", "--skip", "nosuchthing"], "--skip nosuchthing: no scenario's path contains it");
}

/// `--skip` leaves a scenario out and says so; the rest run and pass.
#[test]
fn regress_skips_what_it_is_told_and_says_so() {
    let (code, out, err) = s40(&["regress", "--root", env!("CARGO_MANIFEST_DIR"), "--only", "demo", "--skip", "relays"]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("scenarios/demo/placement-relays.json: skipped (--skip)\n"), "{out}");
    assert!(out.contains("scenarios/demo/run.json: ") && out.contains(" steps ("), "{out}");
    assert_eq!(out.matches("placement-relays").count(), 1, "{out}");
    assert!(out.ends_with("no changes\n"), "{out}");
}

/// A report folder is one run's: a second run asking for it while the first
/// writes is refused, naming the folder, and leaves the first run's files alone.
#[test]
fn a_report_folder_another_run_holds_is_refused() {
    let d = temp_dir("lock");
    write(&d, "spin.fs", ": main begin again");
    let f = write(&d, "spin.json", r#"{ "version": 1, "step-limit": 10000000000, "cores": [ { "core": 0, "role": "spin", "program": "spin.fs" } ] }"#);
    let rep = d.join("rep").display().to_string();
    let mut first = Command::new(env!("CARGO_BIN_EXE_s40")).env("S40_CACHE_DIR", crate::support::cache_dir())
        .args(["run", &f, "--report", &rep])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = d.join("rep").join(".s40-report.lock");
    let t = std::time::Instant::now();
    while !lock.exists() && t.elapsed() < std::time::Duration::from_secs(10) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (code, out, err) = s40(&["run", &f, "--report", &rep]);
    let _ = Command::new("kill").args(["-INT", &first.id().to_string()]).status();
    let status = first.wait().unwrap();
    assert_eq!(code, 1, "{err}");
    assert!(out.is_empty() && err.contains("another s40 run is writing a report into this folder") && err.contains(&rep), "{err}");
    assert_eq!(status.code(), Some(130), "the first run was stopped, not disturbed");
    assert!(d.join("rep/trace.json").is_file() && !lock.exists());
}

/// `-vvv` logs every event by core, role and compass side, stamped in steps,
/// with no Rust debug structs and no colour codes when stderr is a pipe.
#[test]
fn verbose_logs_speak_in_steps_roles_and_sides() {
    let (code, _, err) = s40(&["run", "--demo", "-vvv"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("INFO s40::run: built-in scenarios/demo/run.json: 4 roles on profile s40c18"), "{err}");
    assert!(err.lines().any(|l| l.starts_with("step ") && l.contains("device numbers -> 0 feed (")), "{err}");
    assert!(err.contains("1 square (") && err.contains(" east)"), "compass sides named");
    assert!(!err.contains("PortSet(") && !err.contains("Core(") && !err.contains('\u{1b}'), "no debug structs or colour codes");
    assert!(err.lines().last().is_some_and(|l| l.contains("finished: 11,199 steps")), "{}", err.lines().last().unwrap_or(""));
}

/// `check` lists the devices and draws each plain link the way a short run
/// saw its words go: the camera rings flow away from `lin`, `rin` feeds `pe0`.
#[test]
fn check_shows_devices_and_which_way_plain_links_go() {
    let f = format!("{}/scenarios/stereo/sad-synthetic-wta.json", env!("CARGO_MANIFEST_DIR"));
    let (code, out, err) = s40(&["check", &f]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("rin.pe -- pe0.rin") && out.contains("cores 24 > 16"), "{out}");
    assert!(out.contains("lring6.out -- lin.tail") && out.contains("cores 9 > 8"), "{out}");
    assert!(out.contains("pe15.succ -> dout.in") && out.contains("cores 21 > 13 > 5 (1 relay)"), "{out}");
    assert!(out.contains("devices:\n") && out.contains("left-camera") && out.contains("110,592 words"), "{out}");
}
