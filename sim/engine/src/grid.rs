//! The grid: core ids, positions, compass sides, and the F18A's parity rule
//! that names each link's port the same on both ends.
//!
//! Heads up! read `ISA.md` §1.2 ("Port naming on the grid") first.
//!
//! Core ids count from the lower left, row by row: id = row × columns + column.
//! Row 0 is the bottom row, as GA144's node 000 is the lower left.
//!
//! * column even: east = `right`, west = `left`; column odd: east = `left`, west = `right`;
//! * row even: north = `down`, south = `up`; row odd: north = `up`, south = `down`.

use s40_isa::Port;
use serde::{Deserialize, Serialize};
use std::fmt;

/// One core's index in the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct CoreId(pub u16);

impl fmt::Display for CoreId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A compass side of a core.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// Towards higher rows.
    North,
    /// Towards higher columns.
    East,
    /// Towards row 0.
    South,
    /// Towards column 0.
    West,
}

impl Side {
    /// All four.
    pub const ALL: [Side; 4] = [Side::North, Side::East, Side::South, Side::West];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Side::North => "north",
            Side::East => "east",
            Side::South => "south",
            Side::West => "west",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The shape of the core array.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Grid {
    /// Cores per row.
    pub columns: u16,
    /// Rows.
    pub rows: u16,
}

impl Grid {
    /// Number of cores.
    pub fn len(&self) -> usize {
        self.columns as usize * self.rows as usize
    }

    /// True for a grid without cores.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when `id` is on the grid.
    pub fn contains(&self, id: CoreId) -> bool {
        (id.0 as usize) < self.len()
    }

    /// (column, row) of `id`.
    pub fn pos(&self, id: CoreId) -> (u16, u16) {
        (id.0 % self.columns, id.0 / self.columns)
    }

    /// The core at (column, row).
    pub fn at(&self, x: u16, y: u16) -> Option<CoreId> {
        (x < self.columns && y < self.rows).then_some(CoreId(y * self.columns + x))
    }

    /// Every core id.
    pub fn ids(&self) -> impl Iterator<Item = CoreId> {
        (0..self.len() as u16).map(CoreId)
    }

    /// The neighbour of `id` on `side`, if the grid has one.
    pub fn neighbour(&self, id: CoreId, side: Side) -> Option<CoreId> {
        let (x, y) = self.pos(id);
        match side {
            Side::North => self.at(x, y + 1),
            Side::South => y.checked_sub(1).and_then(|y| self.at(x, y)),
            Side::East => self.at(x + 1, y),
            Side::West => x.checked_sub(1).and_then(|x| self.at(x, y)),
        }
    }

    /// The side of `from` that faces its neighbour `to`; `None` when they
    /// are not neighbours.
    pub fn side_towards(&self, from: CoreId, to: CoreId) -> Option<Side> {
        Side::ALL.into_iter().find(|&s| self.neighbour(from, s) == Some(to))
    }

    /// True when `side` of `id` faces off the chip.
    pub fn is_outward(&self, id: CoreId, side: Side) -> bool {
        self.neighbour(id, side).is_none()
    }

    /// True when any side of `id` faces off the chip.
    pub fn is_edge(&self, id: CoreId) -> bool {
        Side::ALL.iter().any(|&s| self.is_outward(id, s))
    }

    /// The port name `id` uses for the link on `side` (ISA.md §1.2).
    pub fn port_of(&self, id: CoreId, side: Side) -> Port {
        let (x, y) = self.pos(id);
        match side {
            Side::East if x % 2 == 0 => Port::Right,
            Side::East => Port::Left,
            Side::West if x % 2 == 0 => Port::Left,
            Side::West => Port::Right,
            Side::North if y % 2 == 0 => Port::Down,
            Side::North => Port::Up,
            Side::South if y % 2 == 0 => Port::Up,
            Side::South => Port::Down,
        }
    }

    /// The side of `id` that port `p` faces.
    pub fn side_of(&self, id: CoreId, p: Port) -> Side {
        Side::ALL.into_iter().find(|&s| self.port_of(id, s) == p).unwrap_or(Side::North)
    }

    /// "12 (x4,y1)": id and position, for messages.
    pub fn label(&self, id: CoreId) -> String {
        let (x, y) = self.pos(id);
        format!("{id} (x{x},y{y})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_ends_of_a_link_use_one_port_name() {
        let g = Grid { columns: 8, rows: 5 };
        for id in g.ids() {
            for side in Side::ALL {
                if let Some(n) = g.neighbour(id, side) {
                    let back = Side::ALL.into_iter().find(|&s| g.neighbour(n, s) == Some(id)).unwrap();
                    assert_eq!(g.port_of(id, side), g.port_of(n, back), "{id} {side}");
                }
            }
        }
        assert_eq!(g.port_of(CoreId(0), Side::East), Port::Right, "000-001 is right for both");
        assert_eq!(g.port_of(CoreId(1), Side::West), Port::Right);
        assert_eq!(g.port_of(CoreId(0), Side::North), Port::Down, "rows 0-1 link is down");
        assert_eq!(g.port_of(CoreId(8), Side::South), Port::Down);
        assert_eq!(g.side_of(CoreId(1), Port::Left), Side::East);
    }

    #[test]
    fn edges() {
        let g = Grid { columns: 8, rows: 5 };
        assert_eq!(g.ids().filter(|&i| g.is_edge(i)).count(), 22);
        assert!(g.is_outward(CoreId(31), Side::East));
        assert!(!g.is_edge(CoreId(9)));
        assert_eq!(g.label(CoreId(12)), "12 (x4,y1)");
    }
}
