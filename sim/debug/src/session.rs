//! [`Session`]: the debugger's commands, read one line at a time, run on a
//! [`Target`], answered as text or as one JSON object a command.
//!
//! `help` lists the commands; the README's "Debugging" section shows a
//! session.

use crate::stops::{Cmp, Condition, Goal, Place, Reg, Stops};
use crate::target::{Reason, Stop, Target};
use crate::view::{grid_map, steps, where_lines, CoreView, Status};
use s40_core::Picos;
use s40_engine::{CoreId, Endpoint, SimError};
use serde_json::{json, Value};
use std::fmt::Write as _;

/// The commands, for `help`.
pub const HELP: &str = "\
commands (a CORE is a role name or a core number, `b:12` on a board):
  break step N | break time T            stop at a step, or a time (`2.5us`, `800ns`, `1600ps`)
  break CORE FILE:LINE [if COND]         stop before the core runs code of that source line
  break CORE @ADDR [if COND]             stop before the core runs RAM word ADDR (slot 0)
  break link CORE CORE | break link NAME stop after the next word over that link (a placement link's name)
  break serdes                           stop after the next word over any SerDes link
  watch CORE @ADDR [if COND]             stop after the core stores into RAM word ADDR
      COND: REG OP NUMBER [and ...], REG one of t s r a b p, OP one of == != < <= > >=
  breaks | delete N | delete all         list breakpoints, remove one or all
  continue | c                           run to the next stop (traps and deadlocks always stop)
  step [CORE] [N]                        run until the core has retired N more opcodes (1)
  step [CORE] word [N]                   ... reached the start of its N-th next word
  step [CORE] port                       ... reached its next port or io access
  advance step N | advance time T        run the whole chip to a time
  show [CORE]                            registers, stacks, RAM with source lines, what it waits on
  print [CORE] REG | print [CORE] @ADDR  one register (t s r a b p) or RAM word
  where                                  every core in one line, and the grid map
  core [CORE]                            the core `step`, `show` and `print` mean when none is named
  restart | quit | help
aliases: b (break), c (continue), s (step), w (where), q (quit), info (breaks); on a terminal an
empty line repeats the last command";

/// A command that could not be done.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CommandError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, CommandError> {
    Err(CommandError(msg.into()))
}

/// What a command answered.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// As text.
    pub text: String,
    /// As JSON.
    pub json: Value,
    /// The session should end.
    pub quit: bool,
}

impl Answer {
    fn new(text: String, json: Value) -> Answer {
        Answer { text, json, quit: false }
    }
}

/// A named link of a placement: its name and the cores it passes.
pub type NamedLink = (String, Vec<CoreId>);

/// A debugger session on a target.
#[derive(Debug)]
pub struct Session<T: Target> {
    target: T,
    stops: Stops,
    last: Stop,
    current: Option<CoreId>,
    links: Vec<NamedLink>,
    colour: bool,
}

fn parse_time(s: &str) -> Option<Picos> {
    let (num, scale) = [("ps", 1.0), ("ns", 1e3), ("us", 1e6), ("ms", 1e9)]
        .iter()
        .find_map(|(unit, k)| s.strip_suffix(unit).map(|n| (n, *k)))?;
    let v: f64 = num.parse().ok()?;
    (v.is_finite() && v >= 0.0).then(|| Picos((v * scale).round() as u64))
}

fn parse_count(s: &str) -> Result<u64, CommandError> {
    match s40_asm::parse_number(&s.replace(',', "")) {
        Some(v) if v >= 0 => Ok(v as u64),
        _ => err(format!("`{s}` is not a count")),
    }
}

