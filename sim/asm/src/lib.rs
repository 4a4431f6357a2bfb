//! The assembler for the s40 Forth dialect, its listing and the disassembler.
//!
//! Heads up! read `ISA.md` §2 (slots, jump fields) before changing the packer.
//!
//! | module | owns |
//! | --- | --- |
//! | [`lex`] | tokens with line and column |
//! | [`number`] | [`parse_number`]: how numbers are spelled, and the range of each use |
//! | [`assemble`](mod@crate::assemble) | the packer: slots, literals, labels, control structures, fixups; [`AsmOptions`] |
//! | [`program`] | [`Program`], its warnings, the listing |
//! | [`error`] | [`AsmError`], [`AsmErrors`] |
//! | [`warning`] | [`AsmWarning`], and the F18A carry timing hazard rule |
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
//! only NAME N   the caller must give constant NAME equal to N (else an error naming both values)
//! zeros N       N data words of 0 (N a number or a constant)
//! [if] N … [else] … [then]   assemble one branch: N (a number or constant) nonzero or zero
//! ```
//!
//! Constants and symbolic port names come from the caller (the placement) in
//! [`Symbols`]; a use of either is a literal.
//!
//! Numbers are decimal, `0x` hex or `0b` binary, with an optional `-`
//! (`-0x5`); callers that take numbers for the assembler parse them with
//! [`parse_number`] ([`number`]). Each is checked against the range of its
//! use, never cut to fit: a literal, a data word, an `[if]` test or a
//! constant used as a literal must fit 18 bits (−0x20000 ..= 0x3FFFF); a
//! `jump`/`call` target (number, constant or port) 0 ..= 0x3FF; `org`
//! 0 ..= 63; `zeros` 0 ..= 64; the field of a `{ … }` word 0 ..= 0x1FFF. An
//! error names the value and the range, at `file:line:col`. [`AsmErrors`]
//! prints the first [`ERRORS_SHOWN`] errors and counts the rest.
//!
//! Packing: opcodes fill slots 0–3 in order; one that cannot sit in slot 3
//! pushes a `.` into slot 3 and starts the next word. A backward jump goes in
//! the current slot when its field can reach the target from there (ISA.md §2:
//! 10, 8 or 3 bits), else in slot 0 of the next word. A forward jump (`if`,
//! `else`, a call to a later label) never goes in slot 2, whose 3-bit field
//! cannot be checked before the target is known. Labels and `then` start a new
//! word; unused slots of a word cut short are filled with `.`.
//!
//! Carry timing hazard (ISA.md §3, DB001 §2.3.3): a `+` in slot 1 or 2, or a
//! `+*` in slot 1, 2 or 3, right after an opcode of the same word other than
//! `.` or `unext` (which leave S, T and P9 alone) gets an [`AsmWarning`] in
//! [`Program::warnings`] and a `! hazard` note in the listing; so does one in
//! slot 0 that the word before runs into after such an opcode in its slot 3
//! ([`warning`] says what the assembler can and cannot see there). The words
//! stay exactly as written unless [`AsmOptions::fix_hazards`] is set
//! ([`assemble_with`]): then the packer puts a `.` before each such opcode of
//! slots 1 to 3 instead of warning (a slot-0 site stays a warning). `{ … }`
//! words are never changed.
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod assemble;
pub mod disasm;
pub mod error;
pub mod lex;
pub mod number;
pub mod program;
pub mod warning;

pub use assemble::{assemble, assemble_with, AsmOptions, Symbols};
pub use disasm::disassemble;
pub use error::{AsmError, AsmErrorKind, AsmErrors, Value, ERRORS_SHOWN};
pub use number::parse_number;
pub use program::{Program, WordKind, RAM_WORDS};
pub use warning::{AsmWarning, AsmWarningKind};
