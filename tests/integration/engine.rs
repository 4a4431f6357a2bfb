//! Rendezvous timing, multiport reads, port execution, io status, deadlock,
//! step limit, determinism and time accounting.

use crate::support::{build, run};
use s40_engine::{CoreId, Endpoint, Picos, SimError};
use s40_isa::{Bundle, Opcode, Port};

const DB001: &str = "s40c18-db001";

fn two_cores(profile: &str, a: &str, b: &str) -> String {
    format!(
        r#"{{ "version": 1, "profile": "{profile}",
  "cores": [ {{ "core": 0, "role": "left", "program": "{a}", "ports": {{ "io": "east", "out": "east", "in": "east" }} }},
             {{ "core": 1, "role": "right", "program": "{b}", "ports": {{ "out": "west", "in": "west" }} }} ] }}"#
    )
}

/// Writer arrives at `!b` after @p @p b! . = 5.1+5.1+1.5+1.5 = 13.2 ns.
const WRITER: &str = ": main 5 out b! !b";
/// Reader: [@p b! @p .] 13.2 ns, [>r . . .] 6.0, then [. unext @b .]: ten
/// rounds of `. unext` (35.0) fall through to `@b`, which arrives at 54.2 ns.
const SLOW_READER: &str = ": main in b! 9 for . unext @b";

#[test]
fn writer_first_completes_at_reader_arrival_plus_cost() {
    let run_json = two_cores(DB001, "w.fs", "r.fs").replace("\"io\": \"east\", ", "");
    let mut sim = build(&run_json, &[("w.fs", WRITER), ("r.fs", SLOW_READER)]);
    let (_, ev) = run(&mut sim);
    assert_eq!(ev.suspends(0)[0], Picos(13_200), "writer waits from its arrival");
    let t = ev.transfers();
    assert_eq!(t.len(), 1);
    assert_eq!((t[0].0, t[0].1), (Picos(54_200), Picos(59_300)), "max(arrivals) + 5.1 ns");
    assert_eq!((t[0].2, t[0].3), (Endpoint::Core(CoreId(0), Port::Right), Endpoint::Core(CoreId(1), Port::Right)));
    assert_eq!(t[0].4, 5);
    assert_eq!(sim.core(CoreId(1)).t().get(), 5);
    let r = sim.report();
    assert_eq!(r.cores[0].wait_by_port["right"].write_ps, 54_200 - 13_200);
    // After `!b`: three nops, then RAM's reset word `call 0x0A9` and the ROM's
    // `jump rdlu`: the writer idles waiting for code from 59.3 + 4.5 + 10.2 ns.
    assert_eq!(ev.suspends(0)[1], Picos(74_000));
}

#[test]
fn reader_first_completes_at_writer_arrival_plus_cost() {
    let slow_writer = ": main out b! 9 for . unext 7 !b";
    let reader = ": main in b! @b";
    let run_json = two_cores(DB001, "w.fs", "r.fs").replace("\"io\": \"east\", ", "");
    let mut sim = build(&run_json, &[("w.fs", slow_writer), ("r.fs", reader)]);
    let (_, ev) = run(&mut sim);
    // Reader: [@p b! @b .]: `@b` arrives after 5.1 + 1.5 ns.
    assert_eq!(ev.suspends(1)[0], Picos(6_600));
    // Writer: [@p b! @p .] 13.2, [>r . . .] 6.0, [. unext @p .] 35.0 + 5.1 + 1.5,
    // then [!b . . .]: arrives at 60.8 ns.
    let t = ev.transfers();
    assert_eq!(t.len(), 1);
    assert_eq!((t[0].0, t[0].1), (Picos(60_800), Picos(65_900)));
    assert_eq!(t[0].4, 7);
}

