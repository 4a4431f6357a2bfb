//! Native code against the interpreter: random RAM, random costs, every
//! hazard mode, limits anywhere, port requests answered alike.

use super::*;
use proptest::prelude::*;
use s40_core::{CostTable, Femtojoules, PortRequest};
use s40_isa::Word;
use std::sync::atomic::{AtomicUsize, Ordering};
use Opcode::*;

/// Everything [`run`] must leave as the interpreter does.
fn state(c: &Core) -> String {
    let regs = ([c.t(), c.s(), c.r(), c.a()], c.b(), c.p(), c.data_stack(), c.return_stack(), c.carry());
    let word = (c.slot(), c.word_addr(), c.i(), c.pending(), c.hazards(), c.first_hazard());
    format!("{regs:?} {word:?} {:?}", c.ram_words())
}

/// Answer a pending request alike on both cores (a read gets `w`).
fn answer(c: &mut Core, w: Word) {
    match c.pending() {
        Some(PortRequest::Read { .. } | PortRequest::IoRead) => {
            c.complete_read(w);
        }
        Some(PortRequest::Write { .. } | PortRequest::IoWrite(_)) => {
            c.complete_write();
        }
        None => {}
    }
}

fn word() -> impl Strategy<Value = Word> {
    prop_oneof![
        1 => (0u32..0x40000).prop_map(Word::masked),
        4 => (proptest::collection::vec(0u8..32, 4), 0u32..64).prop_map(|(codes, field)| {
            let mut ops = vec![];
            for (slot, op) in codes.iter().filter_map(|&c| Opcode::from_code(c)).enumerate() {
                let op = if slot == 3 && (op.takes_address() || !op.fits_slot3()) { Nop } else { op };
                ops.push(op);
                if op.takes_address() {
                    break;
                }
            }
            let field = field & [0x3F, 0x3F, 0x7, 0][ops.len() - 1];
            Bundle::new(&ops, field).map_or(Word::ZERO, |b| b.emit())
        }),
    ]
}

/// Random RAM from a random entry, random class costs and hazard mode:
/// [`run`] with native code for every word (or
/// for the words the interpreter fetched in a first run) and [`Core::run`]
/// end each of several runs alike (step, registers, RAM, slot, time,
/// counts), the port requests between them answered alike. Stores into
/// the compiled words (which make the core stale), counted carry hazards and
/// runs that enter native code (either way it is made) happen in many cases.
#[test]
fn native_code_runs_as_the_interpreter_does() {
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config { cases: 400, ..Default::default() });
    let strategy = (
        proptest::collection::vec(word(), 64),
        0u16..64,
        proptest::collection::vec(0u64..300_000, 4),
        0usize..3,
        proptest::array::uniform4(1u64..8000),
        proptest::array::uniform4(0u32..0x40000),
        any::<bool>(),
    );
    let (stale, hazards) = (AtomicUsize::new(0), AtomicUsize::new(0));
    // Runs that enter native code, with code for every word and for the fetched ones.
    let entered = [AtomicUsize::new(0), AtomicUsize::new(0)];
    runner
        .run(&strategy, |(image, entry, limits, check, classes, regs, warm)| {
            let costs = CostTable::from_classes(classes.map(Picos), [Femtojoules(0); 4]);
            let mut slow = Core::with_program(&image, entry);
            slow.set_costs(&costs);
            slow.set_hazard_check([HazardCheck::Off, HazardCheck::Warn, HazardCheck::Trap][check]);
            let mut fast = slow.clone();
            let (mut t_slow, mut c_slow) = (Picos(0), [0u64; 32]);
            let (mut t_fast, mut c_fast) = (Picos(0), [0u64; 32]);
            let mut native = None;
            let mut limit = 0;
            for (k, &more) in limits.iter().enumerate() {
                limit += more;
                if native.is_none() && (!warm || k == 1) {
                    let mut key = Key::of(&fast);
                    if !warm {
                        key = Key { entries: u128::MAX, words: u64::MAX, code: fast.ram_words().to_vec(), ..key };
                    }
                    let n = Native::compile(&key).expect("compiles");
                    fast.watch(n.words());
                    native = Some(n);
                }
                let end_slow = slow.run(&mut t_slow, Picos(limit), &mut c_slow);
                let end_fast = match &native {
                    Some(n) => {
                        if n.enters(&fast) {
                            entered[usize::from(warm)].fetch_add(1, Ordering::Relaxed);
                        }
                        run(&mut fast, n, &mut t_fast, Picos(limit), &mut c_fast)
                    }
                    None => fast.run_noting(&mut t_fast, Picos(limit), &mut c_fast),
                };
                prop_assert_eq!(end_fast, end_slow);
                prop_assert_eq!(t_fast, t_slow);
                prop_assert_eq!(c_fast, c_slow);
                prop_assert_eq!(state(&fast), state(&slow));
                if let Step::Trap(_) = end_slow {
                    break;
                }
                let w = Word::masked(regs[k] ^ 0x2A5A5);
                answer(&mut slow, w);
                answer(&mut fast, w);
            }
            if fast.stale() {
                stale.fetch_add(1, Ordering::Relaxed);
            }
            if fast.hazards() > 0 {
                hazards.fetch_add(1, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
    assert!(stale.load(Ordering::Relaxed) > 20, "stores into code: {stale:?}");
    assert!(hazards.load(Ordering::Relaxed) > 5, "hazards counted: {hazards:?}");
    assert!(entered.iter().all(|e| e.load(Ordering::Relaxed) > 50), "runs entering native code: {entered:?}");
}

/// The ALU loop runs in native code, alike with the interpreter over a long run.
#[test]
fn the_alu_loop_runs_alike() {
    let asm = s40_asm::assemble("alu.fs", ": main 1 begin dup + dup + dup + again", &s40_asm::Symbols::default()).expect("assembles");
    let mut fast = Core::with_program(&asm.image(), asm.entry);
    let mut slow = fast.clone();
    let (mut t1, mut c1, mut t2, mut c2) = (Picos(0), [0u64; 32], Picos(0), [0u64; 32]);
    fast.run_noting(&mut t1, Picos(100_000), &mut c1);
    let native = Native::compile(&Key::of(&fast)).expect("compiles");
    fast.watch(native.words());
    assert!(native.covers(fast.word_addr()));
    run(&mut fast, &native, &mut t1, Picos(500_000_000), &mut c1);
    slow.run(&mut t2, Picos(500_000_000), &mut c2);
    assert_eq!((t1, c1, state(&fast), fast.hazards(), fast.first_hazard()), (t2, c2, state(&slow), slow.hazards(), slow.first_hazard()));
    assert!(c1[Add.code() as usize] > 50_000);
}
