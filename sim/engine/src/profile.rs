//! Chip profiles: the grid, which cores may carry devices, and what each
//! opcode class costs in time and energy.
//!
//! Heads up! read `ISA.md` §5 (timing, energy) and §6 (what is known of the
//! 40C18) first.
//!
//! Two profiles are built in (JSON under `sim/engine/profiles/`):
//!
//! * `s40c18` (the default): one 1.6 ns step per executed opcode, as the
//!   paper's vendor simulator counted ("each step of a generic instruction is
//!   completed in about 1.6 ns", §3.1), and 10 pJ a step, which is 250 mW over
//!   40 cores all active. It is the default because the paper's tables, the
//!   yardstick of every scenario, are in these steps.
//! * `s40c18-db001`: DB001's class timings and 4.5 mW active power.
//!
//! Choices marked \[U\] in ISA.md §6, made here and kept in the profile: the
//! grid is 8 columns × 5 rows (ids 0–39 row by row from the lower left), all
//! 22 edge cores may carry devices, and the SerDes cores are 1 and 31 (both
//! on the edge in this layout, as in the paper's numbering).
//!
//! # SerDes
//!
//! The paper gives the SerDes of cores 1 and 31 "a speed of 400MHz" for
//! 18-bit words between chips (§3.1). [`SerdesCost`] reads that as a
//! 400 MHz *bit* clock, one bit a cycle: an 18-bit word takes 18 / 400 MHz =
//! 45 ns on the wire (`word-ps`: 45,000). A word clock of 400 MHz would be
//! 7.2 Gbit/s a link, four times the chip's own 100 Mword/s parallel ports,
//! which the chip's 2008 process and 250 mW budget make unlikely. To the
//! 45 ns the built-in profiles add `latency-ps` 5,000 (two bit times each for
//! the serialiser and the deserialiser: an assumption, the public record has
//! no figure) and charge `fj-per-word` 180,000 (10 pJ a bit, the energy of
//! a step per bit moved, also an assumption). All three are profile values.
//!
//! A SerDes link is a blocking port like any other: a word starts when both
//! ends have arrived and completes `word-ps + latency-ps` later, and both
//! ends wait for it (the handshake is end to end, so a link moves at most one
//! word per `word-ps + latency-ps`; a word takes at least a memory-class
//! cost, the port cycle that completes it). Its energy is charged to the
//! writing core.

use crate::grid::{CoreId, Grid};
use s40_core::{CostTable, Femtojoules, HazardCheck, Picos};
use s40_isa::Class;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Cost of one opcode of a class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassCost {
    /// Duration, picoseconds.
    pub ps: u64,
    /// Energy, femtojoules.
    pub fj: u64,
}

/// Costs of the four classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Classes {
    /// Register, stack and arithmetic opcodes.
    pub alu: ClassCost,
    /// Memory and port opcodes; also the cost of a port transfer and of an
    /// instruction fetched from a port.
    pub memory: ClassCost,
    /// Control transfers.
    pub control: ClassCost,
    /// `unext`.
    pub unext: ClassCost,
}

/// A chip profile, as read from JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ChipProfile {
    /// Schema version; must be 1.
    pub version: u32,
    /// Short name.
    pub name: String,
    /// What the profile models.
    #[serde(default)]
    pub description: String,
    /// Array shape.
    pub grid: Grid,
    /// Cores whose outward ports may carry devices.
    pub io_cores: Vec<CoreId>,
    /// Cores with a SerDes link.
    #[serde(default)]
    pub serdes_cores: Vec<CoreId>,
    /// Length of the reporting step, picoseconds.
    pub step_ps: u64,
    /// Chip power with every core active, mW (the "% of max" base).
    pub max_power_mw: f64,
    /// Opcode class costs.
    pub classes: Classes,
    /// Power of a suspended core, nanowatts.
    pub suspended_nw: f64,
    /// What a word over a SerDes link between chips costs.
    #[serde(default)]
    pub serdes: SerdesCost,
    /// What a core does at a `+` or `+*` the carry timing hazard makes
    /// unreliable: `"off"`, `"warn"` (the default: add, and count it) or
    /// `"trap"` ([`HazardCheck`]).
    #[serde(default, with = "hazard_check")]
    pub hazards: HazardCheck,
}

/// [`HazardCheck`] in a profile file, by name.
mod hazard_check {
    use s40_core::HazardCheck;
    use serde::{Deserialize, Deserializer, Serializer};

    /// The names, in the order of the variants.
    pub(super) const NAMES: [(&str, HazardCheck); 3] = [("off", HazardCheck::Off), ("warn", HazardCheck::Warn), ("trap", HazardCheck::Trap)];

    pub(super) fn serialize<S: Serializer>(h: &HazardCheck, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(super::hazard_name(*h))
    }

    pub(super) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<HazardCheck, D::Error> {
        let name = String::deserialize(d)?;
        super::hazard_check(&name).ok_or_else(|| serde::de::Error::custom(format!("`{name}` is not a hazard check (off, warn, trap)")))
    }
}