fn parse_conditions(words: &[&str]) -> Result<Vec<Condition>, CommandError> {
    let mut out = vec![];
    for (i, chunk) in words.split(|w| *w == "and").enumerate() {
        let [reg, cmp, value] = chunk else {
            return err(format!("condition {} should read `REG OP NUMBER` (as `t == 7`), not `{}`", i + 1, chunk.join(" ")));
        };
        let reg = match reg.to_ascii_lowercase().as_str() {
            "t" => Reg::T,
            "s" => Reg::S,
            "r" => Reg::R,
            "a" => Reg::A,
            "b" => Reg::B,
            "p" => Reg::P,
            other => return err(format!("`{other}` is not a register a condition reads (t s r a b p)")),
        };
        let cmp = match *cmp {
            "==" => Cmp::Eq,
            "!=" => Cmp::Ne,
            "<" => Cmp::Lt,
            "<=" => Cmp::Le,
            ">" => Cmp::Gt,
            ">=" => Cmp::Ge,
            other => return err(format!("`{other}` is not a comparison (== != < <= > >=)")),
        };
        let value = match s40_asm::parse_number(value) {
            Some(v) if (0..=0x3FFFF).contains(&v) => v as u32,
            Some(v) if (-0x20000..0).contains(&v) => (v & 0x3FFFF) as u32,
            _ => return err(format!("`{value}` is not an 18-bit number")),
        };
        out.push(Condition { reg, cmp, value });
    }
    Ok(out)
}

impl<T: Target> Session<T> {
    /// A session on `target`, stopped at time 0; `links` name a placement's
    /// links for `break link NAME`; `colour` colours the grid map.
    pub fn new(target: T, links: Vec<NamedLink>, colour: bool) -> Session<T> {
        Session { target, stops: Stops::default(), last: Stop::start(), current: None, links, colour }
    }

    /// The target.
    pub fn target(&self) -> &T {
        &self.target
    }

    /// The last stop.
    pub fn last(&self) -> &Stop {
        &self.last
    }

    /// Core `spec`: a role name, a core name, or a core number.
    pub fn core(&self, spec: &str) -> Result<CoreId, CommandError> {
        let cores = self.target.cores();
        if let Some(&c) = cores.iter().find(|&&c| self.target.role(c).as_deref() == Some(spec)) {
            return Ok(c);
        }
        if let Some(&c) = cores.iter().find(|&&c| self.target.name(c) == spec) {
            return Ok(c);
        }
        let roles: Vec<String> = cores.iter().filter_map(|&c| self.target.role(c)).take(8).collect();
        err(format!("unknown core `{spec}`: not a role or a core number (roles: {}{})", roles.join(", "), if roles.len() == 8 { ", ..." } else { "" }))
    }

    fn current_or(&self, spec: Option<&str>) -> Result<CoreId, CommandError> {
        match spec {
            Some(s) => self.core(s),
            None => self.current.or(self.last.core).map_or_else(|| err("name a core (`core CORE` sets the one meant when none is named)"), Ok),
        }
    }

    fn title(&self, c: CoreId) -> String {
        match self.target.role(c) {
            Some(r) => format!("{} `{r}`", self.target.name(c)),
            None => self.target.name(c),
        }
    }

    /// The (RAM word, slot) pairs of `file:line` on core `c`.
    fn line_sites(&self, c: CoreId, file: &str, line: u32) -> Result<Vec<(usize, u8)>, CommandError> {
        let Some(map) = self.target.source(c) else {
            return err(format!("core {} has no program with source lines", self.title(c)));
        };
        let short = |f: &str| f.rsplit(['/', '\\']).next().unwrap_or(f).to_string();
        if map.file != file && short(&map.file) != short(file) {
            return err(format!("core {} runs {}, not {file}", self.title(c), map.file));
        }
        let at: Vec<(usize, u8)> = map
            .slots
            .iter()
            .enumerate()
            .filter(|(a, _)| !map.data.get(*a).copied().unwrap_or(false))
            .flat_map(|(a, slots)| slots.iter().enumerate().filter(|(_, l)| **l == Some(line)).map(move |(s, _)| (a, s as u8)))
            .collect();
        if at.is_empty() {
            let code = map.slots.iter().enumerate().filter(|(a, _)| !map.data.get(*a).copied().unwrap_or(false));
            let mut lines: Vec<u32> = code.flat_map(|(_, s)| s.iter().flatten().copied()).collect();
            lines.sort();
            lines.dedup();
            let near: Vec<String> = lines.iter().filter(|&&l| l.abs_diff(line) <= 3).map(|l| l.to_string()).collect();
            let hint = match near.is_empty() {
                true => String::new(),
                false => format!(" (lines near it with code: {})", near.join(", ")),
            };
            return err(format!("{}:{line} has no code on core {}{hint}", map.file, self.title(c)));
        }
        Ok(at)
    }

