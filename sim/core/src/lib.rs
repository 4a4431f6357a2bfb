//! One core: the interpreter of `ISA.md`, knowing nothing of the engine.
//!
//! Heads up! read `ISA.md` §1–§4 (DB001 §2–§3) first.
//!
//! | module | owns |
//! | --- | --- |
//! | [`time`] | [`Picos`], [`Femtojoules`] and the per-class [`CostTable`] |
//! | [`core`](mod@crate::core) | [`Core`]: registers, stacks, RAM/ROM, [`Core::step`] |
//!
//! # How a core meets the world
//!
//! When an opcode touches a port or the io register, [`Core::step`] returns
//! [`Step::Port`] with a [`PortRequest`] and the core stays parked on that
//! opcode; whoever drives it answers later with [`Core::complete_read`] or
//! [`Core::complete_write`]. (The one call out: [`Core::run_meeting`] asks a
//! [`Rendezvous`] at a data access whether the word moves now, for an engine
//! that can tell at once; if not, the core parks as here.) This is the resumable
//! form of a bus trait: a trait method would have to return "not yet" anyway
//! for a blocking rendezvous, and a returned request lets the engine answer it
//! only once the global clock reaches the core's local time, which is what keeps
//! io polling and multiport reads exact while cores run ahead between port
//! accesses. Unit tests drive a core with a `Vec` of canned port words.
//!
//! ```text
//!   engine ──step()──► Core ──Step::Retired(op)──► engine charges CostTable[op]
//!                        └──Step::Port(req)──────► engine rendezvous ──complete_*()──► Core
//! ```
//!
//! [`Core::run`], which runs to the next access or a time limit, charges the
//! opcodes itself, from a copy of the core's [`CostTable`] durations
//! ([`Core::set_costs`]): a table passed in on every run cost a stereo frame
//! 3.6 % more instructions (its address reloaded at every opcode).
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod core;
pub mod time;

pub use crate::core::{Core, HazardCheck, Layout, Parks, PortRequest, ReadKind, Rendezvous, Step, Trap};
pub use time::{CostTable, Femtojoules, Picos};