#[test]
fn multiport_read_takes_whoever_writes() {
    // Core 1 (x odd): west = right, east = left, so r-l- (0x1F5) listens to both.
    let run_json = r#"{ "version": 1, "profile": "s40c18",
      "cores": [
        { "core": 0, "role": "a", "program": "a.fs", "ports": { "out": "east" } },
        { "core": 1, "role": "mid", "program": "mid.fs", "ports": { "out": "south" }, "constants": { "both": 501 } },
        { "core": 2, "role": "b", "program": "b.fs", "ports": { "out": "west" } } ],
      "devices": [ { "name": "sink", "kind": "sink", "core": 1, "side": "south" } ] }"#;
    let a = ": main 7 out b! !b";
    let b = ": main out b! 20 for . unext 9 !b";
    let mid = ": main both b! @b @b out b! !b !b";
    let mut sim = build(run_json, &[("a.fs", a), ("b.fs", b), ("mid.fs", mid)]);
    let (r, _) = run(&mut sim);
    let words: Vec<u32> = r.unwrap().sinks[0].words.iter().map(|(_, w)| w.get()).collect();
    assert_eq!(words, [9, 7], "7 (early, west) first, then 9 (late, east); stack order sends 9 first");
}

#[test]
fn port_execution_loads_a_neighbours_ram() {
    // Core 1 has no program: after reset it executes whatever arrives on any port.
    let payload = s40_asm::assemble("p.fs", ": main 42 dn b! !b", &{
        let mut s = s40_asm::Symbols::default();
        s.ports.insert("dn".into(), Port::Up.addr()); // core 1 is on row 0: south = up
        s
    })
    .unwrap();
    let image = payload.image();
    let w = |ops: &[Opcode], field: u32| Bundle::new(ops, field).unwrap().emit().get();
    use Opcode::*;
    // Streamed code: A = 0; R = n - 1; `@p !+ unext` stores n words; then jump 0.
    let mut msg = vec![
        w(&[FetchP, AStore, Nop, Nop], 0),
        0,
        w(&[FetchP, ToR, Nop, Nop], 0),
        image.len() as u32 - 1,
        w(&[FetchP, StorePlus, Unext, Nop], 0),
    ];
    msg.extend(image.iter().map(|x| x.get()));
    msg.push(w(&[Jump], 0));
    let data: String = msg.iter().map(|v| format!("{v} ,\n")).collect();
    let loader = format!(": main out b! ' msg a! {} for @+ !b unext jump rdlu\n: msg\n{data}", msg.len() - 1);
    let run_json = r#"{ "version": 1,
      "cores": [ { "core": 0, "role": "loader", "program": "l.fs", "ports": { "out": "east" } } ],
      "devices": [ { "name": "sink", "kind": "sink", "core": 1, "side": "south" } ] }"#;
    let mut sim = build(run_json, &[("l.fs", &loader)]);
    let (r, _) = run(&mut sim);
    let f = r.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(f.sinks[0].words.iter().map(|(_, w)| w.get()).collect::<Vec<_>>(), [42]);
    for (i, word) in image.iter().enumerate() {
        assert_eq!(sim.core(CoreId(1)).ram(i), *word, "RAM[{i}] loaded through the port");
    }
    assert_eq!(sim.report().cores[1].port_fetches, 4, "four instruction words came through the port");
}

/// A core that executes what one port brings (a single live port, so the
/// direct engine takes each word on its lean path, as an instruction fetch
/// or as the literal an `@p` reads there) ends as on the reference engine.
#[test]
fn executing_from_one_port_is_the_same_on_both_engines() {
    let w = |ops: &[Opcode], field: u32| Bundle::new(ops, field).unwrap().emit().get();
    use Opcode::*;
    let values = [7u32, 0x3FFFF, 0, 12345, 99];
    let msg: String = values.iter().map(|v| format!("{} , {v} ,\n", w(&[FetchP, StoreB, Nop, Nop], 0))).collect();
    let feeder = format!(": main out b! ' msg a! {} for @+ !b unext jump rdlu\n: msg\n{msg}", 2 * values.len() - 1);
    let run_json = r#"{ "version": 1,
      "cores": [ { "core": 0, "role": "feeder", "program": "f.fs", "ports": { "out": "east" } },
                 { "core": 1, "role": "exec", "program": "x.fs", "ports": { "in": "west", "out": "south" } } ],
      "devices": [ { "name": "sink", "kind": "sink", "core": 1, "side": "south" } ] }"#;
    let mut sim = build(run_json, &[("f.fs", &feeder), ("x.fs", ": main out b! in >r ;")]);
    let (r, _) = run(&mut sim);
    let f = r.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(f.sinks[0].words.iter().map(|(_, w)| w.get()).collect::<Vec<_>>(), values);
    assert_eq!(sim.report().cores[1].port_fetches, values.len() as u64, "one instruction word a value came through the port");
    assert_eq!(sim.report().engine, "direct");
}

