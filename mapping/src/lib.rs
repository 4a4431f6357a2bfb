//! From files to a chip: run-file schema, validation, program assembly with
//! the constants and port addresses each core's position implies.
//!
//! | module | owns |
//! | --- | --- |
//! | [`runfile`] | the run file (`s40 run FILE`): cores, programs, devices listed directly |
//! | [`placement`] | placement files: roles, symbolic links, devices, relay routing, the grid map |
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
pub mod placement;
pub mod runfile;

pub use error::MapError;
pub use placement::{grid_map, load_placement, LinkInfo, Relay};
pub use runfile::{load_run, Folder, LoadedRun, ProgramSource, RoleInfo};

/// Load a run file or a placement: a JSON object with `roles` is a placement.
pub fn load_any(file: &str, text: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    let is_placement = serde_json::from_str::<serde_json::Value>(text)
        .map(|v| v.get("roles").is_some())
        .unwrap_or(false);
    if is_placement {
        load_placement(file, text, files)
    } else {
        load_run(file, text, files)
    }
}
