//! The run file: a chip profile, programs on cores, devices on edge ports.
//!
//! ```json
//! { "version": 1, "profile": "s40c18", "step-limit": 1000000,
//!   "cores": [ { "core": 0, "role": "feed", "program": "../../programs/demo/pass.fs",
//!                "ports": { "in": "west", "out": "east" }, "constants": { "n": 3 } } ],
//!   "devices": [ { "name": "numbers", "kind": "source", "core": 0, "side": "west",
//!                  "rate-bps": 18000000, "words": [1, 2, 3] },
//!                { "name": "result", "kind": "sink", "core": 0, "side": "south" } ] }
//! ```
//!
//! `profile` is a built-in name or a JSON file; paths are relative to the run
//! file. A source's word k is ready at k × bits-per-word / rate-bps (default
//! 18 bits a word; no rate means all words are ready at once). Unknown keys
//! are errors.

use crate::error::MapError;
use crate::loaded::{assemble_role, device_kind, load_profile, schema, DeviceFields, DeviceKindEntry, LoadedRun, ProgramSource};
use s40_engine::{ChipBuilder, CoreId, DeviceSetup, Side};
use serde::Deserialize;
use std::collections::BTreeMap;

/// A run file, typed.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct RunFile {
    version: u32,
    #[serde(default = "default_profile")]
    profile: String,
    #[serde(default)]
    step_limit: Option<u64>,
    cores: Vec<CoreEntry>,
    #[serde(default)]
    devices: Vec<DeviceEntry>,
}

fn default_profile() -> String {
    "s40c18".into()
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct CoreEntry {
    core: u16,
    role: String,
    program: String,
    #[serde(default)]
    ports: BTreeMap<String, Side>,
    #[serde(default)]
    constants: BTreeMap<String, i64>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct DeviceEntry {
    name: String,
    core: u16,
    side: Side,
    kind: DeviceKindEntry,
    #[serde(default)]
    rate_bps: Option<f64>,
    #[serde(default)]
    bits_per_word: Option<u32>,
    #[serde(default)]
    words: Vec<i64>,
}

/// Parse and load a run file named `file` with contents `text`; programs and
/// profile files are read through `files`.
pub fn load_run(file: &str, text: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    load_typed(file, schema(file, text)?, files)
}

/// Load run file `file`, already typed.
pub fn load_typed(file: &str, run: RunFile, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    let invalid = |key: String, message: String| MapError::Key(s40_engine::json::KeyError::new(file, key, message));
    if run.version != 1 {
        return Err(invalid("version".into(), format!("version {} is not supported (1 is)", run.version)));
    }
    let profile = load_profile(file, &run.profile, files)?;
    let grid = profile.grid;
    let mut builder = ChipBuilder::new(profile.clone());
    if let Some(limit) = run.step_limit {
        builder = builder.step_limit(limit);
    }
    let mut roles = vec![];
    let mut errors = vec![];
    for (i, c) in run.cores.iter().enumerate() {
        let id = CoreId(c.core);
        if !grid.contains(id) {
            return Err(invalid(format!("cores[{i}].core"), format!("core {} is outside the {}-core grid", c.core, grid.len())));
        }
        let ports = c.ports.iter().map(|(name, side)| (name.clone(), grid.port_of(id, *side).addr())).collect();
        match assemble_role(file, &format!("cores[{i}].program"), &c.role, id, &c.program, &c.constants, ports, files) {
            Ok((setup, info)) => {
                builder = builder.core(setup);
                roles.push(info);
            }
            Err(MapError::Asm(e)) => errors.extend(e.0),
            Err(e) => return Err(e),
        }
    }
    if !errors.is_empty() {
        return Err(MapError::Asm(s40_asm::AsmErrors(errors)));
    }
    for (i, d) in run.devices.iter().enumerate() {
        let fields = DeviceFields { kind: d.kind, rate_bps: d.rate_bps, bits_per_word: d.bits_per_word, words: &d.words };
        let kind = device_kind(file, &format!("devices[{i}]"), fields)?;
        builder = builder.device(DeviceSetup { name: d.name.clone(), core: CoreId(d.core), side: d.side, kind });
    }
    Ok(LoadedRun { file: file.to_string(), builder, roles, relays: vec![], links: vec![] })
}
