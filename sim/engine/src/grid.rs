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
//!
//! A [`Board`] is one or more chips of one grid joined by SerDes links. Its
//! core ids run chip after chip (chip k's core i is k × cores + i), and it
//! answers the grid's questions (neighbours, outward sides, port names) for
//! every core of the board: a SerDes link is a neighbour across chips,
//! through the SerDes core's outward side. Its two ends may name the link's
//! port differently, since each end's name follows its own position.

use s40_isa::Port;
use serde::{Deserialize, Serialize};
use std::fmt;

/// One core's index in the grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, schemars::JsonSchema)]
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

/// Chips of one grid and the SerDes links between them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Board {
    /// Each chip's grid.
    pub grid: Grid,
    /// Chip names, in id order (one unnamed chip for a lone chip).
    pub chips: Vec<String>,
    /// SerDes links, by board core id: (end, its outward side) both ways.
    serdes: Vec<((CoreId, Side), (CoreId, Side))>,
}

impl Board {
    /// A lone chip.
    pub fn single(grid: Grid) -> Board {
        Board { grid, chips: vec![String::new()], serdes: vec![] }
    }

    /// Chips `chips` of `grid` joined by `serdes` links between board core
    /// ids, each through its end's first outward side (north, east, south,
    /// west). [`crate::ChipBuilder::build`] checks the links.
    pub fn new(grid: Grid, chips: Vec<String>, serdes: &[(CoreId, CoreId)]) -> Board {
        let mut b = Board { grid, chips, serdes: vec![] };
        b.serdes = serdes.iter().map(|&(x, y)| ((x, b.serdes_side(x)), (y, b.serdes_side(y)))).collect();
        b
    }

    /// The side a SerDes on core `id` uses: its first outward side.
    pub fn serdes_side(&self, id: CoreId) -> Side {
        let local = self.local(id);
        Side::ALL.into_iter().find(|&s| self.grid.is_outward(local, s)).unwrap_or(Side::North)
    }

    /// The SerDes links, as pairs of board core ids.
    pub fn links(&self) -> impl Iterator<Item = (CoreId, CoreId)> + '_ {
        self.serdes.iter().map(|&((a, _), (b, _))| (a, b))
    }

    /// True for a board of more than one chip.
    pub fn is_board(&self) -> bool {
        self.chips.len() > 1
    }

    /// Cores on the board.
    pub fn len(&self) -> usize {
        self.grid.len() * self.chips.len()
    }

    /// True for a board without cores.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when `id` is on the board.
    pub fn contains(&self, id: CoreId) -> bool {
        (id.0 as usize) < self.len()
    }

    /// Every board core id.
    pub fn ids(&self) -> impl Iterator<Item = CoreId> {
        (0..self.len() as u16).map(CoreId)
    }

    /// The chip (its index) of `id`.
    pub fn chip_of(&self, id: CoreId) -> usize {
        id.0 as usize / self.grid.len().max(1)
    }

    /// `id` as a core of its own chip.
    pub fn local(&self, id: CoreId) -> CoreId {
        CoreId((id.0 as usize % self.grid.len().max(1)) as u16)
    }

    /// The board id of core `local` of chip `chip`.
    pub fn global(&self, chip: usize, local: CoreId) -> CoreId {
        CoreId((chip * self.grid.len() + local.0 as usize) as u16)
    }

    /// (column, row) of `id` on its chip.
    pub fn pos(&self, id: CoreId) -> (u16, u16) {
        self.grid.pos(self.local(id))
    }

    /// The SerDes link on `side` of `id`: the other end.
    pub fn serdes_peer(&self, id: CoreId, side: Side) -> Option<CoreId> {
        self.serdes.iter().find_map(|&(a, b)| match () {
            _ if a == (id, side) => Some(b.0),
            _ if b == (id, side) => Some(a.0),
            _ => None,
        })
    }

    /// True when `side` of `id` carries a SerDes link.
    pub fn is_serdes(&self, id: CoreId, side: Side) -> bool {
        self.serdes_peer(id, side).is_some()
    }

    /// The core across `side` of `id`: a neighbour on its chip, or the far
    /// end of a SerDes link.
    pub fn neighbour(&self, id: CoreId, side: Side) -> Option<CoreId> {
        match self.grid.neighbour(self.local(id), side) {
            Some(n) => Some(self.global(self.chip_of(id), n)),
            None => self.serdes_peer(id, side),
        }
    }

    /// The side of `from` that faces `to`; `None` when they are not joined.
    pub fn side_towards(&self, from: CoreId, to: CoreId) -> Option<Side> {
        Side::ALL.into_iter().find(|&s| self.neighbour(from, s) == Some(to))
    }

    /// True when `side` of `id` faces off its chip with no SerDes link on it.
    pub fn is_outward(&self, id: CoreId, side: Side) -> bool {
        self.grid.is_outward(self.local(id), side) && !self.is_serdes(id, side)
    }

    /// True when `id` is on the edge of its chip.
    pub fn is_edge(&self, id: CoreId) -> bool {
        self.grid.is_edge(self.local(id))
    }

    /// The port name `id` uses for the link on `side` (its own position's parity).
    pub fn port_of(&self, id: CoreId, side: Side) -> Port {
        self.grid.port_of(self.local(id), side)
    }

    /// The side of `id` that port `p` faces.
    pub fn side_of(&self, id: CoreId, p: Port) -> Side {
        self.grid.side_of(self.local(id), p)
    }

    /// The chip's name and the core: "b:12"; just "12" on a lone chip.
    pub fn name(&self, id: CoreId) -> String {
        match self.is_board() {
            true => format!("{}:{}", self.chips[self.chip_of(id)], self.local(id)),
            false => id.to_string(),
        }
    }

    /// "b:12 (x4,y1)", or "12 (x4,y1)" on a lone chip: for messages.
    pub fn label(&self, id: CoreId) -> String {
        let (x, y) = self.pos(id);
        format!("{} (x{x},y{y})", self.name(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_serdes_link_joins_two_chips_through_their_outward_sides() {
        let g = Grid { columns: 8, rows: 5 };
        let b = Board::new(g, vec!["a".into(), "b".into()], &[(CoreId(31), CoreId(41))]);
        assert_eq!(b.len(), 80);
        assert_eq!(b.serdes_side(CoreId(31)), Side::East);
        assert_eq!(b.serdes_side(CoreId(41)), Side::South);
        assert_eq!(b.neighbour(CoreId(31), Side::East), Some(CoreId(41)));
        assert_eq!(b.neighbour(CoreId(41), Side::South), Some(CoreId(31)));
        assert_eq!(b.side_towards(CoreId(41), CoreId(31)), Some(Side::South));
        assert_eq!(b.neighbour(CoreId(47), Side::North), Some(CoreId(55)), "chip b's own neighbours");
        assert!(!b.is_outward(CoreId(31), Side::East), "the SerDes side is taken by the link");
        assert_eq!(b.port_of(CoreId(31), Side::East), Port::Left);
        assert_eq!(b.port_of(CoreId(41), Side::South), Port::Up, "the ends name the link differently");
        assert_eq!(b.label(CoreId(52)), "b:12 (x4,y1)");
        assert_eq!(Board::single(g).label(CoreId(12)), "12 (x4,y1)");
    }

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
