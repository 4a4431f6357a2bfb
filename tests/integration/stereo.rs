//! Stereo on the chip: small frames bit-exact against the reference, SAD and
//! SSD; the streaming PE on extreme frames; the full Tsukuba frame when
//! `../shared/data` is present.

use crate::support::Mem;
use s40_scenarios::reference::Cost;
use s40_scenarios::stereo;
use std::path::Path;

fn files() -> Mem {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut m = std::collections::HashMap::new();
    for p in ["ring", "camin", "pe", "min", "dout", "white", "obavoid", "minstripe"] {
        m.insert(format!("../../programs/stereo/{p}.fs"), std::fs::read_to_string(format!("{root}/programs/stereo/{p}.fs")).unwrap());
    }
    m.insert("../../programs/relay.fs".into(), std::fs::read_to_string(format!("{root}/programs/relay.fs")).unwrap());
    for p in ["placement.json", "placement-wta.json", "placement-oa.json"] {
        m.insert(p.into(), std::fs::read_to_string(format!("{root}/scenarios/stereo/{p}")).unwrap());
    }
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


fn shared_data() -> Option<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/stereo");
    if dir.join("tsukuba_l.pgm").exists() {
        Some(dir)
    } else {
        // Straight to the stream, past the test harness's capture, so the skip shows.
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "SKIPPED: ../shared/data/stereo is not present; the Tsukuba checks need it");
        None
    }
}

