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
use s40_asm::{assemble, Symbols};
use s40_engine::{ChipBuilder, ChipProfile, CoreId, CoreSetup, DeviceKind, DeviceSetup, Picos, Side, SourceMap};
use s40_isa::Word;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct RunFile {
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
    kind: DeviceKindEntry,
    core: u16,
    side: Side,
    #[serde(default)]
    rate_bps: Option<f64>,
    #[serde(default)]
    bits_per_word: Option<u32>,
    #[serde(default)]
    words: Vec<i64>,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum DeviceKindEntry {
    Source,
    Sink,
}

/// Where program and profile files come from: the file system, or text
/// built into the binary (the embedded demo).
pub trait ProgramSource {
    /// The text of `path` (as written in the run file).
    fn read(&self, path: &str) -> std::io::Result<String>;
}

/// A loaded run: the chip, ready to build, and what it was made from.
#[derive(Debug)]
pub struct LoadedRun {
    /// The builder, every program assembled.
    pub builder: ChipBuilder,
    /// Role of each programmed core, with its program file and size.
    pub roles: Vec<(CoreId, String, String, usize)>,
}

fn schema<T: for<'de> Deserialize<'de>>(file: &str, text: &str) -> Result<T, MapError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| MapError::Schema {
        file: file.to_string(),
        path: e.path().to_string(),
        message: e.inner().to_string(),
    })
}

/// Parse and load a run file named `file` with contents `text`; programs and
/// profile files are read through `files`.
pub fn load_run(file: &str, text: &str, files: &dyn ProgramSource) -> Result<LoadedRun, MapError> {
    let run: RunFile = schema(file, text)?;
    let invalid = |key: String, message: String| MapError::Invalid { file: file.to_string(), key, message };
    if run.version != 1 {
        return Err(invalid("version".into(), format!("version {} is not supported (1 is)", run.version)));
    }
    let profile = if ChipProfile::builtin_names().any(|n| n == run.profile) {
        ChipProfile::builtin(&run.profile)?
    } else {
        let text = files.read(&run.profile).map_err(|source| MapError::Read {
            file: file.to_string(),
            key: "profile".into(),
            path: run.profile.clone(),
            source,
        })?;
        ChipProfile::from_json(&run.profile, &text)?
    };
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
        let mut symbols = Symbols { constants: c.constants.clone(), ports: BTreeMap::new() };
        for (name, side) in &c.ports {
            symbols.ports.insert(name.clone(), grid.port_of(id, *side).addr());
        }
        let src = files.read(&c.program).map_err(|source| MapError::Read {
            file: file.to_string(),
            key: format!("cores[{i}].program"),
            path: c.program.clone(),
            source,
        })?;
        match assemble(&c.program, &src, &symbols) {
            Ok(p) => {
                roles.push((id, c.role.clone(), c.program.clone(), p.size()));
                builder = builder.core(CoreSetup {
                    core: id,
                    role: c.role.clone(),
                    image: p.image(),
                    entry: p.entry,
                    source: Some(SourceMap {
                        file: c.program.clone(),
                        slots: p.slot_lines.clone(),
                        text: src.lines().map(str::to_string).collect(),
                    }),
                });
            }
            Err(e) => errors.extend(e.0),
        }
    }
    if !errors.is_empty() {
        return Err(MapError::Asm(s40_asm::AsmErrors(errors)));
    }
    for (i, d) in run.devices.iter().enumerate() {
        let bits = d.bits_per_word.unwrap_or(18);
        let interval = match d.rate_bps {
            None => Picos::ZERO,
            Some(r) if r > 0.0 && r.is_finite() => Picos((bits as f64 / r * 1e12).round() as u64),
            Some(r) => return Err(invalid(format!("devices[{i}].rate-bps"), format!("{r} is not a positive rate"))),
        };
        let kind = match d.kind {
            DeviceKindEntry::Source => {
                let mut words = Vec::with_capacity(d.words.len());
                for (k, &v) in d.words.iter().enumerate() {
                    words.push(Word::from_i64(v).ok_or_else(|| {
                        invalid(format!("devices[{i}].words[{k}]"), format!("{v} does not fit 18 bits"))
                    })?);
                }
                DeviceKind::Source { words, interval, start: Picos::ZERO }
            }
            DeviceKindEntry::Sink => {
                if !d.words.is_empty() {
                    return Err(invalid(format!("devices[{i}].words"), "a sink takes no words".into()));
                }
                DeviceKind::Sink { interval }
            }
        };
        builder = builder.device(DeviceSetup { name: d.name.clone(), core: CoreId(d.core), side: d.side, kind });
    }
    Ok(LoadedRun { builder, roles })
}
