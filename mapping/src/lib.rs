//! From files to a chip: run-file schema, validation, program assembly with
//! the constants and port addresses each core's position implies.
//!
//! | module | owns |
//! | --- | --- |
//! | [`runfile`] | the run file (`s40 run FILE`): cores, programs, devices listed directly |
//! | [`error`] | [`MapError`]: every refusal names its file and key path |
//!
//! ```text
//!   run.json ──parse (serde, key paths)──► RunFile ──load programs, assemble──► ChipBuilder ──build──► Simulation
//!                                             │ symbolic ports: name → side → port address (grid parity)
//! ```
//!
//! Programs refer to their links by symbolic name (`in`, `out`); the run file
//! says which compass side each name is on, and the loader turns that into the
//! port address the core's position gives (ISA.md §1.2), so moving a role
//! never touches its program.
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod error;
pub mod runfile;

pub use error::MapError;
pub use runfile::{load_run, LoadedRun, ProgramSource};
