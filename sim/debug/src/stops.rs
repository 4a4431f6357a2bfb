//! What stops a run: breakpoints (a time, a source line or RAM word of a
//! core, a write to a RAM word, a transfer over a link), their conditions
//! on the registers, and the goal of a `step`.

use crate::cursor::{ram, Cursor};
use s40_core::{Core, Picos};
use s40_engine::CoreId;

/// A register a condition reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reg {
    /// T.
    T,
    /// S.
    S,
    /// R.
    R,
    /// A.
    A,
    /// B.
    B,
    /// P.
    P,
}

/// A comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmp {
    /// `==`.
    Eq,
    /// `!=`.
    Ne,
    /// `<`.
    Lt,
    /// `<=`.
    Le,
    /// `>`.
    Gt,
    /// `>=`.
    Ge,
}

/// `t == 7`: a register against a number (18-bit words compare unsigned).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Condition {
    /// The register.
    pub reg: Reg,
    /// How.
    pub cmp: Cmp,
    /// Against what.
    pub value: u32,
}

impl Condition {
    /// True on `core`'s registers.
    pub fn holds(&self, core: &Core) -> bool {
        let v = match self.reg {
            Reg::T => core.t().get(),
            Reg::S => core.s().get(),
            Reg::R => core.r().get(),
            Reg::A => core.a().get(),
            Reg::B => u32::from(core.b()),
            Reg::P => u32::from(core.p()),
        };
        match self.cmp {
            Cmp::Eq => v == self.value,
            Cmp::Ne => v != self.value,
            Cmp::Lt => v < self.value,
            Cmp::Le => v <= self.value,
            Cmp::Gt => v > self.value,
            Cmp::Ge => v >= self.value,
        }
    }
}

/// Where a breakpoint is.
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    /// A time.
    Time(Picos),
    /// A core reaching code: the (RAM word, slot) pairs of a source line,
    /// or slot 0 of a RAM word.
    Code {
        /// The core.
        core: CoreId,
        /// (RAM word 0..64, slot).
        at: Vec<(usize, u8)>,
        /// Stop only on entering it from other code (a source line: not at
        /// each of its opcodes, nor at each round of a loop within it).
        entry: bool,
    },
    /// A store into RAM word `word` of `core`.
    Watch {
        /// The core.
        core: CoreId,
        /// RAM word 0..64.
        word: usize,
    },
    /// The next word moved between any of these pairs of cores (either way).
    Link(Vec<(CoreId, CoreId)>),
    /// The next word moved over any SerDes link.
    Serdes,
}

/// A breakpoint or watch, as the user set it.
#[derive(Clone, Debug, PartialEq)]
pub struct Breakpoint {
    /// Its number.
    pub id: usize,
    /// Where.
    pub place: Place,
    /// Every one must hold.
    pub conditions: Vec<Condition>,
    /// As typed, for listings.
    pub text: String,
    /// Times it stopped the run.
    pub hits: u64,
}

/// What a `step` runs to on one core.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    /// Until it has retired this many opcodes in all.
    Opcodes(u64),
    /// To the start of its next instruction word.
    Word,
    /// To its next port or io access.
    Port,
}

/// The breakpoints and the step under way.
#[derive(Clone, Debug, Default)]
pub struct Stops {
    /// Set breakpoints.
    pub breaks: Vec<Breakpoint>,
    /// The step under way: its core and goal.
    pub step: Option<(CoreId, Goal)>,
    /// A time to stop at (`advance`).
    pub until: Option<Picos>,
    next_id: usize,
}

/// Which stop a core met.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Met {
    /// Breakpoint or watch, by index in [`Stops::breaks`].
    Break(usize),
    /// The step's goal.
    Step,
}

impl Stops {
    /// Add a breakpoint; its number.
    pub fn add(&mut self, place: Place, conditions: Vec<Condition>, text: String) -> usize {
        self.next_id += 1;
        self.breaks.push(Breakpoint { id: self.next_id, place, conditions, text, hits: 0 });
        self.next_id
    }

    /// Cores that must be run opcode by opcode to find their stops.
    pub fn watched(&self) -> Vec<CoreId> {
        let mut v: Vec<CoreId> = self
            .breaks
            .iter()
            .filter_map(|b| match b.place {
                Place::Code { core, .. } | Place::Watch { core, .. } => Some(core),
                _ => None,
            })
            .chain(self.step.map(|(c, _)| c))
            .collect();
        v.sort();
        v.dedup();
        v
    }

    /// The earliest time stop after `after`.
    pub fn time_after(&self, after: Picos) -> Option<(Picos, Option<usize>)> {
        let times = self.breaks.iter().enumerate().filter_map(|(i, b)| match b.place {
            Place::Time(t) if t > after => Some((t, Some(i))),
            _ => None,
        });
        times.chain(self.until.filter(|&t| t > after).map(|t| (t, None))).min_by_key(|x| x.0)
    }

    /// The stop `core` meets before the opcode `cur` is about to run (or,
    /// when `parked`, at the access it has reached).
    pub fn met(&self, core: CoreId, cur: &Cursor, parked: bool) -> Option<Met> {
        if let Some((c, goal)) = self.step {
            let done = match goal {
                Goal::Opcodes(n) => cur.opcodes() >= n,
                Goal::Word => cur.next().fetch && !parked,
                Goal::Port => parked,
            };
            if c == core && done {
                return Some(Met::Step);
            }
        }
        if parked {
            return None;
        }
        let next = cur.next();
        let here = ram(next.addr).map(|w| (w, next.slot));
        self.breaks.iter().position(|b| {
            let at = match &b.place {
                Place::Code { core: c, at, entry } => {
                    *c == core && here.is_some_and(|h| at.contains(&h)) && !(*entry && cur.prev.is_some_and(|p| at.contains(&p)))
                }
                Place::Watch { core: c, word } => *c == core && cur.last_store == Some(*word),
                _ => false,
            };
            at && b.conditions.iter().all(|k| k.holds(&cur.core))
        }).map(Met::Break)
    }

    /// The breakpoint a word moved between `a` and `b` meets, if any.
    pub fn link_met(&self, a: CoreId, b: CoreId, serdes: bool) -> Option<usize> {
        self.breaks.iter().position(|k| match &k.place {
            Place::Link(pairs) => pairs.iter().any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b)),
            Place::Serdes => serdes,
            _ => false,
        })
    }

    /// True when some breakpoint watches transfers.
    pub fn watches_links(&self) -> bool {
        self.breaks.iter().any(|b| matches!(b.place, Place::Link(_) | Place::Serdes))
    }

    /// Remove breakpoint `id`; false if there is none.
    pub fn delete(&mut self, id: usize) -> bool {
        let before = self.breaks.len();
        self.breaks.retain(|b| b.id != id);
        self.breaks.len() != before
    }
}
