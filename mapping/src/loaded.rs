//! What every input file loads to, and what the loaders share: a
//! [`LoadedRun`] (the chip builder with its roles, relays and links), where
//! program files come from ([`ProgramSource`]), profiles by name or file,
//! a role's program assembled, a device from its file form.
//!
//! The run file, the board file and the placement all sit above this
//! module and none of them above another but the placement, which names its
//! board: the arrows between the loaders point one way.

use crate::error::MapError;
use s40_asm::{assemble, Symbols};
use s40_engine::{ChipBuilder, ChipProfile, CoreId, CoreSetup, DeviceKind, Picos, Simulation, SourceMap};
use s40_isa::Word;
use serde::Deserialize;
use std::collections::BTreeMap;

/// What a device is and does, as run files and placements write it (each
/// entry has these keys beside its own, not flattened, so errors keep their
/// key paths).
#[derive(Clone, Copy, Debug)]
pub(crate) struct DeviceFields<'a> {
    pub(crate) kind: DeviceKindEntry,
    pub(crate) rate_bps: Option<f64>,
    pub(crate) bits_per_word: Option<u32>,
    pub(crate) words: &'a [i64],
}

#[derive(Debug, Deserialize, serde::Serialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub(crate) enum DeviceKindEntry {
    Source,
    Sink,
}

/// Where program and profile files come from: the file system, or text
/// built into the binary (the embedded demo).
pub trait ProgramSource {
    /// The text of `path` (as written in the run file).
    fn read(&self, path: &str) -> std::io::Result<String>;
}

/// Files read from a folder: paths in run files, placements and scenarios
/// are relative to the file that names them.
#[derive(Clone, Debug)]
pub struct Folder {
    /// The folder.
    pub base: std::path::PathBuf,
}

impl ProgramSource for Folder {
    fn read(&self, path: &str) -> std::io::Result<String> {
        crate::files::read_text(&self.base.join(path))
    }
}

/// Files named relative to another file: a placement named by a scenario
/// reads its programs relative to the placement, not the scenario.
#[derive(Clone, Copy)]
pub struct Relative<'a> {
    files: &'a dyn ProgramSource,
    dir: &'a str,
}

impl std::fmt::Debug for Relative<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Relative({:?})", self.dir)
    }
}

impl<'a> Relative<'a> {
    /// Paths relative to the folder of `file` (itself a path `files` reads).
    pub fn to(files: &'a dyn ProgramSource, file: &'a str) -> Relative<'a> {
        Relative { files, dir: file.rsplit_once('/').map_or("", |(d, _)| d) }
    }
}

impl ProgramSource for Relative<'_> {
    fn read(&self, path: &str) -> std::io::Result<String> {
        if self.dir.is_empty() || path.starts_with('/') {
            self.files.read(path)
        } else {
            self.files.read(&format!("{}/{path}", self.dir))
        }
    }
}

/// One programmed core, for summaries.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RoleInfo {
    /// Its core.
    pub core: CoreId,
    /// Role name.
    pub role: String,
    /// Program file.
    pub program: String,
    /// Words of RAM the program uses.
    pub words: usize,
}

/// A loaded run: the chip, ready to build, and what it was made from.
#[derive(Debug)]
pub struct LoadedRun {
    /// The run or placement file it came from (errors name it).
    pub file: String,
    /// The builder, every program assembled.
    pub builder: ChipBuilder,
    /// Every programmed core, by core id.
    pub roles: Vec<RoleInfo>,
    /// Relays the mapper placed (placements only).
    pub relays: Vec<Relay>,
    /// Resolved links (placements only).
    pub links: Vec<LinkInfo>,
}

impl LoadedRun {
    /// Build the chip; a refusal names the file.
    pub fn build(&self) -> Result<Simulation, MapError> {
        self.builder.clone().build().map_err(|error| MapError::Build { file: self.file.clone(), error })
    }

    /// The board's chips in groups that a link of the placement joins (a
    /// link routed over SerDes puts its chips in one group), each group's
    /// chips by index, in order; chips no link joins to another stand alone.
    /// Words go only along links, so a group shares nothing with another:
    /// what [`ChipBuilder::thread_atoms`] wants.
    pub fn chips_joined(&self) -> Vec<Vec<usize>> {
        let board = self.builder.board_shape();
        let mut group: Vec<usize> = (0..board.chips.len()).collect();
        fn root(group: &mut [usize], mut k: usize) -> usize {
            while group[k] != k {
                group[k] = group[group[k]];
                k = group[k];
            }
            k
        }
        for l in &self.links {
            for pair in l.path.windows(2) {
                let (x, y) = (root(&mut group, board.chip_of(pair[0])), root(&mut group, board.chip_of(pair[1])));
                group[x.max(y)] = x.min(y);
            }
        }
        let mut joined: Vec<Vec<usize>> = vec![];
        let mut index = std::collections::HashMap::new();
        for k in 0..group.len() {
            let r = root(&mut group, k);
            let i = *index.entry(r).or_insert_with(|| {
                joined.push(vec![]);
                joined.len() - 1
            });
            joined[i].push(k);
        }
        joined
    }
}

