//! Fuzz target `grid2x2`: random RAM images and entry points on the four
//! cores of a 2x2 chip (every core an edge core), with up to two sources and
//! two sinks, run to a small step limit twice: the run must end (finished,
//! deadlock, step limit or trap) and both runs must agree.
//!
//! Input: four entries (2 bytes each), four RAM word counts (1 byte each),
//! which devices to attach (1 byte, one bit each), device interval (1), then
//! the RAM words of cores 0 to 3 (3 bytes a word), then source words.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_engine::{ChipBuilder, CoreId, CoreSetup, DeviceKind, DeviceSetup, Picos, Side};
use s40_fuzz::{profile, run_twice, words, QUAD_PROFILE};

fuzz_target!(|data: &[u8]| {
    let Some((head, mut rest)) = data.split_first_chunk::<14>() else { return };
    let interval = Picos(u64::from(head[13]) * 300);
    let mut builder = ChipBuilder::new(profile(QUAD_PROFILE)).step_limit(2_000);
    for k in 0..4 {
        let entry = u16::from_le_bytes([head[2 * k], head[2 * k + 1]]);
        let n = usize::from(head[8 + k] % 65);
        let (ram, tail) = rest.split_at((n * 3).min(rest.len()));
        rest = tail;
        let core = CoreId(k as u16);
        builder = builder.core(CoreSetup { core, role: format!("fuzz{k}"), image: words(ram, n), entry, source: None });
    }
    let stream = words(rest, 32);
    let devices = [
        (0, Side::West, Some(stream.clone())),
        (1, Side::South, Some(stream.iter().rev().copied().collect())),
        (3, Side::East, None),
        (2, Side::North, None),
    ];
    for (bit, (core, side, words)) in devices.into_iter().enumerate() {
        if head[12] & (1 << bit) == 0 {
            continue;
        }
        let kind = match words {
            Some(words) => DeviceKind::Source { words, interval, start: Picos::ZERO },
            None => DeviceKind::Sink { interval },
        };
        builder = builder.device(DeviceSetup { name: format!("dev{bit}"), core: CoreId(core), side, kind });
    }
    assert!(run_twice(builder).is_some(), "a valid 2x2 chip was refused");
});
