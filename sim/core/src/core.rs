//! [`Core`]: the registers, stacks and memory of one core, and the
//! one-opcode-at-a-time interpreter.
//!
//! Heads up! read `ISA.md` §1 (registers, reset), §2 (word format), §3
//! (opcodes, stack mechanics, `+*`, P9) and §4 (ports, port execution) first.
//!
//! Execution follows ISA.md §8: fetch the word at P (P increments unless it
//! points into I/O space), run slots 0–3, refetch after slot 3 or after an
//! opcode that ends the word; a taken `unext` restarts at slot 0 without a
//! fetch.
//!
//! Speed. A stereo frame runs about 260 million opcodes on 34 cores, a few
//! at a time between port accesses, so what costs is the opcode dispatch and
//! the fetch, not the arithmetic. [`Core::run`] dispatches from one `match`
//! per slot (four sites the branch predictor tells apart, which took 13 % off
//! a frame against one shared site) laid out in a row, so a word runs from
//! slot to slot by predicted branches (20 % more opcodes a second on an ALU
//! loop than a dispatch on the slot number before each), RAM words are
//! decoded once and kept until a store changes them, and the hot registers
//! sit together at the front of the struct. Within a run the slot is a
//! local, and each opcode returns what follows it (`Flow`, no payload: a
//! parked access's step goes through an out-parameter), so an opcode that
//! goes on to the next slot falls into the next site with nothing stored:
//! with the engine's lean rendezvous, 22 % fewer instructions on a
//! chain-winner frame (callgrind), where a `Flow` carrying the step cost 3 %
//! more than before. A `unext` loop over one opcode that needs no dispatch
//! to repeat (`. 2* 2/ +*`) runs its rounds at once ([`Core::run`] only,
//! where the limit is known).

use crate::time::{CostTable, Picos};
use s40_isa::addr::{incr_memory, IO_REG};
use s40_isa::{Bundle, Opcode, PortSet, Region, Word};

const MASK: u32 = Word::MASK;
const SIGN: u32 = Word::SIGN;
const P9: u32 = 0x200;
/// Every RAM word after reset: `call 0x0A9`.
const RESET_RAM: u32 = 0x134A9;
/// `slot` value meaning "fetch the next word first".
const FETCH: u8 = 4;

/// What a run asks at a data read or write on ports, before the core
/// parks on it: whether the word moves now, the partner being there
/// already ([`Core::run_meeting`]). The engine answers; the core knows only
/// this question.
pub trait Rendezvous {
    /// The core reaches, at `now`, a read (`write` `None`) or a write of the
    /// word in `write` on `ports`. `Some((word, done))`: the word moved, done
    /// at `done` (the word read; for a write, anything), and the opcode
    /// retires then; `None`: the core parks on it.
    fn meet(&mut self, ports: PortSet, write: Option<Word>, now: Picos) -> Option<(Word, Picos)>;
}

/// No rendezvous during a run: every access parks ([`Core::run`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Parks;

impl Rendezvous for Parks {
    #[inline(always)]
    fn meet(&mut self, _: PortSet, _: Option<Word>, _: Picos) -> Option<(Word, Picos)> {
        None
    }
}

/// What a pending port read is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReadKind {
    /// A data read (`@b`, `@`, `@+`, `@p`): the word goes onto the stack.
    Data,
    /// An instruction fetch from a port (port execution, DB001 §3.3.2).
    Fetch,
}

/// A request the core cannot finish alone. The core stays parked on it until
/// the driver calls [`Core::complete_read`] or [`Core::complete_write`]
/// (or, in [`Core::run_meeting`], a [`Rendezvous`] finishes it on the spot).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PortRequest {
    /// Read one word from any port of the set (several = multiport read).
    Read {
        /// Ports selected by the address.
        ports: PortSet,
        /// Data or an instruction word.
        kind: ReadKind,
    },
    /// Write `value` to the ports of the set (several = multiport write).
    Write {
        /// Ports selected by the address.
        ports: PortSet,
        /// The word (T).
        value: Word,
    },
    /// Read the io register; its status bits depend on the neighbours now.
    IoRead,
    /// Write the io register.
    IoWrite(Word),
}

/// What a core does at a `+` or `+*` that the carry timing hazard makes
/// unreliable (ISA.md "Timing hazard rule", DB001 §2.3.3, §2.4.2): the
/// previously executed opcode changed S, T or P9, so on an F18A the carry
/// has rippled only about 9 bits when the add ends. `+` in slot 3 is exempt
/// (the prefetch stretches its time); `+*` in slot 3 is not. The rule is
/// about the opcode executed just before, so it holds across a word boundary
/// (a slot-0 add after the previous word's last opcode) and after a port
/// fetch (the opcode before the fetched word); `.` and `unext` leave S, T
/// and P9 alone, and so do the jumps, calls, returns, `next`, `if` and `-if`
/// unless the P they set differs from the old one in bit 9.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HazardCheck {
    /// Add correctly and say nothing.
    Off,
    /// Add correctly and count it ([`Core::hazards`]).
    #[default]
    Warn,
    /// Stop with [`Trap::CarryHazard`] before the add.
    Trap,
}

/// A fault: the core did something DB001 says may hang a node. The core stays
/// where it was; a run that meets a trap cannot continue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trap {
    /// Read, write or fetch at an I/O address with no meaning.
    UndefinedIo {
        /// The 9-bit address.
        addr: u16,
    },
    /// A write into ROM.
    RomWrite {
        /// The 9-bit address.
        addr: u16,
    },
    /// A `+` or `+*` whose inputs may not have settled ([`HazardCheck::Trap`]).
    CarryHazard {
        /// The `+` or `+*`.
        op: Opcode,
        /// Its slot.
        slot: u8,
        /// The opcode executed before it.
        after: Opcode,
    },
}

