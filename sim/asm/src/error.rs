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
    /// A number outside −2^17 ..= 2^18 − 1.
    #[error("number {0} does not fit 18 bits")]
    NumberTooWide(String),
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
    /// A jump target that no field can reach.
    #[error("jump target 0x{0:X} does not fit the 10-bit address field")]
    TargetOutOfRange(u32),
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
    #[error("org {0} is outside RAM (0..64)")]
    OrgOutOfRange(i64),
    /// A `{ … }` word the encoding cannot hold.
    #[error("{0}")]
    Encode(s40_isa::EncodeError),
    /// A `(` comment never closed.
    #[error("comment `(` is never closed")]
    UnclosedComment,
    /// A caller-supplied constant or port named like an opcode, port or directive.
    #[error("symbol `{0}` is a reserved word")]
    ReservedName(String),
    /// A `needs NAME` whose constant or port the caller does not give.
    #[error("needs `{0}`, which is not given (a constant or port of the placement)")]
    NotGiven(String),
    /// Two things placed at one address.
    #[error("address {0} is written twice")]
    Overlap(usize),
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

/// Every error of one assembly, in source order.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub struct AsmErrors(pub Vec<AsmError>);

impl fmt::Display for AsmErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}
