//! Building a chip: programs on cores and devices on edge ports, every check
//! done here so that a [`Simulation`] that exists can run.

use crate::error::BuildError;
use crate::grid::{Board, CoreId, Side};
use crate::profile::{limits, ChipProfile};
use crate::queue::HORIZON;
use crate::sim::Simulation;
use s40_core::{CostTable, Picos};
use s40_isa::Word;

/// Source line of each slot of each RAM word, for reports that point at code.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SourceMap {
    /// The program file.
    pub file: String,
    /// Line number (1-based) of each slot of the word at each address.
    pub slots: Vec<[Option<u32>; 4]>,
    /// Which words are not code: literals `@p` reads and data words.
    pub data: Vec<bool>,
    /// Column (1-based) of each opcode of each word, where known.
    pub cols: Vec<[Option<u32>; 4]>,
    /// The program's source lines.
    pub text: Vec<String>,
}

impl SourceMap {
    /// "file:line `text`" for slot `slot` of the word at `addr`, if known.
    pub fn describe(&self, addr: u16, slot: u8) -> Option<String> {
        self.at(addr, slot, false)
    }

    /// "file:line:col `text`" for slot `slot` of the word at `addr`: the
    /// opcode itself, where its column is known (else as [`SourceMap::describe`]).
    pub fn site(&self, addr: u16, slot: u8) -> Option<String> {
        self.at(addr, slot, true)
    }

    fn at(&self, addr: u16, slot: u8, with_col: bool) -> Option<String> {
        if addr & 0x180 != 0 {
            return None;
        }
        let (word, slot) = (addr as usize & 0x3F, slot as usize);
        let line = (*self.slots.get(word)?.get(slot)?)?;
        let text = self.text.get(line as usize - 1)?.trim();
        let col = self.cols.get(word).and_then(|c| c.get(slot).copied().flatten()).filter(|_| with_col);
        Some(format!("{}:{line}{} `{text}`", self.file, col.map(|c| format!(":{c}")).unwrap_or_default()))
    }
}

/// A program for one core.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CoreSetup {
    /// Where it runs.
    pub core: CoreId,
    /// Its role name (reports use it).
    pub role: String,
    /// RAM from address 0 (at most 64 words).
    pub image: Vec<Word>,
    /// Starting P.
    pub entry: u16,
    /// Where each word came from.
    pub source: Option<SourceMap>,
}

/// What a device does.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceKind {
    /// Offers `words` in order; word k is ready at `start + k × interval`
    /// (interval = bits per word / bit rate; 0 = all ready at once).
    Source {
        /// The stream.
        words: Vec<Word>,
        /// Time between words.
        interval: Picos,
        /// When word 0 is ready.
        start: Picos,
    },
    /// Takes words, at most one per `interval`, and logs them with their times.
    Sink {
        /// Least time between words (0 = no limit).
        interval: Picos,
    },
}

/// A device on an outward port of an I/O-capable edge core.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceSetup {
    /// Name (reports and errors use it).
    pub name: String,
    /// The core it is wired to.
    pub core: CoreId,
    /// The outward side of that core.
    pub side: Side,
    /// What it does.
    pub kind: DeviceKind,
}

/// Collects a chip's programs and devices; [`ChipBuilder::build`] checks them.
#[derive(Clone, Debug)]
pub struct ChipBuilder {
    pub(crate) profile: ChipProfile,
    pub(crate) cores: Vec<CoreSetup>,
    pub(crate) devices: Vec<DeviceSetup>,
    pub(crate) step_limit: u64,
    pub(crate) engine: crate::sim::Engine,
    /// Opcode costs that replace the profile's on single cores.
    pub(crate) core_costs: Vec<(CoreId, CostTable)>,
    /// The chips and their SerDes links (one chip unless told).
    pub(crate) board: Board,
    /// Threads the direct engine may use on a board.
    pub(crate) threads: usize,
    /// Chips that share a thread, by index.
    pub(crate) atoms: Vec<Vec<usize>>,
}

