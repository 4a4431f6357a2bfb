//! The machine's instruction set, defined once.
//!
//! Heads up! read `ISA.md` §1–§3 (DB001 §2) before changing anything here.
//!
//! | module | owns |
//! | --- | --- |
//! | [`word`] | [`Word`], the raw 18-bit value, and the XOR-0x15555 encoding constant |
//! | [`opcode`] | the `isa!` table: [`Opcode`], its names, [`Class`] and slot-3 legality |
//! | [`bundle`] | [`Bundle`], the decoded form of an instruction word, `parse`/`emit` |
//! | [`addr`] | address decode (RAM, ROM, I/O), the 7-bit incrementer, port addresses |
//!
//! ```text
//!   Word (18 raw bits) ──parse──► Bundle { ops, field } ──emit──► Word
//!                                   │ uses
//!                                 Opcode table (isa!)
//! ```
//!
//! The assembler, the interpreter, the disassembler and the generated opcode
//! reference (`s40 isa`) all read the one table in [`opcode`].
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod addr;
pub mod bundle;
pub mod opcode;
pub mod word;

pub use addr::{Port, PortIter, PortSet, Region};
pub use bundle::{Bundle, EncodeError};
pub use opcode::{Class, Opcode};
pub use word::Word;