impl std::fmt::Display for Trap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Trap::UndefinedIo { addr } => write!(f, "access to undefined I/O address 0x{addr:03X}"),
            Trap::RomWrite { addr } => write!(f, "write into ROM at 0x{addr:03X}"),
            Trap::CarryHazard { op, slot, after } => {
                write!(f, "`{op}` in slot {slot} right after `{after}`: the carry may not ripple (F18A timing hazard, ISA.md); put `.` before it")
            }
        }
    }
}

/// What one call of [`Core::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// The opcode ran to completion.
    Retired(Opcode),
    /// The core is parked on a port or io access.
    Port(PortRequest),
    /// The core faulted.
    Trap(Trap),
}

/// What follows an opcode ([`Core::exec`]).
#[derive(Clone, Copy, Debug)]
enum Flow {
    /// The next slot.
    Next,
    /// The word ended: fetch the next.
    End,
    /// A taken `unext`: slot 0 of the same word.
    Restart,
    /// A data access whose word moved at once ([`Rendezvous::meet`]): the
    /// next slot, the run's clock at the transfer's end.
    Met,
    /// It parked or trapped, not retired: the step to report is in the
    /// caller's out-parameter (a payload here would make every opcode
    /// return a large value).
    Stop,
}

/// What follows an opcode that goes on to the next slot unless it parked or
/// trapped (`Err`, its step put into `stop`).
#[inline(always)]
fn next_or_stop(done: Result<(), Step>, stop: &mut Step) -> Flow {
    match done {
        Ok(()) => Flow::Next,
        Err(step) => {
            *stop = step;
            Flow::Stop
        }
    }
}

/// T, S, the data stack's index and P, the registers nearly every opcode
/// or word touches: held in a local while [`Core::run`] runs (as fields of
/// the core, behind a pointer, they were a load and a store at every
/// opcode, each opcode waiting on the last one's store), in the core
/// between runs. The rest stay in the core: with R, A and B (and P) held
/// here too, a frame measured 3 % more instructions than with T, S and the
/// index alone and ran no quicker; I with its opcodes, 3 % more and no
/// quicker.
#[derive(Clone, Copy, Debug)]
struct Top {
    t: u32,
    s: u32,
    dsp: usize,
    p: u32,
}

/// Whether P9 is set: extended arithmetic (`+` and `+*` carry).
#[inline(always)]
fn extended(d: &Top) -> bool {
    d.p & P9 != 0
}

/// Pending access: the request and the opcode that finishes with it (`None` for
/// an instruction fetch).
#[derive(Clone, Copy, Debug)]
struct Pending {
    req: PortRequest,
    op: Option<Opcode>,
}

/// One core. See the module docs for the execution model.
///
/// `repr(C)` keeps the declared order: what every opcode and every port
/// access touches (the pending access, registers, I and its opcodes) comes
/// first and shares a cache line or two; the stacks, RAM and its decoded
/// opcodes follow.
#[derive(Clone, Debug)]
#[repr(C)]
pub struct Core {
    pending: Option<Pending>,
    t: u32,
    s: u32,
    r: u32,
    a: u32,
    b: u32,
    p: u32,
    i: u32,
    iaddr: u32,
    /// Every ROM word (see [`rom_word`]): one copy, not 64.
    rom: u32,
    /// The opcodes of I.
    decoded: [Opcode; 4],
    slot: u8,
    carry: bool,
    dsp: usize,
    rsp: usize,
    ds: [u32; 8],
    rs: [u32; 8],
    ram: [u32; 64],
    /// Each RAM word's opcodes, decoded whenever the word is written: a
    /// frame fetches RAM words some 80 million times and stores far fewer,
    /// so a fetch neither decodes nor asks whether it must.
    ram_decoded: [[Opcode; 4]; 64],
    /// Each opcode's duration in picoseconds, by code ([`Core::set_costs`]).
    durations_ps: [u64; 32],
    /// The opcode retired last, and whether it changed P9 (the carry hazard's inputs).
    prev: Opcode,
    p9_flipped: bool,
    hazard_check: HazardCheck,
    /// Carry-hazard adds run, and where the first was: (word address, slot).
    hazards: u64,
    /// ((word address << 8) | slot) + 1 of the first; 0 for none.
    first_hazard: u64,
    /// The P values (0x00 to 0x7F) RAM words were fetched from, a bit each
    /// ([`Core::fetched`]).
    fetched: u128,
    /// RAM words native code was made from ([`Core::watch`]), a bit each,
    /// and whether a store has changed one since.
    watched: u64,
    stale: bool,
}

/// Where native code (the `s40-jit` crate) finds a core's state: byte
/// offsets into [`Core`] of the fields it reads and writes, and their
/// types. T, S, R, A, B, P, I and the word's address are `u32`; the stack
/// indices `usize` (the entry below S or R, 0..8); the stacks `[u32; 8]`;
/// the opcode retired last, whether it flipped P9, the slot and each of a
/// decoded word's four opcodes are a byte (an opcode by its code, 0..32;
/// a flag 0 or 1; a slot 0..4, 4 meaning a fetch is due); the hazard count
/// and the first hazard ((word address << 8 | slot) + 1, 0 for none) `u64`;
/// RAM `[u32; 64]` and its decoded opcodes `[[u8; 4]; 64]`. Native code
/// keeps every value in range, as the interpreter does.
#[derive(Clone, Copy, Debug)]
#[allow(missing_docs)]
pub struct Layout {
    pub t: usize,
    pub s: usize,
    pub r: usize,
    pub a: usize,
    pub b: usize,
    pub p: usize,
    pub i: usize,
    pub iaddr: usize,
    pub decoded: usize,
    pub slot: usize,
    pub dsp: usize,
    pub rsp: usize,
    pub ds: usize,
    pub rs: usize,
    pub ram: usize,
    pub ram_decoded: usize,
    pub prev: usize,
    pub p9_flipped: usize,
    pub hazards: usize,
    pub first_hazard: usize,
}

