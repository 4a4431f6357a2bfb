//! The assembler for the s40 Forth dialect, its listing and the disassembler.
//!
//! Heads up! read `ISA.md` §2 (slots, jump fields) before changing the packer.
//!
//! | module | owns |
//! | --- | --- |
//! | [`lex`] | tokens with line and column |
//! | [`assemble`](mod@crate::assemble) | the packer: slots, literals, labels, control structures, fixups |
//! | [`program`] | [`Program`], the listing |
//! | [`error`] | [`AsmError`], [`AsmErrors`] |
//! | [`disasm`] | [`disassemble`]: words back to source the assembler reads |
//!
//! # The dialect
//!
//! ```text
//! \ comment to end of line      ( comment )
//! : name        label the next word (entry point is `main` if defined, else 0)
//! dup + drop …  opcodes by DB001 or old name; `.` is nop
//! 123 -1 0x1F   literal: `@p` in this word, the value in a word after it
//! 5 ,           a data word          ' name   the label's address as a literal
//! name          call; `name ;` becomes a jump (tail call)
//! begin … again | until (loop while T=0) | -until (loop while T≥0)
//! for … next    R counts down      for … unext   loop inside one word
//! if … then     -if … then         if … else … then   (T is not popped)
//! right down left up io rdlu r-l- … port addresses as literals
//! jump X  call X  explicit target (a number, a label or a port: `jump rdlu`)
//! { op op op op }  { op call 0x12 }  one word, slot by slot (what `disassemble` prints)
//! org N         continue at address N
//! needs NAME    the caller must give constant or port NAME (else an error naming it)
//! zeros N       N data words of 0 (N a number or a constant)
//! [if] N … [else] … [then]   assemble one branch: N (a number or constant) nonzero or zero
//! ```
//!
//! Constants and symbolic port names come from the caller (the placement) in
//! [`Symbols`]; a use of either is a literal.
//!
//! Packing: opcodes fill slots 0–3 in order; one that cannot sit in slot 3
//! pushes a `.` into slot 3 and starts the next word. A backward jump goes in
//! the current slot when its field can reach the target from there (ISA.md §2:
//! 10, 8 or 3 bits), else in slot 0 of the next word. A forward jump (`if`,
//! `else`, a call to a later label) never goes in slot 2, whose 3-bit field
//! cannot be checked before the target is known. Labels and `then` start a new
//! word; unused slots of a word cut short are filled with `.`.
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod assemble;
pub mod disasm;
pub mod error;
pub mod lex;
pub mod program;

pub use assemble::{assemble, Symbols};
pub use disasm::disassemble;
pub use error::{AsmError, AsmErrorKind, AsmErrors};
pub use program::{Program, WordKind, RAM_WORDS};
