//! [`Program`]: an assembled RAM image with its source map, its warnings and
//! its listing.

use crate::warning::{AsmWarning, AsmWarningKind};
use s40_isa::{Bundle, Word};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Words of RAM in a core: the budget every program must fit.
pub const RAM_WORDS: usize = 64;

/// What the assembler put in a word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WordKind {
    /// An instruction word.
    Code,
    /// A literal read by `@p`.
    Literal,
    /// A data word (`N ,`).
    Data,
}

/// An assembled program.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Program {
    /// File name as given to the assembler.
    pub name: String,
    /// Word at each address, `None` for a gap left by `org`.
    pub words: Vec<Option<Word>>,
    /// What each word is.
    pub kinds: Vec<Option<WordKind>>,
    /// Source line of each word (where the word starts).
    pub lines: Vec<Option<u32>>,
    /// Source line of each slot of each word (literals and data: the word's line).
    pub slot_lines: Vec<[Option<u32>; 4]>,
    /// Source column of each opcode of each word (none for literals and data).
    pub slot_cols: Vec<[Option<u32>; 4]>,
    /// Where execution starts.
    pub entry: u16,
    /// Labels and their addresses.
    pub labels: BTreeMap<String, u16>,
    /// The source text (for listings and wait-site reports).
    pub source: String,
    /// What assembled but may not run as written, in source order.
    pub(crate) warnings: Vec<AsmWarning>,
}

/// Reset content of RAM (`call 0x0A9`, ISA.md §1), used for gaps.
const RESET_RAM: Word = Word::masked(0x134A9);

impl Program {
    /// Words used: highest address + 1.
    pub fn size(&self) -> usize {
        self.words.len()
    }

    /// The RAM image from address 0, gaps holding the reset value.
    pub fn image(&self) -> Vec<Word> {
        self.words.iter().map(|w| w.unwrap_or(RESET_RAM)).collect()
    }

    /// Source line of the word at `addr` (RAM addresses mirror, so only the
    /// low six bits count).
    pub fn line_of(&self, addr: u16) -> Option<u32> {
        let a = addr as usize;
        if a & 0x180 != 0 {
            return None;
        }
        self.lines.get(a & 0x3F).copied().flatten()
    }

    /// Text of source line `line` (1-based), trimmed.
    pub fn source_line(&self, line: u32) -> &str {
        self.source.lines().nth(line as usize - 1).unwrap_or("").trim()
    }

    /// Every warning, in source order: what assembled but may not run as
    /// written (today the carry timing hazard, [`crate::warning`]).
    pub fn warnings(&self) -> &[AsmWarning] {
        &self.warnings
    }

    /// The note the listing puts after the word at `addr`: its hazards, if any.
    fn hazard_note(&self, addr: usize) -> Option<String> {
        let hazards: Vec<String> = self
            .warnings
            .iter()
            .filter(|w| w.addr == addr)
            .map(|w| match &w.kind {
                AsmWarningKind::CarryHazard { op, after } => format!("`{op}` after `{after}` in slot {}", w.slot),
                AsmWarningKind::CarryHazardAcross { op, after } => format!("`{op}` in slot 0 after `{after}` that ends the word before"),
            })
            .collect();
        (!hazards.is_empty()).then(|| format!("! hazard: {}", hazards.join(", ")))
    }

    /// The listing: address, word in hex, decoded slots, source line, and
    /// `! hazard: …` after a word with a carry hazard; then the size.
    pub fn listing(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "addr  word   {:<28} line  source", "decoded");
        let mut last_line = None;
        for (addr, w) in self.words.iter().enumerate() {
            let Some(w) = w else { continue };
            let decoded = match self.kinds[addr] {
                Some(WordKind::Code) => Bundle::parse(*w).to_string(),
                Some(WordKind::Literal) => format!("literal {}", w.signed()),
                _ => format!("data {}", w.signed()),
            };
            let line = self.lines[addr];
            let (num, src) = match line {
                Some(l) if line != last_line => (l.to_string(), self.source_line(l)),
                _ => (String::new(), ""),
            };
            last_line = line;
            let mut row = format!("{addr:02X}    {:05X}  {decoded:<28} {num:>4}  {src}", w.get()).trim_end().to_string();
            if let Some(note) = self.hazard_note(addr) {
                row = format!("{row}  {note}");
            }
            let _ = writeln!(out, "{row}");
        }
        let _ = writeln!(out, "{}: {} of {RAM_WORDS} words, entry 0x{:02X}", self.name, self.size(), self.entry);
        out
    }
}