impl Default for Core {
    fn default() -> Self {
        Core::new()
    }
}

/// The ROM image s40 uses: every word is a slot-0 jump to `rdlu`, so code that
/// calls into ROM idles waiting for a neighbour to send instructions.
///
/// [U] The 40C18's ROM contents are not public (ISA.md §6). What a GA144
/// node does after reset or after `warm` is exactly this wait (PB001), and no
/// s40 program calls ROM routines.
pub fn rom_word() -> Word {
    Bundle::new(&[Opcode::Jump], s40_isa::addr::RDLU as u32)
        .map(|b| b.emit())
        .unwrap_or(Word::ZERO)
}

impl Core {
    /// A core in the simulator reset state of ISA.md §1: R, S, T and both
    /// stacks 0x15555, A = 0, B = io, RAM all `call 0x0A9` (0x134A9), P = the
    /// multiport-execute address (the core waits for code from any neighbour);
    /// its opcodes take DB001's times until [`Core::set_costs`].
    pub fn new() -> Core {
        let rom = rom_word().get();
        Core {
            t: 0x15555,
            s: 0x15555,
            ds: [0x15555; 8],
            dsp: 0,
            r: 0x15555,
            rs: [0x15555; 8],
            rsp: 0,
            a: 0,
            b: IO_REG as u32,
            p: s40_isa::addr::RDLU as u32,
            i: 0,
            slot: FETCH,
            carry: false,
            ram: [RESET_RAM; 64],
            rom,
            iaddr: 0,
            decoded: [Opcode::Nop; 4],
            ram_decoded: [Bundle::slot_opcodes(RESET_RAM); 64],
            durations_ps: CostTable::db001().time.map(|t| t.0),
            pending: None,
            prev: Opcode::Nop,
            p9_flipped: false,
            hazard_check: HazardCheck::default(),
            hazards: 0,
            first_hazard: 0,
            fetched: 0,
            watched: 0,
            stale: false,
        }
    }

    /// Each opcode's duration from now on, as [`Core::run`] charges it (the
    /// DB001 timings of [`CostTable::db001`] until set).
    pub fn set_costs(&mut self, costs: &CostTable) {
        self.durations_ps = costs.time.map(|t| t.0);
    }

    /// What the core does at a carry-hazard add ([`HazardCheck`]).
    pub fn set_hazard_check(&mut self, check: HazardCheck) {
        self.hazard_check = check;
    }

    /// Carry-hazard adds run so far (counted under [`HazardCheck::Warn`]).
    pub fn hazards(&self) -> u64 {
        self.hazards
    }

    /// The first carry-hazard add: (word address, slot).
    pub fn first_hazard(&self) -> Option<(u16, u8)> {
        self.first_hazard.checked_sub(1).map(|f| ((f >> 8) as u16, (f & 0xFF) as u8))
    }

    /// Where native code finds the fields it works on ([`Layout`]).
    pub const LAYOUT: Layout = Layout {
        t: std::mem::offset_of!(Core, t),
        s: std::mem::offset_of!(Core, s),
        r: std::mem::offset_of!(Core, r),
        a: std::mem::offset_of!(Core, a),
        b: std::mem::offset_of!(Core, b),
        p: std::mem::offset_of!(Core, p),
        i: std::mem::offset_of!(Core, i),
        iaddr: std::mem::offset_of!(Core, iaddr),
        decoded: std::mem::offset_of!(Core, decoded),
        slot: std::mem::offset_of!(Core, slot),
        dsp: std::mem::offset_of!(Core, dsp),
        rsp: std::mem::offset_of!(Core, rsp),
        ds: std::mem::offset_of!(Core, ds),
        rs: std::mem::offset_of!(Core, rs),
        ram: std::mem::offset_of!(Core, ram),
        ram_decoded: std::mem::offset_of!(Core, ram_decoded),
        prev: std::mem::offset_of!(Core, prev),
        p9_flipped: std::mem::offset_of!(Core, p9_flipped),
        hazards: std::mem::offset_of!(Core, hazards),
        first_hazard: std::mem::offset_of!(Core, first_hazard),
    };

    /// The 64 RAM words, raw.
    #[inline(always)]
    pub fn ram_words(&self) -> &[u32; 64] {
        &self.ram
    }

    /// Each opcode's duration in picoseconds, by code ([`Core::set_costs`]).
    pub fn durations(&self) -> &[u64; 32] {
        &self.durations_ps
    }

    /// What the core does at a carry-hazard add ([`Core::set_hazard_check`]).
    pub fn hazard_check(&self) -> HazardCheck {
        self.hazard_check
    }

    /// The P values 0x00 to 0x7F (RAM and its mirror, P9 clear) words were
    /// fetched from, bit `p` for P `p`, by [`Core::run_noting`] and
    /// [`Core::run_word`] ([`Core::run`] and [`Core::step`] leave it).
    #[inline(always)]
    pub fn fetched(&self) -> u128 {
        self.fetched
    }