#[test]
fn io_status_shows_a_waiting_writer() {
    // Core 1 writes to core 0 (east of 0 = right) and waits; core 0 reads io
    // after a delay, sends it to the sink, then takes the word.
    let run_json = r#"{ "version": 1,
      "cores": [ { "core": 0, "role": "poll", "program": "p.fs", "ports": { "in": "east", "sink": "west" } },
                 { "core": 1, "role": "w", "program": "w.fs", "ports": { "out": "west" } } ],
      "devices": [ { "name": "sink", "kind": "sink", "core": 0, "side": "west" } ] }"#;
    let poll = ": main 9 for . unext io b! @b sink b! !b in b! @b sink b! !b";
    let mut sim = build(run_json, &[("p.fs", poll), ("w.fs", ": main 3 out b! !b")]);
    let (r, _) = run(&mut sim);
    let f = r.unwrap_or_else(|e| panic!("{e}"));
    let io = f.sinks[0].words[0].1.get();
    assert_eq!((io >> 15) & 1, 1, "Rw: the right neighbour is writing");
    assert_eq!((io >> 16) & 1, 1, "Rr-: the right neighbour is not reading");
    assert_eq!(f.sinks[0].words[1].1.get(), 3);
}

#[test]
fn mutual_read_is_a_deadlock_naming_both() {
    let run_json = two_cores("s40c18", "a.fs", "b.fs").replace("\"io\": \"east\", ", "");
    let mut sim = build(&run_json, &[("a.fs", ": main in b!\n@b"), ("b.fs", ": main in b! @b")]);
    let (r, _) = run(&mut sim);
    let Err(SimError::Deadlock(d)) = r else { panic!("expected a deadlock, got {r:?}") };
    assert_eq!(d.blocked.len(), 2);
    assert_eq!(d.cycles, [vec![CoreId(0), CoreId(1), CoreId(0)]]);
    let text = d.to_string();
    assert_eq!(
        text,
        "deadlock: 2 core(s) can never move\n  \
         core 0 (x0,y0) `left`: read on right (east, core 1) since step 2 (3200 ps) at a.fs:2:1 `@b`\n  \
         core 1 (x1,y0) `right`: read on right (west, core 0) since step 2 (3200 ps) at b.fs:1:14 `: main in b! @b`\n  \
         wait-for cycle: 0 -> 1 -> 0"
    );
}

#[test]
fn busy_loop_hits_the_step_limit() {
    let run_json = r#"{ "version": 1, "step-limit": 1000,
      "cores": [ { "core": 0, "role": "spin", "program": "s.fs" } ] }"#;
    let mut sim = build(run_json, &[("s.fs", ": main begin again")]);
    let (r, _) = run(&mut sim);
    assert_eq!(r.unwrap_err(), SimError::StepLimit { steps: 1000, time: Picos(1_600_000) });
}

