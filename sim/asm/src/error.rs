//! Assembly errors: each with its file and, where it has one, line and column.

use std::fmt;
use thiserror::Error;

/// What went wrong.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum AsmErrorKind {
    /// A token that is no opcode, label, constant, port or directive.
    #[error("unknown word `{0}`")]
    UnknownWord(String),
    /// A literal, data word or `[if]` value outside −2^17 ..= 2^18 − 1.
    #[error("number {0} does not fit 18 bits (-0x20000..=0x3FFFF)")]
    NumberTooWide(Value),
    /// The program needs more RAM than a core has.
    #[error("needs {needs} words, a core has {budget}")]
    OverBudget {
        /// Words used (highest address + 1).
        needs: usize,
        /// Words available.
        budget: usize,
    },
    /// A label defined twice.
    #[error("label `{0}` is defined twice")]
    DuplicateLabel(String),
    /// A jump or call target outside the 10-bit address field, or one no
    /// field can reach from where the jump sits.
    #[error("jump target {0} does not fit the 10-bit address field (0..=0x3FF)")]
    TargetOutOfRange(Value),
    /// A control word without its opening partner.
    #[error("`{word}` without a matching `{expected}`")]
    Unmatched {
        /// The word met.
        word: String,
        /// What it needs before it.
        expected: &'static str,
    },
    /// A control structure still open at the end.
    #[error("`{0}` is never closed")]
    Unclosed(String),
    /// A `for … unext` body that spills out of its word.
    #[error("the `for … unext` body does not fit one word")]
    UnextBodyTooLong,
    /// A directive missing its argument.
    #[error("`{0}` needs an argument")]
    MissingArgument(String),
    /// `org` outside RAM.
    #[error("org {0} is outside RAM (0..=63)")]
    OrgOutOfRange(Value),
    /// A `zeros` count larger than RAM, or negative.
    #[error("zeros {0} is outside 0..=64 (the words of RAM)")]
    ZerosOutOfRange(Value),
    /// The address field of a `{ … }` word outside the 13 bits a slot-0 jump leaves.
    #[error("address field {0} is outside 0..=0x1FFF")]
    FieldOutOfRange(Value),
    /// A `{ … }` word the encoding cannot hold.
    #[error("{0}")]
    Encode(s40_isa::EncodeError),
    /// A `(` comment never closed.
    #[error("comment `(` is never closed")]
    UnclosedComment,
    /// A caller-supplied constant or port named like an opcode, port or directive.
    #[error("symbol `{0}` is a reserved word")]
    ReservedName(String),
    /// An `only NAME VALUE` whose constant the caller gives another value.
    #[error("this program is only for `{name}` = {want}, and `{name}` is {given} here")]
    OnlyFor {
        /// The constant.
        name: String,
        /// The value the program is written for.
        want: i64,
        /// The value the caller gives.
        given: i64,
    },
    /// An `only` without both its name and its value.
    #[error("`only` needs a constant's name and a value (`only sq 1`)")]
    OnlyArguments,
    /// An `only NAME VALUE` whose NAME the caller gives as a port.
    #[error("`only` tests a constant, and `{0}` is a port")]
    OnlyOfPort(String),
    /// A `needs NAME` whose constant or port the caller does not give.
    #[error("needs `{0}`, which is not given (a constant or port of the placement)")]
    NotGiven(String),
    /// Two things placed at one address.
    #[error("address {0} is written twice")]
    Overlap(usize),
}

/// A number an error names: as the source spells it, or a caller's constant
/// (or port) with its value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Value {
    /// A number in the source, as written (it may not fit an `i64`).
    Number(String),
    /// A name the caller gave, and its value.
    Named(String, i64),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(text) => f.write_str(text),
            Value::Named(name, v) => write!(f, "`{name}` = {v}"),
        }
    }
}

/// One error with its place.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub struct AsmError {
    /// The file (as the caller named it).
    pub file: String,
    /// Line and column, 1-based, when the error has a place.
    pub at: Option<(u32, u32)>,
    /// What went wrong.
    pub kind: AsmErrorKind,
}

impl fmt::Display for AsmError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((line, col)) => write!(f, "{}:{line}:{col}: {}", self.file, self.kind),
            None => write!(f, "{}: {}", self.file, self.kind),
        }
    }
}

/// Errors [`AsmErrors`] prints one a line; the rest it only counts.
pub const ERRORS_SHOWN: usize = 20;

/// Every error of one assembly, in source order. It prints the first
/// [`ERRORS_SHOWN`], one a line, then `... and N more errors` for the rest;
/// the vector keeps them all.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub struct AsmErrors(pub Vec<AsmError>);

impl fmt::Display for AsmErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().take(ERRORS_SHOWN).enumerate() {
            if i > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{e}")?;
        }
        match self.0.len().saturating_sub(ERRORS_SHOWN) {
            0 => Ok(()),
            1 => f.write_str("\n... and 1 more error"),
            more => write!(f, "\n... and {more} more errors"),
        }
    }
}
