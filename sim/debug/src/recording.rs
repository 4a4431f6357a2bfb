//! [`Recording`]: a run's traffic on disk, every access of every core with
//! what each core started from, so one core can be run alone against it
//! ([`crate::Replay`]).
//!
//! The file is gzip: one line of JSON (format, version, the run, and per
//! core its start state, costs, source map, the counts the full run ended
//! with and the length of its log), then each core's log in core order, as
//! `s40_engine::Traffic` encodes it. A file that is not one, of another
//! version, or cut short, is refused with the reason.

use s40_core::{Core, CostTable, Picos};
use s40_engine::{Access, CoreId, SourceMap, Simulation, Traffic};
use s40_isa::Word;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;

/// The format name the header carries.
pub const FORMAT: &str = "s40-traffic";
/// The version this build writes and reads.
pub const VERSION: u32 = 1;

/// A recording that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// Reading the file failed.
    #[error("{file}: {error}")]
    Io {
        /// The file.
        file: String,
        /// What failed.
        error: std::io::Error,
    },
    /// The file is not a recording, is of another version, or is damaged.
    #[error("{file}: {why}")]
    Bad {
        /// The file.
        file: String,
        /// Why.
        why: String,
    },
}

/// A core's source map, as the header holds it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SourceRecord {
    /// The program file.
    pub file: String,
    /// Line of each slot of each word.
    pub slots: Vec<[Option<u32>; 4]>,
    /// Which words are literals or data.
    pub data: Vec<bool>,
    /// Column of each slot of each word (left out by recordings that predate it).
    #[serde(default)]
    pub cols: Vec<[Option<u32>; 4]>,
    /// The program's lines.
    pub text: Vec<String>,
}

/// One core in the header.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CoreRecord {
    /// Its id on the chip or board.
    pub id: u16,
    /// "12", or "b:12".
    pub name: String,
    /// "12 (x4,y1)".
    pub label: String,
    /// Its role.
    pub role: Option<String>,
    /// RAM at the start.
    pub ram: Vec<u32>,
    /// P at the start.
    pub p: u16,
    /// Each opcode's time in ps, by code.
    pub costs_ps: Vec<u64>,
    /// Where its words came from.
    pub source: Option<SourceRecord>,
    /// Accesses in its log.
    pub accesses: u64,
    /// Bytes of its log.
    pub bytes: u64,
    /// Opcodes it retired in the full run.
    pub opcodes: u64,
    /// Its local time at the end of the full run, in ps.
    pub end_ps: u64,
    /// Instruction words it fetched from a port.
    pub port_fetches: u64,
    /// The carry-hazard check it ran with (`off`, `warn`, `trap`); left out
    /// by recordings that predate it, which ran with `warn`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hazards: Option<String>,
}

/// The header line.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The run file recorded.
    pub file: String,
    /// Picoseconds a step.
    pub step_ps: u64,
    /// How the run ended.
    pub ended: String,
    /// Every core.
    pub cores: Vec<CoreRecord>,
}

/// A recording: the header and each core's log.
#[derive(Clone, Debug)]
pub struct Recording {
    /// The header.
    pub header: Header,
    /// Each core's log, by core id.
    pub logs: Vec<Vec<u8>>,
}

impl CoreRecord {
    /// The carry-hazard check it ran with.
    pub fn hazard_check(&self) -> s40_engine::HazardCheck {
        self.hazards.as_deref().and_then(s40_engine::hazard_check).unwrap_or_default()
    }

    /// The core as it started.
    pub fn start(&self) -> Core {
        let image: Vec<Word> = self.ram.iter().map(|&w| Word::masked(w)).collect();
        Core::with_program(&image, self.p)
    }

    /// Its opcode times.
    pub fn costs(&self) -> CostTable {
        let mut t = CostTable::from_classes([Picos::ZERO; 4], [s40_engine::Femtojoules(0); 4]);
        for (slot, &ps) in t.time.iter_mut().zip(&self.costs_ps) {
            *slot = Picos(ps);
        }
        t
    }

    /// Its source map.
    pub fn source_map(&self) -> Option<SourceMap> {
        self.source.as_ref().map(|s| SourceMap { file: s.file.clone(), slots: s.slots.clone(), cols: s.cols.clone(), data: s.data.clone(), text: s.text.clone() })
    }

    /// "12 `pe3`".
    pub fn title(&self) -> String {
        match &self.role {
            Some(r) => format!("{} `{r}`", self.name),
            None => self.name.clone(),
        }
    }
}

/// Each core's start state, taken from a chip before it runs.
pub fn start_states(sim: &Simulation) -> Vec<(Vec<u32>, u16)> {
    sim.board().ids().map(|c| {
        let core = sim.inspect(c).core;
        ((0..64).map(|i| core.ram(i).get()).collect(), core.p())
    }).collect()
}

