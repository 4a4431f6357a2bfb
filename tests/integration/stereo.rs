//! Stereo on the chip: small frames bit-exact against the reference, SAD and
//! SSD; the full Tsukuba frame when `../shared/data` is present.

use crate::support::Mem;
use s40_scenarios::reference::Cost;
use s40_scenarios::stereo;
use std::path::Path;

fn files() -> Mem {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut m = std::collections::HashMap::new();
    for p in ["ring", "camin", "pe", "min", "dout"] {
        m.insert(format!("../../programs/stereo/{p}.fs"), std::fs::read_to_string(format!("{root}/programs/stereo/{p}.fs")).unwrap());
    }
    m.insert("placement.json".into(), std::fs::read_to_string(format!("{root}/scenarios/stereo/placement.json")).unwrap());
    Mem(m)
}

fn synthetic(cost: Cost, w: usize, h: usize) -> stereo::StereoScenario {
    let text = format!(
        r#"{{ "version": 1, "kind": "stereo", "name": "t", "placement": "placement.json", "cost": "{}",
             "input": {{ "synthetic": {{ "width": {w}, "height": {h} }} }} }}"#,
        if cost == Cost::Sad { "sad" } else { "ssd" }
    );
    stereo::load("t.json", &text, Path::new("."), None, &files()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn small_frames_are_bit_exact() {
    for (cost, w, h) in [(Cost::Sad, 64, 48), (Cost::Ssd, 64, 48), (Cost::Sad, 37, 11), (Cost::Ssd, 37, 11)] {
        let s = synthetic(cost, w, h);
        let r = s.run_plain().unwrap();
        assert!(r.stop.is_none(), "{cost:?} {w}x{h}: {:?}", r.stop);
        assert_eq!(r.outputs, w * h, "{cost:?} {w}x{h}");
        assert_eq!(r.mismatches, 0, "{cost:?} {w}x{h}");
    }
}

