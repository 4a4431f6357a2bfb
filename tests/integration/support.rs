//! Helpers: run files with programs held in memory.

use s40_engine::{Endpoint, Finished, Observer, Picos, SimError, SimEvent, Simulation};
use s40_mapping::{load_run, ProgramSource};
use std::collections::HashMap;

/// Program files held in memory.
pub struct Mem(pub HashMap<String, String>);

impl ProgramSource for Mem {
    fn read(&self, path: &str) -> std::io::Result<String> {
        self.0.get(path).cloned().ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// Build a simulation from a run file and `(name, source)` programs.
pub fn build(run: &str, programs: &[(&str, &str)]) -> Simulation {
    let files = Mem(programs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect());
    let loaded = load_run("test.json", run, &files).unwrap_or_else(|e| panic!("{e}"));
    loaded.builder.build().unwrap_or_else(|e| panic!("{e}"))
}

/// Collects the event stream.
#[derive(Default)]
pub struct Events(pub Vec<SimEvent>);

impl Observer for Events {
    fn on_event(&mut self, e: &SimEvent) {
        self.0.push(*e);
    }
}

impl Events {
    /// Transfers as (start, done, from, to, value).
    pub fn transfers(&self) -> Vec<(Picos, Picos, Endpoint, Endpoint, u32)> {
        self.0
            .iter()
            .filter_map(|e| match *e {
                SimEvent::Transfer { start, done, from, to, value } => Some((start, done, from, to, value.get())),
                _ => None,
            })
            .collect()
    }

    /// Times at which `core` suspended.
    pub fn suspends(&self, core: u16) -> Vec<Picos> {
        self.0
            .iter()
            .filter_map(|e| match *e {
                SimEvent::Suspend { time, core: c, .. } if c.0 == core => Some(time),
                _ => None,
            })
            .collect()
    }
}

/// Run with an event log.
pub fn run(sim: &mut Simulation) -> (Result<Finished, SimError>, Events) {
    let mut ev = Events::default();
    let r = sim.run(&mut ev);
    (r, ev)
}
