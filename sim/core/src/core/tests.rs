//! Per-opcode tests: a tiny program, then the state and the DB001 time of the
//! opcode under test (mooneye-gb style).

use super::*;
use crate::time::Femtojoules;
use proptest::prelude::*;
use s40_isa::Port;
use Opcode::*;

/// A word of `ops`, padded with nops.
fn w(ops: &[Opcode]) -> Word {
    let mut v = ops.to_vec();
    while v.len() < 4 && !v.last().is_some_and(|o| o.takes_address()) {
        v.push(Nop);
    }
    Bundle::new(&v, 0).unwrap().emit()
}

/// A word ending in an address opcode with `field`.
fn j(ops: &[Opcode], field: u32) -> Word {
    Bundle::new(ops, field).unwrap().emit()
}

fn lit(v: u32) -> Word {
    Word::masked(v)
}

/// Drives a core, answering port reads from `inbox` and collecting writes.
struct Rig {
    core: Core,
    costs: CostTable,
    time: Picos,
    inbox: Vec<Word>,
    outbox: Vec<Word>,
}

impl Rig {
    fn new(image: &[Word]) -> Rig {
        Rig { core: Core::with_program(image, 0), costs: CostTable::db001(), time: Picos(0), inbox: vec![], outbox: vec![] }
    }

    /// Run one opcode, answering any port access; return it.
    fn step(&mut self) -> Opcode {
        loop {
            match self.core.step() {
                Step::Retired(op) => return self.charge(op),
                Step::Port(PortRequest::Read { .. } | PortRequest::IoRead) => {
                    let v = self.inbox.remove(0);
                    if let Some(op) = self.core.complete_read(v) {
                        return self.charge(op);
                    }
                }
                Step::Port(PortRequest::Write { value, .. } | PortRequest::IoWrite(value)) => {
                    self.outbox.push(value);
                    let op = self.core.complete_write().unwrap();
                    return self.charge(op);
                }
                Step::Trap(t) => panic!("trap {t}"),
            }
        }
    }

    fn charge(&mut self, op: Opcode) -> Opcode {
        self.time += self.costs.time[op.code() as usize];
        op
    }

    fn steps(&mut self, n: usize) -> &mut Rig {
        for _ in 0..n {
            self.step();
        }
        self
    }
}

/// Push `stack` (bottom first) with `@p` words, then run `ops` (one word) and
/// return the core and the time the ops took.
fn run_word(stack: &[u32], ops: &[Opcode]) -> (Core, Picos) {
    let mut image = vec![];
    for &v in stack {
        image.push(w(&[FetchP]));
        image.push(lit(v));
    }
    image.push(w(ops));
    let mut rig = Rig::new(&image);
    rig.steps(stack.len() * 4);
    let t0 = rig.time;
    for &op in ops {
        assert_eq!(rig.step(), op);
    }
    (rig.core, rig.time - t0)
}

const ALU: Picos = Picos(1500);
const MEM: Picos = Picos(5100);
const CTL: Picos = Picos(5100);

#[test]
fn trap_is_small_and_copy() {
    assert!(std::mem::size_of::<Trap>() <= 4);
    assert!(std::mem::size_of::<Step>() <= 12);
}

#[test]
fn reset_state_matches_isa_md() {
    let c = Core::new();
    assert_eq!((c.t().get(), c.s().get(), c.r().get()), (0x15555, 0x15555, 0x15555));
    assert_eq!((c.a().get(), c.b()), (0, 0x15D));
    assert_eq!(c.ram(5).get(), 0x134A9);
    assert_eq!(c.p(), 0x1A5);
}

#[test]
fn test_fetch_p_literal() {
    let (c, t) = run_word(&[7], &[]);
    assert_eq!(c.t().get(), 7);
    assert_eq!(c.p(), 2);
    assert_eq!(t, Picos(0));
    let (c, t) = run_word(&[], &[FetchP]);
    assert_eq!((c.t().get(), t), (0x134A9, MEM), "reads the next word: reset RAM");
}

#[test]
fn test_two_star_logical() {
    let (c, t) = run_word(&[0x30001], &[TwoStar]);
    assert_eq!((c.t().get(), t), (0x20002, ALU));
}

#[test]
fn test_two_slash_keeps_sign() {
    let (c, t) = run_word(&[0x20004], &[TwoSlash]);
    assert_eq!((c.t().get(), t), (0x30002, ALU));
    let (c, _) = run_word(&[5], &[TwoSlash]);
    assert_eq!(c.t().get(), 2);
}

