//! `trace.json`: the Chrome trace-event format, which ui.perfetto.dev and
//! chrome://tracing open. A process per chip (one, named for the run, on a
//! lone chip; `TITLE: chip NAME` on a board), a thread per core named
//! `chip:core role`; on it a slice for each time the core is suspended on a
//! port (from its arrival to the transfer that wakes it) and a `read` or
//! `write` slice for each word it moves (from the transfer's start to its
//! end, with the port, its compass direction, the peer's name and the word
//! as args); a flow arrow for each transfer between cores, from inside the
//! writer's slice to inside the reader's, so every arrow has an enclosing
//! slice at both ends (Perfetto drops arrows that have none), across chips
//! too.
//!
//! Counter tracks, in bins of [`Counters::bin`]: each programmed core's
//! activity (% of the bin not suspended), each chip's power (activity times
//! the profile's active power per core, plus suspended power: an estimate,
//! where the run's energy counts every opcode), each link's words a second.
//!
//! Only events inside the window `[from, to)` (in picoseconds) are written,
//! and they are written as the run produces them, so memory stays bounded
//! however long the run is. Once `max_bytes` are written the trace stops
//! (still valid JSON) and [`ChromeTrace::cut_at`] says when. Timestamps are
//! microseconds, as the format wants.

use s40_engine::{Board, CoreAtCut, Endpoint, Observer, Picos, SimEvent};
use std::collections::BTreeMap;
use std::io::Write;

/// What the process, the tracks and the peers are called.
#[derive(Clone, Debug)]
pub struct Tracks {
    /// The run's title: the process of a lone chip, the prefix of each chip's on a board.
    pub title: String,
    /// A track name per core, by id.
    pub cores: Vec<String>,
    /// Per core, whether it is programmed (idle cores get no counter track).
    pub programmed: Vec<bool>,
    /// Device names, in the builder's order.
    pub devices: Vec<String>,
    /// The chips, for compass directions.
    pub grid: Board,
}

/// How the counter tracks are made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counters {
    /// The bin width.
    pub bin: Picos,
    /// A core's power while it executes, mW (the profile's maximum over its cores).
    pub active_mw: f64,
    /// A suspended core's power, mW.
    pub suspended_mw: f64,
}

/// The counters of the bin under way.
#[derive(Debug)]
struct Bins {
    how: Counters,
    /// The bin's start, ps.
    start: u64,
    /// Per core: suspended ps in this bin.
    suspended: Vec<u64>,
    /// Words per link (writer, reader) in this bin, every link seen so far
    /// a key, so a bin without words writes 0.
    words: BTreeMap<(Endpoint, Endpoint), u64>,
}

impl Tracks {
    /// What an end of a transfer is called: "core role" or "device NAME".
    pub fn peer(&self, e: Endpoint) -> String {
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
    bins: Option<Bins>,
    /// The first write error, if any (the run goes on; the caller reports it).
    pub error: Option<std::io::Error>,
}

impl<W: Write> ChromeTrace<W> {
    /// A trace of the window `[from, to)` with one named track per core,
    /// counter tracks when `counters` says how, that stops once it has
    /// written `max_bytes`.
    pub fn new(out: W, (from, to): (Picos, Picos), tracks: Tracks, counters: Option<Counters>, max_bytes: u64) -> ChromeTrace<W> {
        let cores = tracks.cores.len();
        let bins = counters.map(|how| Bins {
            // A bin longer than the window is the window.
            how: Counters { bin: Picos(how.bin.0.clamp(1, to.0.saturating_sub(from.0).max(1))), ..how },
            start: from.0,
            suspended: vec![0; cores],
            words: BTreeMap::new(),
        });
        let mut t = ChromeTrace { out, from, to, first: true, suspended: vec![None; cores], flows: 0, tracks, written: 0, max_bytes, cut: None, bins, error: None };
        if let Err(e) = t.out.write_all(b"{\"traceEvents\":[\n") {
            t.error = Some(e);
        }
        let grid = t.tracks.grid.clone();
        for (k, chip) in grid.chips.iter().enumerate() {
            let name = if grid.is_board() { format!("{}: chip {chip}", t.tracks.title) } else { t.tracks.title.clone() };
            t.emit(serde_json::json!({"name": "process_name", "ph": "M", "pid": k + 1, "args": {"name": name}}));
            t.emit(serde_json::json!({"name": "process_sort_index", "ph": "M", "pid": k + 1, "args": {"sort_index": k}}));
        }
        for i in 0..cores {
            let name = t.tracks.cores[i].clone();
            let pid = t.pid(i);
            t.emit(serde_json::json!({"name": "thread_name", "ph": "M", "pid": pid, "tid": i, "args": {"name": name}}));
        }
        t
    }

    /// Take each core's suspension at the window's start from a cut there
    /// ([`s40_engine::Simulation::cut_at`]), in place of the events before it.
    pub fn start_from(&mut self, cores: &[CoreAtCut]) {
        for (s, cut) in self.suspended.iter_mut().zip(cores) {
            *s = cut.waiting.map(|w| w.0);
        }
    }

    /// The process of core `c`: its chip, from 1.
    fn pid(&self, c: usize) -> usize {
        self.tracks.grid.chip_of(s40_engine::CoreId(c as u16)) + 1
    }

