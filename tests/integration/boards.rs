//! Boards of several chips: SerDes words at the profile's cost on both
//! engines, routes over SerDes, and the stereo workloads on small frames
//! (stripes, bands, whole frames a chip each, the PE chain across chips)
//! bit-exact.

use crate::support::{run, Mem};
use s40_engine::{ChipProfile, Picos};
use s40_mapping::Placement;
use s40_scenarios::reference::{self, Cost};
use s40_scenarios::stereo::{self, Rect, SplitKind};
use std::path::Path;

const RELAY: &str = "needs in\nneeds out\n: main in b! out a! begin @b ! again\n";

/// Numbers from a source on chip a's corner core 39, relayed over the
/// SerDes link a:31 - b:1 to a sink on chip b's core 0.
fn serdes_line(words: usize, profile: &str) -> Mem {
    let board = format!(r#"{{ "version": 1, "profile": "{profile}", "chips": [{{ "name": "a" }}, {{ "name": "b" }}], "serdes": [["a:31", "b:1"]] }}"#);
    let numbers: Vec<String> = (1..=words).map(|n| n.to_string()).collect();
    let placement = format!(
        r#"{{ "version": 1, "board": "board.json", "relay-program": "relay.fs",
  "roles": {{
    "feed": {{ "chip": "a", "core": 39, "program": "relay.fs", "ports": {{ "in": "numbers", "out": {{ "to": "take" }} }} }},
    "take": {{ "chip": "b", "core": 0, "program": "relay.fs", "ports": {{ "in": {{ "from": "feed" }}, "out": "sums" }} }} }},
  "devices": {{
    "numbers": {{ "kind": "source", "role": "feed", "side": "north", "words": [{}] }},
    "sums": {{ "kind": "sink", "role": "take", "side": "west" }} }} }}"#,
        numbers.join(", ")
    );
    Mem([("board.json", board), ("p.json", placement), ("relay.fs", RELAY.to_string())].into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

fn load(files: &Mem) -> s40_mapping::LoadedRun {
    Placement::parse("p.json", &files.0["p.json"]).unwrap().load("p.json", files).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_serdes_word_takes_the_profiles_time_on_both_engines() {
    let profile = ChipProfile::default_profile();
    let files = serdes_line(20, "s40c18");
    let loaded = load(&files);
    let path: Vec<String> = loaded.links[0].path.iter().map(|&c| loaded.builder.board_shape().name(c)).collect();
    assert_eq!(path, ["a:39", "a:31", "b:1", "b:0"], "the route crosses chips over the SerDes link");
    assert_eq!(loaded.relays.len(), 2);
    let mut sim = loaded.build().unwrap();
    let (result, events) = run(&mut sim);
    let sink = &result.unwrap().sinks[0];
    assert_eq!(sink.words.iter().map(|(_, w)| w.get()).collect::<Vec<_>>(), (1..=20).collect::<Vec<_>>());
    // The SerDes word is the bottleneck: words reach the sink one SerDes
    // word apart, less than one relay loop later.
    let serdes = profile.serdes.transfer().0;
    for w in sink.words.windows(2) {
        let gap = (w[1].0 - w[0].0).0;
        assert!((serdes..serdes + 8 * profile.step_ps).contains(&gap), "{gap} ps between words, a SerDes word is {serdes} ps");
    }
    // Each SerDes transfer starts a wire time after the later arrival and
    // lasts a memory-class cost, like any other.
    let over: Vec<_> = events.transfers().into_iter().filter(|(_, _, f, _, _)| matches!(f, s40_engine::Endpoint::Core(c, _) if c.0 == 31)).collect();
    assert_eq!(over.len(), 20);
    assert!(over.iter().all(|(s, d, ..)| (*d - *s).0 == profile.classes.memory.ps));
    let r = sim.report();
    for c in &r.cores {
        assert_eq!(c.active_ps + c.suspended_ps + c.idle_ps, r.end_ps, "core {}: active + suspended + idle is the run", c.id);
    }
    let chips = sim.chip_reports();
    assert_eq!(chips.iter().map(|c| c.chip.clone().unwrap()).collect::<Vec<_>>(), ["a", "b"]);
    assert_eq!(chips[0].serdes_words, 20);
    assert_eq!(chips[1].serdes_words, 0);
    // The SerDes energy is the writing core's: a:31, core 31 of chip a.
    let relay = &chips[0].cores[31];
    let leak = (r.end_ps - relay.active_ps) as f64 * 1e-12 * profile.suspended_nw * 1e-9;
    let ops = relay.ops as f64 * 10_000.0 * 1e-15;
    let sd = 20.0 * profile.serdes.fj_per_word as f64 * 1e-15;
    assert!((relay.energy_j - (ops + leak + sd)).abs() < 1e-15, "{} J", relay.energy_j);
    assert!((chips.iter().map(|c| c.energy_j).sum::<f64>() - r.energy_j).abs() < 1e-15);
}

#[test]
fn the_serdes_word_time_is_a_profile_value() {
    let gap = |word_ps: u64| {
        let mut files = serdes_line(10, "slow.json");
        let text = include_str!("../../sim/engine/profiles/s40c18.json").replace("\"word-ps\": 45000", &format!("\"word-ps\": {word_ps}"));
        files.0.insert("slow.json".into(), text);
        let mut sim = load(&files).build().unwrap();
        let sink = run(&mut sim).0.unwrap().sinks.remove(0);
        (sink.words[9].0 - sink.words[8].0).0
    };
    assert_eq!(gap(90_000) - gap(45_000), 45_000);
}

fn stereo_files() -> Mem {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut m = std::collections::HashMap::new();
    for p in ["ring", "camin", "pe", "dout", "pack", "unpack"] {
        m.insert(format!("../../programs/stereo/{p}.fs"), std::fs::read_to_string(format!("{root}/programs/stereo/{p}.fs")).unwrap());
    }
    m.insert("../../programs/relay.fs".into(), std::fs::read_to_string(format!("{root}/programs/relay.fs")).unwrap());
    for p in ["placement-wta.json", "placement-deep32.json", "placement-deep64.json", "placement-deep64-pack.json", "board-2.json", "board-4.json"] {
        m.insert(p.into(), std::fs::read_to_string(format!("{root}/scenarios/stereo/{p}")).unwrap());
    }
    Mem(m)
}

fn scenario(placement: &str, w: usize, h: usize, extra: &str) -> stereo::StereoScenario {
    let text = format!(
        r#"{{ "version": 1, "kind": "stereo", "name": "t", "placement": "{placement}", "cost": "sad",
             "input": {{ "synthetic": {{ "width": {w}, "height": {h} }} }} {extra} }}"#
    );
    stereo::load("t.json", &text, Path::new("."), None, &stereo_files()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn stripes_over_a_board_give_the_whole_frames_depth_map() {
    for (board, w, h) in [("board-4.json", 64, 24), ("board-2.json", 40, 7)] {
        let s = scenario("placement-wta.json", w, h, &format!(r#", "board": "{board}", "split": "stripes""#));
        let r = s.run_plain().unwrap();
        assert!(r.stop.is_none(), "{board} {w}x{h}: {:?}", r.stop);
        assert_eq!((r.mismatches, r.outputs), (0, r.expected), "{board} {w}x{h}: every chip bit-exact");
        assert_eq!(r.whole_frame, Some((0, 0, w * h)), "{board} {w}x{h}: the stitched map is the whole frame's");
        assert_eq!(r.chips.len(), s.parts.len());
        assert!(r.one_chip_steps.is_some_and(|one| one > r.report.steps), "{board}: a board is faster than one chip");
    }
}

/// Frame-parallel: each chip a whole frame, the figures a frame's share of
/// the run, the cameras' rate the stream's (each chip every 4th frame).
#[test]
fn whole_frames_over_a_board_give_a_frame_a_chip() {
    let (w, h) = (64, 24);
    let s = scenario("placement-wta.json", w, h, r#", "board": "board-4.json", "split": "frames""#);
    assert!(s.parts.iter().all(|p| p.view == Rect { x0: 0, x1: w, y0: 0, y1: h } && p.out == p.view));
    let r = s.run_plain().unwrap();
    assert!(r.stop.is_none(), "{:?}", r.stop);
    assert_eq!((r.mismatches, r.outputs, r.expected), (0, 4 * w * h, 4 * w * h), "every chip's frame bit-exact");
    assert_eq!((r.frames, r.whole_frame), (4, None), "four frames, nothing stitched");
    let f = r.figures(w, h, s.disparities);
    assert_eq!(f.steps, (r.report.steps + 2) / 4);
    assert!((f.fps * r.report.seconds - 4.0).abs() < 1e-9);
    let one = r.one_chip_steps.unwrap();
    assert!(one <= r.report.steps && r.report.steps < one + 100, "each chip as long as one chip alone: {} against {one}", r.report.steps);
    let rows = stereo::figure_rows(&s, &r);
    let row = |key: &str| rows.iter().find(|x| x.key == key).unwrap_or_else(|| panic!("{key}")).value;
    // A frame costs what one chip spends on its frame, and is as late as
    // one chip's frame.
    assert!(r.chips.iter().all(|c| (c.energy_j * 1e3 - row("energy_per_frame_mj")).abs() < 1e-9 * row("energy_per_frame_mj")), "{:?}", r.chips.iter().map(|c| c.energy_j).collect::<Vec<_>>());
    let one_ms = one as f64 * r.report.step_ps as f64 * 1e-9;
    assert!((row("frame_latency_ms") - one_ms).abs() < 100.0 * r.report.step_ps as f64 * 1e-9, "{} ms against {one_ms}", row("frame_latency_ms"));
    assert!(row("speedup_over_one_chip") > 3.99);
    // A stream of 4,000 frames a second: each chip's cameras at 1,000.
    let s = scenario("placement-wta.json", w, h, r#", "board": "board-4.json", "split": "frames", "camera-fps": 4000"#);
    let r = s.run_plain().unwrap();
    assert_eq!(r.mismatches, 0);
    let fps = r.figures(w, h, s.disparities).fps;
    assert!((3990.0..4000.0).contains(&fps), "{fps} fps: the stream's rate, but for the last pixels' way through");
    let e = stereo::parts(SplitKind::Frames, (400, 8), 4, 16, 385).unwrap_err();
    assert!(e.contains("400 columns") && e.contains("bands"), "{e}");
    // A stream slow enough that each chip's frame would outlast a run.
    let text = r#"{ "version": 1, "kind": "stereo", "name": "t", "placement": "placement-wta.json", "cost": "sad", "input": { "synthetic": { "width": 64, "height": 24 } }, "board": "board-4.json", "split": "frames", "camera-fps": 0.01 }"#;
    let e = stereo::load("t.json", text, Path::new("."), None, &stereo_files()).unwrap_err().to_string();
    assert!(e.contains("camera-fps") && e.contains("every 4th frame") && e.contains("281 s"), "{e}");
}

#[test]
fn bands_differ_from_the_whole_frame_only_where_its_stream_wraps() {
    let s = scenario("placement-wta.json", 100, 9, r#", "board": "board-2.json", "split": "bands""#);
    let r = s.run_plain().unwrap();
    assert_eq!((r.mismatches, r.outputs), (0, r.expected));
    let (differ, border, n) = r.whole_frame.unwrap();
    assert_eq!(n, 900);
    assert_eq!(differ, border, "{differ} pixels differ, {border} of them in the border columns");
    assert_eq!(s.parts.iter().map(|p| (p.view.x0, p.view.x1)).collect::<Vec<_>>(), [(0, 58), (41, 100)]);
}

#[test]
fn the_pe_chain_continues_over_serdes_bit_exact() {
    for (placement, d) in [("placement-deep32.json", 32), ("placement-deep64.json", 64), ("placement-deep64-pack.json", 64)] {
        let s = scenario(placement, d + 10, 6, "");
        assert_eq!(s.disparities, d);
        let r = s.run_plain().unwrap();
        assert!(r.stop.is_none(), "{placement}: {:?}", r.stop);
        assert_eq!((r.mismatches, r.outputs), (0, (d + 10) * 6), "{placement}");
        // The reference searched all D: disparities beyond 15 won somewhere.
        let expect = reference::stream(&s.left, &s.right, Cost::Sad, d);
        assert!(expect.iter().any(|&v| v as usize >= 16), "{placement}: the frame exercises the far chips");
        assert!(r.chips.iter().skip(1).all(|c| c.ops > 0), "{placement}: every chip works");
        // The chain of pack.fs and unpack.fs sends a pixel's newest two
        // pixels and its winner, two words, where pe.fs's sends eight.
        let words = if placement.contains("pack") { 2 } else { 8 };
        let sent: Vec<u64> = r.chips.iter().map(|c| c.serdes_words).collect();
        assert!(sent[..sent.len() - 1].iter().all(|&w| w == words * ((d + 10) * 6) as u64) && sent[sent.len() - 1] == 0, "{placement}: {sent:?}");
    }
}

#[test]
fn split_rectangles_cover_the_frame_with_the_overlap_the_window_needs() {
    let views = stereo::parts(SplitKind::Stripes, (384, 288), 4, 16, 385).unwrap();
    assert_eq!(views[1], Rect { x0: 0, x1: 384, y0: 70, y1: 146 });
    assert_eq!(views[3], Rect { x0: 0, x1: 384, y0: 214, y1: 288 });
    let views = stereo::parts(SplitKind::Bands, (640, 480), 2, 16, 385).unwrap();
    assert_eq!(views, [Rect { x0: 0, x1: 328, y0: 0, y1: 480 }, Rect { x0: 311, x1: 640, y0: 0, y1: 480 }]);
    assert!(stereo::parts(SplitKind::Bands, (753, 8), 2, 16, 385).is_ok(), "753 columns: the most 2 chips hold");
    let e = stereo::parts(SplitKind::Bands, (754, 8), 2, 16, 385).unwrap_err();
    assert!(e.contains("at most 753"), "{e}");
    // The reference on each view, stitched, is the whole frame's: for
    // stripes everywhere, for bands but where the whole frame's stream wraps.
    for (kind, (w, h)) in [(SplitKind::Stripes, (64, 30)), (SplitKind::Bands, (150, 12))] {
        stitch_the_reference(kind, w, h);
    }
}

fn stitch_the_reference(kind: SplitKind, w: usize, h: usize) {
    let scene = s40_scenarios::synthetic::default_scene(w, h);
    let whole = reference::depth(&reference::stream(&scene.left, &scene.right, Cost::Sad, 16), w, h);
    for chips in 1..=4 {
        let mut stitched = vec![0u8; w * h];
        let views = stereo::parts(kind, (w, h), chips, 16, 385).unwrap();
        let mut next = 0;
        for (k, v) in views.iter().copied().enumerate() {
            let crop = |g: &s40_scenarios::Gray| {
                let mut c = s40_scenarios::Gray::new(v.x1 - v.x0, v.y1 - v.y0);
                for y in v.y0..v.y1 {
                    for x in v.x0..v.x1 {
                        c.pixels[(y - v.y0) * (v.x1 - v.x0) + x - v.x0] = g.at(x, y);
                    }
                }
                c
            };
            let d = reference::depth(&reference::stream(&crop(&scene.left), &crop(&scene.right), Cost::Sad, 16), v.x1 - v.x0, v.y1 - v.y0);
            // What this view gives: up to where the next view's output starts.
            let out = match kind {
                SplitKind::Stripes => Rect { y0: k * h / chips, y1: (k + 1) * h / chips, ..v },
                SplitKind::Bands => Rect { x0: next, x1: views.get(k + 1).map_or(w, |n| n.x0 + 16), ..v },
                SplitKind::Frames => unreachable!("whole frames are not stitched"),
            };
            next = out.x1;
            for y in out.y0..out.y1 {
                for x in out.x0..out.x1 {
                    stitched[y * w + x] = d.at(x - v.x0, y - v.y0);
                }
            }
        }
        let differ: Vec<usize> = (0..w * h).filter(|&i| stitched[i] != whole.pixels[i]).collect();
        assert!(differ.iter().all(|&i| kind == SplitKind::Bands && (i % w < 16 || i % w == w - 1)), "{kind:?}, {chips} chips: {} pixels differ", differ.len());
        if kind == SplitKind::Stripes {
            assert!(differ.is_empty());
        }
    }
}

#[test]
fn a_board_runs_its_chips_in_one_time() {
    // Chips of a board share one clock: the frame ends with the slowest chip.
    let s = scenario("placement-wta.json", 64, 24, r#", "board": "board-4.json", "split": "stripes""#);
    let r = s.run_plain().unwrap();
    let done = r.part_done_ps.iter().max().copied().unwrap();
    assert!(r.report.end_ps >= done && r.report.end_ps - done < 100 * r.report.step_ps, "{} ps, the last depth word at {done}", r.report.end_ps);
    assert!(r.chips.iter().all(|c| c.end_ps == r.report.end_ps));
    assert!(Picos(r.report.end_ps) > Picos::ZERO);
}

#[test]
fn a_split_of_a_board_placement_gives_each_part_its_chips() {
    // The 2-chip chain of 32 disparities, twice, in 2 bands on a 4-chip board.
    let s = scenario("placement-deep32.json", 120, 6, r#", "board": "board-4.json", "split": "bands""#);
    assert_eq!(s.parts.iter().map(|p| p.chips.join(",")).collect::<Vec<_>>(), ["a,b", "c,d"]);
    let r = s.run_plain().unwrap();
    assert!(r.stop.is_none(), "{:?}", r.stop);
    assert_eq!((r.mismatches, r.outputs), (0, r.expected), "every band bit-exact at 32 disparities");
    let (differ, border, _) = r.whole_frame.unwrap();
    assert_eq!(differ, border);
    assert!(r.chips.iter().all(|c| c.ops > 0), "all 4 chips work");
    assert!(r.chips[1].serdes_words == 0 && r.chips[0].serdes_words > 0, "words go from a to b, c to d: {:?}", r.chips.iter().map(|c| c.serdes_words).collect::<Vec<_>>());
}

#[test]
fn the_speedups_baseline_runs_on_the_boards_profile() {
    let s = scenario("placement-wta.json", 64, 24, r#", "board": "board-4.json", "split": "stripes""#);
    let db001 = ChipProfile::builtin("s40c18-db001").unwrap();
    let sim = s.run.builder.clone().with_profile(db001.clone()).unwrap().build().unwrap();
    let r = s.run_on(sim, &mut s40_engine::NoObserver);
    let mut one = s.one_chip.as_ref().unwrap().builder.clone().with_profile(db001).unwrap().build().unwrap();
    one.run(&mut s40_engine::NoObserver).unwrap();
    assert_eq!(r.one_chip_steps, Some(one.report().steps));
    assert_eq!(r.report.profile, "s40c18-db001");
}

/// A split frame's parts, each a chain over SerDes, run on a thread each to
/// the one-thread result; a chain is never cut between threads.
#[test]
fn a_boards_parts_run_on_threads_to_the_one_thread_result() {
    let cases = [
        ("placement-deep32.json", 120, 6, r#", "board": "board-4.json", "split": "bands""#, 4, vec![vec![0, 1], vec![2, 3]], "direct on 2 threads"),
        // 4 chips on 3 threads: 2 chips a thread is the least the largest can have.
        ("placement-wta.json", 64, 24, r#", "board": "board-4.json", "split": "stripes""#, 3, vec![vec![0], vec![1], vec![2], vec![3]], "direct on 2 threads"),
        ("placement-deep64.json", 74, 6, "", 4, vec![vec![0, 1, 2, 3]], "direct"),
    ];
    for (placement, w, h, extra, threads, joined, engine) in cases {
        let s = scenario(placement, w, h, extra);
        assert_eq!(s.run.chips_joined(), joined, "{placement}");
        let one = s.run_on(s.run.build().unwrap(), &mut s40_engine::NoObserver);
        let sim = s.run.builder.clone().threads(threads).thread_atoms(s.run.chips_joined()).build().unwrap();
        let many = s.run_on(sim, &mut s40_engine::NoObserver);
        assert!(many.stop.is_none(), "{placement}: {:?}", many.stop);
        assert_eq!(many.report.engine, engine, "{placement}");
        assert_eq!(crate::support::engine_blind(many.report.clone()), crate::support::engine_blind(one.report.clone()), "{placement}");
        assert_eq!(many.chips.into_iter().map(crate::support::engine_blind).collect::<Vec<_>>(), one.chips.into_iter().map(crate::support::engine_blind).collect::<Vec<_>>());
        assert_eq!(many.depth.pixels, one.depth.pixels, "{placement}");
        assert_eq!((many.mismatches, many.one_chip_steps), (0, one.one_chip_steps), "{placement}");
    }
}

/// `s40 run` keeps a split frame's one-chip baseline in its cache folder:
/// the second run reads it and prints the same; a cache file it cannot read
/// is run again, and a run on threads prints the same but for the engine.
#[test]
fn the_baseline_is_cached_by_its_inputs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cache = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("s40-baseline-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    let run = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_s40"))
            .args(["run", "scenarios/stereo/sad-synthetic-4stripes.json"])
            .args(extra)
            .current_dir(root)
            .env("S40_CACHE_DIR", &cache)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let first = run(&[]);
    assert!(first.contains("speedup over one chip"), "{first}");
    let files: Vec<_> = std::fs::read_dir(cache.join("baselines")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(files.len(), 1, "{files:?}");
    assert_eq!(std::fs::read_to_string(&files[0]).unwrap().trim(), "20607769", "the chain-winner frame's steps");
    assert_eq!(run(&[]), first);
    std::fs::write(&files[0], "not steps").unwrap();
    assert_eq!(run(&[]), first);
    assert_eq!(std::fs::read_to_string(&files[0]).unwrap().trim(), "20607769", "written again");
    let threaded = run(&["-j", "2", "--json"]);
    let single = run(&["--json"]);
    assert!(threaded.contains(r#""engine": "direct on 2 threads""#), "{threaded}");
    assert_eq!(threaded.replace("direct on 2 threads", "direct"), single);
    let _ = std::fs::remove_dir_all(&cache);
}

/// A run on threads interrupted goes on, when run again, to the one-thread
/// result: a split's parts a thread each, and a chain over SerDes cut
/// between two threads (no atoms: every pixel's words cross, and cores wait
/// on the link when the run stops).
#[test]
fn a_threaded_run_interrupted_goes_on_to_the_same_end() {
    let split = scenario("placement-deep32.json", 120, 6, r#", "board": "board-4.json", "split": "bands""#);
    let chain = scenario("placement-deep32.json", 42, 6, "");
    for (s, atoms) in [(&split, split.run.chips_joined()), (&chain, vec![])] {
        let mut one = s.run.build().unwrap();
        let want = one.run(&mut s40_engine::NoObserver);
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
        let mut two = s.run.builder.clone().threads(2).thread_atoms(atoms).build().unwrap();
        two.set_interrupt(flag.clone());
        assert!(matches!(two.run(&mut s40_engine::NoObserver), Err(s40_engine::SimError::Interrupted { .. })));
        assert!(two.report().ops < one.report().ops, "stopped before the end");
        flag.store(false, std::sync::atomic::Ordering::Relaxed);
        let got = two.run(&mut s40_engine::NoObserver);
        assert_eq!(got, want);
        assert_eq!(two.fingerprint(), one.fingerprint());
        assert_eq!(crate::support::engine_blind(two.report()), crate::support::engine_blind(one.report()));
        assert_eq!(two.report().engine, "direct on 2 threads");
    }
}