    fn word_of(s: &str) -> Result<usize, CommandError> {
        let a = s.strip_prefix('@').unwrap_or(s);
        match s40_asm::parse_number(a) {
            Some(v) if (0..64).contains(&v) => Ok(v as usize),
            _ => err(format!("`{s}` is not a RAM word (@0 to @63, or @0x00 to @0x3F)")),
        }
    }

    /// Split off `if COND...`.
    fn split_if<'a>(words: &'a [&'a str]) -> Result<(&'a [&'a str], Vec<Condition>), CommandError> {
        match words.iter().position(|w| *w == "if") {
            Some(i) if i + 1 < words.len() => Ok((&words[..i], parse_conditions(&words[i + 1..])?)),
            Some(_) => err("`if` needs a condition, as `if t == 7`"),
            None => Ok((words, vec![])),
        }
    }

    fn break_cmd(&mut self, args: &[&str], watch: bool) -> Result<Answer, CommandError> {
        let text = format!("{} {}", if watch { "watch" } else { "break" }, args.join(" "));
        let (place_words, conditions) = Self::split_if(args)?;
        let place = match (watch, place_words) {
            (true, [core, word]) => Place::Watch { core: self.core(core)?, word: Self::word_of(word)? },
            (true, _) => return err("watch takes a core and a RAM word: `watch CORE @ADDR`"),
            (false, ["step", n]) => Place::Time(Picos(parse_count(n)?.saturating_mul(self.target.step_ps()))),
            (false, ["time", t]) => Place::Time(parse_time(t).ok_or_else(|| CommandError(format!("`{t}` is not a time (as 2.5us, 800ns, 1600ps)")))?),
            (false, ["serdes"]) if !self.target.cores().iter().any(|&c| self.target.partners(c).iter().any(|&(_, s)| s)) => {
                return err("no SerDes link here: `break serdes` is for boards");
            }
            (false, ["serdes"]) => Place::Serdes,
            (false, ["trap" | "deadlock"]) => return Ok(Answer::new("traps and deadlocks always stop the run".into(), json!({"always": true}))),
            (false, ["link", a, b]) => {
                let (a, b) = (self.core(a)?, self.core(b)?);
                if !self.target.partners(a).iter().any(|&(n, _)| n == b) {
                    return err(format!("cores {} and {} are not neighbours: no link joins them", self.title(a), self.title(b)));
                }
                Place::Link(vec![(a, b)])
            }
            (false, ["link", name]) => match self.links.iter().find(|(n, _)| n == name) {
                Some((_, path)) => Place::Link(path.windows(2).map(|w| (w[0], w[1])).collect()),
                None => {
                    let known: Vec<&str> = self.links.iter().map(|(n, _)| n.as_str()).take(6).collect();
                    let more = if self.links.len() > known.len() { ", ..." } else { "" };
                    return err(format!("unknown link `{name}` ({})", if known.is_empty() { "this file names no links".to_string() } else { format!("links: {}{more}", known.join(", ")) }));
                }
            },
            (false, [core, at]) if at.starts_with('@') => {
                let c = self.core(core)?;
                Place::Code { core: c, at: vec![(Self::word_of(at)?, 0)], entry: false }
            }
            (false, [core, at]) if at.contains(':') => {
                let c = self.core(core)?;
                let (file, line) = at.rsplit_once(':').unwrap_or((at, ""));
                let line: u32 = line.parse().map_err(|_| CommandError(format!("`{at}` should be FILE:LINE")))?;
                Place::Code { core: c, at: self.line_sites(c, file, line)?, entry: true }
            }
            (false, [_, at]) => return err(format!("`{at}`: a code breakpoint is CORE FILE:LINE or CORE @ADDR")),
            _ => return err(format!("`{text}`: not a breakpoint (`help` lists them)")),
        };
        if !conditions.is_empty() && !matches!(place, Place::Code { .. } | Place::Watch { .. }) {
            return err("conditions are on a core's registers: only a code breakpoint or a watch takes `if`");
        }
        let id = self.stops.add(place, conditions, text.clone());
        Ok(Answer::new(format!("breakpoint {id}: {}", text), json!({"breakpoint": id, "text": text})))
    }

    fn breaks(&self) -> Answer {
        let mut s = String::new();
        for b in &self.stops.breaks {
            let _ = writeln!(s, "  {}  {}  (hits: {})", b.id, b.text, b.hits);
        }
        if s.is_empty() {
            s.push_str("no breakpoints\n");
        }
        let list: Vec<Value> = self.stops.breaks.iter().map(|b| json!({"id": b.id, "text": b.text, "hits": b.hits})).collect();
        Answer::new(s.trim_end().to_string(), json!({"breakpoints": list}))
    }

    fn view(&self, c: CoreId) -> CoreView {
        self.target.view(c, self.last.at)
    }

    fn endpoint(&self, e: Endpoint) -> String {
        match e {
            Endpoint::Core(c, p) => format!("{} ({p})", self.title(c)),
            Endpoint::Device(d) => format!("device {d}"),
        }
    }

    /// The stop just reached, described.
    fn stopped(&mut self) -> Answer {
        let step_ps = self.target.step_ps();
        let at = format!("step {}", steps(self.last.at, step_ps));
        let mut extra = String::new();
        let why = match &self.last.reason {
            Reason::Start => "the start".to_string(),
            Reason::Break(id) => {
                if let Some(b) = self.stops.breaks.iter_mut().find(|b| b.id == *id) {
                    b.hits += 1;
                }
                let text = self.stops.breaks.iter().find(|b| b.id == *id).map(|b| b.text.clone()).unwrap_or_default();
                format!("breakpoint {id} ({text})")
            }
            Reason::Step => "step done".to_string(),
            Reason::Until => "the time asked for".to_string(),
            Reason::Link { id, from, to, value } => {
                if let Some(b) = self.stops.breaks.iter_mut().find(|b| b.id == *id) {
                    b.hits += 1;
                }
                format!("breakpoint {id}: 0x{:05X} moved from {} to {}", value.get(), self.endpoint(*from), self.endpoint(*to))
            }
            Reason::Finished => "the run finished".to_string(),
            Reason::Departed(why) => why.clone(),
            Reason::Error(SimError::Deadlock(d)) => {
                extra = format!("\n{d}");
                "a deadlock".to_string()
            }
            Reason::Error(e) => format!("{e}"),
        };
        let mut text = format!("stopped at {at}: {why}{extra}");
        if let Some(c) = self.last.core {
            self.current = Some(c);
            let v = self.view(c);
            let _ = write!(text, "\n  core {}: {}\n  {}\n  T 0x{:05X}  S 0x{:05X}  A 0x{:05X}", v.title(), v.status.text(step_ps), v.position(), v.core.t().get(), v.core.s().get(), v.core.a().get());
        }
        let json = json!({
            "stopped": why,
            "step": self.last.at.0 / step_ps.max(1),
            "time_ps": self.last.at.0,
            "core": self.last.core.map(|c| self.target.name(c)),
        });
        Answer::new(text, json)
    }

    fn go(&mut self) -> Answer {
        self.last = self.target.advance(&self.stops, &self.last);
        self.stops.step = None;
        self.stops.until = None;
        self.stopped()
    }

    fn step_cmd(&mut self, args: &[&str]) -> Result<Answer, CommandError> {
        // [CORE] [N] | [CORE] word [N] | [CORE] port: a lone number is a count,
        // the first of two words a core.
        let lone_count = args.len() == 1 && parse_count(args[0]).is_ok();
        let (core, rest) = match args.first() {
            Some(&a) if a != "word" && a != "port" && !lone_count => (Some(a), &args[1..]),
            _ => (None, args),
        };
        if rest.iter().any(|n| parse_count(n).is_ok_and(|n| n == 0)) {
            return err("a step counts from 1");
        }
        let c = self.current_or(core)?;
        self.current = Some(c);
        match rest {
            [] | [_] if rest.first().is_none_or(|n| parse_count(n).is_ok()) => {
                let n = rest.first().map(|n| parse_count(n)).transpose()?.unwrap_or(1);
                let now = self.view(c).opcodes;
                self.stops.step = Some((c, Goal::Opcodes(now + n)));
                Ok(self.go())
            }
            ["word"] | ["word", _] => {
                let n = rest.get(1).map(|n| parse_count(n)).transpose()?.unwrap_or(1);
                let mut last = None;
                for _ in 0..n.max(1) {
                    self.stops.step = Some((c, Goal::Word));
                    let a = self.go();
                    let done = !matches!(self.last.reason, Reason::Step);
                    last = Some(a);
                    if done {
                        break;
                    }
                }
                Ok(last.unwrap_or_else(|| self.stopped()))
            }
            ["port"] => {
                self.stops.step = Some((c, Goal::Port));
                Ok(self.go())
            }
            _ => err("step takes [CORE] [N], [CORE] word [N] or [CORE] port"),
        }
    }

    fn advance_cmd(&mut self, args: &[&str]) -> Result<Answer, CommandError> {
        let t = match args {
            ["step", n] => Picos(parse_count(n)?.saturating_mul(self.target.step_ps())),
            ["time", t] => parse_time(t).ok_or_else(|| CommandError(format!("`{t}` is not a time (as 2.5us, 800ns, 1600ps)")))?,
            _ => return err("advance takes `step N` or `time T`"),
        };
        if t <= self.last.at {
            return err(format!("step {} is not after the stop, step {}", steps(t, self.target.step_ps()), steps(self.last.at, self.target.step_ps())));
        }
        self.stops.until = Some(t);
        Ok(self.go())
    }

    /// `print [CORE] REG` or `print [CORE] @ADDR`.
    fn print(&self, args: &[&str]) -> Result<Answer, CommandError> {
        let (core, what) = match args {
            [what] => (None, *what),
            [core, what] => (Some(*core), *what),
            _ => return err("print takes [CORE] and a register (t s r a b p) or a RAM word (@ADDR)"),
        };
        let v = self.view(self.current_or(core)?);
        let c = &v.core;
        let (name, value) = match what.to_ascii_lowercase().as_str() {
            "t" => ("T".to_string(), c.t().get()),
            "s" => ("S".to_string(), c.s().get()),
            "r" => ("R".to_string(), c.r().get()),
            "a" => ("A".to_string(), c.a().get()),
            "b" => ("B".to_string(), u32::from(c.b())),
            "p" => ("P".to_string(), u32::from(c.p())),
            w if w.starts_with('@') => {
                let i = Self::word_of(w)?;
                (format!("RAM {i:02X}"), c.ram(i).get())
            }
            other => return err(format!("`{other}` is not a register (t s r a b p) or a RAM word (@ADDR)")),
        };
        let signed = if value & 0x20000 != 0 { i64::from(value) - 0x40000 } else { i64::from(value) };
        Ok(Answer::new(format!("{} {name} = 0x{value:05X} ({value}, signed {signed})", v.title()), json!({"core": v.name, "what": name, "value": value})))
    }

    fn show(&self, args: &[&str]) -> Result<Answer, CommandError> {
        let c = self.current_or(args.first().copied())?;
        let v = self.view(c);
        let step_ps = self.target.step_ps();
        Ok(Answer::new(v.text(step_ps, true).trim_end().to_string(), v.json(step_ps)))
    }

    fn where_cmd(&self) -> Answer {
        let step_ps = self.target.step_ps();
        let views: Vec<CoreView> = self.target.cores().into_iter().map(|c| self.view(c)).collect();
        let mut s = format!("at step {}:\n", steps(self.last.at, step_ps));
        s.push_str(&where_lines(&views, step_ps));
        let marked: Vec<CoreId> = self.current.into_iter().collect();
        s.push_str(&grid_map(&views, self.target.columns(), &self.target.chips(), &marked, self.colour));
        if let Some(SimError::Deadlock(d)) = self.last.error() {
            for cycle in &d.cycles {
                let names: Vec<String> = cycle.iter().map(|&c| self.title(c)).collect();
                let _ = writeln!(s, "  wait-for cycle: {}", names.join(" -> "));
            }
        }
        let cores: Vec<Value> = views
            .iter()
            .filter(|v| v.role.is_some() || v.status != Status::Computing)
            .map(|v| json!({"core": v.name, "role": v.role, "status": v.status.letter().to_string(), "state": v.status.text(step_ps), "local_step": v.local.0 / step_ps.max(1)}))
            .collect();
        let cycles: Vec<Vec<String>> = match self.last.error() {
            Some(SimError::Deadlock(d)) => d.cycles.iter().map(|c| c.iter().map(|&id| self.target.name(id)).collect()).collect(),
            _ => vec![],
        };
        Answer::new(s.trim_end().to_string(), json!({"step": self.last.at.0 / step_ps.max(1), "cores": cores, "cycles": cycles}))
    }

    /// Run one command line. An error leaves the session as it was.
    pub fn execute(&mut self, line: &str) -> Result<Answer, CommandError> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some((&cmd, args)) = words.split_first() else {
            return Ok(Answer::new(String::new(), json!({})));
        };
        match (cmd, args) {
            ("break" | "b", _) => self.break_cmd(args, false),
            ("watch", _) => self.break_cmd(args, true),
            ("breaks" | "info", _) => Ok(self.breaks()),
            ("delete", ["all"]) => {
                self.stops.breaks.clear();
                Ok(Answer::new("every breakpoint deleted".into(), json!({"deleted": "all"})))
            }
            ("delete", []) | ("delete", [_, _, ..]) => err("delete takes a breakpoint number or `all`"),
            ("delete", [n]) => {
                let id = parse_count(n)? as usize;
                match self.stops.delete(id) {
                    true => Ok(Answer::new(format!("breakpoint {id} deleted"), json!({"deleted": id}))),
                    false => err(format!("no breakpoint {id} (`breaks` lists them)")),
                }
            }
            ("continue" | "c", []) => Ok(self.go()),
            ("step" | "s", _) => self.step_cmd(args),
            ("advance", _) => self.advance_cmd(args),
            ("show", [] | [_]) => self.show(args),
            ("show", _) => err("show takes at most one core"),
            ("print" | "p", _) => self.print(args),
            ("where" | "w", []) => Ok(self.where_cmd()),
            ("core", [c]) => {
                let c = self.core(c)?;
                self.current = Some(c);
                Ok(Answer::new(format!("core {}", self.title(c)), json!({"core": self.target.name(c)})))
            }
            ("core", []) => {
                let c = self.current_or(None)?;
                Ok(Answer::new(format!("core {}", self.title(c)), json!({"core": self.target.name(c)})))
            }
            ("core", _) => err("core takes one core"),
            ("restart", []) => {
                self.target.restart().map_err(|e| CommandError(format!("restart: {e}")))?;
                self.last = Stop::start();
                self.stops.breaks.iter_mut().for_each(|b| b.hits = 0);
                Ok(Answer::new("back at step 0".into(), json!({"step": 0})))
            }
            ("quit" | "q" | "exit", []) => Ok(Answer { text: String::new(), json: json!({"quit": true}), quit: true }),
            ("help" | "?", _) => Ok(Answer::new(HELP.into(), json!({"help": HELP}))),
            ("continue" | "c" | "where" | "w" | "restart" | "quit" | "q" | "exit", _) => err(format!("{cmd} takes no arguments")),
            _ => err(format!("unknown command `{cmd}` (`help` lists them)")),
        }
    }
}
