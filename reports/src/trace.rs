//! `trace.json`: the Chrome trace-event format, which ui.perfetto.dev and
//! chrome://tracing open. A track per core; a slice for each time a core is
//! suspended on a port (from its arrival to the transfer that wakes it); a
//! flow arrow for each transfer between cores. Only events inside the window
//! `[from, to)` (in picoseconds) are written, and they are written as the run
//! produces them, so memory stays bounded however long the run is.
//! Timestamps are microseconds, as the format wants.

use s40_engine::{Endpoint, Observer, Picos, SimEvent};
use std::io::Write;

/// Writes a Chrome trace as the run goes.
#[derive(Debug)]
pub struct ChromeTrace<W: Write> {
    out: W,
    from: Picos,
    to: Picos,
    first: bool,
    /// Arrival time of each core's current suspension.
    suspended: Vec<Option<Picos>>,
    flows: u64,
    /// The first write error, if any (the run goes on; the caller reports it).
    pub error: Option<std::io::Error>,
}

impl<W: Write> ChromeTrace<W> {
    /// A trace of the window `[from, to)` for `cores` cores, with one named track per core.
    pub fn new(mut out: W, from: Picos, to: Picos, names: &[String]) -> ChromeTrace<W> {
        let mut error = out.write_all(b"{\"traceEvents\":[\n").err();
        let mut first = true;
        for (i, n) in names.iter().enumerate() {
            let ev = serde_json::json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": i, "args": {"name": n}});
            let sep = if first { "" } else { ",\n" };
            first = false;
            if let Err(e) = write!(out, "{sep}{ev}") {
                error.get_or_insert(e);
            }
        }
        ChromeTrace { out, from, to, first, suspended: vec![None; names.len()], flows: 0, error }
    }

    fn emit(&mut self, ev: serde_json::Value) {
        let sep = if self.first { "" } else { ",\n" };
        self.first = false;
        if let Err(e) = write!(self.out, "{sep}{ev}") {
            self.error.get_or_insert(e);
        }
    }

    fn us(t: Picos) -> f64 {
        t.0 as f64 / 1e6
    }

    fn inside(&self, t: Picos) -> bool {
        t >= self.from && t < self.to
    }

    /// Close the JSON and return the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.write_all(b"\n]}\n")?;
        self.out.flush()?;
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }

    fn wake(&mut self, core: usize, at: Picos) {
        if let Some(since) = self.suspended.get_mut(core).and_then(Option::take) {
            let (a, b) = (since.max(self.from), at.min(self.to));
            if a < b {
                self.emit(serde_json::json!({"name": "suspended", "ph": "X", "pid": 1, "tid": core, "ts": Self::us(a), "dur": Self::us(b - a)}));
            }
        }
    }
}

impl<W: Write> Observer for ChromeTrace<W> {
    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, core, .. } => {
                if let Some(s) = self.suspended.get_mut(core.0 as usize) {
                    *s = Some(time);
                }
            }
            SimEvent::Transfer { start, done, from, to, value } => {
                for e in [from, to] {
                    if let Endpoint::Core(c, _) = e {
                        self.wake(c.0 as usize, start);
                    }
                }
                if let (Endpoint::Core(a, _), Endpoint::Core(b, _), true) = (from, to, self.inside(start)) {
                    self.flows += 1;
                    let id = self.flows;
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "s", "id": id, "pid": 1, "tid": a.0, "ts": Self::us(start), "args": {"value": value.get()}}));
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "f", "bp": "e", "id": id, "pid": 1, "tid": b.0, "ts": Self::us(done)}));
                }
            }
        }
    }
}