impl ChipBuilder {
    /// A chip of `profile` with no programs; cores without one wait for code
    /// on all ports, as after reset. The step limit defaults to 10^10 steps.
    pub fn new(profile: ChipProfile) -> ChipBuilder {
        let board = Board::single(profile.grid);
        ChipBuilder { profile, cores: vec![], devices: vec![], step_limit: 10_000_000_000, core_costs: vec![], engine: crate::sim::Engine::Direct, board, threads: 1, atoms: vec![] }
    }

    /// Make it a board: chips `chips` of the profile's grid, joined by
    /// SerDes `links` between board core ids (chip k's core i is
    /// k × cores + i). Every core and device id is then a board id.
    pub fn board(mut self, chips: Vec<String>, links: &[(CoreId, CoreId)]) -> ChipBuilder {
        self.board = Board::new(self.profile.grid, chips, links);
        self
    }

    /// The chips and SerDes links the run will have.
    pub fn board_shape(&self) -> &Board {
        &self.board
    }

    /// Put a program on a core.
    pub fn core(mut self, setup: CoreSetup) -> ChipBuilder {
        self.cores.push(setup);
        self
    }

    /// Attach a device.
    pub fn device(mut self, setup: DeviceSetup) -> ChipBuilder {
        self.devices.push(setup);
        self
    }

    /// The devices attached so far.
    pub fn devices(&self) -> &[DeviceSetup] {
        &self.devices
    }

    /// The profile the chip will have.
    pub fn profile(&self) -> &ChipProfile {
        &self.profile
    }

    /// Use `profile` instead of the one given to [`ChipBuilder::new`]. It
    /// must have the same grid: the programs were assembled for their cores'
    /// positions and the links routed on that grid.
    pub fn with_profile(mut self, profile: ChipProfile) -> Result<ChipBuilder, BuildError> {
        let placed = self.profile.grid;
        if profile.grid != placed {
            return Err(BuildError::GridChanged {
                profile: profile.name,
                new: format!("{}x{}", profile.grid.columns, profile.grid.rows),
                placed: format!("{}x{}", placed.columns, placed.rows),
            });
        }
        self.profile = profile;
        Ok(self)
    }

    /// Charge the opcodes of `core` from `costs` instead of the profile's
    /// class costs (a chip whose cores differ, or a timing perturbation).
    /// Port transfers keep the profile's memory-class cost. Every time must
    /// be 1 ps to [`limits::MAX_PS`], every
    /// energy at most [`limits::MAX_FJ`].
    pub fn core_costs(mut self, core: CoreId, costs: CostTable) -> ChipBuilder {
        self.core_costs.push((core, costs));
        self
    }

    /// Run on `engine` ([`crate::sim::Engine::Direct`] unless told).
    pub fn engine(mut self, engine: crate::sim::Engine) -> ChipBuilder {
        self.engine = engine;
        self
    }

    /// Let the direct engine run a board on up to `threads` threads, a
    /// group of chips each (1, the default, is one thread). The result is
    /// the one-thread result; the engine module `threads` says when a run
    /// uses them and how the chips are grouped.
    pub fn threads(mut self, threads: usize) -> ChipBuilder {
        self.threads = threads.max(1);
        self
    }

    /// Keep each list of chips (by index on the board) on one thread: parts
    /// of a board that talk to each other, so no word between them crosses
    /// threads. Chips not listed go one by one.
    pub fn thread_atoms(mut self, atoms: Vec<Vec<usize>>) -> ChipBuilder {
        self.atoms = atoms;
        self
    }

    /// Stop a run whose time passes `steps` reporting steps (at most 2^48 ps
    /// of chip time: 175 billion steps of the default profile).
    pub fn step_limit(mut self, steps: u64) -> ChipBuilder {
        self.step_limit = steps;
        self
    }

    /// The step limit ([`ChipBuilder::step_limit`]).
    pub fn limit(&self) -> u64 {
        self.step_limit
    }