impl Recording {
    /// The recording of `sim`, which ran with its traffic recorded from the
    /// start states `start` ([`start_states`]).
    pub fn of(sim: &mut Simulation, start: Vec<(Vec<u32>, u16)>, file: &str, ended: String) -> Option<Recording> {
        let traffic: Traffic = sim.take_traffic()?;
        let board = sim.board().clone();
        let cores = board
            .ids()
            .zip(start)
            .map(|(c, (ram, p))| {
                let st = sim.inspect(c);
                let i = c.0 as usize;
                CoreRecord {
                    id: c.0,
                    name: board.name(c),
                    label: board.label(c),
                    role: st.role.map(str::to_string),
                    ram,
                    p,
                    costs_ps: sim.costs(c).time.iter().map(|t| t.0).collect(),
                    source: st.source.map(|s| SourceRecord { file: s.file.clone(), slots: s.slots.clone(), data: s.data.clone(), cols: s.cols.clone(), text: s.text.clone() }),
                    accesses: traffic.accesses[i],
                    bytes: traffic.cores[i].len() as u64,
                    opcodes: st.counts.iter().sum(),
                    end_ps: st.now.0,
                    port_fetches: st.port_fetches,
                    hazards: Some(s40_engine::hazard_name(sim.profile().hazards).to_string()),
                }
            })
            .collect();
        let header = Header { format: FORMAT.into(), version: VERSION, file: file.into(), step_ps: sim.profile().step_ps, ended, cores };
        Some(Recording { header, logs: traffic.cores })
    }

    /// Words moved in the run (each appears in its writer's and its reader's log).
    pub fn accesses(&self) -> u64 {
        self.header.cores.iter().map(|c| c.accesses).sum()
    }

    /// The file's bytes.
    pub fn encode(&self) -> Vec<u8> {
        let mut gz = flate2::write::GzEncoder::new(vec![], flate2::Compression::fast());
        let header = serde_json::to_string(&self.header).unwrap_or_default();
        // Writing into a vector does not fail.
        let _ = gz.write_all(header.as_bytes()).and_then(|_| gz.write_all(b"\n"));
        for log in &self.logs {
            let _ = gz.write_all(log);
        }
        gz.finish().unwrap_or_default()
    }

    /// Read `path`.
    pub fn read(path: &Path) -> Result<Recording, RecordingError> {
        let file = path.display().to_string();
        let bad = |why: String| RecordingError::Bad { file: file.clone(), why };
        let raw = std::fs::read(path).map_err(|error| RecordingError::Io { file: file.clone(), error })?;
        if !raw.starts_with(&[0x1f, 0x8b]) {
            return Err(bad("not an s40 recording (`s40 run FILE --record REC` writes one)".into()));
        }
        let mut bytes = vec![];
        flate2::read::GzDecoder::new(&raw[..])
            .read_to_end(&mut bytes)
            .map_err(|e| bad(format!("the recording is cut short or damaged ({e})")))?;
        let nl = bytes.iter().position(|&b| b == b'\n').ok_or_else(|| bad("no header line: not an s40 recording".into()))?;
        let value: serde_json::Value = serde_json::from_slice(&bytes[..nl]).map_err(|_| bad("the header is not JSON: not an s40 recording".into()))?;
        if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT) {
            return Err(bad("not an s40 recording (its header names another format)".into()));
        }
        let version = value.get("version").and_then(|v| v.as_u64());
        if version != Some(u64::from(VERSION)) {
            return Err(bad(format!(
                "a recording of version {}, which this s40 does not read (it reads version {VERSION}): record it again",
                version.map_or("?".into(), |v| v.to_string())
            )));
        }
        let header: Header = serde_json::from_value(value).map_err(|e| bad(format!("the header is damaged: {e}")))?;
        let mut logs = vec![];
        let mut at = nl + 1;
        for c in &header.cores {
            let end = at.checked_add(c.bytes as usize).filter(|&e| e <= bytes.len()).ok_or_else(|| {
                bad(format!("the recording is cut short: the log of core {} ends past the file", c.title()))
            })?;
            logs.push(bytes[at..end].to_vec());
            at = end;
        }
        if at != bytes.len() {
            return Err(bad(format!("{} bytes after the last log: the recording is damaged", bytes.len() - at)));
        }
        if header.cores.iter().any(|c| c.ram.len() != 64 || c.costs_ps.len() != 32) {
            return Err(bad("the header is damaged: a core's RAM or costs have the wrong length".into()));
        }
        Ok(Recording { header, logs })
    }

    /// The core a user names: a role, or a core name.
    pub fn find(&self, role: Option<&str>, core: Option<&str>) -> Result<usize, String> {
        let cores = &self.header.cores;
        let found = match (role, core) {
            (Some(r), _) => cores.iter().position(|c| c.role.as_deref() == Some(r)),
            (None, Some(n)) => cores.iter().position(|c| c.name == n),
            (None, None) => return Err("name the core to replay: --role ROLE or --core N".into()),
        };
        found.ok_or_else(|| {
            let all = cores.iter().filter(|c| c.role.is_some()).count();
            let roles: Vec<&str> = cores.iter().filter_map(|c| c.role.as_deref()).take(8).collect();
            let more = if all > roles.len() { format!(", ... {all} in all") } else { String::new() };
            match role {
                Some(r) => format!("no role `{r}` in the recording (roles: {}{more})", roles.join(", ")),
                None => format!("no core `{}` in the recording (cores 0 to {})", core.unwrap_or_default(), cores.len().saturating_sub(1)),
            }
        })
    }

    /// The accesses of core `i`, decoded.
    pub fn accesses_of(&self, i: usize) -> Result<Vec<Access>, String> {
        Traffic::decode(&self.logs[i]).collect::<Result<Vec<_>, _>>().map_err(|e| format!("core {}: {e}", self.header.cores[i].title()))
    }

    /// The id of core `i`.
    pub fn id(&self, i: usize) -> CoreId {
        CoreId(self.header.cores[i].id)
    }
}
