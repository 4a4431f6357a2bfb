//! The chip and its discrete-event engine.
//!
//! Heads up! read `ISA.md` §4 (ports) and §8 (execution, time) first.
//!
//! | module | owns |
//! | --- | --- |
//! | [`json`] | schema-checked JSON with the failing key's path |
//! | [`grid`] | [`CoreId`], [`Side`], [`Grid`], the port parity rule, [`Board`]: chips joined by SerDes links |
//! | [`profile`] | [`ChipProfile`]: grid, I/O and SerDes cores, class costs, step, power, a SerDes word's cost |
//! | [`build`] | [`ChipBuilder`]: cores, programs and devices, checked, to a [`Simulation`] |
//! | `queue` | the pending events in (time, target) order |
//! | [`sim`] | [`Simulation::run`]: the reference event loop, rendezvous, io status, deadlock |
//! | `direct` | the direct engine: rendezvous from the two local clocks, no queue |
//! | `native` | which cores run on native code (the `s40-jit` crate) on the direct engine, and when it is made |
//! | `threads` | the direct engine on a thread a group of a board's chips, joined by a mailbox where SerDes links cross |
//! | [`cut`] | a direct run to a time handed on to the reference engine as it would stand there, each core's state there |
//! | [`debug`] | a run that pauses, each core's state and last resume state, the traffic log a replay runs against |
//! | [`record`] | the run's happens-before graph: exact re-timing under other costs (what-if), the critical path, each core's slack |
//! | [`event`] | [`SimEvent`], [`Observer`], the event-stream [`Fingerprint`] |
//! | [`stats`] | [`ChipReport`], [`CoreReport`]: what a run measured |
//! | [`error`] | [`BuildError`], [`SimError`], [`DeadlockReport`] |
//!
//! ```text
//!   ChipProfile ─┐
//!   CoreSetup ───┼─► ChipBuilder::build() ─► Simulation ─run()─► Finished + ChipReport
//!   DeviceSetup ─┘        (all checks here)       │ SimEvent
//!                                                 ▼
//!                                              Observer (reports, tracing)
//! ```
//!
//! # How time advances
//!
//! Cores are actors, not threads. A core runs ahead on its own local clock
//! through every opcode that touches only its registers and RAM (the
//! interpreter's [`s40_core::Core::run`]); the engine hears from it only when it
//! reaches a port or io access, which becomes an *arrival event* at the core's
//! local time. Arrivals are handled in global time order, so whenever an
//! arrival is handled, every core's state at that instant is known exactly:
//! a neighbour is either parked on an earlier arrival or still computing.
//! That makes rendezvous, multiport reads and io status polling exact while
//! the hot loop never touches the event queue.
//!
//! A rendezvous completes at max(writer arrival, reader arrival) + the
//! profile's memory-class cost; both sides resume then. Waiting is suspended
//! time, charged leakage only.
//!
//! # Two engines
//!
//! The *reference* engine hands every arrival to one time-ordered queue, as
//! just described. The *direct* engine ([`Engine::Direct`], the default)
//! does without it: it runs a core until it blocks and completes the
//! rendezvous on the spot when the partner is already parked, because a
//! point-to-point rendezvous's times follow from the two local clocks alone
//! (module `direct`). It gives the same counts, times, sink logs, deadlocks
//! and [`Fingerprint`] as the reference engine, which is kept as its oracle:
//! the integration tests and the engine fuzz targets run both and compare.
//! The direct one is the default because it is the fast one: no queue
//! insertion and no time-ordered arrival per word moved, and the lean
//! rendezvous (module `direct`), make a word chain through all 40 cores 2.3
//! times as fast and a stereo frame 1.4 to 2.1 times (the README's
//! "Benchmarks" section has the figures).
//!
//! It hands a run to the reference engine, from time 0, when the answer
//! depends on global time: an `io` status read, a multiport access that
//! could meet partners on more than one port, a trap, or an observer that
//! needs events in time order ([`Observer::any_order`]; the trace and VCD
//! writers do). [`Simulation::engine_ran`] says which ran and why.
//!
//! # Boards
//!
//! Several chips joined by SerDes links are one [`Simulation`]: a
//! [`Board`] numbers the cores chip after chip and answers the grid's
//! questions for all of them, a SerDes link being one more neighbour of the
//! two cores it joins. A lone chip is a board of one, so the engine, the
//! mapping and the reports know one shape. One simulation rather than one
//! per chip coupled at the SerDes, because a SerDes word is a rendezvous
//! like any other: both engines resolve it with the same code (the two ends
//! name the port differently, so a link records the partner's own name for
//! it), the ordering contract and the fingerprint span the board, and a
//! board whose chips do not talk costs what its chips cost one by one (the
//! engine's work is per opcode and per word). A SerDes word waits its wire
//! time (`serdes` in the profile) before the usual memory-class transfer,
//! both ends suspended. The direct engine can still run the chips on
//! threads ([`ChipBuilder::threads`], module `threads`): a copy of the board
//! a thread, each moving its own chips' cores, joined where a SerDes link
//! crosses between them, with the one-thread result.
//!
//! # Ordering contract
//!
//! Events are handled in order of (time, target): among events at one time,
//! the cores' by id, then the devices'. The order is a function of the state
//! alone, not of when each event was posted, so a run can be cut at any time
//! and handed to the reference engine there ([`Simulation::cut_at`]: what a
//! late trace window replays from) with the events of a run from step 0;
//! a first-posted, first-handled order would need the posting history, which
//! the direct engine never had. At time 0 the cores start in id order. A
//! multiport read that finds several writers parked takes the first of
//! right, down, left, up (a writer arriving at the reader's time is parked
//! or not by the target order). Nothing reads the wall clock or a random source, so
//! the same inputs give the same event stream, the same [`Fingerprint`], the
//! same counts and the same output bytes. An interrupt flag
//! ([`Simulation::set_interrupt`]) makes a computing core look at it every
//! 2^20 opcodes; until it is set, that changes no event and no count.
//!
//! What depends on timing, and so on the profile's costs: only what reads
//! time-dependent state, a multiport read or write with more than one live
//! partner, and `io` status. Point-to-point rendezvous give the same words
//! whatever the costs (the shipped programs use nothing else; the jitter
//! test in `tests/integration/jitter.rs` holds them to it).
#![warn(missing_docs, missing_debug_implementations, unreachable_pub)]

pub mod build;
pub mod cut;
pub mod debug;
mod direct;
pub mod error;
pub mod event;
pub mod grid;
pub mod json;
mod native;
pub mod profile;
mod queue;
pub mod record;
pub mod sim;
pub mod stats;
mod threads;

pub use debug::{Access, AccessKind, CoreState, Partner, Progress, Resumed, Traffic, TrafficError};
pub use build::{ChipBuilder, CoreSetup, DeviceKind, DeviceSetup, SourceMap};
pub use cut::CoreAtCut;
pub use error::{BlockedCore, BuildError, DeadlockReport, SimError};
pub use event::{Endpoint, Fingerprint, NoObserver, Observer, SimEvent};
pub use grid::{Board, CoreId, Grid, Side};
pub use profile::{hazard_check, hazard_name, ChipProfile, ProfileError, SerdesCost};
pub use record::{Costs, CriticalPath, DeviceTiming, Graph, Segment};
pub use s40_core::{CostTable, Femtojoules, HazardCheck, Picos};
pub use sim::{Engine, Finished, Ran, SinkLog, Simulation};
pub use stats::{ChipReport, CoreReport, DeviceReport};