    /// Write the counters of every bin that ends by `t` (at most the
    /// window's end), then start the bin `t` falls in.
    fn bins_to(&mut self, t: Picos) {
        let Some(mut b) = self.bins.take() else { return };
        let end = t.min(self.to).0;
        while b.start.saturating_add(b.how.bin.0) <= end && self.cut.is_none() {
            // Counters obey the size limit as slices do.
            if self.written >= self.max_bytes {
                self.cut = Some(Picos(b.start));
                break;
            }
            let bin_end = b.start + b.how.bin.0;
            for c in 0..b.suspended.len() {
                if let Some(since) = self.suspended[c] {
                    b.suspended[c] += bin_end.saturating_sub(since.0.max(b.start));
                }
            }
            self.write_bin(&b);
            b.suspended.iter_mut().chain(b.words.values_mut()).for_each(|x| *x = 0);
            b.start = bin_end;
        }
        self.bins = Some(b);
    }

    /// One bin's counter events.
    fn write_bin(&mut self, b: &Bins) {
        let ts = Self::us(Picos(b.start));
        let width = b.how.bin.0 as f64;
        let mut chip_mw = vec![0.0; self.tracks.grid.chips.len()];
        for c in 0..b.suspended.len() {
            let active = 1.0 - (b.suspended[c] as f64 / width).min(1.0);
            chip_mw[self.pid(c) - 1] += active * b.how.active_mw + (1.0 - active) * b.how.suspended_mw;
            if self.tracks.programmed.get(c).copied().unwrap_or(false) {
                let (name, pid) = (format!("{} activity %", self.tracks.cores[c]), self.pid(c));
                self.emit(serde_json::json!({"name": name, "ph": "C", "pid": pid, "ts": ts, "args": {"%": (active * 1000.0).round() / 10.0}}));
            }
        }
        for (k, mw) in chip_mw.into_iter().enumerate() {
            self.emit(serde_json::json!({"name": "power mW (estimate)", "ph": "C", "pid": k + 1, "ts": ts, "args": {"mW": (mw * 1000.0).round() / 1000.0}}));
        }
        for (&(from, to), &words) in &b.words {
            let pid = match (from, to) {
                (Endpoint::Core(c, _), _) | (_, Endpoint::Core(c, _)) => self.pid(c.0 as usize),
                _ => 1,
            };
            let name = format!("words/s {} -> {}", self.tracks.peer(from), self.tracks.peer(to));
            self.emit(serde_json::json!({"name": name, "ph": "C", "pid": pid, "ts": ts, "args": {"words/s": (words as f64 / (width * 1e-12)).round()}}));
        }
    }

    /// Write the counters of the bins up to `end` (the run's end, or the
    /// window's when the run went past it).
    pub fn close_counters(&mut self, end: Picos) {
        let end = end.min(self.to);
        self.bins_to(end);
        // The last, partial bin, as far as the run went.
        if let Some(b) = self.bins.as_mut().filter(|b| b.start < end.0) {
            b.how.bin = Picos(end.0 - b.start);
            self.bins_to(end);
        }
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
        if let (Some(b), Some(Some(since))) = (self.bins.as_mut(), self.suspended.get(core)) {
            // A wake past the window (a SerDes word's wire time) counts to its end only.
            let at = at.min(self.to);
            if at.0 > b.start {
                b.suspended[core] += at.0.saturating_sub(since.0.max(b.start));
            }
        }
        if let Some(since) = self.suspended.get_mut(core).and_then(Option::take) {
            let (a, b) = (since.max(self.from), at.min(self.to));
            if a < b && self.open(a) {
                let pid = self.pid(core);
                self.emit(serde_json::json!({"name": "suspended", "ph": "X", "pid": pid, "tid": core, "ts": Self::us(a), "dur": Self::us(b - a)}));
            }
        }
    }

    /// The `read` or `write` slice of one end (`me`) of a transfer.
    fn end_slice(&mut self, (start, done): (Picos, Picos), me: Endpoint, peer: Endpoint, value: u32, writes: bool) {
        let Endpoint::Core(c, port) = me else { return };
        let direction = self.tracks.grid.side_of(c, port).name();
        let (name, towards) = if writes { ("write", "to") } else { ("read", "from") };
        let peer = self.tracks.peer(peer);
        let pid = self.pid(c.0 as usize);
        self.emit(serde_json::json!({"name": name, "cat": "transfer", "ph": "X", "pid": pid, "tid": c.0, "ts": Self::us(start), "dur": Self::us(done - start),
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
                if time >= self.from {
                    self.bins_to(time);
                }
                if let Some(s) = self.suspended.get_mut(core.0 as usize) {
                    *s = Some(time);
                }
            }
            SimEvent::Transfer { start, done, from, to, value } => {
                if start >= self.from {
                    self.bins_to(start);
                }
                for e in [from, to] {
                    if let Endpoint::Core(c, _) = e {
                        self.wake(c.0 as usize, start);
                    }
                }
                if !self.open(start) {
                    return;
                }
                if let Some(b) = self.bins.as_mut() {
                    *b.words.entry((from, to)).or_default() += 1;
                }
                let done = done.min(self.to).max(start);
                self.end_slice((start, done), from, to, value.get(), true);
                self.end_slice((start, done), to, from, value.get(), false);
                if let (Endpoint::Core(a, _), Endpoint::Core(b, _)) = (from, to) {
                    // Both ends strictly inside their slices, so the arrow attaches.
                    let q = Picos((done.0 - start.0) / 4);
                    self.flows += 1;
                    let id = self.flows;
                    let (pa, pb) = (self.pid(a.0 as usize), self.pid(b.0 as usize));
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "s", "id": id, "pid": pa, "tid": a.0, "ts": Self::us(start + q)}));
                    self.emit(serde_json::json!({"name": "word", "cat": "transfer", "ph": "f", "bp": "e", "id": id, "pid": pb, "tid": b.0, "ts": Self::us(done - q)}));
                }
            }
        }
    }
}
