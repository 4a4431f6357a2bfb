//! The packer: tokens to words, following the packing rules in the crate docs.

use crate::error::{AsmError, AsmErrorKind, AsmErrors, Value};
use crate::lex::{tokens, Token};
use crate::number::{is_number, parse_number, FIELD, ORG, TARGET, ZEROS};
use crate::program::{Program, WordKind, RAM_WORDS};
use crate::warning::{carry_hazard, carry_hazard_across, AsmWarning, AsmWarningKind};
use s40_isa::addr::{incr, IO_REG};
use s40_isa::{Bundle, Opcode, PortSet, Word};
use std::collections::BTreeMap;
use std::ops::RangeInclusive;

/// Names the caller supplies: constants and symbolic ports (a port name
/// mapped to its address for this core's position). Both assemble as literals.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Symbols {
    /// Named numbers.
    pub constants: BTreeMap<String, i64>,
    /// Named port addresses.
    pub ports: BTreeMap<String, u16>,
}

/// How to assemble, beyond the source and its symbols.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AsmOptions {
    /// Put a `.` before each `+` or `+*` of the carry timing hazard
    /// ([`crate::warning`]), which then gives no warning. Off by default: the
    /// words are exactly as written, and [`Program::warnings`] lists each
    /// hazard. `{ … }` words are never changed, only warned about.
    pub fix_hazards: bool,
}

/// Assemble `src` (named `file` in errors) with the default [`AsmOptions`].
/// Returns every error found, in source order, or the program.
pub fn assemble(file: &str, src: &str, symbols: &Symbols) -> Result<Program, AsmErrors> {
    assemble_with(file, src, symbols, &AsmOptions::default())
}

/// Assemble `src` (named `file` in errors) with `options`. Returns every
/// error found, in source order, or the program (with its warnings).
pub fn assemble_with(file: &str, src: &str, symbols: &Symbols, options: &AsmOptions) -> Result<Program, AsmErrors> {
    let mut asm = Asm::new(file, symbols, *options);
    for name in symbols.constants.keys().chain(symbols.ports.keys()) {
        if is_reserved(name) {
            asm.errors.push(AsmError { file: file.to_string(), at: None, kind: AsmErrorKind::ReservedName(name.clone()) });
        }
    }
    let (toks, open) = tokens(src);
    if let Some(at) = open {
        asm.error(at, AsmErrorKind::UnclosedComment);
    }
    asm.run(&toks);
    asm.finish(src)
}

/// The word being filled.
#[derive(Debug)]
struct Cur {
    addr: usize,
    ops: Vec<Opcode>,
    /// (line, column) of each opcode.
    op_lines: Vec<(u32, u32)>,
    field: u32,
    lits: Vec<Lit>,
    line: u32,
}

#[derive(Debug)]
enum Lit {
    Value(Word),
    Label(String, (u32, u32)),
}

/// A jump whose target is not known yet.
#[derive(Debug)]
struct Fixup {
    addr: usize,
    slot: usize,
    p_next: u32,
    dest: Option<u32>,
    label: Option<String>,
    at: (u32, u32),
}

/// An open `[if]`: whether this branch is taken, whether any branch was
/// taken, and where the `[if]` stands.
type Cond = (bool, bool, (u32, u32));

#[derive(Debug)]
enum Ctl {
    Begin(usize),
    For(usize),
    If(usize),
    Else(usize),
}

/// How a jump names its target.
enum Target {
    Known(u32),
    Label(String),
    Later,
}

struct Asm<'s> {
    file: String,
    symbols: &'s Symbols,
    options: AsmOptions,
    errors: Vec<AsmError>,
    warnings: Vec<AsmWarning>,
    words: Vec<Option<Word>>,
    kinds: Vec<Option<WordKind>>,
    lines: Vec<Option<u32>>,
    slot_lines: Vec<[Option<u32>; 4]>,
    slot_cols: Vec<[Option<u32>; 4]>,
    lc: usize,
    cur: Option<Cur>,
    labels: BTreeMap<String, u16>,
    fixups: Vec<Fixup>,
    lit_fixups: Vec<(usize, String, (u32, u32))>,
    ctl: Vec<(Ctl, String, (u32, u32))>,
    last_call: Option<usize>,
    /// Names a `needs` asked for and the caller did not give (already reported).
    missing: Vec<String>,
}