    /// Watch RAM words `words` (bit `i` for word `i`) for stores, from now:
    /// [`Core::stale`] says whether one has been written since.
    pub fn watch(&mut self, words: u64) {
        self.watched = words;
        self.stale = false;
    }

    /// Whether a store has written a word [`Core::watch`] watches.
    #[inline(always)]
    pub fn stale(&self) -> bool {
        self.stale
    }

    /// Whether `op` in `slot`, run after `prev`, would add with unsettled inputs now.
    #[inline(always)]
    fn carry_hazard(&self, op: Opcode, slot: u8, prev: Opcode) -> bool {
        use Opcode::*;
        let exempt = op == Add && slot == 3;
        let unsettled = match prev {
            Nop | Unext => false,
            Ret | Ex | Jump | Call | Next | If | MinusIf => self.p9_flipped,
            _ => true,
        };
        !exempt && unsettled
    }

    /// Before a `+` or `+*` in `slot`: count or trap a carry hazard. The
    /// opcode run before it is the word's previous slot, or at slot 0 the
    /// opcode retired last (`prev`), looked up here, by an add alone.
    #[inline(always)]
    fn check_carry(&mut self, op: Opcode, slot: u8) -> Result<(), Step> {
        if self.hazard_check == HazardCheck::Off {
            return Ok(());
        }
        let prev = if slot == 0 { self.prev } else { self.decoded[(slot as usize + 3) & 3] };
        if !self.carry_hazard(op, slot, prev) {
            return Ok(());
        }
        if self.hazard_check == HazardCheck::Trap {
            return Err(Step::Trap(Trap::CarryHazard { op, slot, after: prev }));
        }
        self.hazards += 1;
        if self.first_hazard == 0 {
            self.first_hazard = ((u64::from(self.iaddr) << 8) | u64::from(slot)) + 1;
        }
        Ok(())
    }

    /// P becomes `p`: a control opcode notes whether P9 changed.
    #[inline(always)]
    fn set_p(&mut self, d: &mut Top, p: u32) {
        self.p9_flipped = (d.p ^ p) & P9 != 0;
        d.p = p;
    }

    /// A reset core with `image` in RAM from address 0 and P = `entry`.
    pub fn with_program(image: &[Word], entry: u16) -> Core {
        let mut c = Core::new();
        for (i, w) in image.iter().take(64).enumerate() {
            c.write_ram(i, w.get());
        }
        c.p = entry as u32 & 0x3FF;
        c
    }

    /// T.
    pub fn t(&self) -> Word {
        Word::masked(self.t)
    }
    /// S.
    pub fn s(&self) -> Word {
        Word::masked(self.s)
    }
    /// R.
    pub fn r(&self) -> Word {
        Word::masked(self.r)
    }
    /// A.
    pub fn a(&self) -> Word {
        Word::masked(self.a)
    }
    /// B (9 bits).
    pub fn b(&self) -> u16 {
        self.b as u16
    }
    /// P (10 bits, P9 = extended arithmetic).
    pub fn p(&self) -> u16 {
        self.p as u16
    }
    /// The carry latch of extended arithmetic.
    pub fn carry(&self) -> bool {
        self.carry
    }
    /// RAM word `i` (0..64).
    pub fn ram(&self, i: usize) -> Word {
        Word::masked(self.ram[i & 0x3F])
    }
    /// The data stack below S, top first (8 entries).
    pub fn data_stack(&self) -> [Word; 8] {
        std::array::from_fn(|k| Word::masked(self.ds[(self.dsp + 8 - k) & 7]))
    }
    /// The return stack below R, top first (8 entries).
    pub fn return_stack(&self) -> [Word; 8] {
        std::array::from_fn(|k| Word::masked(self.rs[(self.rsp + 8 - k) & 7]))
    }
    /// I: the instruction word being run.
    pub fn i(&self) -> Word {
        Word::masked(self.i)
    }
    /// Address the current instruction word was fetched from (for mapping a
    /// stopped core back to its source line).
    pub fn word_addr(&self) -> u16 {
        self.iaddr as u16
    }
    /// The slot about to run, or parked on (4 while a fetch is due).
    pub fn slot(&self) -> u8 {
        self.slot
    }
    /// The request the core is parked on, if any.
    #[inline]
    pub fn pending(&self) -> Option<PortRequest> {
        self.pending.map(|p| p.req)
    }

    /// T, S, the data stack's index and P, taken out for a run ([`Top`]).
    #[inline(always)]
    fn top(&self) -> Top {
        Top { t: self.t, s: self.s, dsp: self.dsp, p: self.p }
    }

    /// T, S, the data stack's index and P put back after a run.
    #[inline(always)]
    fn set_top(&mut self, d: Top) {
        (self.t, self.s, self.dsp, self.p) = (d.t, d.s, d.dsp, d.p);
    }

    #[inline(always)]
    fn push(&mut self, d: &mut Top, v: u32) {
        d.dsp = (d.dsp + 1) & 7;
        self.ds[d.dsp] = d.s;
        d.s = d.t;
        d.t = v;
    }

    #[inline(always)]
    fn pop(&mut self, d: &mut Top) -> u32 {
        let v = d.t;
        d.t = d.s;
        d.s = self.ds[d.dsp];
        d.dsp = (d.dsp + 7) & 7;
        v
    }

    fn rpush(&mut self, v: u32) {
        self.rsp = (self.rsp + 1) & 7;
        self.rs[self.rsp] = self.r;
        self.r = v;
    }

    fn rpop(&mut self) -> u32 {
        let v = self.r;
        self.r = self.rs[self.rsp];
        self.rsp = (self.rsp + 7) & 7;
        v
    }