#[test]
fn test_inv() {
    let (c, t) = run_word(&[0x0F0F0], &[Inv]);
    assert_eq!((c.t().get(), t), (0x30F0F, ALU));
}

#[test]
fn test_add_carry_wrap() {
    let (c, t) = run_word(&[9, 0x3FFFF, 2], &[Add]);
    assert_eq!((c.t().get(), c.s().get(), t), (1, 9, ALU));
    assert!(!c.carry(), "no carry outside extended arithmetic");
}

#[test]
fn test_and_xor() {
    let (c, _) = run_word(&[0b1100, 0b1010], &[And]);
    assert_eq!(c.t().get(), 0b1000);
    let (c, t) = run_word(&[0b1100, 0b1010], &[Xor]);
    assert_eq!((c.t().get(), t), (0b0110, ALU));
}

#[test]
fn test_drop_dup_over() {
    let (c, t) = run_word(&[1, 2], &[Drop]);
    assert_eq!((c.t().get(), t), (1, ALU));
    let (c, _) = run_word(&[1, 2], &[Dup]);
    assert_eq!((c.t().get(), c.s().get(), c.data_stack()[0].get()), (2, 2, 1));
    let (c, _) = run_word(&[1, 2], &[Over]);
    assert_eq!((c.t().get(), c.s().get(), c.data_stack()[0].get()), (1, 2, 1));
}

#[test]
fn test_push_pop_return_stack() {
    let (c, t) = run_word(&[1, 2], &[ToR]);
    assert_eq!((c.r().get(), c.t().get(), t), (2, 1, ALU));
    let (c, t) = run_word(&[1, 2], &[ToR, ToR, FromR]);
    assert_eq!((c.t().get(), c.r().get(), t), (1, 2, Picos(4500)));
}

#[test]
fn test_a_and_b_registers() {
    let (c, t) = run_word(&[0x2ABCD], &[AStore, A]);
    assert_eq!((c.a().get(), c.t().get(), t), (0x2ABCD, 0x2ABCD, Picos(3000)));
    let (c, t) = run_word(&[0x3FFFF], &[BStore]);
    assert_eq!((c.b(), t), (0x1FF, ALU), "B keeps 9 bits");
}

#[test]
fn test_nop() {
    let (c, t) = run_word(&[3], &[Nop]);
    assert_eq!((c.t().get(), t), (3, ALU));
}

#[test]
fn test_fetch_plus_fetch_store_plus_store() {
    // Word 0..: A=10; @+ @ ; RAM[10]=111, RAM[11]=222.
    let mut image = vec![w(&[FetchP, AStore, FetchPlus]), lit(10), w(&[Fetch])];
    image.resize(10, w(&[Nop]));
    image.extend([lit(111), lit(222)]);
    let mut rig = Rig::new(&image);
    rig.steps(2);
    let t0 = rig.time;
    rig.steps(3);
    assert_eq!((rig.core.s().get(), rig.core.t().get(), rig.core.a().get()), (111, 222, 11));
    assert_eq!(rig.time - t0, Picos(2 * MEM.0 + ALU.0));

    let image = [w(&[FetchP, AStore, FetchP, Nop]), lit(20), lit(5), w(&[StorePlus, FetchP, Store]), lit(6)];
    let mut rig = Rig::new(&image);
    rig.steps(7);
    assert_eq!((rig.core.ram(20).get(), rig.core.ram(21).get(), rig.core.a().get()), (5, 6, 21));
}

#[test]
fn test_store_p_writes_at_p() {
    // `!p` writes T into the next word and skips it.
    let image = [w(&[FetchP, StoreP, Nop, Nop]), lit(77), lit(0)];
    let mut rig = Rig::new(&image);
    rig.steps(2);
    assert_eq!(rig.core.ram(2).get(), 77);
    assert_eq!(rig.core.p(), 3);
}

#[test]
fn test_fetch_b_store_b_ports() {
    let image = [w(&[FetchP, BStore, FetchB]), lit(Port::Right.addr() as u32), w(&[StoreB])];
    let mut rig = Rig::new(&image);
    rig.inbox.push(lit(42));
    rig.steps(2);
    assert_eq!(rig.core.step(), Step::Port(PortRequest::Read { ports: PortSet::single(Port::Right), kind: ReadKind::Data }));
    assert_eq!(rig.core.step(), Step::Port(PortRequest::Read { ports: PortSet::single(Port::Right), kind: ReadKind::Data }), "stays parked");
    let t0 = rig.time;
    rig.steps(3);
    assert_eq!(rig.outbox, [lit(42)]);
    assert_eq!(rig.time - t0, Picos(2 * MEM.0 + ALU.0));
}

