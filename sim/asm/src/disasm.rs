//! Words back to text: every word as a `{ … }` bundle, which
//! [`crate::assemble()`] reads back to the same word.

use s40_isa::{Bundle, Word};
use std::fmt::Write as _;

/// Disassemble `words` (from address 0) into source the assembler accepts;
/// `assemble(disassemble(w))` gives `w` back exactly.
pub fn disassemble(words: &[Word]) -> String {
    let mut out = String::new();
    for (addr, w) in words.iter().enumerate() {
        let _ = writeln!(out, "{}  \\ {addr:02X} {:05X}", Bundle::parse(*w), w.get());
    }
    out
}
