//! From files to a chip: run-file schema, validation, program assembly with
//! the constants and port addresses each core's position implies.
//!
//! | module | owns |
//! | --- | --- |
//! | [`input`] | [`InputFile`]: a file read and parsed once, its [`FileKind`], typed from there |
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
pub mod input;
pub mod loaded;
pub mod place;
pub mod placement;
pub mod runfile;

pub use board::BoardSpec;
pub use error::MapError;
pub use input::{FileKind, InputFile};
pub use loaded::{load_profile, not_a_profile, Folder, LinkInfo, LoadedRun, ProgramSource, Relative, Relay, RoleInfo};
pub use placement::{grid_map, load_placement, BoardPart, Placement};
pub use runfile::load_run;

/// Load a run file or a placement: a JSON object with `roles` is a placement.
pub fn load_any(input: &InputFile, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    match input.kind() {
        FileKind::Placement => input.typed::<Placement>()?.load(&input.name, files),
        FileKind::Run => runfile::load_typed(&input.name, input.typed()?, files),
        FileKind::Scenario => Err(MapError::Key(s40_engine::json::KeyError::new(
            &input.name,
            "kind",
            "this is a scenario; `s40 run` runs it (as a placement or run file it has no `roles` or `cores`)",
        ))),
    }
}
