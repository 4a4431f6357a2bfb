//! The recorded happens-before graph: its critical path is as long as the
//! run, it names the stage a delay sits in and follows the delay when it
//! moves, and its what-if estimates equal the reruns to the picosecond, on
//! random pipelines and on every pinned scenario; a multiport race says the
//! estimate is not exact.

use proptest::prelude::*;
use crate::support::{QUAD, SNAKE};
use s40_engine::{ChipBuilder, ChipProfile, CoreId, CostTable, NoObserver, Picos, Segment};
use std::io::Write;
use std::path::Path;

// The 2x2 chip's classes cost differently, so the graph's counts by class matter.

/// A stage: pass words on after a delay loop of `n` (`unext` rounds) and `m` ALU steps.
fn stage(n: u8, m: u8) -> String {
    format!(": main in b! out a! begin @b {n} for . unext {m} for 2* unext ! again")
}

/// Four stages of `programs` (source text) on the 2x2 chip's snake; a
/// source of `words` words one every `source_ps`, a sink one every `sink_ps`.
fn pipeline(programs: &[String], words: u32, source_ps: u64, sink_ps: u64) -> ChipBuilder {
    let profile = ChipProfile::from_json("quad.json", QUAD).unwrap();
    let stages: Vec<(String, String)> = SNAKE.iter().zip(programs).map(|(&(core, _, _), src)| (format!("stage{core}"), src.clone())).collect();
    crate::support::pipeline(ChipBuilder::new(profile), &SNAKE, &stages, words as usize, (source_ps, sink_ps))
}

/// Run `b` with its graph recorded: the graph and the run's end.
fn recorded(b: &ChipBuilder) -> (s40_engine::Graph, Picos) {
    let mut sim = b.clone().build().unwrap();
    sim.record_graph();
    sim.run(&mut NoObserver).unwrap_or_else(|e| panic!("{e}"));
    let end = Picos(sim.report().end_ps);
    (sim.take_graph().unwrap(), end)
}

/// `b` with core `c`'s opcode times scaled by `f` (at least 1 ps each).
fn scaled(b: &ChipBuilder, c: CoreId, f: f64) -> ChipBuilder {
    let mut t: CostTable = b.core_cost_table(c);
    for x in &mut t.time {
        x.0 = ((x.0 as f64 * f).round() as u64).max(1);
    }
    b.clone().core_costs(c, t)
}

/// The end a rerun of `b` gives.
fn rerun(b: &ChipBuilder) -> Picos {
    let mut sim = b.clone().build().unwrap();
    sim.run(&mut NoObserver).unwrap_or_else(|e| panic!("{e}"));
    Picos(sim.report().end_ps)
}

/// Computing time on the critical path, by core.
fn computing(g: &s40_engine::Graph) -> Vec<(u16, u64)> {
    let mut by = std::collections::BTreeMap::new();
    for (s, t) in g.critical_path().segments {
        if let Segment::Compute(c) = s {
            *by.entry(c.0).or_insert(0u64) += t.0;
        }
    }
    let mut v: Vec<(u16, u64)> = by.into_iter().collect();
    v.sort_by_key(|x| std::cmp::Reverse(x.1));
    v
}

#[test]
fn the_path_names_the_delayed_stage_and_follows_the_delay() {
    for (slow, core) in [(1, 1u16), (3, 2u16)] {
        let programs: Vec<String> = (0..4).map(|k| if k == slow { stage(60, 4) } else { stage(2, 1) }).collect();
        let b = pipeline(&programs, 200, 1_000, 1_000);
        let (g, end) = recorded(&b);
        assert_eq!(g.inexact(), None);
        assert_eq!(g.costs(), &b.costs(), "the builder's costs are the ones the run had");
        assert_eq!(g.end(), end);
        let path = g.critical_path();
        assert_eq!(path.length, end, "the path is as long as the run");
        assert_eq!(path.segments.iter().map(|(_, t)| t.0).sum::<u64>(), end.0, "its pieces add up to the run");
        let top = computing(&g);
        assert_eq!(top[0].0, core, "the delayed stage (core {core}) computes most on the path: {top:?}");
        assert_eq!(path.slack[core as usize], Picos::ZERO);
        let half = scaled(&b, CoreId(core), 0.5);
        let estimate = g.end_with(&half.costs());
        assert!(estimate < end, "halving the slow stage's costs speeds the run");
        assert_eq!(estimate, rerun(&half), "the estimate is the rerun's end, to the picosecond");
    }
}

#[test]
fn a_camera_bound_pipeline_waits_for_its_camera() {
    let programs: Vec<String> = (0..4).map(|_| stage(1, 1)).collect();
    let b = pipeline(&programs, 50, 2_000_000, 1_000);
    let (g, end) = recorded(&b);
    let path = g.critical_path();
    assert_eq!(path.length, end);
    let camera: u64 = path.segments.iter().filter(|(s, _)| matches!(s, Segment::Source(_))).map(|(_, t)| t.0).sum();
    assert!(camera * 10 > end.0 * 9, "nine tenths of the path waits for the camera: {camera} of {end}");
    let faster = b.clone().device_interval(0, Picos(1_000_000));
    assert_eq!(g.end_with(&faster.costs()), rerun(&faster));
}

