//! Unit tests: a cursor's stores and steps, the stops it meets, the session's parsing.

use crate::cursor::{Cursor, Ended};
use crate::stops::{Condition, Cmp, Goal, Met, Place, Reg, Stops};
use s40_asm::{assemble, Symbols};
use s40_core::{Core, CostTable, Femtojoules, Picos};
use s40_engine::{CoreId, SourceMap};

/// Every opcode 1 ns: times count opcodes.
fn costs() -> CostTable {
    CostTable::from_classes([Picos(1000); 4], [Femtojoules(0); 4])
}

fn cursor(src: &str) -> (Cursor, SourceMap) {
    let p = assemble("t.fs", src, &Symbols::default()).unwrap();
    let map = SourceMap {
        file: "t.fs".into(),
        slots: p.slot_lines.clone(),
        cols: p.slot_cols.clone(),
        data: p.kinds.iter().map(|k| k.is_some_and(|k| k != s40_asm::WordKind::Code)).collect(),
        text: src.lines().map(str::to_string).collect(),
    };
    (Cursor::new(Core::with_program(&p.image(), p.entry), Picos::ZERO, [0; 32]), map)
}

/// The RAM word each store opcode wrote, whichever register addressed it.
#[test]
fn a_cursor_knows_the_word_each_store_wrote() {
    let (mut cur, _) = cursor(": main 0x30 a! 7 ! 0x31 a! 1 !+ 0x39 b! 2 !b  begin again");
    let mut stores = vec![];
    let end = cur.run(&costs(), Picos(40_000), false, &mut |k| {
        if let Some(w) = k.last_store {
            stores.push((w, k.core.ram(w).get()));
        }
        false
    });
    assert_eq!(end, Ended::Reached);
    stores.dedup();
    assert_eq!(stores, vec![(0x30, 7), (0x31, 1), (0x39, 2)]);
}

/// A step goal counts opcodes; a time bound stops before the opcode that
/// starts at it.
#[test]
fn steps_and_time_bounds_count_opcodes() {
    let (mut cur, _) = cursor(": main begin 1 drop again");
    let mut stops = Stops::default();
    stops.step = Some((CoreId(0), Goal::Opcodes(5)));
    let mut met = None;
    let end = cur.run(&costs(), Picos(u64::MAX), false, &mut |k| {
        met = stops.met(CoreId(0), k, false);
        met.is_some()
    });
    assert_eq!((end, met, cur.opcodes(), cur.now), (Ended::Stopped, Some(Met::Step), 5, Picos(5000)));
    let end = cur.run(&costs(), Picos(8000), false, &mut |_| false);
    assert_eq!((end, cur.opcodes(), cur.now), (Ended::Reached, 8, Picos(8000)));
}

/// A line breakpoint stops on entering the line, not at each of its
/// opcodes nor each round of a loop within it; a word breakpoint stops
/// every time the word starts.
#[test]
fn a_line_stops_on_entry_and_a_word_each_time() {
    let src = ": main\n  begin\n    3 for 2* unext\n    dup dup drop drop\n  again";
    let (start, map) = cursor(src);
    let sites = |line: u32| -> Vec<(usize, u8)> {
        map.slots.iter().enumerate().filter(|(a, _)| !map.data[*a]).flat_map(|(a, s)| s.iter().enumerate().filter(move |(_, l)| **l == Some(line)).map(move |(k, _)| (a, k as u8))).collect()
    };
    let hits = |place: Place| {
        let mut stops = Stops::default();
        stops.add(place, vec![], String::new());
        let mut cur = start.clone();
        let mut times = vec![];
        let mut skip = false;
        while cur.now < Picos(60_000) {
            if cur.run(&costs(), Picos(60_000), std::mem::take(&mut skip), &mut |k| stops.met(CoreId(0), k, false).is_some()) == Ended::Stopped {
                times.push(cur.now.0 / 1000);
                skip = true;
            }
        }
        times
    };
    let line3 = hits(Place::Code { core: CoreId(0), at: sites(3), entry: true });
    let line4 = hits(Place::Code { core: CoreId(0), at: sites(4), entry: true });
    // One stop a round of `begin ... again`, for each line.
    assert!(line3.len() >= 3 && line3.len() == line4.len(), "{line3:?} {line4:?}");
    let rounds: Vec<u64> = line3.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(rounds.windows(2).all(|w| w[0] == w[1]), "{line3:?}");
    let unext_word = sites(3).iter().find(|&&(a, _)| start.core.ram(a).get() != 0 && s40_isa::Bundle::slot_opcodes(start.core.ram(a).get()).contains(&s40_isa::Opcode::Unext)).map(|&(a, _)| a).unwrap();
    let word = hits(Place::Code { core: CoreId(0), at: vec![(unext_word, 0)], entry: false });
    assert!(word.len() > line3.len() * 3, "a word breakpoint stops at every round of the unext loop: {word:?}");
}

/// Conditions compare 18-bit words unsigned.
#[test]
fn conditions_read_the_registers() {
    let (cur, _) = cursor(": main 7 begin again");
    let mut c = cur.clone();
    c.run(&costs(), Picos(3000), false, &mut |_| false);
    let t = |cmp, value| Condition { reg: Reg::T, cmp, value }.holds(&c.core);
    assert!(t(Cmp::Eq, 7) && t(Cmp::Le, 7) && t(Cmp::Ge, 7) && !t(Cmp::Ne, 7) && t(Cmp::Lt, 8) && t(Cmp::Gt, 6));
    assert!(Condition { reg: Reg::S, cmp: Cmp::Eq, value: 0x15555 }.holds(&c.core));
}