/// Sources whose second word comes 1000 s after the first (past the 2^48 ps
/// a run can simulate) end the run at the largest step limit allowed, as a
/// step limit; one step more is refused before anything runs. Two cores wait
/// so that a wake-up past the horizon is queued behind another.
#[test]
fn step_limits_end_at_the_horizon() {
    let run_json = |limit: u64| {
        format!(
            r#"{{ "version": 1, "step-limit": {limit},
  "cores": [ {{ "core": 0, "role": "a", "program": "r.fs", "ports": {{ "in": "west" }} }},
             {{ "core": 8, "role": "b", "program": "r.fs", "ports": {{ "in": "west" }} }} ],
  "devices": [ {{ "name": "slow-a", "kind": "source", "core": 0, "side": "west",
                 "rate-bps": 1, "bits-per-word": 1000, "words": [1, 2] }},
               {{ "name": "slow-b", "kind": "source", "core": 8, "side": "west",
                 "rate-bps": 1, "bits-per-word": 1001, "words": [1, 2] }} ] }}"#
        )
    };
    let program = [("r.fs", ": main in b! @b @b")];
    let max = ((1u64 << 48) - 2) / 1600;
    let mut sim = build(&run_json(max), &program);
    let (r, ev) = run(&mut sim);
    assert_eq!(r.unwrap_err(), SimError::StepLimit { steps: max, time: Picos(max * 1600) });
    assert_eq!(ev.transfers().len(), 2, "only the first word of each source");
    let files = crate::support::Mem(program.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
    let loaded = s40_mapping::load_run("big.json", &run_json(max + 1), &files).unwrap();
    let err = loaded.builder.build().unwrap_err().to_string();
    assert_eq!(err, format!("step limit {} is past what one run can simulate: at most {max} steps (2^48 ps) with this profile", max + 1));
}

#[test]
fn time_accounting_adds_up_for_every_core() {
    let mut sim = crate::demo::demo();
    sim.run(&mut s40_engine::NoObserver).unwrap();
    let r = sim.report();
    for c in &r.cores {
        assert_eq!(c.active_ps + c.suspended_ps + c.idle_ps, r.end_ps, "core {}", c.id);
    }
    let idle = r.cores.iter().filter(|c| c.role.is_none()).count();
    assert_eq!(idle, 36);
}

#[test]
fn same_inputs_same_event_stream() {
    let mut a = crate::demo::demo();
    let mut b = crate::demo::demo();
    let (ra, ea) = run(&mut a);
    let (rb, eb) = run(&mut b);
    assert_eq!(ea.0, eb.0);
    assert_eq!(ra, rb);
    assert_eq!(a.fingerprint(), b.fingerprint());
    assert_eq!(a.report(), b.report());
}


const SPIN: &str = r#"{ "version": 1, "step-limit": 10000000000, "cores": [ { "core": 0, "role": "spin", "program": "s.fs" } ] }"#;

/// A core that computes without touching a port posts no events, yet the
/// interrupt flag stops it within milliseconds, and the run can go on after.
#[test]
fn an_interrupt_stops_a_core_that_never_touches_a_port() {
    for engine in [s40_engine::Engine::Direct, s40_engine::Engine::Reference] {
        interrupt_stops_a_computing_core(engine);
    }
}

/// Run `sim` with an interrupt flag set 100 ms in: how it ended, and how
/// long after the flag.
fn run_interrupted(sim: &mut s40_engine::Simulation) -> (SimError, std::time::Duration) {
    use std::sync::atomic::{AtomicBool, Ordering};
    let flag = std::sync::Arc::new(AtomicBool::new(false));
    sim.set_interrupt(flag.clone());
    let setter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(100));
        flag.store(true, Ordering::Relaxed);
        std::time::Instant::now()
    });
    let err = sim.run(&mut s40_engine::NoObserver).unwrap_err();
    let stopped = std::time::Instant::now();
    (err, stopped.duration_since(setter.join().unwrap()))
}

fn interrupt_stops_a_computing_core(engine: s40_engine::Engine) {
    use std::sync::atomic::AtomicBool;
    let mut sim = build(SPIN, &[("s.fs", ": main begin again")]);
    sim.set_engine(engine);
    let (err, after) = run_interrupted(&mut sim);
    assert!(matches!(err, SimError::Interrupted { time } if time > Picos::ZERO), "{err}");
    assert!(after < std::time::Duration::from_millis(500), "stopped {after:?} after the flag");
    let ops = sim.report().ops;
    assert!(ops > 0);
    // The continuation is queued: the core goes on where it stopped.
    let mut sim2 = sim.clone();
    let flag = std::sync::Arc::new(AtomicBool::new(true));
    sim2.set_interrupt(flag);
    assert!(matches!(sim2.run(&mut s40_engine::NoObserver), Err(SimError::Interrupted { .. })));
    assert!(sim2.report().ops > ops, "the continued run retired more opcodes");
}