fn scenario_file(name: &str, data: Option<&Path>) -> stereo::StereoScenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo");
    let text = std::fs::read_to_string(root.join(name)).unwrap();
    stereo::load(name, &text, &root, data, &files()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn tsukuba_sad_full_frame_matches_reference_and_shared_map() {
    let Some(data) = shared_data() else { return };
    let s = scenario_file("sad-tsukuba.json", Some(&data));
    let r = s.run_plain().unwrap();
    assert!(r.stop.is_none());
    assert_eq!((r.outputs, r.mismatches), (384 * 288, 0), "bit-exact against the Rust reference");
    assert_eq!(stereo::interior_vs_reference(&s, &r.depth), Some((0, 348 * 252)), "interior equals tools/ref_sad.py's map");
    let ((bad, n), masked) = stereo::accuracy(&s, &r.depth).unwrap();
    // The shared README's reference rates for SAD 3x3: 23.24% and 21.52%.
    assert_eq!((format!("{:.2}", bad as f64 * 100.0 / n as f64), n), ("23.24".to_string(), 87_696));
    let (mb, mn) = masked.unwrap();
    assert_eq!((format!("{:.2}", mb as f64 * 100.0 / mn as f64), mn), ("21.52".to_string(), 85_438));
}

/// A reference map read at the wrong scale says the scale it seems to have.
#[test]
fn a_reference_at_the_wrong_scale_says_the_scale_it_seems_to_have() {
    let Some(data) = shared_data() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo");
    let text = std::fs::read_to_string(root.join("sad-tsukuba.json")).unwrap();
    let wrong = text.replace(r#""reference": "tsukuba_ref_sad3_d16.pgm""#, r#""reference": "tsukuba_ref_sad3_d16.pgm", "reference-scale": 1"#);
    assert_ne!(wrong, text);
    let s = stereo::load("w.json", &wrong, &root, Some(&data), &files()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(stereo::seeming_reference_scale(&s), Some(16));
    assert_eq!(stereo::seeming_reference_scale(&scenario_file("sad-tsukuba.json", Some(&data))), None);
}

#[test]
fn bad_stereo_inputs_are_refused() {
    let dir = std::env::temp_dir().join(format!("s40-stereo-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = s40_scenarios::Gray::new(40, 10);
    let b = s40_scenarios::Gray::new(41, 10);
    std::fs::write(dir.join("a.pgm"), a.pgm()).unwrap();
    std::fs::write(dir.join("b.pgm"), b.pgm()).unwrap();
    std::fs::write(dir.join("junk.pgm"), b"not an image").unwrap();
    std::fs::write(dir.join("narrow.pgm"), s40_scenarios::Gray::new(12, 10).pgm()).unwrap();
    std::fs::write(dir.join("wide.pgm"), s40_scenarios::Gray::new(400, 4).pgm()).unwrap();
    let load = |l: &str, r: &str| {
        let text = format!(
            r#"{{ "version": 1, "kind": "stereo", "name": "t", "placement": "placement.json", "cost": "sad",
                 "input": {{ "files": {{ "dir": ".", "left": "{l}", "right": "{r}" }} }} }}"#
        );
        stereo::load("bad.json", &text, &dir, None, &files()).map(|_| ()).unwrap_err().to_string()
    };
    assert_eq!(load("a.pgm", "b.pgm"), "bad.json: `input`: left is 40x10 but right is 41x10: the views must be the same size");
    assert!(load("a.pgm", "junk.pgm").contains("junk.pgm: not a PGM or PNG image"), "{}", load("a.pgm", "junk.pgm"));
    assert!(load("a.pgm", "missing.pgm").contains("missing.pgm: cannot read"));
    assert_eq!(load("narrow.pgm", "narrow.pgm"), "bad.json: `input`: 12x10 is too small: the 3x3 window and 16 disparities need at least 18x3");
    assert_eq!(
        load("wide.pgm", "wide.pgm"),
        "placement.json: `roles.lin.ports.head`: an image 400 pixels wide does not fit the row ring of 7 segments: it holds 7 to 385 pixels; a wider frame splits into column bands over a board (`\"board\"` and `\"split\": \"bands\"`, the scenario's error then says how many chips)"
    );
}

/// Step counts and checksums of small frames and of the default scenario
/// (`scenarios/stereo/sad-synthetic.json`, what `s40 run` runs), recorded
/// from real runs into `tests/golden/stereo.json`; `S40_BLESS=1` records them
/// again.
#[test]
fn stereo_goldens() {
    let mut got = serde_json::Map::new();
    let runs = [
        ("SAD-64x48".to_string(), synthetic(Cost::Sad, 64, 48)),
        ("SSD-64x48".to_string(), synthetic(Cost::Ssd, 64, 48)),
        ("default".to_string(), scenario_file("sad-synthetic.json", None)),
    ];
    for (name, s) in runs {
        let r = s.run_plain().unwrap();
        assert_eq!(r.mismatches, 0, "{name}");
        let sum: u64 = r.depth.pixels.iter().enumerate().map(|(i, &d)| (i as u64 + 1) * d as u64).sum();
        got.insert(
            name,
            serde_json::json!({ "steps": r.report.steps, "fingerprint": r.report.fingerprint, "depth-checksum": sum, "ops": r.report.ops }),
        );
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/stereo.json");
    let got = serde_json::Value::Object(got);
    if std::env::var_os("S40_BLESS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
    }
    let want: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(got, want, "stereo goldens changed; rerun with S40_BLESS=1 if intended");
}


fn oa(scene: &str, tiles: bool) -> (stereo::StereoScenario, stereo::StereoResult) {
    let text = format!(
        r#"{{ "version": 1, "kind": "oa", "name": "{scene}", "placement": "placement-oa.json", "cost": "sad",
             "input": {{ "synthetic": {{ "width": 384, "height": 48, "scene": "{scene}" }} }}, "oa": {{ "tiles": {tiles} }} }}"#
    );
    let s = stereo::load("oa.json", &text, Path::new("."), None, &files()).unwrap_or_else(|e| panic!("{e}"));
    let r = s.run_plain().unwrap();
    assert!(r.stop.is_none(), "{scene}");
    assert_eq!(r.mismatches, 0, "{scene} tiles={tiles}: chip values equal the reference");
    assert_eq!(r.outputs, if tiles { 49 } else { 1 });
    (s, r)
}

/// Columns of a 0-based stripe, as Ob Avoid counts them.
fn stripe_cols(k: usize) -> std::ops::Range<usize> {
    31 * k..if k == 11 { 384 } else { 31 * k + 47 }
}

#[test]
fn obstacle_scenes_steer_clear_in_both_modes() {
    // Obstacle columns of each scene (see synthetic::named_scene), width 384.
    let blocked: [(&str, std::ops::Range<usize>); 5] =
        [("left", 0..134), ("right", 249..384), ("centre", 134..249), ("near", 19..115), ("clear", 0..0)];
    for tiles in [false, true] {
        for (scene, cols) in blocked.iter().cloned() {
            let (s, r) = oa(scene, tiles);
            let st = stereo::steering(&s, r.oa_values.as_ref().unwrap()).unwrap();
            let lane = stripe_cols(st.stripe);
            assert!(lane.end <= cols.start || lane.start >= cols.end, "{scene}: stripe {} runs into the obstacle", st.stripe + 1);
            if scene == "clear" {
                assert_eq!(st.stripe + 1, 6, "a clear path: ties go to stripe 6, straight ahead");
                assert!(st.heading.abs() < 0.05);
            }
        }
    }
}

#[test]
fn the_bridge_blocks_stripes_but_not_tiles() {
    // The bridge spans columns 96.. across the top quarter only.
    let (s, r) = oa("bridge", false);
    let st = stereo::steering(&s, r.oa_values.as_ref().unwrap()).unwrap();
    assert!(stripe_cols(st.stripe).end <= 96, "stripes: the bridge looks like a wall; turn to the open left");
    assert!(st.heading < -0.3, "{}", st.heading);
    let (s, r) = oa("bridge", true);
    let st = stereo::steering(&s, r.oa_values.as_ref().unwrap()).unwrap();
    let (lower, heading) = st.lower.unwrap();
    assert_eq!(lower + 1, 6, "tiles: the host ignores the top band and goes straight under the bridge");
    assert!(heading.abs() < 0.05);
    assert_eq!(st.stripe, stereo::steering(&s, r.oa_values.as_ref().unwrap()).unwrap().stripe);
}

#[test]
fn tsukuba_obstacle_values_match_the_reference() {
    let Some(data) = shared_data() else { return };
    for name in ["oa-stripes-tsukuba.json", "oa-tiles-tsukuba.json"] {
        let s = scenario_file(name, Some(&data));
        let r = s.run_plain().unwrap();
        assert_eq!(r.mismatches, 0, "{name}");
        let st = stereo::steering(&s, r.oa_values.as_ref().unwrap()).unwrap();
        // Recorded from a real run; the paper also finds stripe 1 on Tsukuba.
        assert_eq!(st.stripe + 1, 1, "{name}");
    }
}

/// A PNG and the PGM of the same image give the same pixels (Pillow's luma),
/// so a scenario reading either gives the same run.
#[test]
fn png_and_pgm_of_one_image_are_the_same_pixels() {
    let Some(data) = shared_data() else { return };
    for name in ["tsukuba_l", "tsukuba_r", "adirondack_l", "adirondack_r"] {
        let pgm = s40_scenarios::Gray::read(&data.join(format!("{name}.pgm"))).unwrap();
        let png = s40_scenarios::Gray::read(&data.join(format!("{name}.png"))).unwrap();
        let differ = pgm.pixels.iter().zip(&png.pixels).filter(|(a, b)| a != b).count();
        assert_eq!((png.width, png.height, differ), (pgm.width, pgm.height, 0), "{name}");
    }
}

/// Ring segments joined through relays: the ring lengths follow the ring
/// however its links are routed, and the depth map stays bit-exact.
#[test]
fn a_routed_ring_link_keeps_the_depth_map_exact() {
    let mut files = files();
    let text = files.0["placement-wta.json"].clone();
    let mut p = s40_mapping::Placement::parse("placement-wta.json", &text).unwrap();
    let edits = [
        ("roles.lring3.core", serde_json::json!(4)),
        ("roles.lring2.ports.out", serde_json::json!({ "to": "lring3" })),
        ("roles.lring3.ports.in", serde_json::json!({ "from": "lring2" })),
        ("roles.lring3.ports.out", serde_json::json!({ "to": "lring4" })),
        ("roles.lring4.ports.in", serde_json::json!({ "from": "lring3" })),
    ];
    for (key, value) in edits {
        p.set_key("placement-wta.json", key, value).unwrap();
    }
    files.0.insert("placement-routed.json".into(), serde_json::to_string(&p).unwrap());
    let text = r#"{ "version": 1, "kind": "stereo", "name": "t", "placement": "placement-routed.json", "cost": "sad",
                   "input": { "synthetic": { "width": 48, "height": 12 } } }"#;
    let s = stereo::load("t.json", text, Path::new("."), None, &files).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.run.relays.len(), 1 + 2, "the placement's own relay and the two new ones");
    let r = s.run_plain().unwrap();
    assert!(r.stop.is_none(), "{:?}", r.stop);
    assert_eq!((r.outputs, r.mismatches), (48 * 12, 0));
}

