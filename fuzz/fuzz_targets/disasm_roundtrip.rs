//! Fuzz target `disasm_roundtrip`: arbitrary 18-bit words (at most a RAM's
//! 64) through `disassemble` and back through `assemble`, which must give the
//! same words; and every word through `Bundle::parse`/`emit`, which must give
//! the word back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_asm::{assemble, disassemble, Symbols, RAM_WORDS};
use s40_isa::{Bundle, Opcode};

fuzz_target!(|data: &[u8]| {
    let words = s40_fuzz::words(data, RAM_WORDS);
    for &w in &words {
        let b = Bundle::parse(w);
        assert_eq!(b.emit(), w, "emit(parse(w)) != w for {w:?} ({b})");
        let rebuilt = Bundle::new(b.ops(), b.field()).unwrap_or_else(|e| panic!("Bundle::new refuses the parse of {w:?} ({b}): {e}"));
        assert_eq!(rebuilt, b, "Bundle::new(parse(w).ops) differs for {w:?}");
    }
    // Arbitrary opcodes and field for Bundle::new: whatever it accepts must
    // survive emit and parse.
    if let Some((&head, rest)) = data.split_first() {
        let ops: Vec<Opcode> = rest.iter().take(usize::from(head % 6)).map(|&b| Opcode::ALL[usize::from(b % 32)]).collect();
        let field = u32::from_le_bytes([data.get(7).copied().unwrap_or(0), data.get(8).copied().unwrap_or(0), 0, 0]);
        if let Ok(b) = Bundle::new(&ops, field) {
            assert_eq!(Bundle::parse(b.emit()), b, "parse(emit(b)) != b for {b}");
        }
    }
    let text = disassemble(&words);
    let p = assemble("disasm.fs", &text, &Symbols::default()).unwrap_or_else(|e| panic!("disassembly refused: {e}\n{text}"));
    assert_eq!(p.image(), words, "disassembly does not assemble back to the same words\n{text}");
});
