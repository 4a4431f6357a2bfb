use super::*;
use crate::disassemble;
use proptest::prelude::*;
use Opcode::*;

fn asm(src: &str) -> Program {
    assemble("t.fs", src, &Symbols::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn err(src: &str) -> String {
    assemble("t.fs", src, &Symbols::default()).unwrap_err().to_string()
}

fn ops_at(p: &Program, addr: usize) -> Vec<Opcode> {
    Bundle::parse(p.words[addr].unwrap()).ops().to_vec()
}

#[test]
fn literals_follow_their_word() {
    let p = asm("1 2 +");
    assert_eq!(ops_at(&p, 0), [FetchP, FetchP, Add, Nop]);
    assert_eq!(p.words[1].unwrap().get(), 1);
    assert_eq!(p.words[2].unwrap().get(), 2);
    assert_eq!(p.size(), 3);
    assert_eq!(asm("-1").words[1].unwrap().get(), 0x3FFFF);
}

#[test]
fn slot3_restriction_moves_the_opcode() {
    let p = asm("dup dup dup drop");
    assert_eq!(ops_at(&p, 0), [Dup, Dup, Dup, Nop]);
    assert_eq!(ops_at(&p, 1), [Drop, Nop, Nop, Nop]);
    let p = asm("dup dup dup +");
    assert_eq!(ops_at(&p, 0), [Dup, Dup, Dup, Add]);
}

#[test]
fn raw_words_enforce_the_encoding() {
    assert_eq!(err("{ . . . drop }"), "t.fs:1:1: `drop` cannot go in slot 3 (only ; unext @p !p +* + dup . can)");
    assert_eq!(err("{ . jump 0x100 }"), "t.fs:1:1: address 0x100 does not fit the 8 bits left after slot 1");
    assert_eq!(err("jump 0x400"), "t.fs:1:1: jump target 0x400 does not fit the 10-bit address field");
    assert_eq!(asm("{ ; . . . }").words[0].unwrap().get() >> 13, (0x15555 >> 13));
}

#[test]
fn every_error_is_reported_with_its_place() {
    let e = err("dup foo\n  300000 bar\n then");
    assert_eq!(
        e,
        "t.fs:1:5: unknown word `foo`\nt.fs:2:3: number 300000 does not fit 18 bits\nt.fs:2:10: unknown word `bar`\nt.fs:3:2: `then` without a matching `if`"
    );
}

#[test]
fn over_budget_names_size_and_budget() {
    let src: String = (0..71).map(|i| format!("{i} ,\n")).collect();
    assert_eq!(assemble("pe.fs", &src, &Symbols::default()).unwrap_err().to_string(), "pe.fs: needs 71 words, a core has 64");
    let src: String = (0..64).map(|i| format!("{i} ,\n")).collect();
    assert_eq!(asm(&src).size(), 64);
}

#[test]
fn labels_calls_and_tail_calls() {
    let p = asm(": f dup ;\n: main f f ;");
    assert_eq!(p.labels["f"], 0);
    assert_eq!(p.entry, 1);
    assert_eq!(ops_at(&p, 1), [Call]);
    assert_eq!(ops_at(&p, 2), [Jump], "`f ;` is a tail call");
    assert_eq!(Bundle::parse(p.words[2].unwrap()).field(), 0);
    let p = asm(": main later ;\n: later dup ;");
    assert_eq!(ops_at(&p, 0), [Jump]);
    assert_eq!(Bundle::parse(p.words[0].unwrap()).field(), 1, "forward target patched");
}

#[test]
fn backward_jump_uses_slot2_when_it_reaches() {
    let p = asm("begin dup dup again");
    assert_eq!(ops_at(&p, 0), [Dup, Dup, Jump]);
    assert_eq!(Bundle::parse(p.words[0].unwrap()).field(), 0);
}

#[test]
fn forward_branches_avoid_slot2() {
    let p = asm("dup dup if drop then dup");
    assert_eq!(ops_at(&p, 0), [Dup, Dup, Nop, Nop]);
    assert_eq!(ops_at(&p, 1), [If]);
    assert_eq!(Bundle::parse(p.words[1].unwrap()).field(), 3);
    assert_eq!(ops_at(&p, 2), [Drop, Nop, Nop, Nop]);
    assert_eq!(ops_at(&p, 3), [Dup, Nop, Nop, Nop]);
}

#[test]
fn if_else_then() {
    let p = asm("if 1 else 2 then dup");
    assert_eq!(ops_at(&p, 0), [If]);
    assert_eq!(ops_at(&p, 1), [FetchP, Jump]);
    assert_eq!(Bundle::parse(p.words[0].unwrap()).field(), 3, "else branch after the literal");
    assert_eq!(Bundle::parse(p.words[1].unwrap()).field(), 5);
}

#[test]
fn for_next_and_unext() {
    let p = asm("7 for dup next");
    assert_eq!(ops_at(&p, 0), [FetchP, ToR, Nop, Nop]);
    assert_eq!(ops_at(&p, 2), [Dup, Next]);
    assert_eq!(Bundle::parse(p.words[2].unwrap()).field(), 2);
    let p = asm("3 for @+ !b unext");
    assert_eq!(ops_at(&p, 2), [FetchPlus, StoreB, Unext, Nop]);
    assert_eq!(err("3 for dup dup dup dup dup unext"), "t.fs:1:27: the `for … unext` body does not fit one word");
}

#[test]
fn ports_constants_and_symbolic_ports() {
    let mut syms = Symbols::default();
    syms.constants.insert("width".into(), 384);
    syms.ports.insert("succ".into(), 0x1D5);
    let p = assemble("t.fs", "width succ b! right io rdlu", &syms).unwrap();
    let lits: Vec<u32> = [1, 2, 3, 5, 6].iter().map(|&a| p.words[a].unwrap().get()).collect();
    assert_eq!(lits, [384, 0x1D5, 0x1D5, 0x15D, 0x1A5]);
    assert_eq!(ops_at(&p, 0), [FetchP, FetchP, BStore, FetchP]);
    assert_eq!(ops_at(&p, 4), [FetchP, FetchP, Nop, Nop]);
}

#[test]
fn data_org_and_address_literals() {
    let p = asm("' table a! @+\norg 10\n: table 5 , 6 ,");
    assert_eq!(p.words[1].unwrap().get(), 10);
    assert_eq!(p.words[10].unwrap().get(), 5);
    assert_eq!(p.kinds[11], Some(WordKind::Data));
    assert_eq!(p.size(), 12);
    assert!(p.words[5].is_none());
    assert_eq!(err("org 64"), "t.fs:1:5: org 64 is outside RAM (0..64)");
}

#[test]
fn jump_to_a_port_executes_from_it() {
    let p = asm("jump rdlu");
    assert_eq!(ops_at(&p, 0), [Jump]);
    assert_eq!(Bundle::destination(0, Bundle::parse(p.words[0].unwrap()).field(), 1), 0x1A5);
}

#[test]
fn listing_shows_words_slots_and_source() {
    let p = asm("\\ add two\n1 2 + ;");
    let l = p.listing();
    assert_eq!(
        l,
        "addr  word   decoded                      line  source\n\
         00    05DF5  { @p @p + ; }                   2  1 2 + ;\n\
         01    00001  literal 1\n\
         02    00002  literal 2\n\
         t.fs: 3 of 64 words, entry 0x00\n"
    );
}

proptest! {
    #[test]
    fn disassembly_round_trips(words in proptest::collection::vec(0u32..(1 << 18), 1..64)) {
        let words: Vec<Word> = words.into_iter().map(Word::masked).collect();
        let text = disassemble(&words);
        let p = assemble("d.fs", &text, &Symbols::default()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(p.image(), words);
    }
}

#[test]
fn symbols_may_not_shadow_reserved_words() {
    let mut syms = Symbols::default();
    syms.ports.insert("next".into(), 0x1D5);
    syms.constants.insert("dup".into(), 1);
    let e = assemble("t.fs", "dup", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs: symbol `dup` is a reserved word\nt.fs: symbol `next` is a reserved word");
}

#[test]
fn needs_names_what_the_caller_must_give() {
    let mut syms = Symbols::default();
    syms.ports.insert("in".into(), 0x1D5);
    assert!(assemble("t.fs", "needs in", &syms).is_ok());
    let e = assemble("t.fs", "needs in\nneeds width", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:2:7: needs `width`, which is not given (a constant or port of the placement)");
}

#[test]
fn zeros_reserves_cleared_words() {
    let mut syms = Symbols::default();
    syms.constants.insert("len".into(), 5);
    let p = assemble("t.fs", "zeros len\n: main dup", &syms).unwrap();
    assert_eq!(p.labels["main"], 5);
    assert!(p.words[..5].iter().all(|w| *w == Some(Word::ZERO)));
}

#[test]
fn conditional_assembly_picks_a_branch() {
    let mut syms = Symbols::default();
    syms.constants.insert("sq".into(), 1);
    syms.constants.insert("off".into(), 0);
    let p = assemble("t.fs", "[if] sq dup [else] drop [then] [if] off over [then] [if] off [else] [if] sq + [then] [then]", &syms).unwrap();
    assert_eq!(ops_at(&p, 0), [Dup, Add, Nop, Nop]);
    assert_eq!(err("[if] 1 dup"), "t.fs:1:1: `[if]` is never closed");
    assert_eq!(err("[then]"), "t.fs:1:1: `[then]` without a matching `[if]`");
    assert_eq!(err("[if] nothere [then]"), "t.fs:1:6: needs `nothere`, which is not given (a constant or port of the placement)");
}
