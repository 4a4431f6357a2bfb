//! The direct engine against the reference engine: random small networks
//! (relays, computing cores, multiport readers and writers, io pollers,
//! cores that deadlock or trap, random device rates and step limits), on one
//! chip and across a SerDes link between two chips at random word times (the
//! board also on two threads, a chip each), end the same way with the same
//! report, fingerprint, sink logs and utilisation on both; and cut at any
//! step and handed to the reference engine there, they go on as from step 0;
//! networks that compute long between words end alike on native code.

use crate::support::same_on_both;
use proptest::prelude::*;
use s40_engine::{ChipBuilder, ChipProfile, CoreId, Engine, NoObserver, Observer, Picos, Side, SimEvent};
use s40_reports::plots::Utilisation;

use crate::support::{QUAD, SNAKE};

/// What a core of the pipeline runs; `d` is a delay loop count.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Relay,
    Delay(u8),
    Compute(u8),
    /// Sends its io status before each word it passes on.
    IoPoll,
    /// Reads from its input and output sides at once.
    MultiRead,
    /// Writes to its output and input sides at once.
    MultiWrite,
    /// Reads one word, then writes back to where it came from.
    WriteBack,
    /// Passes one word on, then reads an undefined I/O address.
    Trap,
    /// Computes `d` rounds of a loop before passing each word on.
    Loop(u8),
}

impl Kind {
    fn source(self) -> String {
        match self {
            Kind::Relay => ": main in b! out a! begin @b ! again".into(),
            Kind::Delay(d) => format!(": main in b! out a! begin @b {d} for . unext ! again"),
            Kind::Compute(d) => format!(": main in b! out a! begin @b dup + {d} for 2* unext ! again"),
            Kind::IoPoll => ": main out a! begin io b! @b ! in b! @b ! again".into(),
            Kind::MultiRead => ": main both b! out a! begin @b ! again".into(),
            Kind::MultiWrite => ": main in b! both a! begin @b ! again".into(),
            Kind::WriteBack => ": main in b! @b !b".into(),
            Kind::Trap => ": main in b! out a! @b ! 0x100 a! @".into(),
            Kind::Loop(d) => format!(": main in b! out a! begin @b {d} for dup xor inv 2* next ! again"),
        }
    }
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        3 => Just(Kind::Relay),
        3 => (0u8..40).prop_map(Kind::Delay),
        2 => (0u8..20).prop_map(Kind::Compute),
        1 => Just(Kind::IoPoll),
        1 => Just(Kind::MultiRead),
        1 => Just(Kind::MultiWrite),
        1 => Just(Kind::WriteBack),
        1 => Just(Kind::Trap),
    ]
}

fn chip(kinds: &[Kind], words: usize, source_ps: u64, sink_ps: u64, step_limit: u64) -> ChipBuilder {
    let profile = ChipProfile::from_json("quad.json", QUAD).unwrap();
    pipeline(ChipBuilder::new(profile).step_limit(step_limit), &SNAKE, kinds, words, (source_ps, sink_ps))
}