/// A key-path override is checked against the schema like the file itself.
#[test]
fn a_key_path_override_is_schema_checked() {
    let text = files().0["placement-wta.json"].clone();
    let mut p = s40_mapping::Placement::parse("placement-wta.json", &text).unwrap();
    let e = p.set_key("placement-wta.json", "roles.pe3.core", serde_json::json!("three")).unwrap_err().to_string();
    assert!(e.contains("`roles.pe3.core`: invalid type: string \"three\""), "{e}");
    let e = p.set_key("placement-wta.json", "roles.pe3.colour", serde_json::json!(1)).unwrap_err().to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
}

/// The bad-pixel rate over the decidable pixels does not depend on how a
/// board splits the frame; the all-pixel rate does (a band's border columns
/// fall elsewhere).
#[test]
fn the_decidable_bad_pixel_rate_is_the_same_on_one_chip_and_in_bands() {
    let d = crate::support::tree("decidable");
    let base = std::fs::read_to_string(d.join("scenarios/stereo/sad-synthetic-wta.json")).unwrap();
    let bands = base.replacen("\"cost\"", "\"board\": \"board-2.json\", \"split\": \"bands\", \"cost\"", 1);
    std::fs::write(d.join("scenarios/stereo/bands.json"), bands).unwrap();
    let rates = |f: &str| {
        let (code, out, err) = crate::support::s40(&["run", f, "--json"], &d);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        (v["results"]["bad_pct"].as_f64().unwrap(), v["results"]["bad_decidable_pct"].as_f64().unwrap())
    };
    let (one_all, one_decided) = rates("scenarios/stereo/sad-synthetic-wta.json");
    let (bands_all, bands_decided) = rates("scenarios/stereo/bands.json");
    assert_eq!(one_decided, bands_decided);
    assert_ne!(one_all, bands_all, "the all-pixel rate counts the border columns, which the bands place elsewhere");
    assert!(one_decided < one_all);
    let _ = std::fs::remove_dir_all(&d);
}