#[test]
fn test_io_register_read_write() {
    let image = [w(&[FetchP, BStore, FetchB]), lit(0x15D), w(&[StoreB])];
    let mut rig = Rig::new(&image);
    rig.steps(2);
    assert_eq!(rig.core.step(), Step::Port(PortRequest::IoRead));
    rig.inbox.push(lit(0x12345));
    rig.steps(3);
    assert_eq!(rig.outbox, [lit(0x12345)]);
}

#[test]
fn test_ret_and_call() {
    // 0: call 3 ; 1: (skipped) ; 3: ; returns to 1.
    let image = [j(&[Call], 3), w(&[FetchP]), lit(9), w(&[Ret])];
    let mut rig = Rig::new(&image);
    assert_eq!(rig.step(), Call);
    assert_eq!((rig.core.p(), rig.core.r().get()), (3, 1));
    assert_eq!(rig.step(), Ret);
    assert_eq!(rig.core.p(), 1);
    assert_eq!(rig.time, Picos(2 * CTL.0));
    assert_eq!(rig.step(), FetchP);
    assert_eq!(rig.core.t().get(), 9);
}

#[test]
fn test_ex_swaps_p_and_r() {
    let image = [w(&[FetchP, ToR, Ex]), lit(5), w(&[]), w(&[]), w(&[]), w(&[Dup])];
    let mut rig = Rig::new(&image);
    rig.steps(2);
    assert_eq!(rig.step(), Ex);
    assert_eq!((rig.core.p(), rig.core.r().get()), (5, 2));
}

#[test]
fn test_jump_slots() {
    // Slot 1 jump keeps P9 and clears P8; slot 2 replaces 3 bits.
    let image = [j(&[Nop, Jump], 0x05), w(&[]), w(&[]), w(&[]), w(&[]), j(&[Nop, Nop, Jump], 0x1)];
    let mut rig = Rig::new(&image);
    rig.steps(2);
    assert_eq!(rig.core.p(), 5);
    rig.steps(3);
    assert_eq!(rig.core.p(), 1, "slot 2: (6 & !7) | 1");
    assert_eq!(rig.time, Picos(3 * ALU.0 + 2 * CTL.0));
}

#[test]
fn test_unext_loops_without_fetch() {
    // 3 >r then `dup + unext` runs 4 times: 1 -> 16.
    let image = [w(&[FetchP, FetchP, ToR]), lit(1), lit(3), w(&[Dup, Add, Unext, Nop])];
    let mut rig = Rig::new(&image);
    rig.steps(4);
    let t0 = rig.time;
    rig.steps(4 * 3);
    assert_eq!(rig.core.t().get(), 16);
    assert_eq!(rig.time - t0, Picos(4 * (2 * ALU.0 + 2000)));
    assert_eq!(rig.step(), Nop, "falls through after R=0");
}

#[test]
fn test_next_loops_with_jump() {
    // 2 >r ; loop at 2: dup + next 2.
    let image = [w(&[FetchP, FetchP, ToR]), lit(1), lit(2), j(&[Dup, Add, Next], 3)];
    let mut rig = Rig::new(&image);
    rig.steps(4 + 9);
    assert_eq!(rig.core.t().get(), 8);
    assert_eq!(rig.core.p(), 4);
}

#[test]
fn test_if_and_minus_if_do_not_pop() {
    // T=0: if jumps to 4.
    let image = [w(&[FetchP]), lit(0), j(&[If], 4), w(&[]), w(&[Dup])];
    let mut rig = Rig::new(&image);
    rig.steps(4);
    let t0 = rig.time;
    assert_eq!(rig.step(), If);
    assert_eq!((rig.core.p(), rig.core.t().get(), rig.time - t0), (4, 0, CTL));
    let image = [w(&[FetchP]), lit(1), j(&[If], 4), w(&[Dup])];
    let mut rig = Rig::new(&image);
    rig.steps(5);
    assert_eq!((rig.core.p(), rig.core.t().get()), (3, 1), "not taken: next word");
    let image = [w(&[FetchP]), lit(0x20000), j(&[MinusIf], 4), w(&[])];
    let mut rig = Rig::new(&image);
    rig.steps(5);
    assert_eq!(rig.core.p(), 3, "negative: -if falls through");
    let image = [w(&[FetchP]), lit(0x1FFFF), j(&[MinusIf], 4), w(&[])];
    let mut rig = Rig::new(&image);
    rig.steps(5);
    assert_eq!((rig.core.p(), rig.core.t().get()), (4, 0x1FFFF));
}