    /// Check everything and make the simulation.
    pub fn build(self) -> Result<Simulation, BuildError> {
        self.profile.check(&self.profile.name)?;
        for (core, costs) in &self.core_costs {
            if !self.board.contains(*core) {
                return Err(BuildError::CostsOutsideGrid { core: *core, cores: self.board.len() });
            }
            let bad_time = costs.time.iter().any(|t| !(1..=limits::MAX_PS).contains(&t.0));
            if bad_time || costs.energy.iter().any(|e| e.0 > limits::MAX_FJ) {
                let key = format!("core {core} costs");
                let message = format!("times must be 1 to {} ps and energies at most {} fJ", limits::MAX_PS, limits::MAX_FJ);
                return Err(crate::profile::ProfileError::Key(crate::json::KeyError::new(&self.profile.name, key, message)).into());
            }
        }
        let max_steps = (HORIZON.0 - 2) / self.profile.step_ps.max(1);
        if self.step_limit > max_steps {
            return Err(BuildError::StepLimitPastHorizon { steps: self.step_limit, max_steps });
        }
        let grid = &self.board;
        if grid.len() > u16::MAX as usize {
            return Err(BuildError::BoardTooLarge { cores: grid.len() });
        }
        let mut serdes_used = std::collections::HashMap::new();
        for (a, b) in grid.links() {
            if let Some(end) = [a, b].into_iter().find(|&e| !grid.contains(e)) {
                return Err(BuildError::SerdesLink { link: format!("{a} - {b}"), why: format!("core {end} is outside the {}-core board", grid.len()) });
            }
            let link = format!("{} - {}", grid.name(a), grid.name(b));
            for end in [a, b] {
                if !self.profile.serdes_cores.contains(&grid.local(end)) {
                    let cores = self.profile.serdes_cores.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ");
                    return Err(BuildError::NoSerdes { link, core: grid.label(end), cores: if cores.is_empty() { "none".into() } else { cores } });
                }
                if let Some(other) = serdes_used.insert(end, link.clone()) {
                    return Err(BuildError::SerdesLink { why: format!("core {} already carries SerDes link {other}; a SerDes has one link", grid.name(end)), link });
                }
            }
            if grid.chip_of(a) == grid.chip_of(b) {
                return Err(BuildError::SerdesLink { link, why: "both ends are on one chip; a SerDes link joins two chips".into() });
            }
        }
        let mut taken = vec![None::<&str>; grid.len()];
        for c in &self.cores {
            if !grid.contains(c.core) {
                return Err(BuildError::CoreOutsideGrid { role: c.role.clone(), core: c.core, cores: grid.len() });
            }
            if let Some(other) = taken[c.core.0 as usize] {
                return Err(BuildError::CoreTaken { core: c.core, first: other.to_string(), second: c.role.clone() });
            }
            taken[c.core.0 as usize] = Some(&c.role);
            if c.image.len() > 64 {
                return Err(BuildError::ProgramTooLarge { role: c.role.clone(), words: c.image.len() });
            }
        }
        let mut used = std::collections::HashMap::new();
        for d in &self.devices {
            if !grid.contains(d.core) {
                return Err(BuildError::DeviceOutsideGrid { device: d.name.clone(), core: d.core });
            }
            if !grid.is_edge(d.core) {
                return Err(BuildError::DeviceOnInnerCore { device: d.name.clone(), core: grid.label(d.core) });
            }
            if !self.profile.is_io_core(grid.local(d.core)) {
                return Err(BuildError::NotIoCore { device: d.name.clone(), core: grid.label(d.core) });
            }
            if let Some(peer) = grid.serdes_peer(d.core, d.side) {
                let link = format!("{} - {}", grid.name(d.core), grid.name(peer));
                return Err(BuildError::SerdesLink { link, why: format!("device `{}` is on the same {} side of core {}", d.name, d.side, grid.name(d.core)) });
            }
            if !grid.is_outward(d.core, d.side) {
                return Err(BuildError::InwardPort { device: d.name.clone(), core: grid.label(d.core), side: d.side });
            }
            if let Some(other) = used.insert((d.core, d.side), d.name.clone()) {
                return Err(BuildError::PortTaken { first: other, second: d.name.clone(), core: grid.label(d.core), side: d.side });
            }
        }
        Ok(Simulation::new(self))
    }
}
