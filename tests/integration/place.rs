//! `s40 place`: from every role free, the chain-winner SAD pipeline gets a
//! placement without relays and no more steps than the hand placement (1 %
//! allowed); stereo with obstacle avoidance (36 roles) gets a legal placement
//! that runs bit-exact; pins stay put; a seed gives the same candidates.

use crate::support::{s40, tree};
use serde_json::Value;
use std::path::Path;

/// The rows of `candidates.jsonl` in `dir`, by candidate label.
fn rows(dir: &Path) -> Vec<(String, Value)> {
    let text = std::fs::read_to_string(dir.join("candidates.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            (v["candidate"].as_str().unwrap().to_string(), v)
        })
        .collect()
}

fn row<'a>(rows: &'a [(String, Value)], label: &str) -> &'a Value {
    &rows.iter().find(|(l, _)| l == label).unwrap_or_else(|| panic!("no candidate {label}")).1
}

/// A stereo scenario `scenarios/stereo/NAME` on `placement` with a synthetic scene.
fn scenario(d: &Path, name: &str, kind_and_more: &str, width: u32, height: u32) -> String {
    let text = format!(r#"{{ "version": 1, {kind_and_more}, "input": {{ "synthetic": {{ "width": {width}, "height": {height} }} }} }}"#);
    std::fs::write(d.join("scenarios/stereo").join(name), text).unwrap();
    format!("scenarios/stereo/{name}")
}

#[test]
fn the_chain_winner_pipeline_is_placed_without_relays_from_every_role_free() {
    let d = tree("place-wta");
    let s = scenario(&d, "s.json", r#""kind": "stereo", "name": "wta", "placement": "placement-wta.json", "cost": "sad""#, 96, 32);
    let t = std::time::Instant::now();
    let (code, out, err) = s40(&["place", &s, "--free", "all", "--out", "o", "--seed", "1"], &d);
    assert_eq!(code, 0, "{out}\n{err}");
    eprintln!("chain-winner search and runs: {:.1} s", t.elapsed().as_secs_f64());
    let r = rows(&d.join("o"));
    let (best, given) = (row(&r, "1"), row(&r, "given"));
    assert_eq!(best["status"], "ok", "{best}");
    assert_eq!(best["relays"], 0, "{best}");
    assert_eq!(best["bit_exact"], true);
    assert_eq!(given["relays"], 1, "the hand placement has one relay: {given}");
    let (b, g) = (best["steps"].as_f64().unwrap(), given["steps"].as_f64().unwrap());
    assert!(b <= g * 1.01, "best {b} steps, hand placement {g}");
    // The best placement file runs as the scenario's placement, bit-exact, with no relay.
    let (code, out, err) = s40(&["run", &s, "--placement", "o/best.json"], &d);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("bit-exact") && out.contains("33 cores programmed"), "{out}");
    // Every role the hand placement has is in it, each on its own core.
    let best: Value = serde_json::from_str(&std::fs::read_to_string(d.join("o/best.json")).unwrap()).unwrap();
    let cores: std::collections::BTreeSet<u64> = best["roles"].as_object().unwrap().values().map(|r| r["core"].as_u64().unwrap()).collect();
    assert_eq!(cores.len(), 33);
}

#[test]
fn stereo_with_obstacle_avoidance_gets_a_legal_placement_that_runs_bit_exact() {
    let d = tree("place-oa");
    let s = "scenarios/stereo/oa-stripes-synthetic.json";
    let t = std::time::Instant::now();
    let (code, out, err) = s40(&["place", s, "--free", "all", "--out", "o", "--candidates", "1"], &d);
    assert_eq!(code, 0, "{out}\n{err}");
    eprintln!("stereo + OA search and runs: {:.1} s", t.elapsed().as_secs_f64());
    let r = rows(&d.join("o"));
    let best = row(&r, "1");
    assert_eq!(best["status"], "ok", "{best}");
    assert_eq!(best["bit_exact"], true, "{best}");
    assert_eq!(best["oa_winner_stripe"], row(&r, "given")["oa_winner_stripe"]);
    assert!(out.contains("36 roles, 36 free"), "{out}");
}

#[test]
fn pins_stay_put_and_a_seed_gives_the_same_candidates() {
    let d = tree("place-demo");
    let p = "scenarios/demo/placement.json";
    let args = |out: &'static str, seed: &'static str| ["place", p, "--free", "square,sum", "--out", out, "--seed", seed, "--moves", "20000", "--restarts", "4"];
    let (code, out, err) = s40(&args("a", "5"), &d);
    assert_eq!(code, 0, "{out}\n{err}");
    let (code, _, _) = s40(&args("b", "5"), &d);
    assert_eq!(code, 0);
    // The same table but for wall seconds (the last column).
    let table = |dir: &str| -> Vec<String> {
        std::fs::read_to_string(d.join(dir).join("candidates.csv")).unwrap().lines().map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string()).collect()
    };
    assert_eq!(table("a"), table("b"));
    let given: Value = serde_json::from_str(&std::fs::read_to_string(d.join(p)).unwrap()).unwrap();
    let best: Value = serde_json::from_str(&std::fs::read_to_string(d.join("a/best.json")).unwrap()).unwrap();
    for role in ["feed", "emit"] {
        assert_eq!(best["roles"][role]["core"], given["roles"][role]["core"], "pinned role {role} moved");
    }
    // The best placement runs as it is, from its new folder.
    let (code, out, err) = s40(&["run", "a/best.json"], &d);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("finished"), "{out}");
}

/// A given placement that cannot be built is a row of its own, refused with
/// the reason, and the summary says so; the search goes on from every role free.
#[test]
fn a_refused_given_placement_keeps_its_row_and_says_why() {
    let d = tree("place-refused");
    let text = std::fs::read_to_string(d.join("scenarios/demo/placement.json")).unwrap().replacen("\"core\": 0", "\"core\": 15", 1);
    std::fs::write(d.join("scenarios/demo/inner.json"), text).unwrap();
    let (code, out, err) = s40(&["place", "scenarios/demo/inner.json", "--free", "all", "--out", "o", "--moves", "20000", "--restarts", "4"], &d);
    assert_eq!(code, 0, "{out}\n{err}");
    let r = rows(&d.join("o"));
    let given = row(&r, "given");
    assert_eq!(given["status"], "error", "{given}");
    let why = given["error"].as_str().unwrap();
    assert!(why.contains("15"), "the refusal names the core: {why}");
    assert!(out.contains(&format!("the given placement: refused: {why}")), "{out}");
    assert_eq!(row(&r, "1")["status"], "ok");
}