#[test]
fn test_circular_data_stack() {
    // Push 1..=10, then pop ten times: T,S are 10,9; the 8 below wrap round.
    let mut image = vec![];
    for v in 1..=10 {
        image.push(w(&[FetchP]));
        image.push(lit(v));
    }
    image.extend([w(&[Drop, Drop, Drop, Nop]), w(&[Drop])]);
    image.extend([w(&[Drop, Drop, Drop, Nop]), w(&[Drop])]);
    image.extend([w(&[Drop, Drop, Drop, Nop]), w(&[Drop])]);
    let mut rig = Rig::new(&image);
    rig.steps(40);
    assert_eq!((rig.core.t().get(), rig.core.s().get()), (10, 9));
    let below: Vec<u32> = rig.core.data_stack().iter().map(|w| w.get()).collect();
    assert_eq!(below, [8, 7, 6, 5, 4, 3, 2, 1]);
    let mut seen = vec![];
    for _ in 0..10 {
        while rig.step() != Drop {}
        seen.push(rig.core.t().get());
    }
    assert_eq!(seen, [9, 8, 7, 6, 5, 4, 3, 2, 1, 8], "after 8 pops the same 8 come round");
}

#[test]
fn test_circular_return_stack() {
    let mut image = vec![];
    for v in 1..=9 {
        image.push(w(&[FetchP, ToR]));
        image.push(lit(v));
    }
    image.extend([w(&[FromR, FromR, FromR, Nop]), w(&[FromR])]);
    image.extend([w(&[FromR, FromR, FromR, Nop]), w(&[FromR])]);
    image.extend([w(&[FromR, FromR, FromR, Nop]), w(&[FromR])]);
    let mut rig = Rig::new(&image);
    rig.steps(36);
    let mut seen = vec![];
    for _ in 0..10 {
        while rig.step() != FromR {}
        seen.push(rig.core.t().get());
    }
    assert_eq!(seen, [9, 8, 7, 6, 5, 4, 3, 2, 1, 8], "after 8 pops the circular entries come round");
}

#[test]
fn test_extended_arithmetic_by_p9() {
    // 0: jump 0x201 (slot 0, sets P9; RAM mirror so same memory).
    // 1: @p @p + + with carry; 0x3FFFF + 1 = 0 carry 1; then 0 + 0 + 1.
    let image = [
        j(&[Jump], 0x202),
        w(&[]),
        w(&[FetchP, FetchP, Add, FetchP]),
        lit(0x3FFFF),
        lit(1),
        lit(0),
        w(&[Add, Nop, Ret]),
    ];
    let mut rig = Rig::new(&image);
    rig.core.r = 0x009;
    rig.steps(1);
    assert_eq!(rig.core.p(), 0x202);
    rig.steps(3);
    assert_eq!(rig.core.t().get(), 0);
    assert!(rig.core.carry());
    rig.steps(2);
    assert_eq!(rig.core.t().get(), 1, "carry added in");
    rig.steps(2);
    assert_eq!(rig.core.p(), 0x009, "return to a P9-clear address leaves the mode");
    assert_eq!(rig.core.p() & 0x200, 0);
}

#[test]
fn test_slot1_jump_keeps_p9() {
    let image = [j(&[Jump], 0x203), w(&[]), w(&[]), j(&[Nop, Jump], 0x05), w(&[]), w(&[])];
    let mut rig = Rig::new(&image);
    rig.steps(3);
    assert_eq!(rig.core.p(), 0x205);
}

#[test]
fn test_mul_step_even_shifts_arithmetically() {
    let (c, t) = run_word(&[0x20001, 6], &[AStore, MulStep]);
    assert_eq!(c.a().get(), 0x20003, "T0 into A17, A shifted");
    assert_eq!(c.t().get(), 0x30000, "T17 copied into T16");
    assert_eq!(t, Picos(2 * ALU.0));
}

/// `a! 0 17 for +* unext`: multiplicand in S, multiplier in A, T = 0.
fn multiply(multiplicand: u32, multiplier: u32) -> (u32, u32) {
    let image = [
        w(&[FetchP, FetchP, AStore, FetchP]),
        lit(multiplicand),
        lit(multiplier),
        lit(0),
        w(&[FetchP, ToR, Nop, Nop]),
        lit(17),
        w(&[MulStep, Unext, Nop, Nop]),
    ];
    let mut rig = Rig::new(&image);
    rig.steps(8 + 18 * 2);
    (rig.core.t().get(), rig.core.a().get())
}

