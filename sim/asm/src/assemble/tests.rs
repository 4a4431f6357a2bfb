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
    assert_eq!(err("jump 0x400"), "t.fs:1:6: jump target 0x400 does not fit the 10-bit address field (0..=0x3FF)");
    assert_eq!(asm("{ ; . . . }").words[0].unwrap().get() >> 13, (0x15555 >> 13));
}

#[test]
fn every_error_is_reported_with_its_place() {
    let e = err("dup foo\n  300000 bar\n then");
    assert_eq!(
        e,
        "t.fs:1:5: unknown word `foo`\nt.fs:2:3: number 300000 does not fit 18 bits (-0x20000..=0x3FFFF)\nt.fs:2:10: unknown word `bar`\nt.fs:3:2: `then` without a matching `if`"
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
    assert_eq!(err("org 64"), "t.fs:1:5: org 64 is outside RAM (0..=63)");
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
         00    05DF5  { @p @p + ; }                   2  1 2 + ;  ! hazard: `+` after `@p` in slot 2\n\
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
fn only_refuses_another_value_of_a_constant() {
    let mut syms = Symbols::default();
    syms.constants.insert("sq".into(), 1);
    let p = assemble("t.fs", "only sq 1 dup", &syms).unwrap();
    assert_eq!(ops_at(&p, 0), [Dup, Nop, Nop, Nop]);
    let e = assemble("t.fs", "dup\nonly sq 0", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:2:6: this program is only for `sq` = 0, and `sq` is 1 here");
    let e = assemble("t.fs", "only width 384", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:1:6: needs `width`, which is not given (a constant or port of the placement)");
    let e = assemble("t.fs", "only sq", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:1:1: `only` needs a constant's name and a value (`only sq 1`)");
    let e = assemble("t.fs", "only sq one", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:1:9: unknown word `one`");
    syms.ports.insert("in".into(), 0x1D5);
    let e = assemble("t.fs", "only in 1", &syms).unwrap_err().to_string();
    assert_eq!(e, "t.fs:1:6: `only` tests a constant, and `in` is a port");
    let p = assemble("t.fs", "[if] 0 only sq 0 [then] dup", &syms).unwrap();
    assert_eq!(ops_at(&p, 0), [Dup, Nop, Nop, Nop], "a branch left out is not tested");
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

fn syms_big() -> Symbols {
    let mut syms = Symbols::default();
    syms.constants.insert("big".into(), 1 << 32);
    syms.constants.insert("neg".into(), -1);
    syms
}

fn err_with(src: &str, syms: &Symbols) -> String {
    assemble("t.fs", src, syms).unwrap_err().to_string()
}

#[test]
fn jump_targets_are_range_checked_not_cut() {
    let target = "does not fit the 10-bit address field (0..=0x3FF)";
    assert_eq!(err("jump 4294967296"), format!("t.fs:1:6: jump target 4294967296 {target}"));
    assert_eq!(err("call -1"), format!("t.fs:1:6: jump target -1 {target}"));
    assert_eq!(err("jump 99999999999999999999"), format!("t.fs:1:6: jump target 99999999999999999999 {target}"));
    let syms = syms_big();
    assert_eq!(err_with("jump big", &syms), format!("t.fs:1:6: jump target `big` = 4294967296 {target}"));
    assert_eq!(err_with("call neg", &syms), format!("t.fs:1:6: jump target `neg` = -1 {target}"));
    let p = asm("jump 0x3FF");
    assert_eq!(Bundle::parse(p.words[0].unwrap()).field(), 0x3FF);
}

#[test]
fn literals_data_and_constants_must_fit_18_bits() {
    let wide = "does not fit 18 bits (-0x20000..=0x3FFFF)";
    assert_eq!(err("99999999999999999999"), format!("t.fs:1:1: number 99999999999999999999 {wide}"));
    assert_eq!(err("dup -0x20001 ,"), format!("t.fs:1:5: number -0x20001 {wide}"));
    assert_eq!(err_with("dup big", &syms_big()), format!("t.fs:1:5: number `big` = 4294967296 {wide}"));
    let p = asm("-0x5 0x3FFFF -0x20000 ,");
    assert_eq!(p.words[1].unwrap().get(), 0x3FFFB);
    assert_eq!(p.words[2].unwrap().get(), 0x3FFFF);
    assert_eq!(p.words[3].unwrap().get(), 0x20000);
}

#[test]
fn org_zeros_if_and_fields_are_range_checked() {
    let syms = syms_big();
    assert_eq!(err("org 4294967296"), "t.fs:1:5: org 4294967296 is outside RAM (0..=63)");
    assert_eq!(err("org -1"), "t.fs:1:5: org -1 is outside RAM (0..=63)");
    assert_eq!(err("zeros 65"), "t.fs:1:7: zeros 65 is outside 0..=64 (the words of RAM)");
    assert_eq!(err_with("zeros neg", &syms), "t.fs:1:7: zeros `neg` = -1 is outside 0..=64 (the words of RAM)");
    assert_eq!(err_with("zeros big", &syms), "t.fs:1:7: zeros `big` = 4294967296 is outside 0..=64 (the words of RAM)");
    assert_eq!(
        err_with("[if] big dup [then]", &syms),
        "t.fs:1:6: number `big` = 4294967296 does not fit 18 bits (-0x20000..=0x3FFFF)"
    );
    assert_eq!(err("[if] 0x40000 [then]"), "t.fs:1:6: number 0x40000 does not fit 18 bits (-0x20000..=0x3FFFF)");
    assert_eq!(err("{ jump 0x100000000 }"), "t.fs:1:8: address field 0x100000000 is outside 0..=0x1FFF");
    assert_eq!(err("{ dup jump -1 }"), "t.fs:1:12: address field -1 is outside 0..=0x1FFF");
    assert_eq!(asm("[if] -0x5 dup [then]").size(), 1);
}

#[test]
fn the_report_shows_twenty_errors_and_counts_the_rest() {
    let src = "begin ".repeat(200_000);
    let e = assemble("t.fs", &src, &Symbols::default()).unwrap_err();
    assert_eq!(e.0.len(), 200_000, "every error is kept");
    let text = e.to_string();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 21);
    assert_eq!(lines[0], "t.fs:1:1: `begin` is never closed");
    assert_eq!(lines[19], "t.fs:1:115: `begin` is never closed");
    assert_eq!(lines[20], "... and 199980 more errors");
    assert!(err(&"then ".repeat(21)).ends_with("`then` without a matching `if`\n... and 1 more error"));
    assert_eq!(err(&"then ".repeat(20)).lines().count(), 20);
}

fn asm_fixed(src: &str) -> Program {
    assemble_with("t.fs", src, &Symbols::default(), &AsmOptions { fix_hazards: true }).unwrap_or_else(|e| panic!("{e}"))
}

fn warnings(src: &str) -> Vec<String> {
    asm(src).warnings().iter().map(ToString::to_string).collect()
}

#[test]
fn carry_hazards_warn_and_leave_the_words_as_written() {
    let p = asm("dup 2* + !b");
    assert_eq!(ops_at(&p, 0), [Dup, TwoStar, Add, Nop]);
    assert_eq!(ops_at(&p, 1), [StoreB, Nop, Nop, Nop]);
    assert_eq!(
        warnings("dup 2* + !b"),
        ["t.fs:1:8: `+` right after `2*` in the same word: the carry may not ripple (F18A timing hazard); put `.` before it"]
    );
    let w = &p.warnings()[0];
    assert_eq!((w.addr, w.slot), (0, 2));
    assert_eq!(warnings("dup dup dup +*").len(), 1, "`+*` in slot 3 is not exempt");
    let p = asm("1 2 +\n: f @+ +* ;");
    let at: Vec<_> = p.warnings().iter().map(|w| (w.at, w.addr, w.slot)).collect();
    assert_eq!(at, [((1, 5), 0, 2), ((2, 8), 3, 1)]);
}

#[test]
fn no_carry_hazard_after_nop_unext_or_in_the_exempt_slots() {
    for src in [
        "0x1FFFF 1 2* +",
        "dup dup dup +",
        "dup . +",
        "dup . +*",
        "3 for dup unext +",
        "17 for +* unext",
        "{ ; + . . }",
        "dup 2* drop",
    ] {
        assert_eq!(warnings(src), Vec::<String>::new(), "{src}");
    }
}

/// A `+` in slot 0 that a full word ending in `dup` runs into is the
/// hazard too; one entered after a padded word or through `next` is not.
#[test]
fn a_word_that_runs_into_a_slot_0_add_warns() {
    assert_eq!(
        warnings("dup dup dup dup +"),
        ["t.fs:1:17: `+` at the start of a word the word before runs into, right after its `dup`: the carry may not ripple (F18A timing hazard); put `.` before it"]
    );
    assert!(asm("dup dup dup dup +").listing().contains("! hazard: `+` in slot 0 after `dup` that ends the word before"));
    assert_eq!(warnings("1 dup dup dup +*").len(), 1, "past the word's literal");
    assert_eq!(warnings("dup dup dup : x +"), Vec::<String>::new(), "the label pads the word before with `.`");
    assert_eq!(warnings("3 for dup unext +"), Vec::<String>::new());
    // `--fix-hazards` leaves it: the `.` would go into the word before.
    assert_eq!(asm_fixed("dup dup dup dup +").warnings().len(), 1);
}

#[test]
fn raw_words_warn_but_are_never_fixed() {
    let src = "{ dup + . . }";
    assert_eq!(warnings(src).len(), 1);
    assert_eq!(asm(src).warnings()[0].at, (1, 7));
    let fixed = asm_fixed(src);
    assert_eq!(fixed.image(), asm(src).image());
    assert_eq!(fixed.warnings().len(), 1);
}

#[test]
fn fix_hazards_puts_a_nop_before_the_add() {
    let p = asm_fixed("dup 2* + drop");
    assert_eq!(ops_at(&p, 0), [Dup, TwoStar, Nop, Add]);
    assert_eq!(ops_at(&p, 1), [Drop, Nop, Nop, Nop]);
    assert!(p.warnings().is_empty());
    let p = asm_fixed("dup dup 2* +* ;");
    assert_eq!(ops_at(&p, 0), [Dup, Dup, TwoStar, Nop]);
    assert_eq!(ops_at(&p, 1), [MulStep, Ret, Nop, Nop]);
    assert_eq!(asm_fixed("dup . + 17 for +* unext").image(), asm("dup . + 17 for +* unext").image());
    assert!(!asm_fixed("1 2 + ;").listing().contains("hazard"));
}
