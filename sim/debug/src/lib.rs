//! The chip debugger: stop a run and look inside, dump every core's state,
//! and run one core alone against the traffic a run recorded.
//!
//! | module | owns |
//! | --- | --- |
//! | [`cursor`] | [`Cursor`]: a copy of one core run opcode by opcode, asked before each whether to stop |
//! | [`stops`] | breakpoints, watches, conditions on registers, a step's goal |
//! | [`target`] | [`Target`]: what a session runs; [`Stop`]: where and why it stopped |
//! | [`chip`] | [`Chip`]: a chip or board on the reference engine, every core's state at the stop time |
//! | [`view`] | [`CoreView`]: one core as shown (text, JSON), the grid map |
//! | [`session`] | [`Session`]: the commands |
//! | [`dump`] | every core's state where a run stopped, text and JSON |
//! | [`recording`] | [`Recording`]: a run's traffic and each core's start on disk |
//! | [`replay`] | [`Replay`]: one core alone against its recorded traffic |
//!
//! ```text
//!   Simulation ─► Chip ─┐                      ┌─► text / JSON answers
//!                       ├─► Target ◄─ Session ◄┤
//!   Recording ─► Replay ┘      ▲               └── command lines (terminal, --commands, stdin)
//!                            Stops
//! ```
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod chip;
pub mod cursor;
pub mod dump;
pub mod recording;
pub mod replay;
pub mod session;
pub mod stops;
pub mod target;
pub mod view;

pub use chip::Chip;
pub use cursor::Cursor;
pub use dump::dump;
pub use recording::{Recording, RecordingError};
pub use replay::Replay;
pub use session::{Answer, CommandError, Session, HELP};
pub use stops::Stops;
pub use target::{Reason, Stop, Target};
pub use view::CoreView;

#[cfg(test)]
mod tests;