    /// Store `w` into RAM word `i` and decode it for fetching.
    #[inline(always)]
    fn write_ram(&mut self, i: usize, w: u32) {
        self.ram[i] = w;
        self.ram_decoded[i] = Bundle::slot_opcodes(w);
        self.stale |= (self.watched >> i) & 1 != 0;
    }

    /// Move past the opcode in the current slot.
    fn next_slot(&mut self) {
        self.slot += 1;
    }

    fn park(&mut self, req: PortRequest, op: Option<Opcode>) -> Step {
        self.pending = Some(Pending { req, op });
        Step::Port(req)
    }

    /// Start a read at `addr`: memory answers at once, a port parks the core.
    #[inline(always)]
    fn read_at(&mut self, addr: u32, op: Opcode) -> Result<u32, Step> {
        match Region::of(addr) {
            Region::Ram(i) => Ok(self.ram[i]),
            Region::Rom(_) => Ok(self.rom),
            Region::Ports(ports) => Err(self.park(PortRequest::Read { ports, kind: ReadKind::Data }, Some(op))),
            Region::Io => Err(self.park(PortRequest::IoRead, Some(op))),
            Region::Undefined(addr) => Err(Step::Trap(Trap::UndefinedIo { addr })),
        }
    }

    /// Start a write of T (`t`) at `addr`.
    #[inline(always)]
    fn write_at(&mut self, t: u32, addr: u32, op: Opcode) -> Result<(), Step> {
        match Region::of(addr) {
            Region::Ram(i) => {
                self.write_ram(i, t);
                Ok(())
            }
            Region::Rom(_) => Err(Step::Trap(Trap::RomWrite { addr: (addr & 0x1FF) as u16 })),
            Region::Ports(ports) => {
                let value = Word::masked(t);
                Err(self.park(PortRequest::Write { ports, value }, Some(op)))
            }
            Region::Io => Err(self.park(PortRequest::IoWrite(Word::masked(t)), Some(op))),
            Region::Undefined(addr) => Err(Step::Trap(Trap::UndefinedIo { addr })),
        }
    }

    /// The effects a read opcode has once its word `v` is known. Not from a
    /// port or io, the address was in RAM or ROM ([`Core::read_at`]): bit 8
    /// clear, so the increment is [`incr_memory`], which changes bits 0-6
    /// only, so P and A keep their widths (the I/O test and the mask of
    /// `incr` were 0.3 % of a frame's instructions).
    #[inline(always)]
    fn finish_read(&mut self, d: &mut Top, op: Opcode, v: u32, from_port: bool) {
        match op {
            Opcode::FetchP if !from_port => d.p = incr_memory(d.p),
            Opcode::FetchPlus if !from_port => self.a = incr_memory(self.a),
            _ => {}
        }
        self.push(d, v);
    }

    /// The effects a write opcode has once its word is taken (not to a
    /// port, in RAM: the increment as in [`Core::finish_read`]).
    #[inline(always)]
    fn finish_write(&mut self, d: &mut Top, op: Opcode, to_port: bool) {
        match op {
            Opcode::StoreP if !to_port => d.p = incr_memory(d.p),
            Opcode::StorePlus if !to_port => self.a = incr_memory(self.a),
            _ => {}
        }
        self.pop(d);
    }

    /// Finish the pending read with `w`. Returns the opcode that retires with
    /// it, or `None` when the read was an instruction fetch.
    ///
    /// Calling it with no read pending does nothing and returns `None`.
    #[inline]
    pub fn complete_read(&mut self, w: Word) -> Option<Opcode> {
        let pending = self.pending.take()?;
        match (pending.req, pending.op) {
            (PortRequest::Read { kind: ReadKind::Fetch, .. }, _) => {
                self.set_i(w.get());
                self.iaddr = self.p;
                self.slot = 0;
                None
            }
            (PortRequest::Read { .. } | PortRequest::IoRead, Some(op)) => {
                let mut d = self.top();
                self.finish_read(&mut d, op, w.get(), true);
                self.set_top(d);
                self.next_slot();
                self.prev = op;
                Some(op)
            }
            _ => {
                self.pending = Some(pending);
                None
            }
        }
    }

    /// Finish the pending write. Returns the opcode that retires with it
    /// (`None` when no write was pending).
    #[inline]
    pub fn complete_write(&mut self) -> Option<Opcode> {
        let pending = self.pending.take()?;
        match (pending.req, pending.op) {
            (PortRequest::Write { .. } | PortRequest::IoWrite(_), Some(op)) => {
                let mut d = self.top();
                self.finish_write(&mut d, op, true);
                self.set_top(d);
                self.next_slot();
                self.prev = op;
                Some(op)
            }
            _ => {
                self.pending = Some(pending);
                None
            }
        }
    }

    /// Fetch the word at P (the caller moves to slot 0). `Err` carries the
    /// step to report when the fetch parks or traps.
    #[inline(always)]
    fn fetch<const TRACK: bool>(&mut self, d: &mut Top) -> Result<(), Step> {
        let p = d.p;
        match Region::of(p) {
            Region::Ram(i) => {
                self.i = self.ram[i];
                self.decoded = self.ram_decoded[i];
                if TRACK && p < 0x80 {
                    self.fetched |= 1 << p;
                }
            }
            Region::Rom(_) => self.set_i(self.rom),
            Region::Ports(ports) => {
                return Err(self.park(PortRequest::Read { ports, kind: ReadKind::Fetch }, None));
            }
            Region::Io | Region::Undefined(_) => {
                return Err(Step::Trap(Trap::UndefinedIo { addr: (p & 0x1FF) as u16 }));
            }
        }
        self.iaddr = p;
        // In memory, P stays 10 bits: no I/O test and no mask.
        d.p = incr_memory(p);
        Ok(())
    }