/// The hazard check called `name` (`off`, `warn`, `trap`).
pub fn hazard_check(name: &str) -> Option<HazardCheck> {
    hazard_check::NAMES.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}

/// The name of hazard check `h`.
pub fn hazard_name(h: HazardCheck) -> &'static str {
    hazard_check::NAMES.iter().find(|(_, v)| *v == h).map_or("warn", |(n, _)| n)
}

/// What a word over a SerDes link costs (module docs, "SerDes").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct SerdesCost {
    /// Time a word takes on the wire, ps (18 bits at the bit clock).
    pub word_ps: u64,
    /// Added time from writer to reader, ps.
    pub latency_ps: u64,
    /// Energy of a word, femtojoules, charged to the writing core.
    pub fj_per_word: u64,
}

impl Default for SerdesCost {
    /// 18 bits at 400 Mbit/s, 5 ns of latency, 10 pJ a bit.
    fn default() -> SerdesCost {
        SerdesCost { word_ps: 45_000, latency_ps: 5_000, fj_per_word: 180_000 }
    }
}

impl SerdesCost {
    /// A word's time from start to completion.
    pub fn transfer(&self) -> Picos {
        Picos(self.word_ps + self.latency_ps)
    }
}

/// Why a profile was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum ProfileError {
    /// Not valid JSON for the schema, or a value the chip cannot have.
    #[error(transparent)]
    Key(#[from] crate::json::KeyError),
    /// No built-in profile of that name.
    #[error("no built-in profile `{0}` (built in: s40c18, s40c18-db001)")]
    UnknownBuiltin(String),
}

/// The bounds a profile's values must keep. They are far beyond any real
/// chip, and chosen so that no sum a run makes can overflow: every time stays
/// below the 2^48 ps horizon plus one opcode, and energies are summed in
/// 128 bits.
pub mod limits {
    /// Longest step or opcode, ps (1 ms).
    pub const MAX_PS: u64 = 1_000_000_000;
    /// Most energy an opcode may cost, fJ (1 µJ).
    pub const MAX_FJ: u64 = 1_000_000_000;
    /// Highest chip power, mW (1 MW).
    pub const MAX_MW: f64 = 1e9;
    /// Highest leakage of a suspended core, nW (1 kW).
    pub const MAX_NW: f64 = 1e12;
}

const BUILTIN: [(&str, &str); 2] = [
    ("s40c18", include_str!("../profiles/s40c18.json")),
    ("s40c18-db001", include_str!("../profiles/s40c18-db001.json")),
];

impl ChipProfile {
    /// The default profile, `s40c18`.
    pub fn default_profile() -> ChipProfile {
        ChipProfile::builtin("s40c18").unwrap_or_else(|e| unreachable!("built-in profile is valid: {e}"))
    }