/// A core that trades with a device alone (here an endless writer into a
/// sink, which always takes) is stopped by the interrupt flag as quickly.
#[test]
fn an_interrupt_stops_a_core_that_only_feeds_a_sink() {
    let run_json = r#"{ "version": 1, "step-limit": 10000000000,
      "cores": [ { "core": 0, "role": "writer", "program": "w.fs", "ports": { "out": "west" } } ],
      "devices": [ { "name": "sink", "kind": "sink", "core": 0, "side": "west" } ] }"#;
    for engine in [s40_engine::Engine::Direct, s40_engine::Engine::Reference] {
        let mut sim = build(run_json, &[("w.fs", ": main out b! begin dup !b again")]);
        sim.set_engine(engine);
        let (err, after) = run_interrupted(&mut sim);
        assert!(matches!(err, SimError::Interrupted { .. }), "{engine:?}: {err}");
        assert!(after < std::time::Duration::from_millis(500), "{engine:?}: stopped {after:?} after the flag");
        assert!(sim.transfers() > 0);
    }
}

/// Slicing a computing core to look at the flag changes nothing it computes.
#[test]
fn an_unset_interrupt_flag_changes_nothing() {
    let prog = [("s.fs", ": main 0 begin 1 + dup -if drop ; then again")];
    let limited = SPIN.replace("10000000000", "5000000");
    for engine in [s40_engine::Engine::Direct, s40_engine::Engine::Reference] {
        let mut plain = build(&limited, &prog);
        plain.set_engine(engine);
        let a = plain.run(&mut s40_engine::NoObserver);
        let mut flagged = build(&limited, &prog);
        flagged.set_engine(engine);
        flagged.set_interrupt(std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)));
        let b = flagged.run(&mut s40_engine::NoObserver);
        assert_eq!(a, b);
        assert_eq!(plain.report(), flagged.report());
    }
}

/// A rate so slow its interval passes the clock gives one word, then none:
/// the sums saturate instead of wrapping round to "all at once".
#[test]
fn an_absurdly_slow_source_saturates_instead_of_wrapping() {
    let run_json = r#"{ "version": 1, "step-limit": 100000,
  "cores": [ { "core": 0, "role": "r", "program": "r.fs", "ports": { "in": "west", "out": "south" } } ],
  "devices": [ { "name": "slow", "kind": "source", "core": 0, "side": "west", "rate-bps": 1e-300, "words": [1, 2, 3] },
               { "name": "out", "kind": "sink", "core": 0, "side": "south" } ] }"#;
    let mut sim = build(run_json, &[("r.fs", ": main in b! out a! begin @b ! again")]);
    let (r, ev) = run(&mut sim);
    assert!(matches!(r, Err(SimError::StepLimit { steps: 100_000, .. })), "{r:?}");
    assert_eq!(ev.transfers().len(), 2, "word 0 in and out, then nothing");
    assert_eq!(sim.sinks()[0].words.len(), 1);
}

/// A run stopped by its step limit reports the limit as its end, the same
/// number the error gives.
#[test]
fn a_step_limit_stop_reports_the_limit() {
    let mut sim = build(&SPIN.replace("10000000000", "1000"), &[("s.fs", ": main begin again")]);
    let (r, _) = run(&mut sim);
    assert_eq!(r.unwrap_err(), SimError::StepLimit { steps: 1000, time: Picos(1_600_000) });
    let rep = sim.report();
    assert_eq!((rep.steps, rep.end_ps), (1000, 1_600_000));
    assert!(rep.cores[0].activity <= 1.0);
}

