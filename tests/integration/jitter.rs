//! Timing jitter: the programs compute the same bytes however long each
//! opcode takes. Every scenario runs with its opcode costs perturbed by up to
//! ±20 % (each class of each core drawn on its own, and the transfer cost
//! with them) under several fixed seeds: the steps change, the output words
//! (sink streams, depth maps, obstacle-avoidance values) do not.
//!
//! The stereo scenarios run on smaller synthetic scenes of the same kinds
//! (the programs and placements are the scenario's own; Tsukuba adds no
//! timing case of its own, and a full frame per seed would be slow).
//!
//! What may differ: a program whose output depends on time. On this chip
//! that is a multiport read or write with more than one live partner (the
//! first to arrive is served) and a loop that polls `io` status. None of the
//! shipped programs does either; [`a_multiport_race_depends_on_timing`]
//! shows that such a program's output does move with the jitter.

use crate::support::Mem;
use s40_engine::{ChipBuilder, CostTable, Femtojoules, NoObserver, Picos};
use s40_isa::Class;
use s40_mapping::{load_any, Folder};
use s40_scenarios::stereo;
use std::path::Path;

/// A small seeded generator (xorshift64*): the same seed, the same draws.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// `ps` scaled by a factor in [0.8, 1.2], at least 1 ps.
    fn jitter(&mut self, ps: u64) -> u64 {
        let f = 0.8 + 0.4 * (self.next() >> 11) as f64 / (1u64 << 53) as f64;
        ((ps as f64 * f).round() as u64).max(1)
    }
}

const SEEDS: [u64; 3] = [0x5EED_0001, 0x5EED_0002, 0x5EED_0003];

/// `b` with its transfer cost and every core's class costs perturbed.
fn perturbed(b: ChipBuilder, seed: u64) -> ChipBuilder {
    let mut rng = Rng(seed);
    let mut profile = b.profile().clone();
    profile.classes.memory.ps = rng.jitter(profile.classes.memory.ps);
    let grid = profile.grid;
    let classes = Class::ALL.map(|c| profile.class(c));
    let mut b = b.with_profile(profile).unwrap();
    for core in grid.ids() {
        let time = classes.map(|c| Picos(rng.jitter(c.ps)));
        let energy = classes.map(|c| Femtojoules(c.fj));
        b = b.core_costs(core, CostTable::from_classes(time, energy));
    }
    b
}

/// Steps and output words of a run file or placement, with jitter or without.
fn run_file(path: &Path, seed: Option<u64>) -> (u64, Vec<Vec<u32>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let input = s40_mapping::InputFile::parse(&path.display().to_string(), text).unwrap();
    let loaded = load_any(&input, &Folder { base: path.parent().unwrap().to_path_buf() }).unwrap();
    let b = match seed {
        Some(s) => perturbed(loaded.builder, s),
        None => loaded.builder,
    };
    let mut sim = b.build().unwrap();
    let f = sim.run(&mut NoObserver).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    (sim.report().steps, f.sinks.iter().map(|s| s.words.iter().map(|(_, w)| w.get()).collect()).collect())
}

#[test]
fn demo_outputs_do_not_depend_on_timing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/demo");
    for name in ["run.json", "placement.json", "placement-relays.json"] {
        let (steps, words) = run_file(&root.join(name), None);
        let mut moved = false;
        for seed in SEEDS {
            let (s, w) = run_file(&root.join(name), Some(seed));
            assert_eq!(w, words, "{name}, seed {seed:#x}: the sink words changed with timing");
            moved |= s != steps;
        }
        assert!(moved, "{name}: the jitter never changed the step count, so it tested nothing");
    }
}

/// Every stereo scenario, on a smaller scene of its kind: (file, width, height).
const STEREO: [(&str, usize, usize); 9] = [
    ("sad-synthetic.json", 48, 16),
    ("ssd-synthetic.json", 48, 16),
    ("sad-synthetic-wta.json", 48, 16),
    ("ssd-synthetic-wta.json", 48, 16),
    ("sad-synthetic-3fps.json", 48, 16),
    ("sad-synthetic-wta-25fps.json", 48, 16),
    ("sad-synthetic-wta-27fps.json", 48, 16),
    ("oa-stripes-synthetic.json", 384, 8),
    ("oa-tiles-synthetic.json", 384, 8),
];

#[test]
fn stereo_outputs_do_not_depend_on_timing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo");
    let files = Folder { base: root.clone() };
    for (name, w, h) in STEREO {
        let text = std::fs::read_to_string(root.join(name)).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["input"]["synthetic"]["width"] = w.into();
        v["input"]["synthetic"]["height"] = h.into();
        let mut sc = stereo::load(name, &v.to_string(), &root, None, &files).unwrap_or_else(|e| panic!("{name}: {e}"));
        let plain = sc.run_plain().unwrap();
        assert!(plain.stop.is_none() && plain.mismatches == 0, "{name}: {:?}, {} mismatches", plain.stop, plain.mismatches);
        let base = sc.run.builder.clone();
        let mut moved = false;
        for seed in SEEDS {
            sc.run.builder = perturbed(base.clone(), seed);
            let r = sc.run_plain().unwrap();
            assert!(r.stop.is_none(), "{name}, seed {seed:#x}: {:?}", r.stop);
            assert_eq!(r.depth.pixels, plain.depth.pixels, "{name}, seed {seed:#x}: the depth map changed with timing");
            assert_eq!(r.oa_values, plain.oa_values, "{name}, seed {seed:#x}: the obstacle-avoidance values changed with timing");
            assert_eq!(r.mismatches, 0, "{name}, seed {seed:#x}");
            moved |= r.report.steps != plain.report.steps;
        }
        assert!(moved, "{name}: the jitter never changed the step count");
    }
}

/// Two writers race for one multiport read: which word comes first depends
/// on when each writer arrives, so the merged stream moves with the jitter.
#[test]
fn a_multiport_race_depends_on_timing() {
    let run = r#"{ "version": 1, "step-limit": 1000000,
      "cores": [ { "core": 0, "role": "ones", "program": "w.fs", "ports": { "out": "east" }, "constants": { "v": 1, "pad": 20 } },
                 { "core": 1, "role": "merge", "program": "m.fs", "ports": { "out": "south" } },
                 { "core": 2, "role": "twos", "program": "w.fs", "ports": { "out": "west" }, "constants": { "v": 2, "pad": 33 } } ],
      "devices": [ { "name": "merged", "kind": "sink", "core": 1, "side": "south" } ] }"#;
    let writer = ": main out b! 15 for pad for dup drop next v !b next jump rdlu";
    let merge = ": main 31 for r-l- b! @b out b! !b next jump rdlu";
    let files = Mem([("w.fs", writer), ("m.fs", merge)].iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
    let words = |seed: Option<u64>| {
        let loaded = s40_mapping::load_run("race.json", run, &files).unwrap_or_else(|e| panic!("{e}"));
        let b = match seed {
            Some(s) => perturbed(loaded.builder, s),
            None => loaded.builder,
        };
        let f = b.build().unwrap().run(&mut NoObserver).unwrap_or_else(|e| panic!("{e}"));
        f.sinks[0].words.iter().map(|(_, w)| w.get()).collect::<Vec<u32>>()
    };
    let plain = words(None);
    assert_eq!(plain.len(), 32);
    assert_eq!(plain.iter().filter(|&&w| w == 1).count(), 16, "every word arrives, whatever the order");
    let differs = SEEDS.iter().chain(&[0x5EED_0004, 0x5EED_0005]).any(|&s| words(Some(s)) != plain);
    assert!(differs, "the merged order never moved with timing: {plain:?}");
}
