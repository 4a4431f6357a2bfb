//! The debugger, state dumps and replay: scripted sessions as golden text
//! (`tests/golden/debug-*.txt`, recorded from real sessions; `S40_BLESS=1`
//! records them again), each checked against an independent run where one
//! exists: the reference engine run without pauses, and the replay of the
//! same core from a recording (which shares only the interpreter with the
//! chip debugger).

use crate::support::{golden, s40, tree};
use s40_engine::{Engine, NoObserver, Picos, Progress};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The line of `text` starting `prefix`.
fn line<'a>(text: &'a str, prefix: &str) -> &'a str {
    text.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no line `{prefix}` in:\n{text}"))
}

/// A breakpoint on a PE's source line with a condition on T, a step across
/// a rendezvous, a watch on a RAM word, a link breakpoint and `where`, on
/// the SAD frame.
#[test]
fn a_session_on_a_pe_reads_as_its_golden() {
    let (code, out, err) = s40(&["debug", "scenarios/stereo/sad-synthetic-wta.json", "--commands", "tests/data/debug/pe.txt"], root());
    assert_eq!(code, 0, "{err}");
    golden("debug-pe.txt", &out);
    // The line breakpoint stopped with T as asked, on the line asked.
    let stop = out.split("(s40) continue").nth(1).unwrap();
    assert!(line(stop.trim_start(), "stopped at step").contains("breakpoint 1"), "{stop}");
    assert!(stop.contains("T 0x00007"), "{stop}");
    assert!(stop.contains("pe.fs:34"), "{stop}");
    // The watch stopped right after a store into word 0x2F: it now holds the
    // column sum the `dup !+` wrote.
    let watch = out.split("(s40) show pe3").nth(1).unwrap();
    assert!(watch.contains("pe.fs:35"), "{watch}");
    assert!(!line(watch, "    2F ").contains("00000"), "{watch}");
}

/// A paused and continued run handles the same events as a plain one: the
/// same fingerprint, counts and times, with every core's resume state kept.
#[test]
fn pausing_the_reference_engine_changes_nothing() {
    let base = root().join("scenarios/stereo");
    let text = std::fs::read_to_string(base.join("sad-synthetic-wta.json")).unwrap();
    let input = s40_mapping::InputFile::parse("sad-synthetic-wta.json", text).unwrap();
    let folder = s40_mapping::Folder { base: base.clone() };
    let mut exp = s40_scenarios::Experiment::load(&input, s40_scenarios::Inputs::new(&folder, &base), &s40_scenarios::Kinds::builtin()).unwrap();
    exp.set_step_limit(300_000);
    exp.set_engine(Engine::Reference);
    let mut plain = exp.build().unwrap();
    let want = plain.run(&mut NoObserver);
    let mut paused = exp.build().unwrap();
    paused.keep_resumes();
    for c in paused.board().ids().collect::<Vec<_>>() {
        paused.watch_resumes(c, c.0 % 3 == 0);
    }
    let mut until = Picos(0);
    let mut pauses = 0;
    let got = loop {
        match paused.run_until(&mut NoObserver, until) {
            Ok(Progress::Paused) => {
                pauses += 1;
                until += Picos(9_973);
            }
            Ok(Progress::Finished(f)) => break Ok(f),
            Err(e) => break Err(e),
        }
    };
    assert!(pauses > 10_000, "{pauses}");
    assert_eq!(got, want);
    assert_eq!(paused.fingerprint(), plain.fingerprint());
    assert_eq!(paused.report(), plain.report());
}

