//! [`CoreView`]: one core as the debugger shows it at a stop (registers,
//! stacks, RAM with the source line of each word, what it waits on), as
//! text and as JSON, and [`grid_map`], every core's state on the chip grid.

use s40_core::{Core, Picos, PortRequest, ReadKind, Trap};
use s40_engine::{CoreId, SourceMap};
use s40_isa::{Bundle, Port, Word};
use s40_engine::stats::group;
use serde_json::{json, Value};
use std::fmt::Write as _;

/// What a core is doing at the view's time.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Running opcodes.
    Computing,
    /// Parked on an access, since `since`; `ports` says what each port it
    /// names is wired to.
    Waiting {
        /// When it arrived.
        since: Picos,
        /// The access.
        req: PortRequest,
        /// Each port of the access and what is there.
        ports: Vec<(Port, String)>,
    },
    /// Its access is being completed: it goes on at `until`.
    Transferring {
        /// When it goes on.
        until: Picos,
    },
    /// It trapped.
    Trapped(Trap),
    /// The engine never let it run: the run stopped before it started it.
    NotStarted,
}

impl Status {
    /// One letter for the grid map.
    pub fn letter(&self) -> char {
        match self {
            Status::Computing => 'C',
            Status::Waiting { req: PortRequest::Read { ports, kind: ReadKind::Fetch }, .. } if ports.is_multi() => 'i',
            Status::Waiting { req: PortRequest::Read { kind: ReadKind::Fetch, .. }, .. } => 'f',
            Status::Waiting { req: PortRequest::Read { .. }, .. } => 'r',
            Status::Waiting { req: PortRequest::Write { .. }, .. } => 'w',
            Status::Waiting { .. } => 'o',
            Status::Transferring { .. } => 'x',
            Status::Trapped(_) => 'T',
            Status::NotStarted => '-',
        }
    }

    /// ANSI colour code for the grid map.
    fn colour(&self) -> &'static str {
        match self.letter() {
            'C' => "32",
            'x' => "36",
            'r' | 'w' | 'f' | 'o' => "33",
            'T' => "31",
            _ => "90",
        }
    }

    /// "waiting to read right (east, core 13 `pe4`) since step 1,200".
    pub fn text(&self, step_ps: u64) -> String {
        match self {
            Status::Computing => "computing".into(),
            Status::Trapped(t) => format!("trapped: {t}"),
            Status::NotStarted => "not started: the run stopped before the engine let it run".into(),
            Status::Transferring { until } => format!("completing a port access, goes on at step {}", steps(*until, step_ps)),
            Status::Waiting { since, req, ports } => {
                let what = match req {
                    PortRequest::Read { ports: p, kind: ReadKind::Fetch } if p.is_multi() => "idle, waiting for code on".to_string(),
                    PortRequest::Read { kind: ReadKind::Fetch, .. } => "waiting for code on".to_string(),
                    PortRequest::Read { .. } => "waiting to read".to_string(),
                    PortRequest::Write { value, .. } => format!("waiting to write 0x{:05X} to", value.get()),
                    PortRequest::IoRead => "reading io".to_string(),
                    PortRequest::IoWrite(_) => "writing io".to_string(),
                };
                let on: Vec<String> = match (ports.is_empty(), req) {
                    (true, PortRequest::Read { ports, .. } | PortRequest::Write { ports, .. }) => ports.iter().map(|p| p.name().to_string()).collect(),
                    _ => ports.iter().map(|(p, what)| format!("{p} ({what})")).collect(),
                };
                format!("{what} {} since step {}", on.join(", "), steps(*since, step_ps)).replace("  ", " ")
            }
        }
    }
}

/// One core at a stop.
#[derive(Clone, Debug)]
pub struct CoreView {
    /// Its id.
    pub id: CoreId,
    /// "12", or "b:12" on a board.
    pub name: String,
    /// "12 (x4,y1)".
    pub label: String,
    /// Its role, if it has a program.
    pub role: Option<String>,
    /// Its local time.
    pub local: Picos,
    /// What it does.
    pub status: Status,
    /// Registers, stacks and RAM.
    pub core: Core,
    /// Opcodes retired.
    pub opcodes: u64,
    /// Where its words came from.
    pub source: Option<SourceMap>,
}

/// `t` in whole steps.
pub fn steps(t: Picos, step_ps: u64) -> String {
    group(t.0 / step_ps.max(1))
}

fn hex(w: Word) -> String {
    format!("0x{:05X}", w.get())
}

impl CoreView {
    /// "12 `pe3`".
    pub fn title(&self) -> String {
        match &self.role {
            Some(r) => format!("{} `{r}`", self.name),
            None => self.name.clone(),
        }
    }

    /// The source line of slot `slot` of the word at `addr`, if known.
    fn site(&self, addr: u16, slot: u8) -> Option<String> {
        self.source.as_ref()?.describe(addr, slot)
    }

    /// Where it is: "P 0x06, I 0x... {...} slot 1 (`+`) at pe.fs:12 `...`".
    pub fn position(&self) -> String {
        let c = &self.core;
        let p = c.p();
        match c.slot() {
            4 => format!("P 0x{p:03X}, fetch due{}", self.site(p & 0x1FF, 0).map(|s| format!(", next at {s}")).unwrap_or_default()),
            slot => {
                let ops = Bundle::slot_opcodes(c.i().get());
                let op = ops[slot as usize & 3];
                format!(
                    "P 0x{p:03X}, I {} {} from 0x{:03X}, slot {slot} (`{}`){}",
                    hex(c.i()),
                    Bundle::parse(c.i()),
                    c.word_addr(),
                    op.name(),
                    self.site(c.word_addr(), slot).map(|s| format!(" at {s}")).unwrap_or_default()
                )
            }
        }
    }