    /// Load I and decode its four slots (ISA.md §8 step 2).
    #[inline(always)]
    fn set_i(&mut self, w: u32) {
        self.i = w;
        self.decoded = Bundle::slot_opcodes(w);
    }

    /// Jump target for the address opcode in `slot` of the current word.
    fn dest(&self, d: &Top, slot: u8) -> u32 {
        let field = self.i & [0x3FF, 0xFF, 0x7][slot as usize];
        Bundle::destination(slot as usize, field, d.p)
    }

    /// Run one opcode (fetching first when the current word is finished).
    pub fn step(&mut self) -> Step {
        if let Some(p) = self.pending {
            return Step::Port(p.req);
        }
        // A fetch that parks or traps leaves the core as it was.
        let mut d = self.top();
        if self.slot == FETCH {
            if let Err(step) = self.fetch::<false>(&mut d) {
                return step;
            }
            self.slot = 0;
        }
        let slot = self.slot & 3;
        let op = self.decoded[slot as usize];
        let mut stop = Step::Retired(op);
        // With `Parks` no word moves at an access: `Flow::Met` cannot come back.
        let flow = self.exec(&mut d, op, slot, &mut stop, &mut 0, &mut Parks);
        self.set_top(d);
        match flow {
            Flow::Next | Flow::Met => self.slot = slot + 1,
            Flow::End => self.slot = FETCH,
            Flow::Restart => self.slot = 0,
            Flow::Stop => return stop,
        }
        self.prev = op;
        Step::Retired(op)
    }

    /// Run opcodes until one needs a port or io access or traps, or until the
    /// local time `now` passes `limit`. Each retired opcode adds its cost
    /// ([`Core::set_costs`]: DB001's unless set) to `now` and one to
    /// `counts[code]`. Returns the step that stopped the run (`Retired`
    /// means the limit was reached).
    ///
    /// Always inlined: the engine calls it once per port access, a few
    /// opcodes at a time on a stereo frame, and the call's entry and exit
    /// were 5 % of a frame's instructions (callgrind).
    #[inline(always)]
    pub fn run(&mut self, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
        self.run_until::<false, false, Parks>(now, limit, counts, &mut Parks)
    }

    /// [`Core::run`], asking `rendezvous` at each data read or write on
    /// ports whether the word moves now: if it does, the opcode retires at
    /// the time given back (its count added, no cost: the transfer is its
    /// time) and the run goes on, as after [`Core::complete_read`] or
    /// [`Core::complete_write`] and a new run; else the core parks there.
    /// The engine's lean rendezvous uses it, so a word met on the spot costs
    /// no return from the run and no new one.
    #[inline(always)]
    pub fn run_meeting<R: Rendezvous>(&mut self, now: &mut Picos, limit: Picos, counts: &mut [u64; 32], rendezvous: &mut R) -> Step {
        self.run_until::<false, false, R>(now, limit, counts, rendezvous)
    }

    /// [`Core::run`], noting the RAM words it fetches ([`Core::fetched`]).
    #[inline(always)]
    pub fn run_noting(&mut self, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
        self.run_until::<false, true, Parks>(now, limit, counts, &mut Parks)
    }

    /// [`Core::run`], stopping also where the word being run ends (or, at a
    /// word boundary, the next word): `Retired` with `now` at or below
    /// `limit` then. Native code runs whole words and hands the core back
    /// here for a word it does not cover, or from the slot it stopped at.
    #[inline(always)]
    pub fn run_word(&mut self, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
        self.run_until::<true, true, Parks>(now, limit, counts, &mut Parks)
    }