proptest! {
    #[test]
    fn mul_18x18_is_exact(x in 0u32..(1 << 18), y in 0u32..(1 << 18)) {
        let (hi, lo) = multiply(x, y);
        let product = ((hi as u64) << 18) | lo as u64;
        let signed_x = Word::masked(x).signed() as i64;
        let expect = (signed_x * y as i64) as u64 & ((1u64 << 36) - 1);
        prop_assert_eq!(product, expect);
    }
}

#[test]
fn test_unsigned_multiply_examples() {
    assert_eq!(multiply(3, 5), (0, 15));
    assert_eq!(multiply(0x1FFFF, 0x3FFFF), (0x1FFFE, 0x20001));
}

#[test]
fn test_port_execution_fetches_from_port() {
    let mut c = Core::new();
    assert_eq!(
        c.step(),
        Step::Port(PortRequest::Read { ports: PortSet::from_name("rdlu").unwrap(), kind: ReadKind::Fetch })
    );
    assert_eq!(c.complete_read(w(&[FetchP, Dup, Nop, Nop])), None);
    assert!(matches!(c.step(), Step::Port(PortRequest::Read { kind: ReadKind::Data, .. })), "@p reads the port");
    assert_eq!(c.complete_read(lit(5)), Some(FetchP));
    assert_eq!(c.p(), 0x1A5, "P does not move in I/O space");
    assert_eq!(c.step(), Step::Retired(Dup));
    assert_eq!((c.t().get(), c.s().get()), (5, 5));
}

#[test]
fn test_traps() {
    let image = [w(&[FetchP, BStore, FetchB]), lit(0x100)];
    let mut rig = Rig::new(&image);
    rig.steps(2);
    assert_eq!(rig.core.step(), Step::Trap(Trap::UndefinedIo { addr: 0x100 }));
    let image = [w(&[FetchP, AStore, Dup, Nop]), lit(0x85), w(&[Store])];
    let mut rig = Rig::new(&image);
    rig.steps(4);
    assert_eq!(rig.core.step(), Step::Trap(Trap::RomWrite { addr: 0x85 }));
}

#[test]
fn run_charges_costs_and_stops_at_port() {
    let image = [w(&[FetchP, BStore, Dup, Nop]), lit(Port::Up.addr() as u32), w(&[FetchB])];
    let mut core = Core::with_program(&image, 0);
    let mut now = Picos(100);
    let mut counts = [0; 32];
    let step = core.run(&mut now, Picos(u64::MAX), &mut counts);
    assert!(matches!(step, Step::Port(PortRequest::Read { .. })));
    assert_eq!(now, Picos(100 + 5100 + 3 * 1500));
    assert_eq!(counts[FetchP.code() as usize], 1);
    assert_eq!(CostTable::db001().energy[Dup.code() as usize], Femtojoules(6750));
}

/// Step `core` opcode by opcode as [`Core::run`] does: until an opcode ends
/// past `limit` (the time `t` counts up) or one stops it.
fn steps_to(core: &mut Core, costs: &CostTable, limit: u64, t: &mut u64, counts: &mut [u64; 32]) -> Step {
    loop {
        match core.step() {
            Step::Retired(op) => {
                *t += costs.time[op.code() as usize].0;
                counts[op.code() as usize] += 1;
                if *t > limit {
                    return Step::Retired(op);
                }
            }
            other => return other,
        }
    }
}

/// `n for X unext` with X in `. 2* 2/ +*` gives, through [`Core::run`] (which
/// runs the rounds at once), the state, counts and time of stepping opcode
/// by opcode, wherever the limit falls.
#[test]
fn unext_rounds_at_once_match_single_steps() {
    let costs = CostTable::db001();
    let mut runner = proptest::test_runner::TestRunner::default();
    let strategy = (0usize..4, 0u32..300, 0u32..0x40000, 0u32..0x40000, 0u32..0x40000, 0u64..2_000_000);
    runner
        .run(&strategy, |(which, n, t0, s0, a0, limit)| {
            let x = [Nop, TwoStar, TwoSlash, MulStep][which];
            // a! >r (A = a0, R = n), then [X unext . .], then jump to itself.
            let image = [
                w(&[FetchP, FetchP, FetchP, Nop]),
                lit(s0),
                lit(a0),
                lit(n),
                w(&[ToR, AStore, FetchP, Nop]),
                lit(t0),
                w(&[x, Unext, Nop, Nop]),
                j(&[Jump], 6),
            ];
            let mut fast = Core::with_program(&image, 0);
            fast.set_costs(&costs);
            let mut slow = fast.clone();
            let (mut t_fast, mut c_fast) = (Picos(0), [0u64; 32]);
            let end = fast.run(&mut t_fast, Picos(limit), &mut c_fast);
            let (mut t_slow, mut c_slow) = (0u64, [0u64; 32]);
            let end_slow = steps_to(&mut slow, &costs, limit, &mut t_slow, &mut c_slow);
            prop_assert_eq!(end, end_slow);
            prop_assert_eq!(t_fast.0, t_slow);
            prop_assert_eq!(c_fast, c_slow);
            prop_assert_eq!((fast.t(), fast.s(), fast.a(), fast.r(), fast.carry(), fast.slot()), (slow.t(), slow.s(), slow.a(), slow.r(), slow.carry(), slow.slot()));
            prop_assert_eq!(fast.data_stack(), slow.data_stack());
            Ok(())
        })
        .unwrap();
}

