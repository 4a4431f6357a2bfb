//! Board files: chips of one grid and the SerDes links between them.
//!
//! ```json
//! { "version": 1, "profile": "s40c18",
//!   "chips": [{ "name": "a" }, { "name": "b" }],
//!   "serdes": [["a:31", "b:1"]] }
//! ```
//!
//! A chip may name its `profile`; every chip of a board must have the
//! board's (the engine runs one step, one set of class costs and one SerDes
//! cost per run), so a chip naming another is refused, naming it. A SerDes
//! link joins two cores the profile gives a SerDes (`serdes-cores`), each
//! `chip:core`, on two chips; a SerDes carries one link. A placement names
//! its board (`"board": "board.json"`, relative to the placement) and puts
//! each role on a chip (`"chip": "b"`, the first chip when it says none).

use crate::error::MapError;
use crate::loaded::{key_err, load_profile, ProgramSource};
use s40_engine::{Board, ChipProfile, CoreId};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct BoardFile {
    version: u32,
    #[serde(default = "default_profile")]
    profile: String,
    chips: Vec<ChipEntry>,
    #[serde(default)]
    serdes: Vec<[String; 2]>,
}

fn default_profile() -> String {
    "s40c18".into()
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
struct ChipEntry {
    name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    profile: Option<String>,
}

/// Most cores a board may have (core ids are 16-bit; a board of 4096
/// cores is 102 chips of 40).
pub const MAX_CORES: usize = 4096;

/// A board, read and checked: its profile, chips and SerDes links.
#[derive(Clone, Debug)]
pub struct BoardSpec {
    /// The file it came from.
    pub file: String,
    /// The profile every chip runs.
    pub profile: ChipProfile,
    /// The chips and links.
    pub board: Board,
}

impl BoardSpec {
    /// Read board `file` (text `text`); a profile file it names is read
    /// through `files`, relative to it.
    pub fn parse(file: &str, text: &str, files: &dyn ProgramSource) -> Result<BoardSpec, MapError> {
        let b: BoardFile = crate::loaded::schema(file, text)?;
        if b.version != 1 {
            return Err(key_err(file, "version".into(), format!("version {} is not supported (1 is)", b.version)));
        }
        if b.chips.is_empty() {
            return Err(key_err(file, "chips".into(), "no chips: a board has one or more".into()));
        }
        let profile = load_profile(file, &b.profile, files)?;
        if b.chips.len() * profile.grid.len() > MAX_CORES {
            return Err(key_err(
                file,
                "chips".into(),
                format!("{} chips of {} cores: a board has at most {MAX_CORES} cores", b.chips.len(), profile.grid.len()),
            ));
        }
        let mut index = HashMap::new();
        for (i, c) in b.chips.iter().enumerate() {
            let key = format!("chips[{i}]");
            if c.name.is_empty() || !c.name.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '-' || ch == '_') {
                return Err(key_err(file, format!("{key}.name"), format!("`{}`: a chip name is letters, digits, `-` and `_`", c.name)));
            }
            if index.insert(c.name.as_str(), i).is_some() {
                return Err(key_err(file, format!("{key}.name"), format!("two chips are named `{}`", c.name)));
            }
            if let Some(p) = &c.profile {
                if *p != b.profile {
                    return Err(key_err(
                        file,
                        format!("{key}.profile"),
                        format!("chip `{}` names profile `{p}`, the board `{}`: every chip of a board runs the board's profile", c.name, b.profile),
                    ));
                }
            }
        }
        let grid = profile.grid;
        let mut links = vec![];
        let mut used: HashMap<CoreId, usize> = HashMap::new();
        for (i, pair) in b.serdes.iter().enumerate() {
            let mut ends = [CoreId(0); 2];
            for (j, end) in pair.iter().enumerate() {
                let key = format!("serdes[{i}][{j}]");
                let (chip, core) = end
                    .split_once(':')
                    .ok_or_else(|| key_err(file, key.clone(), format!("`{end}`: a SerDes end is `chip:core`, such as `a:31`")))?;
                let k = *index.get(chip).ok_or_else(|| key_err(file, key.clone(), format!("`{end}`: no chip is named `{chip}`")))?;
                let core: u16 = core.parse().map_err(|_| key_err(file, key.clone(), format!("`{end}`: `{core}` is not a core number")))?;
                if !grid.contains(CoreId(core)) {
                    return Err(key_err(file, key, format!("`{end}`: core {core} is outside the {}-core grid", grid.len())));
                }
                if !profile.serdes_cores.contains(&CoreId(core)) {
                    let has: Vec<String> = profile.serdes_cores.iter().map(ToString::to_string).collect();
                    return Err(key_err(
                        file,
                        key,
                        format!("`{end}`: core {core} has no SerDes (profile {} gives SerDes to cores {})", profile.name, has.join(" and ")),
                    ));
                }
                let id = CoreId((k * grid.len()) as u16 + core);
                if let Some(other) = used.insert(id, i) {
                    return Err(key_err(file, key, format!("`{end}`: this SerDes already carries serdes[{other}]; a SerDes has one link")));
                }
                ends[j] = id;
            }
            if ends[0].0 as usize / grid.len() == ends[1].0 as usize / grid.len() {
                return Err(key_err(file, format!("serdes[{i}]"), "both ends are on one chip; a SerDes link joins two chips".into()));
            }
            links.push((ends[0], ends[1]));
        }
        let names = b.chips.iter().map(|c| c.name.clone()).collect();
        Ok(BoardSpec { file: file.to_string(), board: Board::new(grid, names, &links), profile })
    }

    /// The index of chip `name`.
    pub fn chip(&self, name: &str) -> Option<usize> {
        self.board.chips.iter().position(|c| c == name)
    }
}
