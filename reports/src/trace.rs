//! `trace.json`: the Chrome trace-event format, which ui.perfetto.dev and
//! chrome://tracing open. One process (the chip), a track per core; on it a
//! slice for each time the core is suspended on a port (from its arrival to
//! the transfer that wakes it) and a `read` or `write` slice for each word it
//! moves (from the transfer's start to its end, with the port, its compass
//! direction, the peer's name and the word as args); a flow arrow for each
//! transfer between cores, from inside the writer's slice to inside the
//! reader's, so every arrow has an enclosing slice at both ends (Perfetto
//! drops arrows that have none).
//!
//! Only events inside the window `[from, to)` (in picoseconds) are written,
//! and they are written as the run produces them, so memory stays bounded
//! however long the run is. Once `max_bytes` are written the trace stops
//! (still valid JSON) and [`ChromeTrace::cut_at`] says when. Timestamps are
//! microseconds, as the format wants.

use s40_engine::{Board, Endpoint, Observer, Picos, SimEvent};
use std::io::Write;

/// What the process, the tracks and the peers are called.
#[derive(Clone, Debug)]
pub struct Tracks {
    /// The process: the chip, as the run's title names it.
    pub title: String,
    /// A track name per core, by id.
    pub cores: Vec<String>,
    /// Device names, in the builder's order.
    pub devices: Vec<String>,
    /// The chips, for compass directions.
    pub grid: Board,
}

impl Tracks {
    fn peer(&self, e: Endpoint) -> String {
        match e {
            Endpoint::Core(c, _) => self.cores.get(c.0 as usize).cloned().unwrap_or_else(|| c.to_string()),
            Endpoint::Device(d) => format!("device {}", self.devices.get(d).cloned().unwrap_or_else(|| d.to_string())),
        }
    }
}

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
    tracks: Tracks,
    written: u64,
    max_bytes: u64,
    cut: Option<Picos>,
    /// The first write error, if any (the run goes on; the caller reports it).
    pub error: Option<std::io::Error>,
}

impl<W: Write> ChromeTrace<W> {
    /// A trace of the window `[from, to)` with one named track per core,
    /// that stops once it has written `max_bytes`.
    pub fn new(out: W, from: Picos, to: Picos, tracks: Tracks, max_bytes: u64) -> ChromeTrace<W> {
        let cores = tracks.cores.len();
        let mut t = ChromeTrace { out, from, to, first: true, suspended: vec![None; cores], flows: 0, tracks, written: 0, max_bytes, cut: None, error: None };
        if let Err(e) = t.out.write_all(b"{\"traceEvents\":[\n") {
            t.error = Some(e);
        }
        let title = t.tracks.title.clone();
        t.emit(serde_json::json!({"name": "process_name", "ph": "M", "pid": 1, "args": {"name": title}}));
        for i in 0..cores {
            let name = t.tracks.cores[i].clone();
            t.emit(serde_json::json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": i, "args": {"name": name}}));
        }
        t
    }

    /// When the trace stopped at its size limit, if it did.
    pub fn cut_at(&self) -> Option<Picos> {
        self.cut
    }

    /// For a run that stopped at the window's end: write the `suspended`
    /// slices of the cores still suspended there that `wakes` (core, since
    /// when) says a word wakes later, as the rest of the run would have.
    /// A core that never wakes again gets no slice, as in a whole run.
    pub fn close_at_window_end(&mut self, wakes: impl Fn(usize, Picos) -> bool) {
        for c in 0..self.suspended.len() {
            if let Some(since) = self.suspended[c] {
                if wakes(c, since) {
                    self.wake(c, self.to);
                }
            }
        }
    }

    fn emit(&mut self, ev: serde_json::Value) {
        let text = format!("{}{ev}", if self.first { "" } else { ",\n" });
        self.first = false;
        self.written += text.len() as u64;
        if let Err(e) = self.out.write_all(text.as_bytes()) {
            self.error.get_or_insert(e);
        }
    }

    fn us(t: Picos) -> f64 {
        t.0 as f64 / 1e6
    }

    fn inside(&self, t: Picos) -> bool {
        t >= self.from && t < self.to
    }

    /// Whether events at `t` are written: inside the window and under the
    /// size limit (the first event past the limit records the cut).
    fn open(&mut self, t: Picos) -> bool {
        if !self.inside(t) || self.cut.is_some() {
            return false;
        }
        if self.written >= self.max_bytes {
            self.cut = Some(t);
            return false;
        }
        true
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
            if a < b && self.open(a) {
                self.emit(serde_json::json!({"name": "suspended", "ph": "X", "pid": 1, "tid": core, "ts": Self::us(a), "dur": Self::us(b - a)}));
            }
        }
    }

    /// The `read` or `write` slice of one end (`me`) of a transfer.
    fn end_slice(&mut self, (start, done): (Picos, Picos), me: Endpoint, peer: Endpoint, value: u32, writes: bool) {
        let Endpoint::Core(c, port) = me else { return };
        let direction = self.tracks.grid.side_of(c, port).name();
        let (name, towards) = if writes { ("write", "to") } else { ("read", "from") };
        let peer = self.tracks.peer(peer);
        self.emit(serde_json::json!({"name": name, "cat": "transfer", "ph": "X", "pid": 1, "tid": c.0, "ts": Self::us(start), "dur": Self::us(done - start),
            "args": {"port": port.name(), "direction": direction, towards: peer, "value": value}}));
    }
}

/// The latest transfer each core took part in: what
/// [`ChromeTrace::close_at_window_end`] asks of the whole run. Takes events
/// in any order.
#[derive(Clone, Debug)]
pub struct LastTransfers(pub Vec<Option<Picos>>);

impl LastTransfers {
    /// None yet, for `cores` cores.
    pub fn new(cores: usize) -> LastTransfers {
        LastTransfers(vec![None; cores])
    }

    /// Whether core `c` took part in a transfer starting at or after `t`.
    pub fn moves_after(&self, c: usize, t: Picos) -> bool {
        self.0.get(c).copied().flatten().is_some_and(|last| last >= t)
    }
}

impl Observer for LastTransfers {
    fn on_event(&mut self, event: &SimEvent) {
        if let SimEvent::Transfer { start, from, to, .. } = *event {
            for e in [from, to] {
                if let Endpoint::Core(c, _) = e {
                    if let Some(last) = self.0.get_mut(c.0 as usize) {
                        *last = Some(last.map_or(start, |l| l.max(start)));
                    }
                }
            }
        }
    }

    fn any_order(&self) -> bool {
        true
    }

    fn restart(&mut self) {
        self.0.iter_mut().for_each(|l| *l = None);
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
                if !self.open(start) {
                    return;
                }
                let done = done.min(self.to).max(start);
                self.end_slice((start, done), from, to, value.get(), true);
                self.end_slice((start, done), to, from, value.get(), false);
                if let (Endpoint::Core(a, _), Endpoint::Core(b, _)) = (from, to) {
                    // Both ends strictly inside their slices, so the arrow attaches.
                    let q = Picos((done.0 - start.0) / 4);
                    self.flows += 1;
                    let id = self.flows;
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "s", "id": id, "pid": 1, "tid": a.0, "ts": Self::us(start + q)}));
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "f", "bp": "e", "id": id, "pid": 1, "tid": b.0, "ts": Self::us(done - q)}));
                }
            }
        }
    }
}
