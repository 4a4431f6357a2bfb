//! From files to a chip: run-file schema, validation, program assembly with
//! the constants and port addresses each core's position implies.
//!
//! | module | owns |
//! | --- | --- |
//! | [`loaded`] | what every file loads to ([`LoadedRun`]), program sources, profiles, a role assembled, a device read |
//! | [`runfile`] | the run file (`s40 run FILE`): cores, programs, devices listed directly |
//! | [`placement`] | placement files: roles, symbolic links, devices, relay routing, the grid map |
//! | [`board`] | board files: chips of one grid and the SerDes links between them |
//! | [`place`] | placement search: the problem a placement poses, the proxy cost, simulated annealing |
//! | [`files`] | bounded reads of input files (regular files, at most 64 MiB) |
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

pub mod board;
pub mod error;
pub mod files;
pub mod loaded;
pub mod place;
pub mod placement;
pub mod runfile;

pub use board::BoardSpec;
pub use error::MapError;
pub use loaded::{load_profile, not_a_profile, Folder, LinkInfo, LoadedRun, ProgramSource, Relative, Relay, RoleInfo};
pub use placement::{grid_map, load_placement, BoardPart, Placement};
pub use runfile::load_run;

/// What a JSON input file is, by its top-level keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A scenario (it has `kind`); the scenario loader checks which.
    Scenario,
    /// A placement (it has `roles`).
    Placement,
    /// A run file (anything else; its schema says what is missing).
    Run,
}

/// Tell a scenario, a placement and a run file apart. A file that is not a
/// JSON object is refused here, with the line and column of the syntax
/// error, before any schema is tried.
pub fn file_kind(file: &str, text: &str) -> Result<FileKind, MapError> {
    let o = s40_engine::json::object(file, text)?;
    Ok(if o.contains_key("kind") {
        FileKind::Scenario
    } else if o.contains_key("roles") {
        FileKind::Placement
    } else {
        FileKind::Run
    })
}

/// Load a run file or a placement: a JSON object with `roles` is a placement.
pub fn load_any(file: &str, text: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    match file_kind(file, text)? {
        FileKind::Placement => load_placement(file, text, files),
        FileKind::Run => load_run(file, text, files),
        FileKind::Scenario => Err(MapError::Key(s40_engine::json::KeyError::new(
            file,
            "kind",
            "this is a scenario; `s40 run` runs it (as a placement or run file it has no `roles` or `cores`)",
        ))),
    }
}