    /// A built-in profile by name.
    pub fn builtin(name: &str) -> Result<ChipProfile, ProfileError> {
        let (_, text) = BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| ProfileError::UnknownBuiltin(name.to_string()))?;
        ChipProfile::from_json(name, text)
    }

    /// Names of the built-in profiles.
    pub fn builtin_names() -> impl Iterator<Item = &'static str> {
        BUILTIN.iter().map(|(n, _)| *n)
    }

    /// Parse and check a profile; `file` names it in errors.
    pub fn from_json(file: &str, text: &str) -> Result<ChipProfile, ProfileError> {
        let p: ChipProfile = crate::json::parse(file, text)?;
        p.check(file)?;
        Ok(p)
    }

    /// Check every value against what a chip can have (see [`limits`]);
    /// `file` names the profile in errors. [`ChipBuilder::build`](crate::ChipBuilder::build)
    /// checks its profile the same way, however it was made.
    pub fn check(&self, file: &str) -> Result<(), ProfileError> {
        let bad = |key: &str, message: String| ProfileError::Key(crate::json::KeyError::new(file, key, message));
        if self.version != 1 {
            return Err(bad("version", format!("version {} is not supported (1 is)", self.version)));
        }
        if self.grid.is_empty() || self.grid.len() > 4096 {
            return Err(bad("grid", format!("{} cores: a grid has 1 to 4096", self.grid.len())));
        }
        for (i, id) in self.io_cores.iter().enumerate() {
            if !self.grid.contains(*id) {
                return Err(bad(&format!("io-cores[{i}]"), format!("core {id} is outside the {}-core grid", self.grid.len())));
            }
            if !self.grid.is_edge(*id) {
                return Err(bad(&format!("io-cores[{i}]"), format!("core {id} is not on the edge")));
            }
        }
        if !(1..=limits::MAX_PS).contains(&self.step_ps) {
            return Err(bad("step-ps", format!("{} ps: a step is 1 to {} ps", self.step_ps, limits::MAX_PS)));
        }
        for class in Class::ALL {
            let c = self.class(class);
            let key = format!("classes.{}", class.name());
            if !(1..=limits::MAX_PS).contains(&c.ps) {
                return Err(bad(&format!("{key}.ps"), format!("{} ps: an opcode takes 1 to {} ps", c.ps, limits::MAX_PS)));
            }
            if c.fj > limits::MAX_FJ {
                return Err(bad(&format!("{key}.fj"), format!("{} fJ: an opcode costs 0 to {} fJ", c.fj, limits::MAX_FJ)));
            }
        }
        if !self.max_power_mw.is_finite() || self.max_power_mw <= 0.0 || self.max_power_mw > limits::MAX_MW {
            return Err(bad("max-power-mw", format!("{} mW: must be above 0 and at most {} mW", self.max_power_mw, limits::MAX_MW)));
        }
        let sd = self.serdes;
        if !(1..=limits::MAX_PS).contains(&sd.word_ps) {
            return Err(bad("serdes.word-ps", format!("{} ps: a SerDes word takes 1 to {} ps", sd.word_ps, limits::MAX_PS)));
        }
        if sd.latency_ps > limits::MAX_PS {
            return Err(bad("serdes.latency-ps", format!("{} ps: a SerDes latency is 0 to {} ps", sd.latency_ps, limits::MAX_PS)));
        }
        if sd.fj_per_word > limits::MAX_FJ {
            return Err(bad("serdes.fj-per-word", format!("{} fJ: a SerDes word costs 0 to {} fJ", sd.fj_per_word, limits::MAX_FJ)));
        }
        for (i, id) in self.serdes_cores.iter().enumerate() {
            if !self.grid.contains(*id) {
                return Err(bad(&format!("serdes-cores[{i}]"), format!("core {id} is outside the grid")));
            }
            if !self.grid.is_edge(*id) {
                return Err(bad(&format!("serdes-cores[{i}]"), format!("core {id} is not on the edge: a SerDes faces off the chip")));
            }
        }
        if !self.suspended_nw.is_finite() || self.suspended_nw < 0.0 || self.suspended_nw > limits::MAX_NW {
            return Err(bad("suspended-nw", format!("{} nW: must be 0 to {} nW", self.suspended_nw, limits::MAX_NW)));
        }
        Ok(())
    }

    /// Cost of `class`.
    pub fn class(&self, class: Class) -> ClassCost {
        match class {
            Class::Alu => self.classes.alu,
            Class::Memory => self.classes.memory,
            Class::Control => self.classes.control,
            Class::Unext => self.classes.unext,
        }
    }

    /// The per-opcode cost table the interpreter charges from.
    pub fn cost_table(&self) -> CostTable {
        CostTable::from_classes(
            Class::ALL.map(|c| Picos(self.class(c).ps)),
            Class::ALL.map(|c| Femtojoules(self.class(c).fj)),
        )
    }

    /// A SerDes word's time from start to completion: `word-ps +
    /// latency-ps`, and at least a memory-class cost (the port cycle that
    /// completes it).
    pub fn serdes_word(&self) -> Picos {
        Picos(self.serdes.transfer().0.max(self.classes.memory.ps))
    }

    /// The reporting step.
    pub fn step(&self) -> Picos {
        Picos(self.step_ps)
    }

    /// True when `id` may carry devices.
    pub fn is_io_core(&self, id: CoreId) -> bool {
        self.io_cores.contains(&id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load() {
        for name in ChipProfile::builtin_names() {
            let p = ChipProfile::builtin(name).unwrap();
            assert_eq!(p.grid.len(), 40);
            assert_eq!(p.io_cores.len(), 22);
        }
        let p = ChipProfile::default_profile();
        assert_eq!(p.cost_table().time[0x14], Picos(1600));
        let d = ChipProfile::builtin("s40c18-db001").unwrap();
        assert_eq!(d.cost_table(), CostTable::db001());
    }

    #[test]
    fn errors_name_the_key() {
        let text = include_str!("../profiles/s40c18.json").replace("\"ps\": 1600, \"fj\": 10000 },\n    \"memory\"", "\"ps\": -1, \"fj\": 10000 },\n    \"memory\"");
        let e = ChipProfile::from_json("p.json", &text).unwrap_err().to_string();
        assert!(e.starts_with("p.json: `classes.alu.ps`: invalid value: integer `-1`"), "{e}");
        let text = include_str!("../profiles/s40c18.json").replace("\"serdes-cores\"", "\"serdes-core\"");
        let e = ChipProfile::from_json("p.json", &text).unwrap_err().to_string();
        assert!(e.starts_with("p.json: `serdes-core`: unknown field `serdes-core`"), "{e}");
        let text = include_str!("../profiles/s40c18.json").replace("\"word-ps\": 45000", "\"word-ps\": 0");
        let e = ChipProfile::from_json("p.json", &text).unwrap_err().to_string();
        assert_eq!(e, "p.json: `serdes.word-ps`: 0 ps: a SerDes word takes 1 to 1000000000 ps");
        let text = include_str!("../profiles/s40c18.json").replace("[0, 1, 2,", "[9, 1, 2,");
        let e = ChipProfile::from_json("p.json", &text).unwrap_err().to_string();
        assert_eq!(e, "p.json: `io-cores[0]`: core 9 is not on the edge");
    }
}
