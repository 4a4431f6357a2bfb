//! `trace.vcd`: a value-change dump for GTKWave. Each core is a scope with
//! `suspended` (1 bit), `word` (the last word it read, 18 bits), `moved`
//! (1 bit that flips at every word the core reads or writes, so two
//! transfers of the same word still show) and `side` (2 bits: the compass
//! side of that word's port, 0 north, 1 east, 2 south, 3 west). Changes are
//! stamped with the time the engine handles them, which only grows, as VCD
//! requires; only changes inside the window `[from, to)` are written, and
//! they are written as the run goes, until `max_bytes` are written
//! ([`Vcd::cut_at`] says when that was). Every event before the window
//! still updates each core's state, and the window opens with a dump of it,
//! so a window that starts late shows the state at its start. Timescale: 1 ps.

use s40_engine::{Board, Endpoint, Observer, Picos, Side, SimEvent};
use std::io::Write;

/// Signals per core.
const SIGNALS: usize = 4;

/// Writes a VCD as the run goes.
#[derive(Debug)]
pub struct Vcd<W: Write> {
    out: W,
    from: Picos,
    to: Picos,
    last: Option<u64>,
    grid: Board,
    /// Per core: suspended, last word read, moved bit, side code.
    state: Vec<(bool, u32, bool, u8)>,
    opened: bool,
    written: u64,
    max_bytes: u64,
    cut: Option<Picos>,
    /// The first write error, if any.
    pub error: Option<std::io::Error>,
}

/// The identifier code of signal `n` (printable ASCII, base 94).
fn code(mut n: usize) -> String {
    let mut s = String::new();
    loop {
        s.push((b'!' + (n % 94) as u8) as char);
        n /= 94;
        if n == 0 {
            return s;
        }
    }
}

impl<W: Write> Vcd<W> {
    /// A VCD of the window `[from, to)` with one scope per name, on `grid`,
    /// that stops once it has written `max_bytes`.
    pub fn new(mut out: W, from: Picos, to: Picos, names: &[String], grid: Board, max_bytes: u64) -> Vcd<W> {
        let mut head = String::from("$timescale 1ps $end\n$scope module chip $end\n");
        for (i, n) in names.iter().enumerate() {
            let scope: String = n.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
            let k = SIGNALS * i;
            head.push_str(&format!(
                "$scope module c{scope} $end\n$var wire 1 {} suspended $end\n$var wire 18 {} word $end\n$var wire 1 {} moved $end\n$var wire 2 {} side $end\n$upscope $end\n",
                code(k),
                code(k + 1),
                code(k + 2),
                code(k + 3)
            ));
        }
        head.push_str("$upscope $end\n$enddefinitions $end\n$dumpvars\n");
        for i in 0..names.len() {
            let k = SIGNALS * i;
            head.push_str(&format!("0{}\nb0 {}\n0{}\nb0 {}\n", code(k), code(k + 1), code(k + 2), code(k + 3)));
        }
        head.push_str("$end\n");
        let error = out.write_all(head.as_bytes()).err();
        Vcd { out, from, to, last: None, grid, state: vec![(false, 0, false, 0); names.len()], opened: false, written: head.len() as u64, max_bytes, cut: None, error }
    }

    /// When the dump stopped at its size limit, if it did.
    pub fn cut_at(&self) -> Option<Picos> {
        self.cut
    }

    /// Write one change at `t`, which [`Vcd::on_event`] has checked is inside
    /// the window.
    fn change(&mut self, t: Picos, text: String) {
        let stamp = if self.last != Some(t.0) { format!("#{}\n", t.0) } else { String::new() };
        self.last = Some(t.0);
        let line = format!("{stamp}{text}\n");
        self.written += line.len() as u64;
        if let Err(e) = self.out.write_all(line.as_bytes()) {
            self.error.get_or_insert(e);
        }
    }

    /// Apply `event` to the cores' state; the changes, as VCD lines.
    fn apply(&mut self, event: &SimEvent) -> Vec<String> {
        let mut out = vec![];
        match *event {
            SimEvent::Suspend { core, .. } => {
                if let Some(st) = self.state.get_mut(core.0 as usize) {
                    st.0 = true;
                    out.push(format!("1{}", code(SIGNALS * core.0 as usize)));
                }
            }
            SimEvent::Transfer { from, to, value, .. } => {
                for (e, reads) in [(from, false), (to, true)] {
                    let Endpoint::Core(c, port) = e else { continue };
                    let i = c.0 as usize;
                    let side = match self.grid.side_of(c, port) {
                        Side::North => 0,
                        Side::East => 1,
                        Side::South => 2,
                        Side::West => 3,
                    };
                    let Some(st) = self.state.get_mut(i) else { continue };
                    st.0 = false;
                    st.2 = !st.2;
                    st.3 = side;
                    out.push(format!("0{}", code(SIGNALS * i)));
                    out.push(format!("{}{}", if st.2 { '1' } else { '0' }, code(SIGNALS * i + 2)));
                    out.push(format!("b{side:b} {}", code(SIGNALS * i + 3)));
                    if reads {
                        st.1 = value.get();
                        out.push(format!("b{:b} {}", value.get(), code(SIGNALS * i + 1)));
                    }
                }
            }
        }
        out
    }

    /// Open the window: every core's state as it is at its start.
    fn open_window(&mut self) {
        self.opened = true;
        if self.from == Picos::ZERO {
            return;
        }
        let lines: Vec<String> = self
            .state
            .iter()
            .enumerate()
            .flat_map(|(i, &(susp, word, moved, side))| {
                let k = SIGNALS * i;
                [
                    format!("{}{}", u8::from(susp), code(k)),
                    format!("b{word:b} {}", code(k + 1)),
                    format!("{}{}", u8::from(moved), code(k + 2)),
                    format!("b{side:b} {}", code(k + 3)),
                ]
            })
            .collect();
        for l in lines {
            self.change(self.from, l);
        }
    }

    /// Flush and return the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.out),
        }
    }
}

impl<W: Write> Observer for Vcd<W> {
    /// Events after the window (or past the size limit) return at once, and
    /// those before it only update the state: a frame has tens of millions.
    fn on_event(&mut self, event: &SimEvent) {
        let (SimEvent::Suspend { time, .. } | SimEvent::Transfer { start: time, .. }) = *event;
        if time >= self.to || self.cut.is_some() {
            return;
        }
        if time < self.from {
            self.apply(event);
            return;
        }
        if !self.opened {
            self.open_window();
        }
        if self.written >= self.max_bytes {
            self.cut = Some(time);
            return;
        }
        for line in self.apply(event) {
            self.change(time, line);
        }
    }
}