pub(crate) fn schema<T: for<'de> Deserialize<'de>>(file: &str, text: &str) -> Result<T, MapError> {
    Ok(s40_engine::json::parse(file, text)?)
}

/// A built-in profile by name, or a profile file read through `files`;
/// `file` (the file that names it) is named in errors.
pub fn load_profile(file: &str, name: &str, files: &dyn ProgramSource) -> Result<ChipProfile, MapError> {
    if ChipProfile::builtin_names().any(|n| n == name) {
        return Ok(ChipProfile::builtin(name)?);
    }
    let text = files.read(name).map_err(|error| MapError::Read {
        file: file.to_string(),
        key: "profile".into(),
        path: name.to_string(),
        error: not_a_profile(error),
    })?;
    Ok(ChipProfile::from_json(name, &text)?)
}

/// A profile file that is not there may be a misspelt built-in: say which exist.
pub fn not_a_profile(e: std::io::Error) -> std::io::Error {
    match e.kind() {
        std::io::ErrorKind::NotFound => {
            let names: Vec<&str> = ChipProfile::builtin_names().collect();
            std::io::Error::new(e.kind(), format!("{e}, and no built-in profile has that name (built in: {})", names.join(", ")))
        }
        _ => e,
    }
}

/// Read and assemble `program` for role `role` on `core` with its constants
/// and port addresses.
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble_role(
    file: &str,
    key: &str,
    role: &str,
    core: CoreId,
    program: &str,
    constants: &BTreeMap<String, i64>,
    ports: BTreeMap<String, u16>,
    files: &dyn ProgramSource,
) -> Result<(CoreSetup, RoleInfo), MapError> {
    let src = files.read(program).map_err(|error| MapError::Read {
        file: file.to_string(),
        key: key.to_string(),
        path: program.to_string(),
        error,
    })?;
    let symbols = Symbols { constants: constants.clone(), ports };
    let p = assemble(program, &src, &symbols)?;
    let setup = CoreSetup {
        core,
        role: role.to_string(),
        image: p.image(),
        entry: p.entry,
        source: Some(SourceMap {
            file: program.to_string(),
            slots: p.slot_lines.clone(),
            cols: p.slot_cols.clone(),
            data: p.kinds.iter().map(|k| k.is_some_and(|k| k != s40_asm::WordKind::Code)).collect(),
            text: src.lines().map(str::to_string).collect(),
        }),
    };
    Ok((setup, RoleInfo { core, role: role.to_string(), program: program.to_string(), words: p.size() }))
}

/// The engine's device from its file form; `key` names it in errors.
pub(crate) fn device_kind(file: &str, key: &str, d: DeviceFields<'_>) -> Result<DeviceKind, MapError> {
    let invalid = |k: String, message: String| MapError::Key(s40_engine::json::KeyError::new(file, k, message));
    let bits = d.bits_per_word.unwrap_or(18);
    if !(1..=1024).contains(&bits) {
        return Err(invalid(format!("{key}.bits-per-word"), format!("{bits}: a word takes 1 to 1024 bits on the wire")));
    }
    // A rate too slow for the u64 ps clock saturates: the source gives its
    // first word, then none within any run (the engine's sums saturate too).
    let interval = match d.rate_bps {
        None => Picos::ZERO,
        Some(r) if r > 0.0 && r.is_finite() => Picos((bits as f64 / r * 1e12).round().min(u64::MAX as f64) as u64),
        Some(r) => return Err(invalid(format!("{key}.rate-bps"), format!("{r} is not a positive rate"))),
    };
    Ok(match d.kind {
        DeviceKindEntry::Source => {
            let mut words = Vec::with_capacity(d.words.len());
            for (k, &v) in d.words.iter().enumerate() {
                words.push(Word::from_i64(v).ok_or_else(|| invalid(format!("{key}.words[{k}]"), format!("{v} does not fit 18 bits")))?);
            }
            DeviceKind::Source { words, interval, start: Picos::ZERO }
        }
        DeviceKindEntry::Sink => {
            if !d.words.is_empty() {
                return Err(invalid(format!("{key}.words"), "a sink takes no words".into()));
            }
            DeviceKind::Sink { interval }
        }
    })
}

/// A relay the mapper placed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Relay {
    /// Its core.
    pub core: CoreId,
    /// Its role name (`relay:writer.port`).
    pub role: String,
    /// The link it serves: "writer.port -> reader.port".
    pub link: String,
}

/// A resolved link, for maps and reports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LinkInfo {
    /// "a.out -> b.in" (or "a.x -- b.y" when undirected).
    pub name: String,
    /// Its roles: writer and reader (or the name-ordered pair, undirected).
    pub ends: (String, String),
    /// The cores it passes, from one end to the other.
    pub path: Vec<CoreId>,
}

/// A refusal of `key` in `file` ([`MapError::Key`]).
pub(crate) fn key_err(file: &str, key: String, message: String) -> MapError {
    MapError::Key(s40_engine::json::KeyError::new(file, key, message))
}
