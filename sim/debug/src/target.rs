//! [`Target`]: what the debugger runs, a whole chip ([`crate::Chip`]) or
//! one core against its recorded traffic ([`crate::Replay`]), and
//! [`Stop`], where and why it stopped.

use crate::stops::Stops;
use crate::view::CoreView;
use s40_core::Picos;
use s40_engine::{CoreId, Endpoint, SimError, SourceMap};
use s40_isa::Word;

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Reason {
    /// Not run yet.
    Start,
    /// A breakpoint or watch, by number.
    Break(usize),
    /// A step reached its goal.
    Step,
    /// `advance` reached its time.
    Until,
    /// A word moved over a watched link.
    Link {
        /// The breakpoint's number.
        id: usize,
        /// The writer.
        from: Endpoint,
        /// The reader.
        to: Endpoint,
        /// The word.
        value: Word,
    },
    /// The run ended well.
    Finished,
    /// A replayed core asked for other traffic than the recording holds.
    Departed(String),
    /// The run ended badly, or was interrupted.
    Error(SimError),
}

/// A stop: when, why, and the core it concerns.
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    /// The view's time.
    pub at: Picos,
    /// Why.
    pub reason: Reason,
    /// The core that met it, if one did.
    pub core: Option<CoreId>,
}

impl Stop {
    /// The start of a session.
    pub fn start() -> Stop {
        Stop { at: Picos::ZERO, reason: Reason::Start, core: None }
    }

    /// The error that ended the run, if one did.
    pub fn error(&self) -> Option<&SimError> {
        match &self.reason {
            Reason::Error(e) => Some(e),
            _ => None,
        }
    }
}

/// What a debugger session runs.
pub trait Target {
    /// Picoseconds a step.
    fn step_ps(&self) -> u64;
    /// Every core, in id order.
    fn cores(&self) -> Vec<CoreId>;
    /// Columns of a chip's grid (for the map).
    fn columns(&self) -> u16;
    /// Chip names.
    fn chips(&self) -> Vec<String>;
    /// "12", or "b:12" on a board.
    fn name(&self, c: CoreId) -> String;
    /// The role of core `c`.
    fn role(&self, c: CoreId) -> Option<String>;
    /// Where the words of core `c` came from.
    fn source(&self, c: CoreId) -> Option<SourceMap>;
    /// The cores wired to `c`, and whether over SerDes.
    fn partners(&self, c: CoreId) -> Vec<(CoreId, bool)>;
    /// Core `c` at time `at` (a stop's time).
    fn view(&self, c: CoreId, at: Picos) -> CoreView;
    /// Run from stop `last` to the next stop `stops` ask for.
    fn advance(&mut self, stops: &Stops, last: &Stop) -> Stop;
    /// Back to time 0.
    fn restart(&mut self) -> Result<(), SimError>;
}
