//! Words back to text: every word as a `{ … }` bundle, which
//! [`crate::assemble()`] reads back to the same word.

use s40_isa::{Bundle, Word};
use std::fmt::Write as _;

/// Disassemble `words` (from address 0) into source the assembler accepts;
/// `assemble(disassemble(w))` gives `w` back exactly.
///
/// A slot-0 jump or call keeps 13 address bits, of which the core uses 10
/// (ISA.md §2): when bits 10-12 are set (another assembler's `call 0` as
/// 0x13400), the bundle keeps them, so the word comes back exactly, and the
/// comment says where the core goes and that they are ignored.
pub fn disassemble(words: &[Word]) -> String {
    let mut out = String::new();
    for (addr, w) in words.iter().enumerate() {
        let b = Bundle::parse(*w);
        let note = match b.address_slot() {
            Some(0) if b.field() > 0x3FF => {
                format!(" goes to 0x{:03X}: bits 10-12 of its address field (0x{:X}) are ignored", Bundle::destination(0, b.field(), 0), b.field() & !0x3FF)
            }
            _ => String::new(),
        };
        let _ = writeln!(out, "{b}  \\ {addr:02X} {:05X}{note}", w.get());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{assemble, Symbols};

    /// A slot-0 call with its ignored bits set comes back exactly, and says
    /// where it goes.
    #[test]
    fn ignored_address_bits_are_kept_and_named() {
        let w = Word::masked(0x13400);
        let text = disassemble(&[w]);
        assert!(text.contains("goes to 0x000: bits 10-12 of its address field (0x1400) are ignored"), "{text}");
        let back = assemble("d.fs", &text, &Symbols::default()).unwrap();
        assert_eq!(back.image(), vec![w]);
        // The reset word `call 0x0A9` (ISA.md §1) has them set too.
        assert!(disassemble(&[Word::masked(0x134A9)]).contains("goes to 0x0A9"));
        let plain = Bundle::new(&[s40_isa::Opcode::Call], 0x0A9).unwrap().emit();
        assert!(!disassemble(&[plain]).contains("ignored"), "{}", disassemble(&[plain]));
    }
}