/// Words of the dialect itself, which caller symbols may not reuse.
const DIRECTIVES: [&str; 25] = [
    ":", ";", "org", "'", "jump", "call", "{", "}", ",", "begin", "again", "until", "-until", "for", "next",
    "unext", "if", "-if", "then", "needs", "only", "zeros", "[if]", "[else]", "[then]",
];

/// True when `name` is an opcode, a port, a directive or `else`.
pub fn is_reserved(name: &str) -> bool {
    DIRECTIVES.contains(&name) || name == "else" || Opcode::from_name(name).is_some() || port_addr(name).is_some()
}

/// Port names as literals: single ports, multiports and `io`.
fn port_addr(name: &str) -> Option<u16> {
    if name == "io" {
        return Some(IO_REG);
    }
    PortSet::from_name(name).map(PortSet::addr)
}

impl<'s> Asm<'s> {
    fn new(file: &str, symbols: &'s Symbols, options: AsmOptions) -> Asm<'s> {
        Asm {
            file: file.to_string(),
            symbols,
            options,
            errors: vec![],
            warnings: vec![],
            words: vec![],
            kinds: vec![],
            lines: vec![],
            slot_lines: vec![],
            slot_cols: vec![],
            lc: 0,
            cur: None,
            labels: BTreeMap::new(),
            fixups: vec![],
            lit_fixups: vec![],
            ctl: vec![],
            last_call: None,
            missing: vec![],
        }
    }

    fn error(&mut self, at: (u32, u32), kind: AsmErrorKind) {
        self.errors.push(AsmError { file: self.file.clone(), at: Some(at), kind });
    }

    fn warn(&mut self, at: (u32, u32), addr: usize, slot: usize, kind: AsmWarningKind) {
        self.warnings.push(AsmWarning { file: self.file.clone(), at, addr, slot, kind });
    }

    /// `v` when it lies in `range`; else an error `kind(value)` at `at`. A
    /// `v` of `None` (a number beyond `i64`) lies in no range.
    fn in_range(
        &mut self,
        v: Option<i64>,
        range: &RangeInclusive<i64>,
        value: Value,
        at: (u32, u32),
        kind: fn(Value) -> AsmErrorKind,
    ) -> Option<i64> {
        match v {
            Some(v) if range.contains(&v) => Some(v),
            _ => {
                self.error(at, kind(value));
                None
            }
        }
    }

    /// `v` as an 18-bit word (a literal, a data word or an `[if]` test); else
    /// an error naming `value` at `at`.
    fn word(&mut self, v: Option<i64>, value: Value, at: (u32, u32)) -> Option<Word> {
        let w = v.and_then(Word::from_i64);
        if w.is_none() {
            self.error(at, AsmErrorKind::NumberTooWide(value));
        }
        w
    }

    /// The number `text` spells, or the caller's constant it names: its value
    /// (`None` beyond `i64`) and how an error names it.
    fn number_or_constant(&self, text: &str) -> Option<(Option<i64>, Value)> {
        if is_number(text) {
            return Some((parse_number(text), Value::Number(text.to_string())));
        }
        self.symbols.constants.get(text).map(|&v| (Some(v), Value::Named(text.to_string(), v)))
    }

    fn put(&mut self, addr: usize, w: Word, kind: WordKind, line: u32) {
        if addr >= self.words.len() {
            self.words.resize(addr + 1, None);
            self.kinds.resize(addr + 1, None);
            self.lines.resize(addr + 1, None);
            self.slot_lines.resize(addr + 1, [None; 4]);
            self.slot_cols.resize(addr + 1, [None; 4]);
        }
        self.slot_lines[addr] = [Some(line); 4];
        if self.words[addr].is_some() {
            self.errors.push(AsmError { file: self.file.clone(), at: Some((line, 1)), kind: AsmErrorKind::Overlap(addr) });
        }
        self.words[addr] = Some(w);
        self.kinds[addr] = Some(kind);
        self.lines[addr] = Some(line);
    }

    /// The open word, opening one at the location counter if needed.
    fn open(&mut self, line: u32) -> &mut Cur {
        let lc = self.lc;
        self.cur.get_or_insert_with(|| Cur { addr: lc, ops: vec![], op_lines: vec![], field: 0, lits: vec![], line })
    }

    /// P after fetching the open word and reading its literals so far.
    fn p_next(cur: &Cur) -> u32 {
        (0..=cur.lits.len()).fold(cur.addr as u32, |p, _| incr(p))
    }

    /// Finish the open word: pad with `.`, store it and its literals.
    fn close(&mut self) {
        let Some(mut cur) = self.cur.take() else { return };
        let ends_in_address = cur.ops.last().is_some_and(|o| o.takes_address());
        while cur.ops.len() < 4 && !ends_in_address {
            cur.ops.push(Opcode::Nop);
        }
        let word = match Bundle::new(&cur.ops, cur.field) {
            Ok(b) => b.emit(),
            Err(e) => {
                self.error((cur.line, 1), AsmErrorKind::Encode(e));
                Word::ZERO
            }
        };
        self.put(cur.addr, word, WordKind::Code, cur.line);
        for (slot, &(l, c)) in cur.op_lines.iter().enumerate() {
            self.slot_lines[cur.addr][slot] = Some(l);
            self.slot_cols[cur.addr][slot] = Some(c);
        }
        self.lc = cur.addr + 1 + cur.lits.len();
        for (i, lit) in cur.lits.into_iter().enumerate() {
            let addr = cur.addr + 1 + i;
            match lit {
                Lit::Value(w) => self.put(addr, w, WordKind::Literal, cur.line),
                Lit::Label(name, at) => {
                    self.put(addr, Word::ZERO, WordKind::Literal, cur.line);
                    self.lit_fixups.push((addr, name, at));
                }
            }
        }
    }

    /// A boundary: close the open word and forget any tail-call candidate.
    fn boundary(&mut self) {
        self.close();
        self.last_call = None;
    }

    /// Make room for `op` in the open word and put it there.
    fn place(&mut self, op: Opcode, at: (u32, u32)) {
        self.last_call = None;
        if self.open(at.0).ops.len() == 3 && !op.fits_slot3() {
            self.close();
        }
        let cur = self.open(at.0);
        cur.ops.push(op);
        cur.op_lines.push(at);
    }

    /// Close the open word when it is full or its last opcode ends it.
    fn settle(&mut self) {
        if let Some(cur) = &self.cur {
            if cur.ops.len() == 4 || cur.ops.last().is_some_and(|o| o.ends_word()) {
                self.close();
            }
        }
    }

    fn op(&mut self, op: Opcode, at: (u32, u32)) {
        self.place(op, at);
        self.settle();
    }

    fn literal(&mut self, lit: Lit, at: (u32, u32)) {
        self.place(Opcode::FetchP, at);
        self.open(at.0).lits.push(lit);
        self.settle();
    }

    /// Before `op` from `t` goes into the open word: warn of a carry hazard
    /// there, or with `fix_hazards` put a `.` in front of it.
    fn guard_carry(&mut self, op: Opcode, t: &Token<'_>) {
        let Some(cur) = &self.cur else { return };
        let (addr, slot) = (cur.addr, cur.ops.len());
        let Some(kind) = cur.ops.last().and_then(|&prev| carry_hazard(prev, op, slot)) else { return };
        if self.options.fix_hazards {
            self.op(Opcode::Nop, (t.line, t.col));
        } else {
            self.warn((t.line, t.col), addr, slot, kind);
        }
    }

    /// Warn of each `+` or `+*` in slot 0 that the code word before (past its
    /// literals) runs into after an opcode changing its inputs ([`crate::warning`]).
    fn cross_word_hazards(&mut self) {
        for a in 1..self.words.len() {
            let (Some(w), Some(WordKind::Code)) = (self.words[a], self.kinds[a]) else { continue };
            let mut v = a - 1;
            while v > 0 && self.kinds[v] == Some(WordKind::Literal) {
                v -= 1;
            }
            let (Some(before), Some(WordKind::Code)) = (self.words[v], self.kinds[v]) else { continue };
            let op = Bundle::slot_opcodes(w.get())[0];
            if let Some(kind) = carry_hazard_across(Bundle::slot_opcodes(before.get()), op) {
                let at = (self.slot_lines[a][0].unwrap_or(0), self.slot_cols[a][0].unwrap_or(1));
                self.warn(at, a, 0, kind);
            }
        }
    }

    /// Emit an address opcode; returns the address of the word it went into
    /// and, for a forward target, the fixup index.
    fn branch(&mut self, op: Opcode, target: Target, t: &Token<'_>) -> (usize, Option<usize>) {
        let at = (t.line, t.col);
        loop {
            let cur = self.open(t.line);
            let slot = cur.ops.len();
            if slot == 3 {
                self.close();
                continue;
            }
            let p_next = Self::p_next(cur);
            match &target {
                Target::Known(dest) => match Bundle::field_for(slot, *dest, p_next) {
                    Some(field) => {
                        let addr = cur.addr;
                        cur.ops.push(op);
                        cur.op_lines.push((t.line, t.col));
                        cur.field = field;
                        self.close();
                        return (addr, None);
                    }
                    None if slot == 0 => {
                        let addr = cur.addr;
                        self.error(at, AsmErrorKind::TargetOutOfRange(Value::Number(format!("0x{dest:X}"))));
                        return (addr, None);
                    }
                    None => self.close(),
                },
                Target::Label(_) | Target::Later if slot >= 2 => self.close(),
                Target::Label(_) | Target::Later => {
                    let addr = cur.addr;
                    cur.ops.push(op);
                    cur.op_lines.push((t.line, t.col));
                    let label = match &target {
                        Target::Label(name) => Some(name.clone()),
                        _ => None,
                    };
                    self.fixups.push(Fixup { addr, slot, p_next, dest: None, label, at });
                    self.close();
                    return (addr, Some(self.fixups.len() - 1));
                }
            }
        }
    }

    fn call(&mut self, op: Opcode, target: Target, t: &Token<'_>) {
        self.last_call = None;
        let (addr, _) = self.branch(op, target, t);
        if op == Opcode::Call {
            self.last_call = Some(addr);
        }
    }

    /// The target a `jump` or `call` argument names: a label, or a number,
    /// port or constant, which must be a 10-bit address.
    fn resolve(&self, text: &str) -> Result<Target, AsmErrorKind> {
        let named = |v: i64| (Some(v), Value::Named(text.to_string(), v));
        let (v, value) = if is_number(text) {
            (parse_number(text), Value::Number(text.to_string()))
        } else if let Some(a) = port_addr(text).or_else(|| self.symbols.ports.get(text).copied()) {
            named(i64::from(a))
        } else if let Some(&v) = self.symbols.constants.get(text) {
            named(v)
        } else {
            return Ok(match self.labels.get(text) {
                Some(&a) => Target::Known(a as u32),
                None => Target::Label(text.to_string()),
            });
        };
        match v {
            Some(v) if TARGET.contains(&v) => Ok(Target::Known(v as u32)),
            _ => Err(AsmErrorKind::TargetOutOfRange(value)),
        }
    }

    /// The value of a conditional-assembly test: a number or a constant that
    /// fits 18 bits.
    fn condition(&mut self, arg: Option<&Token<'_>>, t: &Token<'_>) -> bool {
        let Some(arg) = arg else {
            self.error((t.line, t.col), AsmErrorKind::MissingArgument(t.text.to_string()));
            return false;
        };
        let at = (arg.line, arg.col);
        match self.number_or_constant(arg.text) {
            Some((v, value)) => self.word(v, value, at).is_some_and(|w| w != Word::ZERO),
            None => {
                self.error(at, AsmErrorKind::NotGiven(arg.text.to_string()));
                false
            }
        }
    }

    /// Assemble `toks` in order, skipping what conditional assembly leaves
    /// out, then report each `[if]` left open.
    fn run(&mut self, toks: &[Token<'_>]) {
        let mut i = 0;
        let mut conds: Vec<Cond> = vec![];
        while i < toks.len() {
            let t = &toks[i];
            let active = conds.iter().all(|c| c.0);
            let used = match self.conditional(&mut conds, active, t, toks.get(i + 1)) {
                Some(used) => used,
                None if !active => 1,
                None => match self.token(toks, i) {
                    Some(used) => used,
                    None => return,
                },
            };
            i += used;
        }
        for (_, _, at) in conds {
            self.error(at, AsmErrorKind::Unclosed("[if]".into()));
        }
    }

    /// `[if]` (testing `arg`), `[else]` or `[then]` at `t`, `active` when
    /// every open `[if]` takes its branch: update `conds` and return how many
    /// tokens it used; `None` for any other token.
    fn conditional(&mut self, conds: &mut Vec<Cond>, active: bool, t: &Token<'_>, arg: Option<&Token<'_>>) -> Option<usize> {
        let at = (t.line, t.col);
        match t.text {
            "[if]" => {
                let taken = active && self.condition(arg, t);
                conds.push((taken, !active || taken, at));
                Some(2)
            }
            "[else]" => {
                match conds.last_mut() {
                    Some(c) => {
                        c.0 = !c.1;
                        c.1 = true;
                    }
                    None => self.error(at, AsmErrorKind::Unmatched { word: t.text.into(), expected: "[if]" }),
                }
                Some(1)
            }
            "[then]" => {
                if conds.pop().is_none() {
                    self.error(at, AsmErrorKind::Unmatched { word: t.text.into(), expected: "[if]" });
                }
                Some(1)
            }
            _ => None,
        }
    }

    /// A `needs` or `only` name the caller does not give: an error there,
    /// and the name among those missing.
    fn not_given(&mut self, name: &Token<'_>) {
        self.error((name.line, name.col), AsmErrorKind::NotGiven(name.text.to_string()));
        self.missing.push(name.text.to_string());
    }

    /// `only NAME VALUE`: an error unless the caller gives constant NAME
    /// with that value (a program written for one setting of a constant
    /// that others share, so that a wrong placement fails with the reason
    /// rather than computing something else).
    fn only(&mut self, name: &Token<'_>, value: &Token<'_>) {
        let Some(want) = parse_number(value.text) else {
            self.error((value.line, value.col), AsmErrorKind::UnknownWord(value.text.to_string()));
            return;
        };
        match self.symbols.constants.get(name.text) {
            None if self.symbols.ports.contains_key(name.text) => self.error((name.line, name.col), AsmErrorKind::OnlyOfPort(name.text.to_string())),
            None => self.not_given(name),
            Some(&given) if given != want => self.error((name.line, name.col), AsmErrorKind::OnlyFor { name: name.text.to_string(), want, given }),
            Some(_) => {}
        }
    }

    /// The token at `toks[i]`, assembled: how many tokens it used, or `None`
    /// when an unclosed `{` leaves nothing more to read.
    fn token(&mut self, toks: &[Token<'_>], i: usize) -> Option<usize> {
        let t = &toks[i];
        let at = (t.line, t.col);
        let next = toks.get(i + 1);
        if is_number(t.text) {
            return Some(self.number(t, next));
        }
        match t.text {
            ":" | "org" | "'" | "jump" | "call" | "needs" | "zeros" => {
                let Some(arg) = next else {
                    self.error(at, AsmErrorKind::MissingArgument(t.text.to_string()));
                    return Some(1);
                };
                self.directive(t, arg);
                return Some(2);
            }
            "only" => {
                let (Some(name), Some(value)) = (next, toks.get(i + 2)) else {
                    self.error(at, AsmErrorKind::OnlyArguments);
                    return Some(toks.len() - i);
                };
                self.only(name, value);
                return Some(3);
            }
            "{" => {
                let body = &toks[i + 1..];
                let Some(len) = body.iter().position(|x| x.text == "}") else {
                    self.error(at, AsmErrorKind::Unclosed("{".into()));
                    return None;
                };
                self.raw_word(t, &body[..len]);
                return Some(len + 2);
            }
            ";" => self.semicolon(t),
            "begin" | "again" | "until" | "-until" | "for" | "next" | "unext" => self.loop_word(t),
            "if" | "-if" | "else" | "then" => self.if_word(t),
            "," => self.error(at, AsmErrorKind::MissingArgument(",".into())),
            name => self.name(name, t),
        }
        Some(1)
    }

    /// A number at `t`: a data word of its own when `next` is a `,`, else a
    /// literal. Returns how many tokens it used.
    fn number(&mut self, t: &Token<'_>, next: Option<&Token<'_>>) -> usize {
        let w = self.word(parse_number(t.text), Value::Number(t.text.to_string()), (t.line, t.col));
        if next.is_some_and(|n| n.text == ",") {
            self.boundary();
            if let Some(w) = w {
                self.put(self.lc, w, WordKind::Data, t.line);
            }
            self.lc += 1;
            return 2;
        }
        if let Some(w) = w {
            self.literal(Lit::Value(w), (t.line, t.col));
        }
        1
    }

    /// `;`: a call just before it becomes a jump (a tail call); else a `ret`.
    fn semicolon(&mut self, t: &Token<'_>) {
        if let (Some(addr), None) = (self.last_call, &self.cur) {
            let b = Bundle::parse(self.words[addr].unwrap_or(Word::ZERO));
            let mut ops = b.ops().to_vec();
            if let Some(last) = ops.last_mut() {
                *last = Opcode::Jump;
            }
            if let Ok(nb) = Bundle::new(&ops, b.field()) {
                self.words[addr] = Some(nb.emit());
            }
            self.last_call = None;
        } else {
            self.op(Opcode::Ret, (t.line, t.col));
        }
    }

    /// The loop words: `begin` with `again`, `until` or `-until`, and `for`
    /// with `next` or `unext`.
    fn loop_word(&mut self, t: &Token<'_>) {
        let at = (t.line, t.col);
        match t.text {
            "begin" => {
                self.boundary();
                self.ctl.push((Ctl::Begin(self.lc), t.text.into(), at));
            }
            "again" | "until" | "-until" => {
                let op = match t.text {
                    "again" => Opcode::Jump,
                    "until" => Opcode::If,
                    _ => Opcode::MinusIf,
                };
                match self.ctl.pop() {
                    Some((Ctl::Begin(a), ..)) => {
                        self.last_call = None;
                        self.branch(op, Target::Known(a as u32), t);
                    }
                    other => self.unmatched(other, t, "begin"),
                }
            }
            "for" => {
                self.op(Opcode::ToR, (t.line, t.col));
                self.boundary();
                self.ctl.push((Ctl::For(self.lc), t.text.into(), at));
            }
            "next" => match self.ctl.pop() {
                Some((Ctl::For(a), ..)) => {
                    self.last_call = None;
                    self.branch(Opcode::Next, Target::Known(a as u32), t);
                }
                other => self.unmatched(other, t, "for"),
            },
            _ => match self.ctl.pop() {
                Some((Ctl::For(a), ..)) => {
                    let same_word = self.cur.as_ref().is_some_and(|c| c.addr == a);
                    if !same_word {
                        self.error(at, AsmErrorKind::UnextBodyTooLong);
                    }
                    self.op(Opcode::Unext, (t.line, t.col));
                }
                other => self.unmatched(other, t, "for"),
            },
        }
    }

    /// The branch words: `if` or `-if`, then an optional `else`, then `then`.
    fn if_word(&mut self, t: &Token<'_>) {
        let at = (t.line, t.col);
        match t.text {
            "if" | "-if" => {
                let op = if t.text == "if" { Opcode::If } else { Opcode::MinusIf };
                self.last_call = None;
                if let (_, Some(f)) = self.branch(op, Target::Later, t) {
                    self.ctl.push((Ctl::If(f), t.text.into(), at));
                }
            }
            "else" => match self.ctl.pop() {
                Some((Ctl::If(f), ..)) => {
                    self.last_call = None;
                    let (_, skip) = self.branch(Opcode::Jump, Target::Later, t);
                    self.boundary();
                    self.fixups[f].dest = Some(self.lc as u32);
                    if let Some(s) = skip {
                        self.ctl.push((Ctl::Else(s), t.text.into(), at));
                    }
                }
                other => self.unmatched(other, t, "if"),
            },
            _ => match self.ctl.pop() {
                Some((Ctl::If(f) | Ctl::Else(f), ..)) => {
                    self.boundary();
                    self.fixups[f].dest = Some(self.lc as u32);
                }
                other => self.unmatched(other, t, "if"),
            },
        }
    }

    fn unmatched(&mut self, popped: Option<(Ctl, String, (u32, u32))>, t: &Token<'_>, expected: &'static str) {
        if let Some(entry) = popped {
            self.ctl.push(entry);
        }
        self.error((t.line, t.col), AsmErrorKind::Unmatched { word: t.text.to_string(), expected });
    }

    fn directive(&mut self, t: &Token<'_>, arg: &Token<'_>) {
        let arg_at = (arg.line, arg.col);
        match t.text {
            ":" => {
                self.boundary();
                if self.labels.insert(arg.text.to_string(), self.lc as u16).is_some() {
                    self.error((arg.line, arg.col), AsmErrorKind::DuplicateLabel(arg.text.to_string()));
                }
            }
            "org" => {
                self.boundary();
                if !is_number(arg.text) {
                    self.error(arg_at, AsmErrorKind::UnknownWord(arg.text.to_string()));
                    return;
                }
                let value = Value::Number(arg.text.to_string());
                if let Some(n) = self.in_range(parse_number(arg.text), &ORG, value, arg_at, AsmErrorKind::OrgOutOfRange) {
                    self.lc = n as usize;
                }
            }
            "zeros" => {
                self.boundary();
                let Some((v, value)) = self.number_or_constant(arg.text) else {
                    self.error(arg_at, AsmErrorKind::UnknownWord(arg.text.to_string()));
                    return;
                };
                let n = self.in_range(v, &ZEROS, value, arg_at, AsmErrorKind::ZerosOutOfRange).unwrap_or(0);
                for _ in 0..n {
                    self.put(self.lc, Word::ZERO, WordKind::Data, arg.line);
                    self.lc += 1;
                }
            }
            "needs" => {
                let given = self.symbols.constants.contains_key(arg.text) || self.symbols.ports.contains_key(arg.text);
                if !given {
                    self.not_given(arg);
                }
            }
            "'" => match self.labels.get(arg.text) {
                Some(&a) => self.literal(Lit::Value(Word::masked(a as u32)), (t.line, t.col)),
                None => self.literal(Lit::Label(arg.text.to_string(), arg_at), (t.line, t.col)),
            },
            _ => {
                let op = if t.text == "jump" { Opcode::Jump } else { Opcode::Call };
                match self.resolve(arg.text) {
                    Ok(target) => self.call(op, target, arg),
                    Err(kind) => self.error(arg_at, kind),
                }
            }
        }
    }

    /// `{ op op … [field] }`: one word exactly as written; its carry hazards
    /// are warned about, never fixed.
    fn raw_word(&mut self, t: &Token<'_>, body: &[Token<'_>]) {
        self.boundary();
        let mut ops = vec![];
        let mut op_at = vec![];
        let mut field = 0;
        for x in body {
            let at = (x.line, x.col);
            match Opcode::from_name(x.text) {
                Some(op) => {
                    ops.push(op);
                    op_at.push(at);
                }
                None if is_number(x.text) && ops.last().is_some_and(|o| o.takes_address()) => {
                    let value = Value::Number(x.text.to_string());
                    if let Some(v) = self.in_range(parse_number(x.text), &FIELD, value, at, AsmErrorKind::FieldOutOfRange) {
                        field = v as u32;
                    }
                }
                None => self.error(at, AsmErrorKind::UnknownWord(x.text.to_string())),
            }
        }
        match Bundle::new(&ops, field) {
            Ok(b) => {
                self.put(self.lc, b.emit(), WordKind::Code, t.line);
                for (slot, at) in op_at.iter().enumerate().take(4) {
                    self.slot_cols[self.lc][slot] = Some(at.1);
                }
                for slot in 1..ops.len() {
                    if let Some(kind) = carry_hazard(ops[slot - 1], ops[slot], slot) {
                        self.warn(op_at[slot], self.lc, slot, kind);
                    }
                }
            }
            Err(e) => self.error((t.line, t.col), AsmErrorKind::Encode(e)),
        }
        self.lc += 1;
    }

    fn name(&mut self, name: &str, t: &Token<'_>) {
        if let Some(op) = Opcode::from_name(name) {
            if op.takes_address() {
                self.error((t.line, t.col), AsmErrorKind::UnknownWord(name.to_string()));
            } else {
                self.guard_carry(op, t);
                self.op(op, (t.line, t.col));
            }
            return;
        }
        if let Some(a) = port_addr(name).or_else(|| self.symbols.ports.get(name).copied()) {
            self.literal(Lit::Value(Word::masked(a as u32)), (t.line, t.col));
            return;
        }
        if let Some(&v) = self.symbols.constants.get(name) {
            if let Some(w) = self.word(Some(v), Value::Named(name.to_string(), v), (t.line, t.col)) {
                self.literal(Lit::Value(w), (t.line, t.col));
            }
            return;
        }
        let target = match self.labels.get(name) {
            Some(&a) => Target::Known(a as u32),
            None => Target::Label(name.to_string()),
        };
        self.call(Opcode::Call, target, t);
    }

    fn finish(mut self, src: &str) -> Result<Program, AsmErrors> {
        self.close();
        for (_, word, at) in std::mem::take(&mut self.ctl) {
            self.error(at, AsmErrorKind::Unclosed(word));
        }
        for f in std::mem::take(&mut self.fixups) {
            let dest = match (&f.label, f.dest) {
                (_, Some(d)) => d,
                (Some(name), None) => match self.labels.get(name) {
                    Some(&a) => a as u32,
                    None => {
                        if !self.missing.contains(name) {
                            self.error(f.at, AsmErrorKind::UnknownWord(name.clone()));
                        }
                        continue;
                    }
                },
                (None, None) => continue,
            };
            let Some(field) = Bundle::field_for(f.slot, dest, f.p_next) else {
                self.error(f.at, AsmErrorKind::TargetOutOfRange(Value::Number(format!("0x{dest:X}"))));
                continue;
            };
            let old = Bundle::parse(self.words[f.addr].unwrap_or(Word::ZERO));
            if let Ok(b) = Bundle::new(old.ops(), field) {
                self.words[f.addr] = Some(b.emit());
            }
        }
        for (addr, name, at) in std::mem::take(&mut self.lit_fixups) {
            match self.labels.get(&name) {
                Some(&a) => self.words[addr] = Some(Word::masked(a as u32)),
                None => self.error(at, AsmErrorKind::UnknownWord(name)),
            }
        }
        if self.words.len() > RAM_WORDS {
            self.errors.push(AsmError {
                file: self.file.clone(),
                at: None,
                kind: AsmErrorKind::OverBudget { needs: self.words.len(), budget: RAM_WORDS },
            });
        }
        if !self.errors.is_empty() {
            self.errors.sort_by_key(|e| e.at.unwrap_or((u32::MAX, 0)));
            return Err(AsmErrors(self.errors));
        }
        self.cross_word_hazards();
        let entry = self.labels.get("main").copied().unwrap_or(0);
        self.warnings.sort_by_key(|w| w.at);
        Ok(Program {
            name: self.file,
            words: self.words,
            kinds: self.kinds,
            lines: self.lines,
            slot_lines: self.slot_lines,
            slot_cols: self.slot_cols,
            entry,
            labels: self.labels,
            source: src.to_string(),
            warnings: self.warnings,
        })
    }
}

#[cfg(test)]
mod tests;