    /// The whole state as text: `ram` adds RAM, disassembled.
    pub fn text(&self, step_ps: u64, ram: bool) -> String {
        let c = &self.core;
        let mut s = String::new();
        let _ = writeln!(s, "core {} at step {}: {}", self.title(), steps(self.local, step_ps), self.status.text(step_ps));
        let _ = writeln!(s, "  {}", self.position());
        let _ = writeln!(
            s,
            "  T {}  S {}  R {}  A {}  B 0x{:03X}  carry {}",
            hex(c.t()),
            hex(c.s()),
            hex(c.r()),
            hex(c.a()),
            c.b(),
            u8::from(c.carry())
        );
        let ds: Vec<String> = c.data_stack().iter().map(|w| format!("{:05X}", w.get())).collect();
        let rs: Vec<String> = c.return_stack().iter().map(|w| format!("{:05X}", w.get())).collect();
        let _ = writeln!(s, "  data stack below S:   {}", ds.join(" "));
        let _ = writeln!(s, "  return stack below R: {}", rs.join(" "));
        let _ = writeln!(s, "  opcodes retired {}", group(self.opcodes));
        if ram {
            let _ = writeln!(s, "  RAM:");
            s.push_str(&self.ram_text());
        }
        s
    }

    /// RAM, one word a line, with the source line of its first slot.
    pub fn ram_text(&self) -> String {
        let mut s = String::new();
        let used = self.source.as_ref().map_or(64, |m| m.slots.len().min(64));
        let here = match self.core.slot() {
            4 => self.core.p() & 0x1FF,
            _ => self.core.word_addr(),
        };
        for a in 0..used {
            let w = self.core.ram(a);
            let mark = if usize::from(here) & 0x1C0 == 0 && usize::from(here) & 0x3F == a { '>' } else { ' ' };
            let line = (0..4).find_map(|slot| self.site(a as u16, slot)).map(|l| format!("  {l}")).unwrap_or_default();
            let data = self.source.as_ref().is_some_and(|m| m.data.get(a).copied().unwrap_or(false));
            let text = match data {
                true => "(data)".to_string(),
                false => Bundle::parse(w).to_string(),
            };
            let _ = writeln!(s, "  {mark} {a:02X} {:05X} {text:<24}{line}", w.get());
        }
        if used < 64 {
            let _ = writeln!(s, "    ({} words past the program not shown)", 64 - used);
        }
        s
    }

    /// The whole state as JSON.
    pub fn json(&self, step_ps: u64) -> Value {
        let c = &self.core;
        let w = |x: Word| x.get();
        json!({
            "core": self.name,
            "label": self.label,
            "role": self.role,
            "local_step": self.local.0 / step_ps.max(1),
            "local_ps": self.local.0,
            "status": self.status.letter().to_string(),
            "state": self.status.text(step_ps),
            "p": c.p(),
            "i": w(c.i()),
            "word_addr": c.word_addr(),
            "slot": c.slot(),
            "site": match c.slot() { 4 => self.site(c.p() & 0x1FF, 0), s => self.site(c.word_addr(), s) },
            "t": w(c.t()), "s": w(c.s()), "r": w(c.r()), "a": w(c.a()), "b": c.b(), "carry": c.carry(),
            "data_stack": c.data_stack().iter().map(|&x| w(x)).collect::<Vec<_>>(),
            "return_stack": c.return_stack().iter().map(|&x| w(x)).collect::<Vec<_>>(),
            "ram": (0..64).map(|a| w(c.ram(a))).collect::<Vec<_>>(),
            "opcodes": self.opcodes,
        })
    }
}

/// One line a core: "12 `pe3`  C  step 1,234  P 0x06 ...".
pub fn where_lines(views: &[CoreView], step_ps: u64) -> String {
    let mut s = String::new();
    let width = views.iter().map(|v| v.title().len()).max().unwrap_or(0);
    for v in views.iter().filter(|v| v.role.is_some() || !matches!(v.status.letter(), 'i' | '-')) {
        let _ = writeln!(s, "  {:<width$}  {}  {}", v.title(), v.status.letter(), v.status.text(step_ps));
    }
    for (letter, what) in [('i', "idle"), ('-', "not started")] {
        let n = views.iter().filter(|v| v.role.is_none() && v.status.letter() == letter).count();
        if n > 0 {
            let _ = writeln!(s, "  ({n} cores without a program, {what})");
        }
    }
    s
}

/// The grid with a state letter a core, chip by chip, `marked` cores in
/// brackets; in colour when `colour`.
pub fn grid_map(views: &[CoreView], columns: u16, chips: &[String], marked: &[CoreId], colour: bool) -> String {
    let mut s = String::new();
    let per = views.len() / chips.len().max(1);
    for (k, chip) in chips.iter().enumerate() {
        if chips.len() > 1 {
            let _ = writeln!(s, "  chip {chip}:");
        }
        let chip_views = &views[k * per..(k + 1) * per];
        for row in chip_views.chunks(usize::from(columns.max(1))).rev() {
            s.push_str("   ");
            for v in row {
                let l = v.status.letter();
                let cell = match marked.contains(&v.id) {
                    true => format!("[{l}]"),
                    false => format!(" {l} "),
                };
                match colour {
                    true => {
                        let _ = write!(s, "\x1b[{}m{cell}\x1b[0m", v.status.colour());
                    }
                    false => s.push_str(&cell),
                }
            }
            s.push('\n');
        }
    }
    s.push_str("  (north at the top, core 0 at the bottom left; [ ] the core `step` and `show` mean; C computing, r reading, w writing,\n   f fetching from a port, x completing an access, i idle, o io, T trapped, - not started)\n");
    s
}