/// `b` with `kinds` on the cores of `snake` ([`crate::support::pipeline`]).
fn pipeline(b: ChipBuilder, snake: &[(u16, Side, Side)], kinds: &[Kind], words: usize, rates: (u64, u64)) -> ChipBuilder {
    let stages: Vec<(String, String)> = kinds.iter().map(|k| (format!("{k:?}"), k.source())).collect();
    crate::support::pipeline(b, snake, &stages, words, rates)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Cut at a random step, the network goes on as from step 0 too.
    #[test]
    fn random_networks_run_the_same_on_both_engines(
        kinds in proptest::collection::vec(kind(), 4),
        words in 1usize..30,
        source_ps in 0u64..20_000,
        sink_ps in 0u64..30_000,
        step_limit in prop_oneof![Just(1_000_000u64), 20u64..400],
        step in 1u64..300,
    ) {
        let b = chip(&kinds, words, source_ps, sink_ps, step_limit);
        let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
        let mut direct = b.clone().build().unwrap();
        // The utilisation bins are built from the suspensions the events tell.
        let (mut seen_ref, mut seen_direct) = (Utilisation::new(4, Picos(8000)), Utilisation::new(4, Picos(8000)));
        let want = reference.run(&mut seen_ref);
        let got = direct.run(&mut seen_direct);
        same_on_both(&want, &reference, &got, &direct);
        prop_assert_eq!(direct.words_met_in_runs(), 0, "an observer told events sees every word");
        // Told no events, the direct engine moves words inside a core's run.
        let mut quiet = b.clone().build().unwrap();
        let got = quiet.run(&mut NoObserver);
        same_on_both(&want, &reference, &got, &quiet);
        let end = Picos(reference.report().end_ps);
        prop_assert_eq!(seen_direct.finish(end), seen_ref.finish(end));
        let taken = cut_runs_on(&b, step.min(step_limit))?;
        if kinds.iter().all(|k| matches!(k, Kind::Relay | Kind::Delay(_) | Kind::Compute(_))) {
            prop_assert!(taken, "a point-to-point chip is always cut");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Networks whose cores compute long between words get native code on
    /// the direct engine, and end as on the reference engine and as on the
    /// direct engine's interpreter alone, at any step limit.
    #[test]
    fn cores_on_native_code_run_as_on_the_interpreter(
        kinds in proptest::collection::vec(prop_oneof![1 => Just(Kind::Relay), 3 => (20u8..60).prop_map(Kind::Loop)], 4),
        words in 100usize..300,
        source_ps in 0u64..20_000,
        sink_ps in 0u64..30_000,
        step_limit in prop_oneof![Just(100_000_000u64), 2_000u64..200_000],
    ) {
        let b = chip(&kinds, words, source_ps, sink_ps, step_limit);
        let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
        let mut native = b.clone().build().unwrap();
        let mut interpreted = b.clone().build().unwrap();
        interpreted.set_native(false);
        let want = reference.run(&mut NoObserver);
        let got = native.run(&mut NoObserver);
        same_on_both(&want, &reference, &got, &native);
        let got = interpreted.run(&mut NoObserver);
        same_on_both(&want, &reference, &got, &interpreted);
        prop_assert_eq!(interpreted.native_cores(), 0);
        if step_limit == 100_000_000 && kinds.iter().any(|k| matches!(k, Kind::Loop(_))) {
            prop_assert!(native.native_cores() > 0, "no core got native code");
        }
    }
}

/// The events a run tells, in the order it tells them.
#[derive(Debug, Default)]
struct Told(Vec<SimEvent>);

impl Observer for Told {
    fn on_event(&mut self, event: &SimEvent) {
        self.0.push(*event);
    }
}

/// When an event happened: a suspension's time, a transfer's start.
fn at(e: &SimEvent) -> Picos {
    match *e {
        SimEvent::Suspend { time, .. } => time,
        SimEvent::Transfer { start, .. } => start,
    }
}

/// Cut `b` at step `step` ([`s40_engine::Simulation::cut_at`]) and run it on:
/// where the cut is taken, the run ends as the reference engine's from step
/// 0, and tells the events that one tells from the cut on, in its order.
/// Returns whether the cut was taken.
fn cut_runs_on(b: &ChipBuilder, step: u64) -> Result<bool, TestCaseError> {
    let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
    let mut all = Told::default();
    let want = reference.run(&mut all);
    let mut cut = b.clone().build().unwrap();
    let from = Picos(step * b.profile().step_ps);
    if cut.cut_at(from).is_err() {
        return Ok(false);
    }
    let mut after = Told::default();
    let got = cut.run(&mut after);
    same_on_both(&want, &reference, &got, &cut);
    let tail: Vec<SimEvent> = all.0.into_iter().filter(|e| at(e) >= from).collect();
    prop_assert_eq!(after.0, tail);
    Ok(true)
}

/// A trap right after a word from a source or into a sink is the same trap
/// on both engines.
#[test]
fn a_trap_after_a_device_transfer_is_the_same_on_both() {
    for kinds in [[Kind::Trap, Kind::Relay, Kind::Relay, Kind::Relay], [Kind::Relay, Kind::Relay, Kind::Relay, Kind::Trap]] {
        let b = chip(&kinds, 3, 1000, 1000, 1_000_000);
        let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
        let mut direct = b.build().unwrap();
        let want = reference.run(&mut NoObserver);
        assert!(matches!(want, Err(s40_engine::SimError::Trap { .. })), "{want:?}");
        let got = direct.run(&mut NoObserver);
        same_on_both(&want, &reference, &got, &direct);
    }
}

/// Point-to-point networks never hand over, and the report says which engine ran.
#[test]
fn point_to_point_networks_stay_on_the_direct_engine() {
    for kinds in [[Kind::Relay; 4], [Kind::Delay(9), Kind::Compute(3), Kind::Relay, Kind::Delay(30)]] {
        let mut sim = chip(&kinds, 25, 3000, 8000, 1_000_000).build().unwrap();
        let f = sim.run(&mut NoObserver).unwrap();
        assert_eq!(f.sinks[0].words.len(), 25);
        assert_eq!(sim.report().engine, "direct");
    }
    let mut sim = chip(&[Kind::Relay, Kind::IoPoll, Kind::Relay, Kind::Relay], 5, 0, 0, 1_000_000).build().unwrap();
    sim.run(&mut NoObserver).unwrap();
    assert_eq!(sim.report().engine, "reference (the direct engine handed over: core 1 (x1,y0) (IoPoll) reads io status)");
}

/// The pipeline over a board of two quad chips joined by SerDes a:1 - b:0:
/// source west of a:0, then a:0 -> a:1 -> (SerDes) -> b:0 -> b:1 -> b:3 -> b:2,
/// sink west of b:2 (board ids: chip b's core i is 4 + i). A SerDes sits on
/// its core's first outward side: east of a:1, south of b:0.
const BOARD_SNAKE: [(u16, Side, Side); 6] = [
    (0, Side::West, Side::East),
    (1, Side::West, Side::East),
    (4, Side::South, Side::East),
    (5, Side::West, Side::North),
    (7, Side::South, Side::West),
    (6, Side::East, Side::West),
];

fn board(kinds: &[Kind], words: usize, (source_ps, sink_ps, serdes_ps): (u64, u64, u64), step_limit: u64) -> ChipBuilder {
    let text = QUAD.replace("\"suspended-nw\": 100.0", &format!("\"suspended-nw\": 100.0, \"serdes-cores\": [0, 1], \"serdes\": {{ \"word-ps\": {serdes_ps}, \"latency-ps\": 700, \"fj-per-word\": 5000 }}"));
    let profile = ChipProfile::from_json("quad-serdes.json", &text).unwrap();
    let b = ChipBuilder::new(profile).step_limit(step_limit).board(vec!["a".into(), "b".into()], &[(CoreId(1), CoreId(4))]);
    pipeline(b, &BOARD_SNAKE, kinds, words, (source_ps, sink_ps))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_boards_run_the_same_on_both_engines(
        kinds in proptest::collection::vec(kind(), 6),
        words in 1usize..30,
        source_ps in 0u64..20_000,
        sink_ps in 0u64..30_000,
        serdes_ps in 1u64..40_000,
        step_limit in prop_oneof![Just(1_000_000u64), 20u64..400],
        step in 1u64..300,
    ) {
        let b = board(&kinds, words, (source_ps, sink_ps, serdes_ps), step_limit);
        let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
        // On two threads, a chip each: every word between them goes through the mailbox.
        let mut two = b.clone().threads(2).build().unwrap();
        let mut direct = b.clone().build().unwrap();
        let (mut seen_ref, mut seen_direct) = (Utilisation::new(8, Picos(8000)), Utilisation::new(8, Picos(8000)));
        let want = reference.run(&mut seen_ref);
        let got = direct.run(&mut seen_direct);
        same_on_both(&want, &reference, &got, &direct);
        prop_assert_eq!(direct.words_met_in_runs(), 0, "an observer told events sees every word");
        // Told no events, the direct engine moves words inside a core's run.
        let mut quiet = b.clone().build().unwrap();
        let got = quiet.run(&mut NoObserver);
        same_on_both(&want, &reference, &got, &quiet);
        prop_assert_eq!(direct.chip_reports(), reference.chip_reports().into_iter().map(|mut r| { r.engine = direct.report().engine; r }).collect::<Vec<_>>());
        let end = Picos(reference.report().end_ps);
        prop_assert_eq!(seen_direct.finish(end), seen_ref.finish(end));
        let threaded = two.run(&mut NoObserver);
        same_on_both(&want, &reference, &threaded, &two);
        prop_assert_eq!(two.chip_reports(), reference.chip_reports().into_iter().map(|mut r| { r.engine = two.report().engine; r }).collect::<Vec<_>>());
        // Where one thread stayed direct, two did too.
        if direct.report().engine == "direct" {
            prop_assert_eq!(two.report().engine, "direct on 2 threads");
        }
        cut_runs_on(&b, step.min(step_limit))?;
    }
}

/// Relays all the way: every word crosses the SerDes link, and words reach
/// the sink a SerDes word plus the relay loop on a:1 apart (its `@b`, a
/// memory-class cost, and `again`, a control-class cost, 5,100 ps each).
#[test]
fn a_relay_board_moves_every_word_over_serdes() {
    let mut sim = board(&[Kind::Relay; 6], 10, (0, 0, 30_000), 1_000_000).build().unwrap();
    let f = sim.run(&mut NoObserver).unwrap();
    assert_eq!(f.sinks[0].words.len(), 10);
    assert_eq!(sim.chip_reports()[0].serdes_words, 10);
    assert_eq!(sim.report().engine, "direct");
    let gap = (f.sinks[0].words[9].0 - f.sinks[0].words[8].0).0;
    assert_eq!(gap, 30_000 + 700 + 5_100 + 5_100);
}
/// Relays between a source and a sink slower than they are, cut at every
/// step of the run: each cut goes on as from step 0, among them cuts where
/// the first core waits for the source's next word and the last for the
/// sink to take one.
#[test]
fn a_relay_chain_cut_at_every_step_goes_on_as_from_step_0() {
    let b = chip(&[Kind::Relay; 4], 10, 19_000, 25_000, 1_000_000);
    let mut whole = b.clone().build().unwrap();
    whole.run(&mut NoObserver).unwrap();
    let (mut on_source, mut on_sink) = (0, 0);
    for step in 1..=whole.report().steps {
        assert!(cut_runs_on(&b, step).unwrap(), "step {step}: not cut");
        let cores = b.clone().build().unwrap().cut_at(Picos(step * 1600)).unwrap();
        on_source += usize::from(matches!(cores[0].waiting, Some((_, s40_core::PortRequest::Read { .. }))));
        on_sink += usize::from(matches!(cores[2].waiting, Some((_, s40_core::PortRequest::Write { .. }))));
    }
    assert!(on_source > 5 && on_sink > 5, "cuts with a core waiting on the source: {on_source}, on the sink: {on_sink}");
}

/// Told no events, a relay chain moves words inside the cores' runs (a
/// core meeting a partner already parked goes on in its run), and ends as
/// when told every event and as on the reference engine; told events, it
/// moves none that way.
#[test]
fn words_met_inside_a_run_end_as_words_met_between_runs() {
    let b = chip(&[Kind::Relay, Kind::Delay(3), Kind::Relay, Kind::Relay], 2_000, 0, 0, 1_000_000);
    let mut reference = b.clone().engine(Engine::Reference).build().unwrap();
    let want = reference.run(&mut NoObserver);
    let mut quiet = b.clone().build().unwrap();
    let got = quiet.run(&mut NoObserver);
    same_on_both(&want, &reference, &got, &quiet);
    let mut told = b.clone().build().unwrap();
    let got = told.run(&mut Told::default());
    same_on_both(&want, &reference, &got, &told);
    assert_eq!(told.words_met_in_runs(), 0);
    // Of some 10,000 words, the core-to-core ones met where the partner was parked.
    assert!(quiet.words_met_in_runs() > 2_000, "{} of {} words", quiet.words_met_in_runs(), quiet.transfers());
}

/// An observer that ignores events and keeps the progress times told.
#[derive(Debug, Default)]
struct Progress {
    events: u64,
    times: Vec<Picos>,
}

impl Observer for Progress {
    fn on_event(&mut self, _: &SimEvent) {
        self.events += 1;
    }

    fn any_order(&self) -> bool {
        true
    }

    fn ignores_events(&self) -> bool {
        true
    }

    fn on_progress(&mut self, time: Picos) {
        self.times.push(time);
    }
}

/// An observer that ignores events is told none on either engine, and is
/// told progress now and then (every 4,096 cores or events handled), with
/// times within the run: in order on the reference engine.
#[test]
fn an_observer_that_ignores_events_is_told_progress_only() {
    let b = chip(&[Kind::Relay, Kind::Delay(3), Kind::Relay, Kind::Relay], 20_000, 0, 0, 1_000_000);
    for engine in [Engine::Direct, Engine::Reference] {
        let mut sim = b.clone().engine(engine).build().unwrap();
        let mut seen = Progress::default();
        sim.run(&mut seen).unwrap();
        let end = Picos(sim.report().end_ps);
        assert_eq!(seen.events, 0, "{engine:?}");
        // 20,000 words through 4 cores to a sink: some 100,000 transfers, in
        // some 57,000 cores handled on the direct engine.
        assert!(seen.times.len() >= 10, "{engine:?}: {} progress times", seen.times.len());
        assert!(seen.times.iter().all(|&t| t <= end), "{engine:?}");
        if engine == Engine::Reference {
            assert!(seen.times.windows(2).all(|w| w[0] <= w[1]));
        }
    }
}
