//! `trace.vcd`: a value-change dump for GTKWave. Each core is a scope with
//! `suspended` (1 bit) and `word` (the last word it read, 18 bits). Changes
//! are stamped with the time the engine handles them, which only grows, as
//! VCD requires; only changes inside the window `[from, to)` are written,
//! and they are written as the run goes. Timescale: 1 ps.

use s40_engine::{Endpoint, Observer, Picos, SimEvent};
use std::io::Write;

/// Writes a VCD as the run goes.
#[derive(Debug)]
pub struct Vcd<W: Write> {
    out: W,
    from: Picos,
    to: Picos,
    last: Option<u64>,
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
    /// A VCD of the window `[from, to)` with one scope per name.
    pub fn new(mut out: W, from: Picos, to: Picos, names: &[String]) -> Vcd<W> {
        let mut head = String::from("$timescale 1ps $end\n$scope module chip $end\n");
        for (i, n) in names.iter().enumerate() {
            let scope: String = n.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
            head.push_str(&format!(
                "$scope module c{scope} $end\n$var wire 1 {} suspended $end\n$var wire 18 {} word $end\n$upscope $end\n",
                code(2 * i),
                code(2 * i + 1)
            ));
        }
        head.push_str("$upscope $end\n$enddefinitions $end\n$dumpvars\n");
        for i in 0..names.len() {
            head.push_str(&format!("0{}\nb0 {}\n", code(2 * i), code(2 * i + 1)));
        }
        head.push_str("$end\n");
        let error = out.write_all(head.as_bytes()).err();
        Vcd { out, from, to, last: None, error }
    }

    fn inside(&self, t: Picos) -> bool {
        self.from <= t && t < self.to
    }

    /// Write one change at `t`, which [`Vcd::on_event`] has checked is inside
    /// the window.
    fn change(&mut self, t: Picos, text: String) {
        let stamp = if self.last != Some(t.0) { format!("#{}\n", t.0) } else { String::new() };
        self.last = Some(t.0);
        if let Err(e) = writeln!(self.out, "{stamp}{text}") {
            self.error.get_or_insert(e);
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
    /// Events outside the window return before any text is made: a frame has
    /// tens of millions of them.
    fn on_event(&mut self, event: &SimEvent) {
        match *event {
            SimEvent::Suspend { time, .. } | SimEvent::Transfer { start: time, .. } if !self.inside(time) => {}
            SimEvent::Suspend { time, core, .. } => self.change(time, format!("1{}", code(2 * core.0 as usize))),
            SimEvent::Transfer { start, from, to, value, .. } => {
                for e in [from, to] {
                    if let Endpoint::Core(c, _) = e {
                        self.change(start, format!("0{}", code(2 * c.0 as usize)));
                    }
                }
                if let Endpoint::Core(c, _) = to {
                    self.change(start, format!("b{:b} {}", value.get(), code(2 * c.0 as usize + 1)));
                }
            }
        }
    }
}
