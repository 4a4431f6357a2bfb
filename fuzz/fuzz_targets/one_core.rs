//! Fuzz target `one_core`: a random RAM image and entry point on the only
//! core of a 1x1 chip, with a source and a sink on two sides each, run to a
//! small step limit twice: the run must end (finished, deadlock, step limit
//! or trap) and both runs must agree.
//!
//! Input: entry (2 bytes), source interval (1), sink interval (1), RAM words
//! (1: count, then 3 bytes a word), then source words (3 bytes each).
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_engine::{ChipBuilder, CoreId, CoreSetup, DeviceKind, DeviceSetup, Picos, Side};
use s40_fuzz::{profile, run_twice, words, ONE_CORE_PROFILE};

fuzz_target!(|data: &[u8]| {
    let Some((head, rest)) = data.split_first_chunk::<5>() else { return };
    let entry = u16::from_le_bytes([head[0], head[1]]);
    let source_interval = Picos(u64::from(head[2]) * 400);
    let sink_interval = Picos(u64::from(head[3]) * 400);
    let n = usize::from(head[4] % 65);
    let (ram, stream) = rest.split_at((n * 3).min(rest.len()));
    let image = words(ram, n);
    let stream = words(stream, 32);
    let core = CoreId(0);
    let source = |name: &str, side, words| DeviceSetup {
        name: name.into(),
        core,
        side,
        kind: DeviceKind::Source { words, interval: source_interval, start: Picos::ZERO },
    };
    let sink = |name: &str, side| DeviceSetup { name: name.into(), core, side, kind: DeviceKind::Sink { interval: sink_interval } };
    let builder = ChipBuilder::new(profile(ONE_CORE_PROFILE))
        .step_limit(2_000)
        .core(CoreSetup { core, role: "fuzz".into(), image, entry, source: None })
        .device(source("west-in", Side::West, stream.clone()))
        .device(source("north-in", Side::North, stream.iter().rev().copied().collect()))
        .device(sink("east-out", Side::East))
        .device(sink("south-out", Side::South));
    assert!(run_twice(builder).is_some(), "a valid one-core chip was refused");
});
