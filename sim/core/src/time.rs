//! Simulation time and energy as integer newtypes, and the per-class cost table.
//!
//! Time is in picoseconds ([`Picos`]) so that DB001's class timings (1.5, 2.0,
//! 5.1 ns) and the paper's 1.6 ns step are all exact integers. Energy is in
//! femtojoules ([`Femtojoules`]), exact for every figure in ISA.md §5.

use s40_isa::{Class, Opcode};
use std::fmt;
use std::ops::{Add, AddAssign, Sub};

/// A time or a duration, in picoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Picos(pub u64);

impl Picos {
    /// Zero.
    pub const ZERO: Picos = Picos(0);

    /// Seconds, as a float (reports only).
    pub fn seconds(self) -> f64 {
        self.0 as f64 * 1e-12
    }
}

impl Add for Picos {
    type Output = Picos;
    fn add(self, rhs: Picos) -> Picos {
        Picos(self.0 + rhs.0)
    }
}

impl AddAssign for Picos {
    fn add_assign(&mut self, rhs: Picos) {
        self.0 += rhs.0;
    }
}

impl Sub for Picos {
    type Output = Picos;
    fn sub(self, rhs: Picos) -> Picos {
        Picos(self.0 - rhs.0)
    }
}

impl fmt::Display for Picos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ps", self.0)
    }
}

/// An energy, in femtojoules.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Femtojoules(pub u64);

impl Femtojoules {
    /// Joules, as a float (reports only).
    pub fn joules(self) -> f64 {
        self.0 as f64 * 1e-15
    }
}

impl fmt::Display for Femtojoules {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} fJ", self.0)
    }
}

/// Duration and energy of one opcode of each [`Class`], expanded to a
/// per-opcode table so the hot loop indexes by code.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CostTable {
    /// Duration of each opcode, by code.
    pub time: [Picos; 32],
    /// Energy of each opcode, by code.
    pub energy: [Femtojoules; 32],
}

impl CostTable {
    /// A table from per-class costs, indexed by [`Class::index`].
    pub fn from_classes(time: [Picos; 4], energy: [Femtojoules; 4]) -> CostTable {
        let mut t = CostTable { time: [Picos::ZERO; 32], energy: [Femtojoules(0); 32] };
        for op in Opcode::ALL {
            t.time[op.code() as usize] = time[op.class().index()];
            t.energy[op.code() as usize] = energy[op.class().index()];
        }
        t
    }

    /// DB001's nominal class timings (ALU 1.5 ns, memory and control 5.1 ns,
    /// `unext` 2.0 ns) at 4.5 mW active power (ISA.md §5). Used by unit tests
    /// and the `s40c18-db001` profile.
    pub fn db001() -> CostTable {
        let time = [Picos(1500), Picos(5100), Picos(5100), Picos(2000)];
        let energy = time.map(|t| Femtojoules(t.0 * 45 / 10));
        CostTable::from_classes(time, energy)
    }

    /// Cost of `class`.
    pub fn class_time(&self, class: Class) -> Picos {
        let op = Opcode::ALL.into_iter().find(|o| o.class() == class).unwrap_or(Opcode::Nop);
        self.time[op.code() as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn db001_energy_is_power_times_time() {
        let t = CostTable::db001();
        assert_eq!(t.time[Opcode::Add.code() as usize], Picos(1500));
        assert_eq!(t.energy[Opcode::Add.code() as usize], Femtojoules(6750));
        assert_eq!(t.energy[Opcode::FetchP.code() as usize], Femtojoules(22950));
        assert_eq!(t.class_time(Class::Unext), Picos(2000));
        assert_eq!(format!("{}", Picos(1600)), "1600 ps");
    }
}
