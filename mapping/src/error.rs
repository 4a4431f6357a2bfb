//! [`MapError`]: why a run file or placement was refused, with file and key.

use thiserror::Error;

/// A refused input. Nothing has run and nothing was written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum MapError {
    /// JSON that does not fit the schema, or a value the chip cannot take;
    /// names the file and the key path.
    #[error(transparent)]
    Key(#[from] s40_engine::json::KeyError),
    /// Where the roles sit cannot work: a link with no free route or
    /// between cores that are not neighbours, a port two links need, a
    /// device on a core without the outward side it needs. Another placement
    /// of the same roles may avoid it (the placement search tells these from
    /// the other refusals). Names the file and the key path.
    #[error(transparent)]
    Placement(s40_engine::json::KeyError),
    /// A program file that could not be read.
    #[error("{file}: `{key}`: cannot read {path}: {error}")]
    Read {
        /// The run file.
        file: String,
        /// Key path of the reference.
        key: String,
        /// The program path.
        path: String,
        /// The I/O error (in the message, so not also a `source`).
        error: std::io::Error,
    },
    /// A program that did not assemble (every error, one per line).
    #[error(transparent)]
    Asm(#[from] s40_asm::AsmErrors),
    /// The profile was refused.
    #[error(transparent)]
    Profile(#[from] s40_engine::ProfileError),
    /// The chip builder refused the result.
    #[error("{file}: {error}")]
    Build {
        /// The run file.
        file: String,
        /// Why.
        error: s40_engine::BuildError,
    },
}
