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
         core 0 (x0,y0) `left`: read on right (east, core 1) since step 2 (3200 ps) at a.fs:2 `@b`\n  \
         core 1 (x1,y0) `right`: read on right (west, core 0) since step 2 (3200 ps) at b.fs:1 `: main in b! @b`\n  \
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