/// Profiles whose costs would hang or overflow a run are refused at build,
/// however the profile was made.
#[test]
fn the_builder_refuses_zero_and_absurd_costs() {
    let mut p = s40_engine::ChipProfile::default_profile();
    p.classes.alu.ps = 0;
    let e = s40_engine::ChipBuilder::new(p).build().unwrap_err().to_string();
    assert!(e.contains("`classes.alu.ps`: 0 ps"), "{e}");
    let mut p = s40_engine::ChipProfile::default_profile();
    p.classes.unext.fj = 1 << 63;
    let e = s40_engine::ChipBuilder::new(p).build().unwrap_err().to_string();
    assert!(e.contains("`classes.unext.fj`"), "{e}");
    let zero = s40_engine::CostTable::from_classes([Picos(0); 4], [s40_engine::Femtojoules(0); 4]);
    let e = s40_engine::ChipBuilder::new(s40_engine::ChipProfile::default_profile()).core_costs(CoreId(3), zero).build().unwrap_err().to_string();
    assert!(e.contains("core 3 costs"), "{e}");
}

/// Another grid under a placed chip is refused: its programs were assembled
/// for the first grid's port parity.
#[test]
fn a_profile_with_another_grid_is_refused() {
    let mut p = s40_engine::ChipProfile::default_profile();
    p.grid = s40_engine::Grid { columns: 10, rows: 4 };
    let e = s40_engine::ChipBuilder::new(s40_engine::ChipProfile::default_profile()).with_profile(p).unwrap_err().to_string();
    assert!(e.contains("has a 10x4 grid, but the programs were placed and routed on 8x5"), "{e}");
}

/// A trap is the same error, at the same site and time, on both engines
/// (the direct one hands the run over to report the first in time order).
#[test]
fn a_trap_is_the_same_on_both_engines() {
    let run_json = two_cores("s40c18", "a.fs", "b.fs").replace("\"io\": \"east\", ", "");
    let mut sim = build(&run_json, &[("a.fs", ": main 3 out b! !b 0x100 a! @"), ("b.fs", ": main in b! @b 0x80 a! !")]);
    let (r, _) = run(&mut sim);
    let Err(SimError::Trap { trap, .. }) = &r else { panic!("expected a trap, got {r:?}") };
    assert_eq!(trap.to_string(), "access to undefined I/O address 0x100", "both resume at the transfer's end, the writer first");
    assert!(sim.report().engine.contains("trapped"), "{}", sim.report().engine);
}

/// The stereo frame and the demo run on the direct engine to the end: no
/// access of theirs needs global time order.
#[test]
fn the_shipped_pipelines_never_hand_over() {
    let mut sim = crate::demo::demo();
    sim.run(&mut s40_engine::NoObserver).unwrap();
    assert_eq!(sim.engine_ran(), Some(&s40_engine::Ran::Direct));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stereo");
    let name = "sad-synthetic-wta.json";
    let text = std::fs::read_to_string(root.join(name)).unwrap();
    let files = s40_mapping::Folder { base: root.clone() };
    let input = s40_mapping::InputFile::parse(name, text).unwrap();
    let exp = s40_scenarios::Experiment::load(&input, s40_scenarios::Inputs::new(&files, &root), &s40_scenarios::Kinds::builtin()).unwrap();
    let m = exp.run().unwrap();
    assert!(m.stop.is_none() && m.mismatch.is_none());
    assert_eq!(m.report.engine, "direct");
}

/// An observer that needs events in time order gets them from the reference
/// engine, and the report says so.
#[test]
fn an_ordered_observer_runs_on_the_reference_engine() {
    let mut sim = crate::demo::demo();
    let (r, ev) = crate::support::run(&mut crate::demo::demo());
    let mut log = crate::support::Events::default();
    assert_eq!(sim.run(&mut log), r);
    assert_eq!(log.0, ev.0);
    assert_eq!(sim.report().engine, "reference (the direct engine handed over: an observer takes events in time order only)");
}
