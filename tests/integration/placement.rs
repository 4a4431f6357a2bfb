//! Placements: moving roles keeps the output, relays cost steps, every
//! refusal names its key, random placements never panic.

use crate::support::Mem;
use proptest::prelude::*;
use s40_engine::NoObserver;
use s40_mapping::{load_placement, LoadedRun};

fn repo_files() -> Mem {
    let root = env!("CARGO_MANIFEST_DIR");
    Mem(["relay", "demo/square", "demo/accumulate"]
        .iter()
        .map(|n| (format!("../../programs/{n}.fs"), std::fs::read_to_string(format!("{root}/programs/{n}.fs")).unwrap()))
        .collect())
}

fn scenario(name: &str) -> String {
    std::fs::read_to_string(format!("{}/scenarios/demo/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The demo pipeline with its four roles on `cores`.
fn pipeline(cores: [u16; 4]) -> String {
    format!(
        r#"{{ "version": 1, "step-limit": 10000000,
  "roles": {{
    "feed": {{ "core": {}, "program": "../../programs/relay.fs", "ports": {{ "in": "numbers", "out": {{ "to": "square" }} }} }},
    "square": {{ "core": {}, "program": "../../programs/demo/square.fs", "ports": {{ "in": {{ "from": "feed" }}, "out": {{ "to": "sum" }} }} }},
    "sum": {{ "core": {}, "program": "../../programs/demo/accumulate.fs", "ports": {{ "in": {{ "from": "square" }}, "out": {{ "to": "emit" }} }} }},
    "emit": {{ "core": {}, "program": "../../programs/relay.fs", "ports": {{ "in": {{ "from": "sum" }}, "out": "sums" }} }} }},
  "devices": {{ "numbers": {{ "kind": "source", "role": "feed", "words": [3, 1, 4, 1, 5, 9, 2, 6] }},
               "sums": {{ "kind": "sink", "role": "emit" }} }} }}"#,
        cores[0], cores[1], cores[2], cores[3]
    )
}

fn outputs(run: LoadedRun) -> (Vec<u32>, u64) {
    let mut sim = run.builder.build().unwrap();
    let f = sim.run(&mut NoObserver).unwrap_or_else(|e| panic!("{e}"));
    (f.sinks[0].words.iter().map(|(_, w)| w.get()).collect(), sim.report().steps)
}

#[test]
fn moving_roles_keeps_the_output_and_relays_cost_steps() {
    let files = repo_files();
    let near = load_placement("near.json", &scenario("placement.json"), &files).unwrap();
    assert!(near.relays.is_empty());
    let far = load_placement("far.json", &scenario("placement-relays.json"), &files).unwrap();
    assert_eq!(far.relays.len(), 8);
    let relay_cores: Vec<u16> = far.relays.iter().map(|r| r.core.0).collect();
    let (a, steps_near) = outputs(near);
    let mut sim = far.builder.build().unwrap();
    let f = sim.run(&mut NoObserver).unwrap();
    let b: Vec<u32> = f.sinks[0].words.iter().map(|(_, w)| w.get()).collect();
    assert_eq!(a, b, "same words wherever the roles sit");
    let r = sim.report();
    let forwarded: u64 = relay_cores.iter().map(|&c| r.cores[c as usize].words_by_port.values().map(|w| w.words_in).sum::<u64>()).sum();
    assert_eq!(forwarded, 8 * 100, "each relay forwards all 100 words");
    assert!(r.steps > steps_near, "relays add latency: {} vs {steps_near}", r.steps);
    // Same shape on the top row, where other port names carry the links: same words, same steps.
    let (c, steps_up) = outputs(load_placement("up.json", &pipeline([32, 33, 34, 35]), &files).unwrap());
    let (d, steps_row0) = outputs(load_placement("row0.json", &pipeline([0, 1, 2, 3]), &files).unwrap());
    assert_eq!(c, d);
    assert_eq!(steps_up, steps_row0);
}

/// The one-line refusal for `text`.
fn refusal(text: &str, files: &Mem) -> String {
    match load_placement("p.json", text, files) {
        Ok(run) => match run.build() {
            Ok(_) => panic!("accepted"),
            Err(e) => e.to_string(),
        },
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_refusal_names_its_key() {
    let mut files = repo_files();
    files.0.insert("big.fs".into(), (0..70).map(|i| format!("{i} ,\n")).collect());
    files.0.insert("w.fs".into(), "needs width\n: main width drop".into());
    files.0.insert("idle.fs".into(), ": main begin again".into());
    let base = pipeline([0, 1, 2, 3]);
    let cases: Vec<(String, &str)> = vec![
        (base.replace(r#""out": { "to": "square" }"#, r#""out": { "to": "pe17" }"#), "p.json: `roles.feed.ports.out`: unknown role or device `pe17`"),
        (base.replace(r#""core": 1,"#, r#""core": 0,"#), "p.json: `roles.square.core`: core 0 is already taken by role `feed`"),
        (base.replace(r#""core": 3,"#, r#""core": 45,"#), "p.json: `roles.emit.core`: core 45 is outside the 40-core grid"),
        (pipeline([9, 10, 11, 12]), "p.json: `devices.numbers`: role `feed` sits on core 9 (x1,y1), an inner core; devices attach to edge cores"),
        (base.replace(r#""role": "feed""#, r#""role": "feed", "side": "north""#), "p.json: `devices.numbers.side`: the north side of core 0 (x0,y0) faces another core, not the outside"),
        (
            base.replace(r#""role": "feed""#, r#""role": "feed", "side": "east""#),
            "p.json: `devices.numbers.side`: the east side of core 0 (x0,y0) faces another core, not the outside",
        ),
        (base.replace("../../programs/demo/square.fs", "nope.fs"), "p.json: `roles.square.program`: cannot read nope.fs: no such file"),
        (base.replace("../../programs/demo/square.fs", "big.fs"), "big.fs: needs 70 words, a core has 64"),
        (base.replace("../../programs/demo/square.fs", "w.fs"), "w.fs:1:7: needs `width`, which is not given (a constant or port of the placement)"),
        (
            base.replace(r#""role": "feed""#, r#""role": "feed", "side": "west""#).replace(r#""role": "emit""#, r#""role": "feed", "side": "west""#),
            "p.json: `roles.emit.ports.out`: device `sums` is attached to role `feed`, not `emit`",
        ),
        (
            base.replace(r#""core": 1,"#, r#""core": 8,"#).replace(r#""out": { "to": "square" }"#, r#""out": "square""#).replace(r#""in": { "from": "feed" }"#, r#""in": "feed""#).replace(r#""core": 8,"#, r#""core": 9,"#),
            "p.json: `roles.feed.ports.out`: `feed` (core 0) and `square` (core 9) are not neighbours; write {\"to\": \"square\"} or {\"from\": \"feed\"} so relays can carry the link",
        ),
        (
            r#"{ "version": 1, "roles": {
                "a": { "core": 17, "program": "idle.fs", "ports": { "out": { "to": "b" } } },
                "b": { "core": 0, "program": "idle.fs", "ports": { "in": "a" } },
                "wall1": { "core": 1, "program": "idle.fs" }, "wall2": { "core": 8, "program": "idle.fs" } } }"#
                .into(),
            "p.json: `roles.a.ports.out`: no free path from core 17 to core 0: every route crosses a taken core",
        ),
        (r#"{ "version": 1, "roles": { "a": { "core": 0, "program": "x.fs", "colour": 3 } } }"#.into(), "p.json: `roles.a.colour`: unknown field `colour`"),
    ];
    for (text, expect) in cases {
        let got = refusal(&text, &files);
        assert!(got.contains(expect), "expected `{expect}`\n     got `{got}`");
        assert_eq!(got.lines().count(), 1, "{got}");
    }
}

/// Refusals of where the roles sit (no route, not neighbours, a device on
/// an inner core) are a kind of their own, which the placement search tells
/// from refusals of the file (an unknown role, a core off the grid).
#[test]
fn placement_refusals_are_their_own_kind() {
    let files = repo_files();
    let base = pipeline([0, 1, 2, 3]);
    let not_neighbours = base
        .replace(r#""core": 1,"#, r#""core": 9,"#)
        .replace(r#""out": { "to": "square" }"#, r#""out": "square""#)
        .replace(r#""in": { "from": "feed" }"#, r#""in": "feed""#);
    for (text, placement) in [
        (pipeline([9, 10, 11, 12]), true),
        (not_neighbours, true),
        (base.replace(r#""core": 3,"#, r#""core": 45,"#), false),
        (base.replace(r#""out": { "to": "square" }"#, r#""out": { "to": "pe17" }"#), false),
    ] {
        let err = load_placement("p.json", &text, &files).and_then(|run| run.build().map(|_| ())).expect_err("refused");
        assert_eq!(matches!(err, s40_mapping::MapError::Placement(_)), placement, "{err}");
    }
}

#[test]
fn two_devices_on_one_port() {
    let files = repo_files();
    let text = pipeline([0, 1, 2, 3])
        .replace(r#""role": "feed""#, r#""role": "feed", "side": "west""#)
        .replace(r#""emit": { "core": 3, "program": "../../programs/relay.fs", "ports": { "in": { "from": "sum" }, "out": "sums" } }"#, r#""emit": { "core": 3, "program": "../../programs/relay.fs", "ports": { "in": { "from": "sum" }, "out": "sums", "aux": "more" } }"#)
        .replace(r#""sums": { "kind": "sink", "role": "emit" }"#, r#""sums": { "kind": "sink", "role": "emit", "side": "south" }, "more": { "kind": "sink", "role": "emit", "side": "south" }"#);
    assert_eq!(
        refusal(&text, &files),
        "p.json: `devices.sums`: the south port of core 3 (x3,y0) carries both device `more` and device `sums`"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    #[test]
    fn random_placements_route_or_refuse(cores in proptest::sample::subsequence((0u16..40).collect::<Vec<_>>(), 4).prop_shuffle()) {
        let files = repo_files();
        let text = pipeline([cores[0], cores[1], cores[2], cores[3]]);
        match load_placement("r.json", &text, &files).map(|r| r.builder.build()) {
            Ok(Ok(mut sim)) => {
                let f = sim.run(&mut NoObserver).map_err(|e| TestCaseError::fail(e.to_string()))?;
                let got: Vec<u32> = f.sinks[0].words.iter().map(|(_, w)| w.get()).collect();
                prop_assert_eq!(got, vec![9, 10, 26, 27, 52, 133, 137, 173]);
            }
            Ok(Err(e)) => prop_assert!(!e.to_string().is_empty()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}