#[test]
fn a_multiport_race_says_the_estimate_is_not_exact() {
    let programs = vec![stage(1, 1), ": main both b! out a! begin @b ! again".to_string(), stage(1, 1), stage(1, 1)];
    let b = pipeline(&programs, 20, 1_000, 1_000);
    let mut sim = b.build().unwrap();
    sim.record_graph();
    let _ = sim.run(&mut NoObserver);
    let g = sim.take_graph().unwrap();
    let why = g.inexact().expect("a read from two live ports depends on global time");
    assert!(why.contains("several live ports"), "{why}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// Random point-to-point pipelines, random factors on random cores,
    /// camera and sink rates: the re-timed graph equals the rerun.
    #[test]
    fn what_ifs_on_random_pipelines_equal_their_reruns(
        delays in proptest::collection::vec((0u8..30, 0u8..10), 4),
        words in 1u32..40,
        source_ps in 0u64..20_000,
        sink_ps in 0u64..20_000,
        factors in proptest::collection::vec(0.1f64..3.0, 4),
        camera in 0.2f64..4.0,
    ) {
        let programs: Vec<String> = delays.iter().map(|&(n, m)| stage(n, m)).collect();
        let b = pipeline(&programs, words, source_ps, sink_ps);
        let (g, end) = recorded(&b);
        prop_assert_eq!(g.critical_path().length, end);
        let mut changed = b.clone();
        for (k, &f) in factors.iter().enumerate() {
            changed = scaled(&changed, CoreId(SNAKE[k].0), f);
        }
        changed = changed.device_interval(0, Picos((source_ps as f64 * camera).round() as u64));
        prop_assert_eq!(g.end_with(&changed.costs()), rerun(&changed));
    }
}

/// The scenarios `s40 regress` pins.
fn scenarios() -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(include_str!("../../scenarios/goldens.json")).unwrap();
    v.as_object().unwrap().keys().cloned().collect()
}

/// Two boards whose kinds of mapping other pinned scenarios have, with
/// those twins: what they add is scale, not a kind of event the graph
/// records. The 64-disparity chain is the 32-disparity one over four chips
/// instead of two; the 180-fps board is the frame-parallel board with its
/// cameras paced, as the one-chip 3-fps scenario's are.
const LARGE_TWINS: [(&str, &[&str]); 2] = [
    ("sad-synthetic-deep64.json", &["sad-synthetic-deep32.json"]),
    ("sad-synthetic-4frames-sad-180fps.json", &["sad-synthetic-4frames-sad.json", "sad-synthetic-3fps.json"]),
];

/// Every pinned scenario: the critical path is as long as the run, and a
/// what-if at 0.8 on its busiest role equals the rerun. Scenarios whose
/// images are in `../shared/data` are skipped, saying so, without it. The
/// scenarios on Tsukuba and Adirondack map as their synthetic twins do and
/// take minutes more, and so do the boards of [`LARGE_TWINS`]: they run
/// with `S40_ANALYSIS_ALL=1` (and are skipped, saying so and naming the
/// twins, without it).
#[test]
fn on_every_pinned_scenario_the_path_is_the_run_and_the_estimate_is_the_rerun() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let all = std::env::var("S40_ANALYSIS_ALL").is_ok_and(|v| v == "1");
    let pinned = scenarios();
    // Why `f` is skipped unless all are asked for (`None`: it runs).
    let skip_reason = |f: &str| -> Option<String> {
        if f.contains("tsukuba") || f.contains("adirondack") {
            return Some("a synthetic twin maps the same".into());
        }
        let (_, twins) = LARGE_TWINS.iter().find(|(large, _)| f.ends_with(&format!("/{large}")))?;
        for twin in *twins {
            assert!(pinned.iter().any(|p| p.ends_with(&format!("/{twin}"))), "{f}: its twin {twin} is not pinned");
        }
        Some(format!("its kinds of mapping are in {}", twins.join(" and ")))
    };
    let mut files = vec![];
    for f in &pinned {
        match skip_reason(f) {
            Some(why) if !all => {
                // Straight to stderr: the test harness captures eprintln!, and a skip must show.
                let _ = writeln!(std::io::stderr(), "SKIPPED {f}: {why}; S40_ANALYSIS_ALL=1 runs it");
            }
            _ => files.push(f.clone()),
        }
    }
    let check = |rel: &str| -> Option<String> {
        let path = root.join(rel);
        let base = path.parent().unwrap().to_path_buf();
        let folder = s40_mapping::Folder { base: base.clone() };
        let input = s40_mapping::InputFile::parse(rel, std::fs::read_to_string(&path).unwrap()).unwrap();
        let exp = match s40_scenarios::Experiment::load(&input, s40_scenarios::Inputs::new(&folder, &base), &s40_scenarios::Kinds::builtin()) {
            Ok(e) => e,
            Err(s40_scenarios::ScenarioError::Image { path, .. }) if path.contains("shared/data") => return Some(format!("SKIPPED {rel}: {path} is not present (needs ../shared/data)")),
            Err(e) => panic!("{rel}: {e}"),
        };
        let (m, g) = exp.run_recorded(exp.build().unwrap(), &mut NoObserver);
        assert!(m.stop.is_none(), "{rel}: {:?}", m.stop);
        let g = g.unwrap();
        assert_eq!(g.inexact(), None, "{rel}");
        assert_eq!(g.critical_path().length, Picos(m.report.end_ps), "{rel}: the path is the run");
        let busiest = m.report.cores.iter().filter(|c| c.role.is_some()).max_by_key(|c| c.active_ps).unwrap();
        let role = busiest.role.clone().unwrap();
        let w: s40_scenarios::analysis::WhatIf = format!("{role}=0.8").parse().unwrap();
        let changed = s40_scenarios::analysis::apply(exp.scenario.chip(), &[w]).unwrap();
        let estimate = g.end_with(&changed.costs());
        assert_eq!(estimate, rerun(&changed), "{rel}: {role}=0.8");
        None
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let notes: Vec<String> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let mut notes = vec![];
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(rel) = files.get(i) else { break notes };
                        notes.extend(check(rel));
                    }
                })
            })
            .collect();
        workers.into_iter().flat_map(|w| w.join().unwrap()).collect()
    });
    for n in notes {
        let _ = writeln!(std::io::stderr(), "{n}");
    }
}

