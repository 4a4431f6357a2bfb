//! The carry timing hazard at run time (`--hazards`, the profile's
//! `hazards`): a `+` in slot 0 right after the previous word's `dup`, which
//! the assembler warns of too, counted by default, a trap naming core, role
//! and `file:line:col` on request, silent when off. The rules themselves are
//! tested opcode by opcode in `sim/core/src/core/tests.rs`.

use crate::support::s40;
use std::path::{Path, PathBuf};

/// The program: two words, `@b dup dup dup` and `+ ! jump`: the `+` opens
/// the second word, right after the `dup` that ends the first.
const PROGRAM: &str = ": main  in b! out a!  begin  @b dup dup dup  + ! again\n";

fn tree() -> PathBuf {
    let d = std::env::temp_dir().join(format!("s40-hazards-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("p.fs"), PROGRAM).unwrap();
    let run = |profile: &str| {
        format!(
            r#"{{ "version": 1, "profile": "{profile}", "cores": [{{ "core": 0, "role": "adder", "program": "p.fs", "ports": {{ "in": "west", "out": "south" }} }}],
              "devices": [{{ "name": "src", "kind": "source", "core": 0, "side": "west", "words": [1, 2, 3] }}, {{ "name": "out", "kind": "sink", "core": 0, "side": "south" }}] }}"#
        )
    };
    std::fs::write(d.join("r.json"), run("s40c18")).unwrap();
    let profile = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("sim/engine/profiles/s40c18.json")).unwrap();
    let with = |v: &str| profile.trim_end().trim_end_matches('}').trim_end().to_string() + &format!(",\n  \"hazards\": {v}\n}}\n");
    std::fs::write(d.join("trap.json"), with("\"trap\"")).unwrap();
    std::fs::write(d.join("loud.json"), with("\"loud\"")).unwrap();
    std::fs::write(d.join("r-trap.json"), run("trap.json")).unwrap();
    std::fs::write(d.join("r-loud.json"), run("loud.json")).unwrap();
    d
}

/// The column of the `+`, 1-based.
fn col() -> usize {
    PROGRAM.find("  + ").unwrap() + 3
}

#[test]
fn a_hazard_is_counted_by_default_trapped_on_request_and_silent_when_off() {
    let d = tree();
    let at = format!("p.fs:1:{}", col());
    // The assembler sees it too: the word before runs into the `+`, at the same line and column.
    let (code, _, err) = s40(&["asm", "p.fs", "--port", "in=left", "--port", "out=down"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains(&format!("{at}: `+` at the start of a word the word before runs into, right after its `dup`")), "{err}");
    // Warn (the profiles' default): the sums are right, and counted.
    let (code, out, err) = s40(&["run", "r.json"], &d);
    assert_eq!(code, 0, "{err}");
    let line = out.lines().find(|l| l.starts_with("hazards ")).unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("3 `+`/`+*` ran right after an opcode that changed S, T or P9") && line.contains("on 1 cores") && line.contains(&format!("core 0 `adder` at {at} `")), "{line}");
    let (_, json, _) = s40(&["run", "r.json", "--json"], &d);
    let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(doc["cores"][0]["hazards"], 3);
    assert!(doc["cores"][0]["first_hazard"].as_str().unwrap().starts_with(&at), "{}", doc["cores"][0]);
    assert_eq!(doc["sinks"][0]["words"], serde_json::json!([2, 4, 6]));
    // Trap: the first `+` stops the run, exit 5, one line naming core, role and site.
    let (code, _, err) = s40(&["run", "r.json", "--hazards", "trap"], &d);
    assert_eq!(code, 5, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("core 0 (x0,y0) `adder` trapped") && err.contains("`+` in slot 0 right after `dup`") && err.contains(&format!("at {at} `")), "{err}");
    // The profile's key does the same, and a bad value is named.
    let (code, _, err) = s40(&["run", "r-trap.json"], &d);
    assert_eq!(code, 5, "{err}");
    let (code, _, err) = s40(&["run", "r-trap.json", "--hazards", "warn"], &d);
    assert_eq!(code, 0, "--hazards overrides the profile: {err}");
    let (code, _, err) = s40(&["run", "r-loud.json"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("hazards") && err.contains("`loud` is not a hazard check (off, warn, trap)"), "{err}");
    // Off: as before the check, not even counted.
    let (code, out, err) = s40(&["run", "r.json", "--hazards", "off", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["cores"][0]["hazards"], 0);
    let (_, out, _) = s40(&["run", "r.json", "--hazards", "off"], &d);
    assert!(!out.contains("hazards "), "{out}");
    // A recording of the trapped run replays to the same trap: the recording keeps the check.
    let (code, _, err) = s40(&["run", "r.json", "--hazards", "trap", "--record", "trap.rec"], &d);
    assert_eq!(code, 5, "{err}");
    let (code, out, err) = s40(&["replay", "trap.rec", "--core", "0"], &d);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("the replay trapped where the full run did"), "{out}");
    let (code, _, err) = s40(&["run", "r.json", "--hazards", "sometimes"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("give off, warn or trap"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