/// [`Core::run`] on random RAM (any word: ports, ROM, traps, hazards, stores
/// into code) and random class costs ends where stepping opcode by opcode
/// does, with the same state, counts and time, wherever the limit falls;
/// twice in a row, so a run that stopped at its limit goes on from mid-word.
#[test]
fn run_matches_single_steps_on_random_programs() {
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config { cases: 2000, ..Default::default() });
    let strategy = (proptest::collection::vec(random_word(), 64), 0u16..64, 0u64..400_000, 0u64..400_000, 0usize..3, proptest::array::uniform4(1u64..8000));
    runner
        .run(&strategy, |(image, entry, first, second, check, classes)| {
            let costs = CostTable::from_classes(classes.map(Picos), [Femtojoules(0); 4]);
            let mut fast = Core::with_program(&image, entry);
            fast.set_costs(&costs);
            fast.set_hazard_check([HazardCheck::Off, HazardCheck::Warn, HazardCheck::Trap][check]);
            let mut slow = fast.clone();
            let (mut t_fast, mut c_fast) = (Picos(0), [0u64; 32]);
            let (mut t_slow, mut c_slow) = (0u64, [0u64; 32]);
            for limit in [first, first + second] {
                let end = fast.run(&mut t_fast, Picos(limit), &mut c_fast);
                let end_slow = steps_to(&mut slow, &costs, limit, &mut t_slow, &mut c_slow);
                prop_assert_eq!(end, end_slow);
                prop_assert_eq!(t_fast.0, t_slow);
                prop_assert_eq!(c_fast, c_slow);
                prop_assert_eq!(format!("{fast:?}"), format!("{slow:?}"));
                if !matches!(end, Step::Retired(_)) {
                    break;
                }
            }
            Ok(())
        })
        .unwrap();
}

/// A rendezvous that moves a word when a hash of the access says so, up to
/// a limit: the word and the delay from the hash too.
struct Coin {
    limit: u64,
    moved: u64,
}

