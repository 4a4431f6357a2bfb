//! `trace.vcd`: a value-change dump for GTKWave. A scope per chip (its
//! name on a board, `chip` on a lone chip) and in it a scope per core (its
//! role, or `coreN` when idle), so a signal reads `a.pe0.suspended`. Each
//! core has `suspended` (1 bit), `word` (the last word it read, 18 bits),
//! `moved` (1 bit that flips at every word the core reads or writes, so two
//! transfers of the same word still show), `side` (a string signal, GTKWave's
//! extension: `north`, `east`, `south` or `west`, the compass side of that
//! word's port) and a scope per port (`up`, `down`, `left`, `right`) with
//! its handshake: `read` and `write` (1 while the core waits on the port
//! to read or to write; a multiport read raises every port it waits on)
//! and `transfer` (1 from a word's transfer start to its end).
//!
//! Changes are stamped with the time the engine handles them, which only
//! grows, as VCD requires (a transfer's end, which lies ahead, waits in a
//! queue until the stream reaches it); only changes inside the window
//! `[from, to)` are written, and they are written as the run goes, until
//! `max_bytes` are written ([`Vcd::cut_at`] says when that was). Every event
//! before the window still updates each core's state (or a cut at the
//! window's start gives it, [`Vcd::start_from`]), and the window opens with
//! a dump of it, so a window that starts late shows the state at its start.
//! Timescale: 1 ps.

use s40_core::PortRequest;
use s40_engine::{Board, CoreAtCut, Endpoint, Observer, Picos, SimEvent};
use s40_isa::{Port, PortSet};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::io::Write;

/// Signals per core: suspended, word, moved, side, then read, write and
/// transfer for each of the four ports.
const SIGNALS: usize = 4 + 3 * 4;

/// One core's signals as they stand.
#[derive(Clone, Copy, Debug, Default)]
struct CoreState {
    suspended: bool,
    word: u32,
    moved: bool,
    side: Option<&'static str>,
    /// Per port (`Port::index`): waiting to read, waiting to write, in a transfer.
    ports: [[bool; 3]; 4],
}

