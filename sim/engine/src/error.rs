//! Errors: refusing to build a chip, and the ways a run can end badly.

use crate::grid::{CoreId, Side};
use s40_core::{Picos, Trap};
use std::fmt;
use thiserror::Error;

/// Why a chip was not built. Nothing has run.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The profile has a value no chip can have.
    #[error(transparent)]
    Profile(#[from] crate::profile::ProfileError),
    /// A profile swapped in for a placed chip has another grid: the cores
    /// and port addresses were worked out for the first.
    #[error("profile `{profile}` has a {new} grid, but the programs were placed and routed on {placed}; use a profile with the same grid")]
    GridChanged {
        /// The profile swapped in.
        profile: String,
        /// Its grid, "10x4".
        new: String,
        /// The grid the chip was placed on.
        placed: String,
    },
    /// A per-core cost table for a core the grid does not have.
    #[error("a cost table is given for core {core}, outside the grid (cores 0..{cores})")]
    CostsOutsideGrid {
        /// The core.
        core: CoreId,
        /// Cores in the grid.
        cores: usize,
    },
    /// A program placed on a core the grid does not have.
    #[error("role `{role}`: core {core} is outside the grid (cores 0..{cores})")]
    CoreOutsideGrid {
        /// The role.
        role: String,
        /// The core asked for.
        core: CoreId,
        /// Cores in the grid.
        cores: usize,
    },
    /// Two programs on one core.
    #[error("core {core} is given to both `{first}` and `{second}`")]
    CoreTaken {
        /// The core.
        core: CoreId,
        /// The first role.
        first: String,
        /// The second role.
        second: String,
    },
    /// A step limit past the 2^48 ps of chip time a run can simulate.
    #[error("step limit {steps} is past what one run can simulate: at most {max_steps} steps (2^48 ps) with this profile")]
    StepLimitPastHorizon {
        /// The limit asked for.
        steps: u64,
        /// The largest limit this profile's step allows.
        max_steps: u64,
    },
    /// A RAM image over 64 words.
    #[error("role `{role}`: needs {words} words, a core has 64")]
    ProgramTooLarge {
        /// The role.
        role: String,
        /// Its size.
        words: usize,
    },
    /// A device on a core the grid does not have.
    #[error("device `{device}`: core {core} is outside the grid")]
    DeviceOutsideGrid {
        /// The device.
        device: String,
        /// The core asked for.
        core: CoreId,
    },
    /// A device on a core with no outward side.
    #[error("device `{device}`: core {core} is an inner core; devices attach to edge cores")]
    DeviceOnInnerCore {
        /// The device.
        device: String,
        /// The core.
        core: String,
    },
    /// A device on an edge core the profile does not list as I/O-capable.
    #[error("device `{device}`: core {core} has no I/O in this profile")]
    NotIoCore {
        /// The device.
        device: String,
        /// The core.
        core: String,
    },
    /// A device on a side that faces another core.
    #[error("device `{device}`: the {side} side of core {core} faces another core, not the outside")]
    InwardPort {
        /// The device.
        device: String,
        /// The core.
        core: String,
        /// The side.
        side: Side,
    },
    /// A SerDes link on a core the profile gives no SerDes.
    #[error("SerDes link {link}: core {core} has no SerDes (the profile's SerDes cores: {cores})")]
    NoSerdes {
        /// The link, "a:31 - b:1".
        link: String,
        /// The core.
        core: String,
        /// The profile's SerDes cores.
        cores: String,
    },
    /// More cores than 16-bit core ids number.
    #[error("a board of {cores} cores: core ids are 16-bit, so a board has at most 65535")]
    BoardTooLarge {
        /// Its cores.
        cores: usize,
    },
    /// Two SerDes links on one core, or a link with both ends on one chip.
    #[error("SerDes link {link}: {why}")]
    SerdesLink {
        /// The link, "a:31 - b:1".
        link: String,
        /// What is wrong.
        why: String,
    },
    /// Two devices on one port.
    #[error("devices `{first}` and `{second}` both use the {side} port of core {core}")]
    PortTaken {
        /// The first device.
        first: String,
        /// The second.
        second: String,
        /// The core.
        core: String,
        /// The side.
        side: Side,
    },
}

/// A core that can never move again, as a deadlock report lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BlockedCore {
    /// The core.
    pub core: CoreId,
    /// "12 (x4,y1)".
    pub label: String,
    /// Role, or "(no program)".
    pub role: String,
    /// Ports it waits on, with their compass sides: "right (east)".
    pub ports: String,
    /// "read", "write" or "fetch".
    pub dir: &'static str,
    /// When it arrived.
    pub since: Picos,
    /// The same, in reporting steps.
    pub since_steps: u64,
    /// "pe.fs:12 `@b`" when the source is known.
    pub site: Option<String>,
}

impl fmt::Display for BlockedCore {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "core {} `{}`: {} on {} since step {} ({})",
            self.label, self.role, self.dir, self.ports, self.since_steps, self.since
        )?;
        if let Some(site) = &self.site {
            write!(f, " at {site}")?;
        }
        Ok(())
    }
}

/// Every stuck core, and the cycles of the wait-for graph among them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeadlockReport {
    /// Stuck cores, by id.
    pub blocked: Vec<BlockedCore>,
    /// Each cycle as core ids, first id repeated at the end.
    pub cycles: Vec<Vec<CoreId>>,
}

impl fmt::Display for DeadlockReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "deadlock: {} core(s) can never move", self.blocked.len())?;
        for b in &self.blocked {
            write!(f, "\n  {b}")?;
        }
        for c in &self.cycles {
            let ids: Vec<String> = c.iter().map(|id| id.to_string()).collect();
            write!(f, "\n  wait-for cycle: {}", ids.join(" -> "))?;
        }
        Ok(())
    }
}

/// How a run ended badly. Each is fatal for the run: the simulation cannot
/// continue, but its counters up to the stop stay readable.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum SimError {
    /// Nothing can run and no device can deliver, but some cores wait for a
    /// partner that will never come. Fatal.
    #[error("{0}")]
    Deadlock(DeadlockReport),
    /// Simulated time passed the step limit. Fatal.
    #[error("step limit reached: {steps} steps ({time}) simulated without finishing")]
    StepLimit {
        /// The limit in steps.
        steps: u64,
        /// The limit as time.
        time: Picos,
    },
    /// The run was stopped on request (Ctrl-C). Fatal for the run; the
    /// counters up to the stop stay readable, a partial result.
    #[error("interrupted at {time}: the figures are partial")]
    Interrupted {
        /// When the run stopped.
        time: Picos,
    },
    /// A core did something that may hang real hardware. Fatal.
    #[error("core {label} `{role}` trapped at {time}: {trap}{}", site.as_ref().map(|s| format!(" at {s}")).unwrap_or_default())]
    Trap {
        /// "12 (x4,y1)".
        label: String,
        /// Role.
        role: String,
        /// What it did.
        trap: Trap,
        /// When.
        time: Picos,
        /// Source site, if known.
        site: Option<String>,
    },
}

impl SimError {
    /// When the run stopped, where the error says (a deadlock's time is the
    /// run's end, which the simulation holds).
    pub fn time(&self) -> Option<Picos> {
        match self {
            SimError::StepLimit { time, .. } | SimError::Interrupted { time } | SimError::Trap { time, .. } => Some(*time),
            _ => None,
        }
    }
}