    /// [`Core::run`] (`WORD` false) and [`Core::run_word`] (`WORD` true),
    /// noting fetched words or not (`TRACK`: a core's first runs and its
    /// runs with native code; the rest are spared the work), asking `meet`
    /// at accesses ([`Core::run_meeting`]).
    #[inline(always)]
    fn run_until<const WORD: bool, const TRACK: bool, R: Rendezvous>(&mut self, now: &mut Picos, limit: Picos, counts: &mut [u64; 32], meet: &mut R) -> Step {
        if let Some(p) = self.pending {
            return Step::Port(p.req);
        }
        let mut t = now.0;
        // The slot is a local, stored back only when the run stops: a word
        // runs from its slot through four exec sites in a row, one a slot,
        // each with its own jump table, and an opcode that goes on to the
        // next slot falls into the next site with no slot kept in memory.
        // The opcode run before a site's is the word's previous slot (slot
        // 0: `prev`, kept where a word ends or restarts), looked up by the
        // carry hazard check of an add alone (read at every opcode, it was
        // 0.7 % of a frame's instructions).
        let mut slot = self.slot;
        let mut d = self.top();
        let mut stop = Step::Retired(Opcode::Nop);
        let result = 'run: loop {
            if slot == FETCH {
                if let Err(step) = self.fetch::<TRACK>(&mut d) {
                    break step;
                }
                slot = 0;
            }
            macro_rules! site {
                ($k:literal) => {
                    if slot == $k {
                        let op = self.decoded[$k];
                        let flow = self.exec(&mut d, op, $k, &mut stop, &mut t, meet);
                        // Codes are 0..32: the mask spares a bounds check.
                        let c = op.code() as usize & 31;
                        match flow {
                            Flow::Stop => {
                                slot = $k;
                                if $k > 0 {
                                    self.prev = self.decoded[($k + 3) & 3];
                                }
                                break 'run stop;
                            }
                            // Retired at the transfer's end (`t`), at no cost
                            // of its own; on with the next slot whatever the
                            // time, as a new run would.
                            Flow::Met => {
                                counts[c] += 1;
                                slot = $k + 1;
                            }
                            Flow::Next | Flow::End | Flow::Restart => {
                                t += self.durations_ps[c];
                                counts[c] += 1;
                                slot = match flow {
                                    Flow::Next => $k + 1,
                                    Flow::Restart => 0,
                                    _ => FETCH,
                                };
                                if t > limit.0 {
                                    self.prev = op;
                                    break 'run Step::Retired(op);
                                }
                                if slot != $k + 1 {
                                    // The word ended, or a taken `unext` restarts it.
                                    self.prev = op;
                                    if $k == 1 && slot == 0 {
                                        t = self.unext_rounds(&mut d, t, limit.0, counts);
                                    }
                                    if WORD && slot == FETCH {
                                        break 'run Step::Retired(op);
                                    }
                                    continue 'run;
                                }
                            }
                        }
                    }
                };
            }
            site!(0);
            site!(1);
            site!(2);
            site!(3);
            // Every site goes on with `slot` at the next one: here FETCH.
            self.prev = self.decoded[3];
            if WORD {
                break Step::Retired(self.prev);
            }
        };
        self.slot = slot;
        self.set_top(d);
        *now = Picos(t);
        result
    }

    /// A taken `unext` that loops over one opcode in slot 0 touching neither
    /// memory, ports nor the return stack (`for . unext`, `for 2* unext`,
    /// `for 2/ unext`, `for +* unext`): run the rounds left at once, as many
    /// as end at or before `limit`, with the registers, counts and time that
    /// opcode-by-opcode execution gives. The rest (none, or the rounds that
    /// would cross the limit) go the usual way. Returns the time after
    /// them: `t` goes in and out by value, so the interpreter's clock stays
    /// in a register (its address taken by a call out of line, it lived on
    /// the stack, a load and a store at every opcode).
    #[inline(always)]
    fn unext_rounds(&mut self, d: &mut Top, t: u64, limit: u64, counts: &mut [u64; 32]) -> u64 {
        let x = self.decoded[0];
        if self.decoded[1] != Opcode::Unext || !matches!(x, Opcode::Nop | Opcode::TwoStar | Opcode::TwoSlash | Opcode::MulStep) {
            return t;
        }
        let (cx, cu) = (x.code() as usize & 31, Opcode::Unext.code() as usize & 31);
        let round = self.durations_ps[cx] + self.durations_ps[cu];
        let k = u64::from(self.r).min((limit - t) / round.max(1));
        if k == 0 {
            return t;
        }
        match x {
            Opcode::TwoStar => d.t = if k >= 18 { 0 } else { (d.t << k) & MASK },
            Opcode::TwoSlash => d.t = ((((d.t << 14) as i32) >> 14) >> k.min(17)) as u32 & MASK,
            Opcode::MulStep => (0..k).for_each(|_| self.mul_step(d)),
            _ => {}
        }
        self.r -= k as u32;
        counts[cx] += k;
        counts[cu] += k;
        t + k * round
    }

    /// Run `op`, the opcode in `slot` of the current word:
    /// what follows it ([`Flow`]), or the step to report when it parks or
    /// traps. The slot itself is the caller's to move.
    ///
    /// One arm per opcode, the bodies in the helpers below (control flow,
    /// memory and ports, ALU, stacks), all inlined: each of
    /// [`Core::run`]'s sites is then one jump table, where a
    /// `match` over the classes with a `match` per class dispatches twice,
    /// and an arm whose opcode always goes on to the next slot says so as a
    /// constant the site's branch folds away.
    ///
    /// `t` is the run's clock: passed to `meet` at a data access on ports
    /// ([`Core::load`], [`Core::store`]) and set to the transfer's end on
    /// `Flow::Met`; the run's locals go in by reference (this is always
    /// inlined into the run).
    #[inline(always)]
    fn exec<R: Rendezvous>(&mut self, d: &mut Top, op: Opcode, slot: u8, stop: &mut Step, t: &mut u64, meet: &mut R) -> Flow {
        use Opcode::*;
        match op {
            Ret => self.ret(d),
            Ex => self.ex(d),
            Jump => self.jump(d, slot),
            Call => self.call(d, slot),
            Unext => return self.unext(),
            Next => self.next(d, slot),
            If => self.jump_if(d, d.t == 0, slot),
            MinusIf => self.jump_if(d, d.t & SIGN == 0, slot),
            FetchP => return self.load(d, d.p, op, stop, t, meet),
            FetchPlus | Fetch => return self.load(d, self.a, op, stop, t, meet),
            FetchB => return self.load(d, self.b, op, stop, t, meet),
            StoreP => return self.store(d, d.p, op, stop, t, meet),
            StorePlus | Store => return self.store(d, self.a, op, stop, t, meet),
            StoreB => return self.store(d, self.b, op, stop, t, meet),
            MulStep => {
                let done = self.check_carry(op, slot).map(|()| self.mul_step(d));
                return next_or_stop(done, stop);
            }
            TwoStar => d.t = (d.t << 1) & MASK,
            TwoSlash => d.t = (d.t >> 1) | (d.t & SIGN),
            Inv => d.t = !d.t & MASK,
            Add => {
                let done = self.check_carry(op, slot).map(|()| self.add(d));
                return next_or_stop(done, stop);
            }
            And => self.binary(d, d.s & d.t),
            Xor => self.binary(d, d.s ^ d.t),
            Drop => {
                self.pop(d);
            }
            Dup => self.push(d, d.t),
            FromR => {
                let v = self.rpop();
                self.push(d, v);
            }
            Over => self.push(d, d.s),
            A => self.push(d, self.a),
            Nop => {}
            ToR => {
                let v = self.pop(d);
                self.rpush(v);
            }
            BStore => self.b = self.pop(d) & 0x1FF,
            AStore => self.a = self.pop(d),
        }
        match op {
            Ret | Ex | Jump | Call | Next | If | MinusIf => Flow::End,
            _ => Flow::Next,
        }
    }

    /// `;`: P from R, which pops; the word ends.
    #[inline(always)]
    fn ret(&mut self, d: &mut Top) {
        let p = self.rpop() & 0x3FF;
        self.set_p(d, p);
    }

    /// `ex`: swap P and R; the word ends.
    #[inline(always)]
    fn ex(&mut self, d: &mut Top) {
        let p = d.p;
        self.set_p(d, self.r & 0x3FF);
        self.r = p;
    }

    /// `jump` from `slot`: P from the address field; the word ends.
    #[inline(always)]
    fn jump(&mut self, d: &mut Top, slot: u8) {
        let to = self.dest(d, slot);
        self.set_p(d, to);
    }

    /// `call` from `slot`: P onto the return stack, then as `jump`.
    #[inline(always)]
    fn call(&mut self, d: &mut Top, slot: u8) {
        let to = self.dest(d, slot);
        self.rpush(d.p);
        self.set_p(d, to);
    }

    /// `unext`: at R = 0 pop R and go on; else count R down and restart the
    /// word at slot 0.
    #[inline(always)]
    fn unext(&mut self) -> Flow {
        if self.r == 0 {
            self.rpop();
            Flow::Next
        } else {
            self.r = (self.r - 1) & MASK;
            Flow::Restart
        }
    }

    /// `next` from `slot`: at R = 0 pop R; else count R down and jump. The
    /// word ends either way.
    #[inline(always)]
    fn next(&mut self, d: &mut Top, slot: u8) {
        if self.r == 0 {
            self.rpop();
            self.p9_flipped = false;
        } else {
            self.r = (self.r - 1) & MASK;
            let to = self.dest(d, slot);
            self.set_p(d, to);
        }
    }

    /// `if` or `-if` from `slot`: jump when `taken`; the word ends either way.
    #[inline(always)]
    fn jump_if(&mut self, d: &mut Top, taken: bool, slot: u8) {
        if taken {
            let to = self.dest(d, slot);
            self.set_p(d, to);
        } else {
            self.p9_flipped = false;
        }
    }

    /// A read opcode `op` (`@p`, `@+`, `@`, `@b`) from `addr`, at time `t`:
    /// on ports, `meet` asked first whether the word moves now (`Met`, `t`
    /// set to the transfer's end).
    #[inline(always)]
    fn load<R: Rendezvous>(&mut self, d: &mut Top, addr: u32, op: Opcode, stop: &mut Step, t: &mut u64, meet: &mut R) -> Flow {
        if let Region::Ports(ports) = Region::of(addr) {
            if let Some((word, done)) = meet.meet(ports, None, Picos(*t)) {
                self.finish_read(d, op, word.get(), true);
                *t = done.0;
                return Flow::Met;
            }
        }
        let done = self.read_at(addr, op).map(|v| self.finish_read(d, op, v, false));
        next_or_stop(done, stop)
    }

    /// A write opcode `op` (`!p`, `!+`, `!`, `!b`) to `addr`, at time `t`,
    /// `meet` asked first on ports as by [`Core::load`].
    #[inline(always)]
    fn store<R: Rendezvous>(&mut self, d: &mut Top, addr: u32, op: Opcode, stop: &mut Step, t: &mut u64, meet: &mut R) -> Flow {
        if let Region::Ports(ports) = Region::of(addr) {
            if let Some((_, done)) = meet.meet(ports, Some(Word::masked(d.t)), Picos(*t)) {
                self.finish_write(d, op, true);
                *t = done.0;
                return Flow::Met;
            }
        }
        let done = self.write_at(d.t, addr, op).map(|()| self.finish_write(d, op, false));
        next_or_stop(done, stop)
    }

    /// An ALU opcode on S and T (`+`, `and`, `xor`): the stack pops and T
    /// becomes `t`.
    #[inline(always)]
    fn binary(&mut self, d: &mut Top, t: u32) {
        self.pop(d);
        d.t = t;
    }

    /// `+`, with the carry in and out of extended arithmetic (P9 set).
    #[inline(always)]
    fn add(&mut self, d: &mut Top) {
        let sum = d.s + d.t + u32::from(extended(d) && self.carry);
        if extended(d) {
            self.carry = sum >> 18 != 0;
        }
        self.binary(d, sum & MASK);
    }

    /// `+*` exactly as DB001 §2.3.3 (ISA.md §3): T:A is one 36-bit register.
    #[inline(always)]
    fn mul_step(&mut self, d: &mut Top) {
        if self.a & 1 == 0 {
            self.a = (self.a >> 1) | ((d.t & 1) << 17);
            d.t = (d.t >> 1) | (d.t & SIGN);
        } else {
            let sext = |v: u32| v | ((v & SIGN) << 1);
            let cin = u32::from(extended(d) && self.carry);
            let sum19 = (sext(d.s) + sext(d.t) + cin) & 0x7FFFF;
            if extended(d) {
                self.carry = (d.s + d.t + cin) >> 18 != 0;
            }
            self.a = ((sum19 & 1) << 17) | (self.a >> 1);
            d.t = sum19 >> 1;
        }
    }
}

#[cfg(test)]
mod tests;