/// Writes a VCD as the run goes.
#[derive(Debug)]
pub struct Vcd<W: Write> {
    out: W,
    from: Picos,
    to: Picos,
    last: Option<u64>,
    /// Each core's compass side of each port (`Port::index`), by name.
    sides: Vec<[&'static str; 4]>,
    state: Vec<CoreState>,
    /// Transfer ends ahead of the stream: (time, core, port index).
    ends: BinaryHeap<Reverse<(u64, usize, usize)>>,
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

/// A name as a VCD scope: letters, digits and `_`.
fn scope(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect()
}

/// The code of signal `k` of core `i`.
fn sig(i: usize, k: usize) -> String {
    code(SIGNALS * i + k)
}

/// The code of handshake signal `h` (0 read, 1 write, 2 transfer) of port `p` of core `i`.
fn port_sig(i: usize, p: usize, h: usize) -> String {
    sig(i, 4 + 3 * p + h)
}

/// The ports a core waiting on `request` raises, and which of their
/// handshake signals (0 read, 1 write); none for io.
fn waits_on(request: PortRequest) -> Option<(PortSet, usize)> {
    match request {
        PortRequest::Read { ports, .. } => Some((ports, 0)),
        PortRequest::Write { ports, .. } => Some((ports, 1)),
        PortRequest::IoRead | PortRequest::IoWrite(_) => None,
    }
}

fn bit(b: bool) -> char {
    if b { '1' } else { '0' }
}

impl<W: Write> Vcd<W> {
    /// A VCD of the window `[from, to)` with one scope per core on `grid`,
    /// named `scopes` (by board core id), that stops once it has written
    /// `max_bytes`.
    pub fn new(mut out: W, (from, to): (Picos, Picos), scopes: &[String], grid: Board, max_bytes: u64) -> Vcd<W> {
        let mut head = String::from("$timescale 1ps $end\n");
        for (k, chip) in grid.chips.iter().enumerate() {
            let name = if grid.is_board() { scope(chip) } else { "chip".to_string() };
            head.push_str(&format!("$scope module {name} $end\n"));
            for i in grid.ids().filter(|&c| grid.chip_of(c) == k).map(|c| c.0 as usize) {
                head.push_str(&format!(
                    "$scope module {} $end\n$var wire 1 {} suspended $end\n$var wire 18 {} word $end\n$var wire 1 {} moved $end\n$var string 1 {} side $end\n",
                    scopes.get(i).map_or_else(|| format!("core{i}"), |s| scope(s)),
                    sig(i, 0),
                    sig(i, 1),
                    sig(i, 2),
                    sig(i, 3)
                ));
                for p in Port::ALL {
                    let q = p.index();
                    head.push_str(&format!(
                        "$scope module {} $end\n$var wire 1 {} read $end\n$var wire 1 {} write $end\n$var wire 1 {} transfer $end\n$upscope $end\n",
                        p.name(),
                        port_sig(i, q, 0),
                        port_sig(i, q, 1),
                        port_sig(i, q, 2)
                    ));
                }
                head.push_str("$upscope $end\n");
            }
            head.push_str("$upscope $end\n");
        }
        head.push_str("$enddefinitions $end\n$dumpvars\n");
        let cores = grid.len();
        for i in 0..cores {
            head.push_str(&Self::dump(i, &CoreState::default()).join("\n"));
            head.push('\n');
        }
        head.push_str("$end\n");
        let error = out.write_all(head.as_bytes()).err();
        let sides = grid.ids().map(|c| Port::ALL.map(|p| grid.side_of(c, p).name())).collect();
        Vcd { out, from, to, last: None, sides, state: vec![CoreState::default(); cores], ends: BinaryHeap::new(), opened: false, written: head.len() as u64, max_bytes, cut: None, error }
    }

    /// Take each core's state at the window's start from a cut there
    /// ([`s40_engine::Simulation::cut_at`]), in place of the events before
    /// it: what they would have left.
    pub fn start_from(&mut self, cores: &[CoreAtCut]) {
        for (i, (cut, (st, sides))) in cores.iter().zip(self.state.iter_mut().zip(&self.sides)).enumerate() {
            st.word = cut.word.get();
            st.moved = cut.odd;
            st.side = cut.last.map(|(_, _, p)| sides[p.index()]);
            st.suspended = cut.waiting.is_some();
            if let Some((ports, h)) = cut.waiting.and_then(|w| waits_on(w.1)) {
                for p in ports.iter() {
                    st.ports[p.index()][h] = true;
                }
            }
            if let Some((_, done, p)) = cut.last.filter(|l| l.1 >= self.from) {
                st.ports[p.index()][2] = true;
                self.ends.push(Reverse((done.0, i, p.index())));
            }
        }
    }

    /// Every signal of core `i` in state `st`, as VCD lines.
    fn dump(i: usize, st: &CoreState) -> Vec<String> {
        let mut v = vec![format!("{}{}", bit(st.suspended), sig(i, 0)), format!("b{:b} {}", st.word, sig(i, 1)), format!("{}{}", bit(st.moved), sig(i, 2)), format!("s{} {}", st.side.unwrap_or("none"), sig(i, 3))];
        for (p, hs) in st.ports.iter().enumerate() {
            v.extend(hs.iter().enumerate().map(|(h, &b)| format!("{}{}", bit(b), port_sig(i, p, h))));
        }
        v
    }

    /// When the dump stopped at its size limit, if it did.
    pub fn cut_at(&self) -> Option<Picos> {
        self.cut
    }

    /// Write one change at `t`, which the caller has checked is inside the window.
    fn change(&mut self, t: Picos, text: String) {
        let stamp = if self.last != Some(t.0) { format!("#{}\n", t.0) } else { String::new() };
        self.last = Some(t.0);
        let line = format!("{stamp}{text}\n");
        self.written += line.len() as u64;
        if let Err(e) = self.out.write_all(line.as_bytes()) {
            self.error.get_or_insert(e);
        }
    }

    /// Changes at `t`: written inside the window (opening it first), kept in
    /// the state only before it.
    fn emit(&mut self, t: Picos, lines: Vec<String>) {
        if t < self.from || t >= self.to || self.cut.is_some() {
            return;
        }
        if !self.opened {
            self.open_window();
        }
        if self.written >= self.max_bytes {
            self.cut = Some(t);
            return;
        }
        for l in lines {
            self.change(t, l);
        }
    }

    /// Lower the `transfer` signals whose transfers end by `t`.
    fn ends_to(&mut self, t: Picos) {
        while let Some(&Reverse((at, i, p))) = self.ends.peek() {
            if at > t.0 {
                break;
            }
            self.ends.pop();
            self.state[i].ports[p][2] = false;
            if at >= self.from.0 {
                self.emit(Picos(at), vec![format!("0{}", port_sig(i, p, 2))]);
            }
        }
    }

    /// Apply `event` to the cores' state; the changes, as VCD lines when
    /// `lines` (inside the window: before it, formatting them was most of a
    /// late window's cost).
    fn apply(&mut self, event: &SimEvent, lines: bool) -> Vec<String> {
        let mut out = vec![];
        let line = |out: &mut Vec<String>, l: &dyn Fn() -> String| {
            if lines {
                out.push(l());
            }
        };
        match *event {
            SimEvent::Suspend { core, request, .. } => {
                let i = core.0 as usize;
                let Some(st) = self.state.get_mut(i) else { return out };
                st.suspended = true;
                line(&mut out, &|| format!("1{}", sig(i, 0)));
                let Some((ports, h)) = waits_on(request) else { return out };
                for p in ports.iter() {
                    st.ports[p.index()][h] = true;
                    line(&mut out, &|| format!("1{}", port_sig(i, p.index(), h)));
                }
            }
            SimEvent::Transfer { done, from, to, value, .. } => {
                for (e, reads) in [(from, false), (to, true)] {
                    let Endpoint::Core(c, port) = e else { continue };
                    let i = c.0 as usize;
                    let (Some(sides), Some(st)) = (self.sides.get(i), self.state.get_mut(i)) else { continue };
                    let side = sides[port.index()];
                    st.suspended = false;
                    st.moved = !st.moved;
                    st.side = Some(side);
                    line(&mut out, &|| format!("0{}", sig(i, 0)));
                    line(&mut out, &|| format!("{}{}", bit(st.moved), sig(i, 2)));
                    line(&mut out, &|| format!("s{side} {}", sig(i, 3)));
                    for (p, hs) in st.ports.iter_mut().enumerate() {
                        for (h, waiting) in hs.iter_mut().take(2).enumerate() {
                            if std::mem::take(waiting) {
                                line(&mut out, &|| format!("0{}", port_sig(i, p, h)));
                            }
                        }
                    }
                    // A transfer that ends before the window leaves its
                    // signal low at the window's start: no end to queue
                    // (a core's transfers follow one another, so no later
                    // one on the port is still under way when it ends).
                    if done >= self.from {
                        st.ports[port.index()][2] = true;
                        line(&mut out, &|| format!("1{}", port_sig(i, port.index(), 2)));
                        self.ends.push(Reverse((done.0, i, port.index())));
                    }
                    if reads {
                        st.word = value.get();
                        line(&mut out, &|| format!("b{:b} {}", value.get(), sig(i, 1)));
                    }
                }
            }
        }
        out
    }

    /// Lower the transfers that end before the window (in the state only),
    /// then open it.
    fn open_at_from(&mut self) {
        self.ends_to(Picos(self.from.0.saturating_sub(1)));
        if !self.opened {
            self.open_window();
        }
    }

    /// Open the window: every core's state as it is at its start.
    fn open_window(&mut self) {
        self.opened = true;
        if self.from == Picos::ZERO {
            return;
        }
        let lines: Vec<String> = self.state.iter().enumerate().flat_map(|(i, st)| Self::dump(i, st)).collect();
        for l in lines {
            self.change(self.from, l);
        }
    }

    /// Lower the transfers that end inside the window, flush and return the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        if !self.opened && self.cut.is_none() {
            self.open_at_from();
        }
        let to = Picos(self.to.0.saturating_sub(1));
        self.ends_to(to);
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
        if time >= self.from && !self.opened {
            self.open_at_from();
        }
        self.ends_to(time);
        let lines = self.apply(event, time >= self.from);
        self.emit(time, lines);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use s40_engine::{CoreId, Grid};
    use s40_isa::{PortSet, Word};

    /// A writer waits, its reader comes, the word moves: the handshake
    /// signals rise and fall in time order, the transfer's end included.
    #[test]
    fn a_handshake_in_time_order() {
        let grid = Board::single(Grid { columns: 2, rows: 1 });
        let names = vec!["src".to_string(), "dst".to_string()];
        let mut v = Vcd::new(vec![], (Picos::ZERO, Picos(1000)), &names, grid.clone(), 1 << 20);
        let east = grid.port_of(CoreId(0), s40_engine::Side::East);
        let west = grid.port_of(CoreId(1), s40_engine::Side::West);
        v.on_event(&SimEvent::Suspend { time: Picos(10), core: CoreId(0), request: PortRequest::Write { ports: PortSet::single(east), value: Word::ZERO } });
        v.on_event(&SimEvent::Transfer { start: Picos(30), done: Picos(40), from: Endpoint::Core(CoreId(0), east), to: Endpoint::Core(CoreId(1), west), value: Word::masked(5) });
        v.on_event(&SimEvent::Suspend { time: Picos(50), core: CoreId(1), request: PortRequest::IoRead });
        let text = String::from_utf8(v.finish().unwrap()).unwrap();
        assert!(text.contains("$scope module chip $end\n$scope module src $end"), "{text}");
        assert!(text.contains("$var string 1 $ side $end"), "{text}");
        let body = &text[text.find("$end\n#").unwrap()..];
        let stamps: Vec<u64> = body.lines().filter_map(|l| l.strip_prefix('#')?.parse().ok()).collect();
        assert_eq!(stamps, [10, 30, 40, 50], "{body}");
        let (write, transfer) = (port_sig(0, east.index(), 1), port_sig(0, east.index(), 2));
        // The changes stamped `t`: the lines after `#t` up to the next stamp.
        let at = |t: &str| body.lines().skip_while(|l| *l != format!("#{t}")).skip(1).take_while(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect::<String>();
        assert!(at("10").contains(&format!("1{write}\n")), "{body}");
        assert!(at("30").contains(&format!("0{write}\n")) && at("30").contains(&format!("1{transfer}\n")) && at("30").contains("seast"), "{body}");
        assert!(at("40").contains(&format!("0{transfer}\n")), "{body}");
    }

    /// A window that starts late opens with each core's state at its start:
    /// a transfer that ended before it is low there, one under way at its
    /// start is high and falls inside it.
    #[test]
    fn a_late_window_opens_with_the_transfers_under_way() {
        let grid = Board::single(Grid { columns: 2, rows: 1 });
        let names = vec!["src".to_string(), "dst".to_string()];
        let mut v = Vcd::new(vec![], (Picos(100), Picos(1000)), &names, grid.clone(), 1 << 20);
        let east = grid.port_of(CoreId(0), s40_engine::Side::East);
        let west = grid.port_of(CoreId(1), s40_engine::Side::West);
        let word = |start, done, value| SimEvent::Transfer { start: Picos(start), done: Picos(done), from: Endpoint::Core(CoreId(0), east), to: Endpoint::Core(CoreId(1), west), value: Word::masked(value) };
        v.on_event(&word(30, 40, 5));
        v.on_event(&word(90, 120, 6));
        v.on_event(&SimEvent::Suspend { time: Picos(150), core: CoreId(1), request: PortRequest::IoRead });
        let text = String::from_utf8(v.finish().unwrap()).unwrap();
        let body = &text[text.find("$end\n#").unwrap()..];
        let at = |t: &str| body.lines().skip_while(|l| *l != format!("#{t}")).skip(1).take_while(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect::<String>();
        let (out, into) = (port_sig(0, east.index(), 2), port_sig(1, west.index(), 2));
        assert!(at("100").contains(&format!("1{out}\n")) && at("100").contains(&format!("1{into}\n")), "{body}");
        assert!(at("100").contains(&format!("b110 {}\n", sig(1, 1))), "the last word read: {body}");
        assert!(at("120").contains(&format!("0{out}\n")) && at("120").contains(&format!("0{into}\n")), "{body}");
        assert!(!body.contains("#30") && !body.contains("#40") && !body.contains("#90"), "{body}");
    }
}