/// `s40 run --record`, then one PE of the SAD frame run alone against its
/// traffic: the same opcodes, steps and accesses as in the full run; under
/// the debugger it stops at the same step with the same registers as the
/// whole chip does; a changed program says where its traffic departs.
#[test]
fn a_pe_replayed_against_its_traffic_is_the_full_run() {
    let d = tree("replay");
    let (code, _, err) = s40(&["run", "scenarios/stereo/sad-synthetic-wta.json", "--record", "frame.rec"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("MB per million words"), "{err}");
    let (code, out, err) = s40(&["replay", "frame.rec", "--role", "pe3"], &d);
    assert_eq!(code, 0, "{err}");
    golden("replay-pe3.txt", &out);
    assert!(out.contains("the same opcodes, steps and words as in the full run"), "{out}");
    // The replay under the debugger stops where the chip debugger does.
    std::fs::write(d.join("bp.txt"), "break pe3 pe.fs:34 if t == 7\ncontinue\n").unwrap();
    let (code, replayed, err) = s40(&["debug", "--replay", "frame.rec", "--role", "pe3", "--commands", "bp.txt"], &d);
    assert_eq!(code, 0, "{err}");
    let (code, chip, err) = s40(&["debug", "scenarios/stereo/sad-synthetic-wta.json", "--commands", "bp.txt"], &d);
    assert_eq!(code, 0, "{err}");
    let stop = |s: &str| s.lines().skip_while(|l| !l.starts_with("stopped")).take(4).collect::<Vec<_>>().join("\n");
    assert_eq!(stop(&replayed), stop(&chip));
    assert!(stop(&chip).contains("T 0x00007"), "{chip}");
    // A changed program: a cost one higher, at the same opcodes and times,
    // makes different words; an extra `1 +` makes them later.
    let pe = std::fs::read_to_string(d.join("programs/stereo/pe.fs")).unwrap();
    let edit = |from: &str, to: &str| {
        assert!(pe.contains(from), "pe.fs no longer has `{from}`");
        std::fs::write(d.join("programs/stereo/pe.fs"), pe.replace(from, to)).unwrap();
    };
    edit(": cost  -if inv ; then 1 . + ;", ": cost  -if inv ; then 2 . + ;");
    let (code, out, err) = s40(&["replay", "frame.rec", "--role", "pe3", "--with", "scenarios/stereo/sad-synthetic-wta.json"], &d);
    assert_eq!(code, 6, "{out}{err}");
    assert!(out.contains("differs from the recorded one in"), "{out}");
    assert!(out.contains("traffic departs from the recording at access"), "{out}");
    assert!(out.contains("the recording has a write of"), "{out}");
    edit("@+  inv . + cost  +  next", "@+  inv . + cost 1 . + +  next");
    let (code, out, err) = s40(&["replay", "frame.rec", "--role", "pe3", "--with", "scenarios/stereo/sad-synthetic-wta.json"], &d);
    assert_eq!(code, 6, "{out}{err}");
    assert!(out.contains("only after the recorded one completed"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Both ends of a SerDes link of a (small) deep-32 board replay to the
/// full run's figures.
#[test]
fn the_ends_of_a_serdes_link_replay_to_the_full_run() {
    let d = tree("replay-serdes");
    let scenario = std::fs::read_to_string(d.join("scenarios/stereo/sad-synthetic-deep32.json")).unwrap();
    let small = scenario.replace("\"width\": 384", "\"width\": 96").replace("\"height\": 288", "\"height\": 12");
    assert_ne!(small, scenario);
    std::fs::write(d.join("scenarios/stereo/small-deep32.json"), small).unwrap();
    let (code, checked, err) = s40(&["check", "scenarios/stereo/small-deep32.json"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(checked.contains("SerDes a:31 - b:1"), "{checked}");
    let (code, _, err) = s40(&["run", "scenarios/stereo/small-deep32.json", "--record", "deep.rec"], &d);
    assert_eq!(code, 0, "{err}");
    for core in ["a:31", "b:1"] {
        let (code, out, err) = s40(&["replay", "deep.rec", "--core", core, "--json"], &d);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["same"], true, "{out}");
        assert_eq!(v["replay"], v["full_run"], "{out}");
        assert!(v["replay"]["accesses"].as_u64().unwrap() > 1000, "{out}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("s40-debug-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("r.fs"), ": main in b! @b").unwrap();
    std::fs::write(d.join("t.fs"), ": main 0x1FF b! @b").unwrap();
    std::fs::write(
        d.join("dl.json"),
        r#"{ "version": 1, "cores": [
  { "core": 5, "role": "left", "program": "r.fs", "ports": { "in": "east" } },
  { "core": 6, "role": "right", "program": "r.fs", "ports": { "in": "west" } } ], "devices": [] }"#,
    )
    .unwrap();
    std::fs::write(d.join("trap.json"), r#"{ "version": 1, "cores": [ { "core": 5, "role": "bad", "program": "t.fs" } ], "devices": [] }"#).unwrap();
    d
}

/// `where` in a deadlock names the wait-for cycle; the dump of a trapped
/// core shows it at its trap. Both as golden text.
#[test]
fn a_deadlock_and_a_trap_as_the_debugger_and_the_dump_show_them() {
    let d = scratch("stops");
    std::fs::write(d.join("s.txt"), "continue\nwhere\nshow left\n").unwrap();
    let (code, out, err) = s40(&["debug", "dl.json", "--commands", "s.txt"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wait-for cycle: 5 `left` -> 6 `right` -> 5 `left`"), "{out}");
    golden("debug-deadlock.txt", &out);
    let (code, _, err) = s40(&["run", "trap.json", "--dump-on-stop", "dump"], &d);
    assert_eq!(code, 5, "{err}");
    let text = std::fs::read_to_string(d.join("dump.txt")).unwrap();
    assert!(text.contains("core 5 `bad` at step 2: trapped: access to undefined I/O address 0x1FF"), "{text}");
    golden("dump-trap.txt", &text);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("dump.json")).unwrap()).unwrap();
    assert_eq!(json["cores"][5]["status"], "T");
    assert_eq!(json["cores"][5]["b"], 0x1FF);
    // A deadlock's dump keeps when each stuck core arrived.
    let (code, _, _) = s40(&["run", "dl.json", "--dump-on-stop", "dl.dump.txt"], &d);
    assert_eq!(code, 3);
    let dl: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("dl.dump.json")).unwrap()).unwrap();
    assert_eq!(dl["cycles"], serde_json::json!([["5", "6", "5"]]));
    // A run that ends well writes no dump.
    let (code, _, err) = s40(&["run", &root().join("scenarios/demo/run.json").display().to_string(), "--dump-on-stop", "none"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(!d.join("none.json").exists() && !d.join("none.txt").exists());
    let _ = std::fs::remove_dir_all(&d);
}

/// Every bad command is one error line and the session goes on; the
/// session then exits 2 and says how many failed.
#[test]
fn bad_commands_are_one_line_each_and_the_session_goes_on() {
    let script = [
        ("break pe3 pe.fs:54", "pe.fs:54 has no code on core 19 `pe3`"),
        ("break pe3 pe.fs:999", "pe.fs:999 has no code on core 19 `pe3`"),
        ("break pe3 other.fs:34", "runs ../../programs/stereo/pe.fs, not other.fs"),
        ("break nope pe.fs:34", "unknown core `nope`: not a role or a core number"),
        ("break link pe3 pe9", "are not neighbours"),
        ("break link nosuch", "unknown link `nosuch`"),
        ("break pe3 pe.fs:34 if q == 1", "`q` is not a register"),
        ("break pe3 pe.fs:34 if t == 0x40000", "is not an 18-bit number"),
        ("watch pe3 @64", "`@64` is not a RAM word"),
        ("break time soon", "`soon` is not a time"),
        ("frobnicate pe3", "unknown command `frobnicate`"),
        ("delete 7", "no breakpoint 7"),
        ("step", "name a core"),
        ("show nope", "unknown core `nope`"),
    ];
    let mut text: String = script.iter().map(|(c, _)| format!("{c}\n")).collect();
    text.push_str("advance step 100\nwhere\n");
    let d = scratch("bad");
    std::fs::write(d.join("bad.txt"), &text).unwrap();
    let file = root().join("scenarios/stereo/sad-synthetic-wta.json").display().to_string();
    let (code, out, err) = s40(&["debug", &file, "--commands", "bad.txt"], &d);
    assert_eq!(code, 2, "{out}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(&format!("{} debugger command(s) failed", script.len())), "{err}");
    let errors: Vec<&str> = out.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(errors.len(), script.len(), "{out}");
    for ((cmd, want), got) in script.iter().zip(&errors) {
        assert!(got.contains(want), "`{cmd}`: `{want}` not in `{got}`");
    }
    // The session went on after them.
    assert!(out.contains("stopped at step 100: the time asked for"), "{out}");
    assert!(out.contains("at step 100:"), "{out}");
    // As JSON, one object a command, each saying whether it worked.
    let (_, out, _) = s40(&["debug", &file, "--commands", "bad.txt", "--json"], &d);
    let answers: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(answers.len(), script.len() + 2);
    assert_eq!(answers.iter().filter(|a| a["ok"] == false).count(), script.len());
    assert_eq!(answers[script.len()]["answer"]["step"], 100);
    let _ = std::fs::remove_dir_all(&d);
}

/// A file that is not a recording, one cut short, one of another version,
/// a role it lacks: one line each, exit 2.
#[test]
fn bad_recordings_are_refused_in_one_line() {
    let d = scratch("rec");
    let (code, _, err) = s40(&["run", &root().join("scenarios/demo/run.json").display().to_string(), "--record", "demo.rec"], &d);
    assert_eq!(code, 0, "{err}");
    let good = std::fs::read(d.join("demo.rec")).unwrap();
    std::fs::write(d.join("cut.rec"), &good[..good.len() / 2]).unwrap();
    std::fs::write(d.join("text.rec"), "{ \"version\": 1 }").unwrap();
    let mut bytes = vec![];
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&good[..]), &mut bytes).unwrap();
    let newer: Vec<u8> = String::from_utf8_lossy(&bytes).replacen("\"version\":1", "\"version\":99", 1).into_bytes();
    let mut gz = flate2::write::GzEncoder::new(vec![], flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, &newer).unwrap();
    std::fs::write(d.join("newer.rec"), gz.finish().unwrap()).unwrap();
    for (file, role, want) in [
        ("text.rec", "square", "text.rec: not an s40 recording"),
        ("cut.rec", "square", "cut.rec: the recording is cut short or damaged"),
        ("newer.rec", "square", "a recording of version 99, which this s40 does not read"),
        ("demo.rec", "nope", "no role `nope` in the recording (roles: feed, square, accumulate, emit)"),
        ("absent.rec", "square", "absent.rec"),
    ] {
        let (code, out, err) = s40(&["replay", file, "--role", role], &d);
        assert_eq!(code, 2, "{file}: {out}{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(want), "`{want}` not in {err}");
    }
    let (code, out, err) = s40(&["replay", "demo.rec", "--role", "square"], &d);
    assert_eq!(code, 0, "{out}{err}");
    let _ = std::fs::remove_dir_all(&d);
}