impl Coin {
    fn toss(&self, ports: PortSet, write: Option<Word>, now: Picos) -> Option<(Word, Picos)> {
        let h = (now.0 ^ (u64::from(ports.bits()) << 40) ^ write.map_or(7, |w| u64::from(w.get()) << 20)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (now.0 <= self.limit && h >> 63 == 1).then(|| (Word::masked((h >> 20) as u32), Picos(now.0 + (h >> 40) % 9000)))
    }
}

impl Rendezvous for Coin {
    fn meet(&mut self, ports: PortSet, write: Option<Word>, now: Picos) -> Option<(Word, Picos)> {
        let met = self.toss(ports, write, now);
        self.moved += u64::from(met.is_some());
        met
    }
}

/// [`Core::run_meeting`] on random RAM ends as [`Core::run`] does with the
/// same words moved between runs ([`Core::complete_read`],
/// [`Core::complete_write`], the time set to the transfer's end): the same
/// step, state, counts and time; words move inside runs in many cases.
#[test]
fn a_rendezvous_inside_a_run_is_as_one_between_runs() {
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config { cases: 1000, ..Default::default() });
    // Some word pairs set A to a port and read or write it (`@p a! @` or
    // `@p a! !`, then the port).
    let strategy = (proptest::collection::vec(random_word(), 64), proptest::collection::vec(0usize..5, 32), 0u16..64, 0u64..400_000, 0u64..400_000, proptest::array::uniform4(1u64..8000));
    let met_cases = std::sync::atomic::AtomicUsize::new(0);
    runner
        .run(&strategy, |(mut image, ports, entry, first, second, classes)| {
            for (k, &p) in ports.iter().enumerate() {
                if let Some(&port) = Port::ALL.get(p) {
                    image[2 * k] = w(&[FetchP, AStore, [Fetch, Store][k % 2]]);
                    image[2 * k + 1] = Word::masked(u32::from(port.addr()));
                }
            }
            let costs = CostTable::from_classes(classes.map(Picos), [Femtojoules(0); 4]);
            let mut fast = Core::with_program(&image, entry);
            fast.set_costs(&costs);
            let mut slow = fast.clone();
            let (mut t_fast, mut c_fast) = (Picos(0), [0u64; 32]);
            let (mut t_slow, mut c_slow) = (Picos(0), [0u64; 32]);
            for limit in [first, first + second] {
                let mut coin = Coin { limit, moved: 0 };
                let end = fast.run_meeting(&mut t_fast, Picos(limit), &mut c_fast, &mut coin);
                let end_slow = loop {
                    let step = slow.run(&mut t_slow, Picos(limit), &mut c_slow);
                    let (ports, write) = match step {
                        Step::Port(PortRequest::Read { ports, kind: ReadKind::Data }) => (ports, None),
                        Step::Port(PortRequest::Write { ports, value }) => (ports, Some(value)),
                        _ => break step,
                    };
                    let Some((word, done)) = coin.toss(ports, write, t_slow) else { break step };
                    let op = if write.is_some() { slow.complete_write() } else { slow.complete_read(word) };
                    c_slow[op.expect("a data access").code() as usize] += 1;
                    t_slow = done;
                };
                prop_assert_eq!(end, end_slow);
                prop_assert_eq!(t_fast, t_slow);
                prop_assert_eq!(c_fast, c_slow);
                prop_assert_eq!(format!("{fast:?}"), format!("{slow:?}"));
                if coin.moved > 0 {
                    met_cases.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                }
                if !matches!(end, Step::Retired(_)) {
                    break;
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(met_cases.into_inner() > 100, "runs with words moved inside: too few");
}

/// A random RAM word: any 18 bits, or opcodes (mostly ALU, stack and
/// control) with an address field in RAM, so runs go on for a while and loop.
fn random_word() -> impl Strategy<Value = Word> {
    prop_oneof![
        1 => (0u32..0x40000).prop_map(Word::masked),
        3 => (proptest::collection::vec(0u8..32, 4), 0u32..64).prop_map(|(codes, field)| {
            // `;` and `ex` return to R's reset value and `@b`/`!b`/`b!` reach
            // the io register: the raw words have those.
            let mut ops = vec![];
            for (slot, op) in codes.iter().filter_map(|&c| Opcode::from_code(c)).enumerate() {
                let op = if matches!(op, Ret | Ex | FetchB | StoreB | BStore) || (slot == 3 && (op.takes_address() || !op.fits_slot3())) { Nop } else { op };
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

/// Run `image` from 0 under `check` until `ops` opcodes have retired or it
/// traps; the core and the trap, if any.
fn run_checked(image: &[Word], check: HazardCheck, ops: usize) -> (Core, Option<Trap>) {
    let mut c = Core::with_program(image, 0);
    c.set_hazard_check(check);
    for _ in 0..ops {
        match c.step() {
            Step::Retired(_) => {}
            Step::Trap(t) => return (c, Some(t)),
            Step::Port(p) => panic!("port {p:?}"),
        }
    }
    (c, None)
}

/// The carry timing hazard, rule by rule (ISA.md "Timing hazard rule",
/// DB001 §2.3.3, §2.4.2): `+` and `+*` need the opcode executed before
/// them to have left S, T and P9 unchanged.
#[test]
fn test_add_after_an_opcode_that_changes_t_is_a_hazard() {
    let image = [w(&[Dup, Add])];
    let (c, trap) = run_checked(&image, HazardCheck::Trap, 2);
    assert_eq!(trap, Some(Trap::CarryHazard { op: Add, slot: 1, after: Dup }));
    assert_eq!(c.slot(), 1, "the core stays on the add");
    assert_eq!(trap.unwrap().to_string(), "`+` in slot 1 right after `dup`: the carry may not ripple (F18A timing hazard, ISA.md); put `.` before it");
    let (c, trap) = run_checked(&image, HazardCheck::Warn, 2);
    assert_eq!((trap, c.hazards(), c.first_hazard()), (None, 1, Some((0, 1))), "warn: counted, the add done");
    assert_eq!(c.t().get(), (0x15555 * 2) & 0x3FFFF);
    let (c, _) = run_checked(&image, HazardCheck::Off, 2);
    assert_eq!(c.hazards(), 0, "off: not even counted");
}

#[test]
fn test_nop_and_unext_settle_the_adder() {
    assert_eq!(run_checked(&[w(&[Dup, Nop, Add])], HazardCheck::Trap, 3).1, None);
    // 1 for dup unext +: the loop's last opcode before `+` is `unext`.
    let image = [w(&[FetchP, ToR, Nop, Nop]), lit(1), w(&[Dup, Unext, Add])];
    let (c, trap) = run_checked(&image, HazardCheck::Trap, 4 + 2 * 2 + 1);
    assert_eq!((trap, c.hazards()), (None, 0));
}

#[test]
fn test_slot_3_exempts_add_but_not_mul_step() {
    assert_eq!(run_checked(&[w(&[Dup, Dup, Dup, Add])], HazardCheck::Trap, 4).1, None, "`+` in slot 3: the prefetch stretches it");
    assert_eq!(run_checked(&[w(&[Dup, Dup, Dup, MulStep])], HazardCheck::Trap, 4).1, Some(Trap::CarryHazard { op: MulStep, slot: 3, after: Dup }));
    assert_eq!(run_checked(&[w(&[Dup, MulStep])], HazardCheck::Trap, 2).1, Some(Trap::CarryHazard { op: MulStep, slot: 1, after: Dup }));
    assert_eq!(run_checked(&[w(&[MulStep, MulStep])], HazardCheck::Trap, 2).1, Some(Trap::CarryHazard { op: MulStep, slot: 1, after: MulStep }), "`+*` changes T");
}

/// Across a word boundary the opcode before a slot-0 add is the last one of
/// the word before: a word that ends in `dup` makes it a hazard, one padded
/// with `.` does not.
#[test]
fn test_the_rule_holds_across_a_word_boundary() {
    let ends_in_dup = [w(&[Dup, Dup, Dup, Dup]), w(&[Add])];
    assert_eq!(run_checked(&ends_in_dup, HazardCheck::Trap, 5).1, Some(Trap::CarryHazard { op: Add, slot: 0, after: Dup }));
    let padded = [w(&[Dup]), w(&[Add])];
    assert_eq!(run_checked(&padded, HazardCheck::Trap, 5).1, None);
}

/// A jump, call or return leaves S and T alone; it unsettles the adder
/// only when it changes P9 (entering or leaving extended arithmetic).
#[test]
fn test_control_transfers_hazard_only_when_they_change_p9() {
    // dup, jump 2 (same P9), then `+` at 2: settled.
    let same = [w(&[Dup, Nop, Nop, Nop]), j(&[Jump], 0x002), w(&[Add])];
    assert_eq!(run_checked(&same, HazardCheck::Trap, 7).1, None);
    // A slot-0 jump to 0x202 sets P9: the `+` there is a hazard.
    let into_p9 = [j(&[Jump], 0x202), w(&[]), w(&[Add])];
    assert_eq!(run_checked(&into_p9, HazardCheck::Trap, 2).1, Some(Trap::CarryHazard { op: Add, slot: 0, after: Jump }));
    // A return to a P9-clear address from P9-set code changes P9 back.
    let mut c = Core::with_program(&[w(&[Ret]), w(&[Add])], 0x200);
    c.r = 0x001;
    c.set_hazard_check(HazardCheck::Trap);
    assert!(matches!(c.step(), Step::Retired(Ret)));
    assert_eq!(c.step(), Step::Trap(Trap::CarryHazard { op: Add, slot: 0, after: Ret }));
}

/// A word fetched from a port runs after the opcode before the fetch: that
/// opcode decides, as for a word fetched from RAM.
#[test]
fn test_a_port_fetch_keeps_the_opcode_before_it() {
    // `dup` then a jump to the right port: the jump keeps P9, so a `+` in the
    // word the port sends is settled.
    let right = u32::from(Port::Right.addr());
    let mut c = Core::with_program(&[w(&[Dup]), j(&[Jump], right)], 0);
    c.set_hazard_check(HazardCheck::Trap);
    for _ in 0..5 {
        assert!(matches!(c.step(), Step::Retired(_)));
    }
    assert!(matches!(c.step(), Step::Port(PortRequest::Read { kind: ReadKind::Fetch, .. })));
    assert_eq!(c.complete_read(w(&[Add])), None);
    assert_eq!(c.step(), Step::Retired(Add));
    // A port read's `@b`, then `+`: the read changed T.
    let mut c = Core::with_program(&[w(&[FetchB, Add])], 0);
    c.set_hazard_check(HazardCheck::Trap);
    assert!(matches!(c.step(), Step::Port(_)));
    assert_eq!(c.complete_read(lit(5)), Some(FetchB));
    assert_eq!(c.step(), Step::Trap(Trap::CarryHazard { op: Add, slot: 1, after: FetchB }));
}