/// The streaming PEs (`pe-stream.fs` fed by `feed.fs`, both costs, and
/// `pe-sad.fs` and `pe-ssd.fs`, with the camera cores' shifts written out) on
/// frames made to break them, bit-exact and hazard-free
/// (`--hazards trap`; exit 6 would be a wrong depth word, 5 a trap): every
/// window at the largest SAD and SSD there is (2,295 and 9 x 32,512, a cost
/// the key must hold in 18 bits), columns alternating black and white against
/// their shift, noise, and frames of odd sizes down to the smallest the window
/// and 16 disparities take.
#[test]
fn the_streaming_pe_is_bit_exact_on_extreme_frames() {
    let d = crate::support::tree("stream-extremes");
    let image = |(width, height): (usize, usize), f: &dyn Fn(usize, usize) -> u8| s40_scenarios::Gray {
        width,
        height,
        pixels: (0..height).flat_map(|y| (0..width).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect(),
    };
    let noise = |k: usize| move |x: usize, y: usize| ((x * 7919 + y * 104_729 + k * 31) * 2_654_435_761 % 256) as u8;
    let frames = [
        ("white-black", image((64, 12), &|_, _| 255), image((64, 12), &|_, _| 0)),
        ("black-white", image((64, 12), &|_, _| 0), image((64, 12), &|_, _| 255)),
        ("stripes", image((64, 12), &|x, _| if x % 2 == 0 { 255 } else { 0 }), image((64, 12), &|x, _| if x % 2 == 1 { 255 } else { 0 })),
        ("noise", image((97, 13), &noise(1)), image((97, 13), &noise(2))),
        ("smallest", image((18, 3), &noise(3)), image((18, 3), &noise(4))),
    ];
    for (name, left, right) in frames {
        std::fs::write(d.join(format!("scenarios/stereo/{name}_l.pgm")), left.pgm()).unwrap();
        std::fs::write(d.join(format!("scenarios/stereo/{name}_r.pgm")), right.pgm()).unwrap();
        for (cost, placement) in [("sad", "stream"), ("ssd", "stream"), ("sad", "sad"), ("ssd", "ssd")] {
            let file = format!("scenarios/stereo/{name}-{cost}-{placement}.json");
            let text = format!(
                r#"{{ "version": 1, "kind": "stereo", "name": "{name}", "placement": "placement-wta-{placement}.json", "cost": "{cost}",
                     "input": {{ "files": {{ "dir": ".", "left": "{name}_l.pgm", "right": "{name}_r.pgm" }} }} }}"#
            );
            std::fs::write(d.join(&file), text).unwrap();
            let (code, out, err) = crate::support::s40(&["run", &file, "--hazards", "trap"], &d);
            assert_eq!(code, 0, "{name} {cost} {placement}: {out}{err}");
            assert!(out.contains("equal the reference (bit-exact)"), "{name} {cost} {placement}: {out}");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

