//! [`Cursor`]: a copy of one core run opcode by opcode on its local clock,
//! asked before each opcode whether to stop. Both the chip debugger (a
//! core's state at a time, from the state it last resumed from) and the
//! replay of one core run on it.

use s40_core::{Core, CostTable, Picos, PortRequest, Step, Trap};
use s40_isa::addr::incr;
use s40_isa::{Opcode, Region};

/// A core on its own clock.
#[derive(Clone, Debug)]
pub struct Cursor {
    /// The core.
    pub core: Core,
    /// Its local time: when its next opcode starts.
    pub now: Picos,
    /// Opcodes retired, by code.
    pub counts: [u64; 32],
    /// Instruction words begun (fetched from RAM, ROM or a port).
    pub words: u64,
    /// The RAM word the last opcode stored into, if it was a store into RAM.
    pub last_store: Option<usize>,
    /// The (RAM word, slot) the last opcode came from, if from RAM.
    pub prev: Option<(usize, u8)>,
}

/// What the next opcode is, for a probe to judge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Next {
    /// The word address it comes from (P when a fetch is due).
    pub addr: u16,
    /// Its slot.
    pub slot: u8,
    /// A fetch is due first: the opcode starts a new word.
    pub fetch: bool,
}

/// Why [`Cursor::run`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    /// The next opcode starts at or after the time asked for.
    Reached,
    /// The core reached a port or io access and is parked on it.
    Parked(PortRequest),
    /// The core trapped.
    Trapped(Trap),
    /// The probe asked to stop before the next opcode.
    Stopped,
}

impl Cursor {
    /// A cursor on `core` at local time `now`.
    pub fn new(core: Core, now: Picos, counts: [u64; 32]) -> Cursor {
        // A core resumes after a port opcode: the slot before the one due,
        // or slot 3 when a fetch is due (a port opcode does not end a word).
        let prev = ram(core.word_addr()).map(|w| (w, core.slot().clamp(1, 4) - 1));
        Cursor { core, now, counts, words: 0, last_store: None, prev }
    }

    /// Opcodes retired.
    pub fn opcodes(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Where the next opcode comes from.
    pub fn next(&self) -> Next {
        let c = &self.core;
        match c.slot() {
            4 => Next { addr: c.p() & 0x1FF, slot: 0, fetch: true },
            s => Next { addr: c.word_addr(), slot: s, fetch: false },
        }
    }

    /// The access the next opcode would park on, if it is one: a core whose
    /// next opcode at time `h` is a port access has reached it at `h`.
    pub fn next_access(&self) -> Option<PortRequest> {
        let mut k = self.core.clone();
        match k.step() {
            Step::Port(req) => Some(req),
            _ => None,
        }
    }

    /// Run opcodes that start before `until`, asking `stop` before each
    /// (but the first, when `skip_first`) whether to stop there.
    pub fn run(&mut self, costs: &CostTable, until: Picos, skip_first: bool, stop: &mut dyn FnMut(&Cursor) -> bool) -> Ended {
        let mut first = skip_first;
        loop {
            if let Some(req) = self.core.pending() {
                return Ended::Parked(req);
            }
            if self.now >= until {
                return Ended::Reached;
            }
            if !std::mem::take(&mut first) && stop(self) {
                return Ended::Stopped;
            }
            let fetched = self.core.slot() == 4;
            let next = self.next();
            self.words += u64::from(fetched);
            let (a, b, p) = (self.core.a().get(), self.core.b(), self.core.p());
            match self.core.step() {
                Step::Retired(op) => {
                    self.last_store = stored(op, a, b, p, fetched);
                    self.prev = ram(next.addr).map(|w| (w, next.slot));
                    let c = op.code() as usize & 31;
                    self.now += costs.time[c];
                    self.counts[c] += 1;
                }
                Step::Port(req) => return Ended::Parked(req),
                Step::Trap(t) => return Ended::Trapped(t),
            }
        }
    }
}

/// The RAM word (0..64) `addr` names, if it names one.
pub fn ram(addr: u16) -> Option<usize> {
    match Region::of(u32::from(addr)) {
        Region::Ram(i) => Some(i),
        _ => None,
    }
}

/// The RAM word a store `op` wrote, from the registers before it ran
/// (`fetched`: its word was fetched by the same step, which moved P on).
fn stored(op: Opcode, a: u32, b: u16, p: u16, fetched: bool) -> Option<usize> {
    let addr = match op {
        Opcode::Store | Opcode::StorePlus => a,
        Opcode::StoreB => u32::from(b),
        Opcode::StoreP if fetched => incr(u32::from(p)),
        Opcode::StoreP => u32::from(p),
        _ => return None,
    };
    match Region::of(addr) {
        Region::Ram(i) => Some(i),
        _ => None,
    }
}