/// What `--critical-path` prints of the relay demo (from the `critical
/// path` line on, without the seconds it took), as a golden file people
/// read: `tests/golden/critical-path-relays.txt`, recorded from a real run;
/// `S40_BLESS=1` records it again.
#[test]
fn the_critical_path_of_the_relay_demo_reads_as_its_golden() {
    let d = crate::support::tree("critical-path");
    let (code, out, err) = crate::support::s40(&["run", "scenarios/demo/placement-relays.json", "--critical-path"], &d);
    assert_eq!(code, 0, "{err}");
    let from = out.find("critical path").expect("a critical path section");
    let text: String = out[from..].lines().filter(|l| !l.contains(" s)")).map(|l| format!("{l}\n")).collect();
    crate::support::golden("critical-path-relays.txt", &text);
    // With a report folder: its lines in summary.txt, the table and the picture beside them.
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/placement-relays.json", "--critical-path", "--report", "rep"], &d);
    assert_eq!(code, 0, "{err}");
    let summary = std::fs::read_to_string(d.join("rep/summary.txt")).unwrap();
    assert!(summary.contains("critical path") && summary.contains("sensitivity"), "{summary}");
    let csv = std::fs::read_to_string(d.join("rep/critical-path.csv")).unwrap();
    assert!(csv.starts_with("core,role,critical_ns,critical_pct,busy_ns,slack_ns\n") && csv.contains(",square,"), "{csv}");
    assert!(d.join("rep/critical-path.png").is_file() && d.join("rep/critical-path.svg").is_file());
    // A later report without it leaves none of its files behind.
    let (code, _, err) = crate::support::s40(&["run", "scenarios/demo/placement-relays.json", "--report", "rep"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(!d.join("rep/critical-path.csv").exists());
}

/// On a board a role named without its chip is that role on every chip:
/// `pe*` slows or speeds every chip's PEs, `a/pe*` only chip a's (which
/// leaves the frame to the other chips); a name no chip has lists the roles
/// once, not once a chip.
#[test]
fn a_role_without_a_chip_is_every_chips() {
    let d = crate::support::small_stripes_tree("what-if-board");
    let s = "scenarios/stereo/sad-synthetic-4stripes.json";
    let estimate = |w: &str| -> (i64, String) {
        let (code, out, err) = crate::support::s40(&["run", s, "--what-if", w, "--verify"], &d);
        assert_eq!(code, 0, "{w}: {err}");
        let line = out.lines().find(|l| l.starts_with("what-if")).unwrap_or_else(|| panic!("{out}")).to_string();
        let steps: i64 = line.split(": ").nth(1).unwrap().split(' ').next().unwrap().replace(',', "").parse().unwrap();
        (steps, out)
    };
    let (all, out) = estimate("pe*=0.5");
    assert!(out.contains(&format!("rerun   {}", s40_reports::group(all as u64))) && out.contains("the estimate is exact"), "{out}");
    let (one, _) = estimate("a/pe*=0.5");
    let base: i64 = out.lines().find(|l| l.starts_with("steps per frame")).unwrap().split_whitespace().nth(3).unwrap().replace(',', "").parse().unwrap();
    assert!(all < base * 7 / 10, "every chip's PEs at half: {all} against {base}");
    assert!(one > all, "one chip's alone leaves the frame to the others: {one} against {all}");
    let (code, _, err) = crate::support::s40(&["run", s, "--what-if", "px=0.5"], &d);
    assert_eq!(code, 2);
    assert_eq!(err.matches(" pe3,").count(), 1, "each role once: {err}");
    assert!(err.contains("a role without a chip is every chip's"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
