//! Native code for a core's RAM words, run in place of the interpreter
//! where it covers them.
//!
//! Heads up! read `ISA.md` §2–§3 and [`s40_core::Core::run`] first: this
//! crate states the opcodes' semantics a second time, as cranelift IR, and
//! the interpreter is what it must equal, count for count.
//!
//! What it does. [`Native::compile`] makes one native function from a
//! core's RAM: a block per word address the core has fetched (P 0x00 to
//! 0x7F, so P9 clear and no extended arithmetic), entered by a switch on P
//! (or on word and slot, for a core coming back mid-word);
//! the registers live in SSA values for as long as the code runs, a jump or
//! call to a compiled word is a direct branch, the time is checked once a
//! word (the whole word must end by the limit, else the interpreter takes
//! it, which stops inside it exactly), and each opcode's count and cost are
//! added as constants. [`run`] alternates it with the interpreter: native
//! code from a word boundary for as long as it can, the interpreter
//! ([`s40_core::Core::run_word`]) for what it leaves: a port or io access,
//! a store, a read outside RAM, a word not compiled, a carry hazard under
//! [`HazardCheck::Trap`], a word that would cross the limit. It leaves
//! before the opcode in question, mid-word; the interpreter runs that
//! opcode (an access parks the core there), and the code takes the core
//! back at the next slot (the word, slot and P checked), or at the next
//! word boundary.
//!
//! Why a JIT and not a better interpreter: the interpreter pays an indirect
//! jump, the slot bookkeeping, the time and the counts at every opcode,
//! some 40 to 45 instructions an opcode; this code about 7.5 on an ALU loop.
//! Where it does not pay: a core that runs a few opcodes between accesses,
//! where entering and leaving cost what the opcodes save (the engine's
//! module `native` says which cores get it).
//!
//! What makes it safe to run. The code reads RAM at run time for data
//! (`@p`, `@`, `@+`, `@b`), so only the words it was made from as code
//! matter: [`s40_core::Core::watch`] watches them, and a store into one
//! makes the core [`s40_core::Core::stale`], after which [`run`] never
//! enters this code for it (the engine makes new code, or leaves the core
//! to the interpreter). The code depends on nothing else but the cost table
//! and the hazard mode it was made for ([`Key`]), so cores that run one
//! program share it. The `unsafe` here: the finished code's address made a
//! function pointer, the module's memory freed when the last [`Native`]
//! goes, and `Send`/`Sync` for code nothing writes. The function reads and
//! writes only the memory it is handed (the core's fields at
//! [`Core::LAYOUT`]'s offsets, every index masked into range; the counts;
//! the time).

use cranelift_codegen::ir::condcodes::IntCC;
use cranelift_codegen::ir::{types, AbiParam, Block, InstBuilder, MemFlagsData, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Switch, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};
use s40_core::{Core, HazardCheck, Picos, Step};
use s40_isa::{Bundle, Opcode};

const MASK: i64 = 0x3FFFF;
const SIGN: i64 = 0x20000;

/// Why native code could not be made.
#[derive(Debug, thiserror::Error)]
pub enum JitError {
    /// The host has no cranelift back end, or cranelift refused the code.
    #[error("native code: {0}")]
    Cranelift(String),
}

/// What native code is made from: the P values it covers and the contents
/// of their RAM words, the opcode durations, the hazard mode.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Key {
    /// The P values covered, bit `p` for P `p` (0x00 to 0x7F).
    pub entries: u128,
    /// Their RAM words, bit `i` for word `i`.
    pub words: u64,
    /// Those words, in address order (only the covered ones).
    pub code: Vec<u32>,
    /// Each opcode's duration in picoseconds, by code.
    pub durations: [u64; 32],
    /// The carry-hazard mode.
    pub hazard: HazardCheck,
}

impl Key {
    /// The key of what `core` would be compiled to now: the RAM words it has fetched.
    pub fn of(core: &Core) -> Key {
        let entries = core.fetched();
        let words = entries as u64 | (entries >> 64) as u64;
        let ram = core.ram_words();
        Key { entries, words, code: (0..64).filter(|i| (words >> i) & 1 != 0).map(|i| ram[i]).collect(), durations: *core.durations(), hazard: core.hazard_check() }
    }

    fn word(&self, i: usize) -> u32 {
        let below = (self.words & ((1u64 << i) - 1)).count_ones() as usize;
        self.code[below]
    }
}

/// The native function: the core (its fields where [`Core::LAYOUT`] says),
/// the counts, the time (in and out), the limit, the slot to start from (4:
/// at a word boundary, P says where; else in the core's current word).
/// It leaves the core as the interpreter would, its slot the one to go on
/// from (4: a fetch is due).
type Entry = extern "C" fn(*mut u8, *mut u64, *mut u64, u64, u32);

/// The code reads the stack indices (`usize`) as 64-bit values and makes
/// 64-bit addresses.
const _: () = assert!(std::mem::size_of::<usize>() == 8);

/// Native code for one [`Key`].
pub struct Native {
    /// Owns the code `entry` points into (taken only to free it).
    module: Option<JITModule>,
    entry: Entry,
    /// P values with a block, bit `p` (P 0x00 to 0x7F).
    covers: u128,
    words: u64,
}

impl std::fmt::Debug for Native {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Native").field("words", &format_args!("{:#018x}", self.words)).finish_non_exhaustive()
    }
}

impl Drop for Native {
    fn drop(&mut self) {
        if let Some(module) = self.module.take() {
            // SAFETY: `entry` is the module's only function and goes with
            // this `Native`: nothing calls it again. (Dropped without this,
            // the module would keep its memory.)
            unsafe { module.free_memory() };
        }
    }
}

// SAFETY: the module is only read after `finalize_definitions` (the code
// and its constants never change) and dropped once, with the last `Native`;
// the function keeps no state between calls.
unsafe impl Send for Native {}
// SAFETY: as above: calls share nothing but read-only code.
unsafe impl Sync for Native {}

impl Native {
    /// Native code for the words of `key`.
    pub fn compile(key: &Key) -> Result<Native, JitError> {
        let err = |e: &dyn std::fmt::Display| JitError::Cranelift(e.to_string());
        let mut flags = settings::builder();
        flags.set("opt_level", "speed").map_err(|e| err(&e))?;
        // The IR is made the same way for every program, and the tests run
        // it against the interpreter: checking it at every compile costs
        // more than the compile.
        flags.set("enable_verifier", "false").map_err(|e| err(&e))?;
        let isa = cranelift_native::builder().map_err(|e| err(&e))?.finish(settings::Flags::new(flags)).map_err(|e| err(&e))?;
        let mut module = JITModule::new(JITBuilder::with_isa(isa, default_libcall_names()));
        let mut ctx = module.make_context();
        let ptr = module.target_config().pointer_type();
        let sig = &mut ctx.func.signature;
        sig.params.extend([ptr, ptr, ptr].map(AbiParam::new));
        sig.params.extend([types::I64, types::I32].map(AbiParam::new));
        let mut fbc = FunctionBuilderContext::new();
        let config = module.target_config();
        let covers = Gen::build(FunctionBuilder::new(&mut ctx.func, &mut fbc), key, config);
        let id = module.declare_function("ram", Linkage::Local, &ctx.func.signature).map_err(|e| err(&e))?;
        module.define_function(id, &mut ctx).map_err(|e| err(&e))?;
        module.clear_context(&mut ctx);
        module.finalize_definitions().map_err(|e| err(&e))?;
        let code = module.get_finalized_function(id);
        // SAFETY: `code` is the function just defined with `Entry`'s
        // signature (three pointers, a u64, a u32), and the module that
        // owns it lives as long as this `Native`.
        let entry = unsafe { std::mem::transmute::<*const u8, Entry>(code) };
        Ok(Native { module: Some(module), entry, covers, words: key.words })
    }

    /// The RAM words the code was made from (for [`s40_core::Core::watch`]).
    pub fn words(&self) -> u64 {
        self.words
    }

    /// The P values with native code, bit `p` for P `p`.
    pub fn entries(&self) -> u128 {
        self.covers
    }

    /// Whether a word at P `p` has native code.
    #[inline(always)]
    pub fn covers(&self, p: u16) -> bool {
        p < 128 && (self.covers >> p) & 1 != 0
    }
}

/// Run `core` as [`Core::run`] does, in native code where `native` covers
/// its words: the same registers, RAM, counts, time and step at the end,
/// opcode for opcode. `native` must have been made for this core's cost
/// table and hazard mode, and `core` watching its words.
#[inline(always)]
pub fn run(core: &mut Core, native: &Native, now: &mut Picos, limit: Picos, counts: &mut [u64; 32]) -> Step {
    loop {
        if native.enters(core) {
            let slot = u32::from(core.slot());
            (native.entry)(std::ptr::from_mut(core).cast(), counts.as_mut_ptr(), &mut now.0, limit.0, slot);
        }
        match core.run_word(now, limit, counts) {
            Step::Retired(_) if *now <= limit => {}
            step => return step,
        }
    }
}

impl Native {
    /// Whether native code can take `core` on now: nothing pending, no
    /// store into the code since it was made, and either at a word boundary
    /// with P at a compiled word, or inside a compiled word (the word run
    /// still the one in RAM; the code itself checks the slot and P).
    #[inline(always)]
    fn enters(&self, core: &Core) -> bool {
        if core.pending().is_some() || core.stale() {
            return false;
        }
        if core.slot() == 4 {
            return self.covers(core.p());
        }
        let at = core.word_addr();
        self.covers(at) && core.i().get() == core.ram_words()[usize::from(at) & 0x3F]
    }
}

/// The registers kept in SSA values.
#[derive(Clone, Copy)]
struct Vars {
    t: Variable,
    s: Variable,
    r: Variable,
    a: Variable,
    b: Variable,
    p: Variable,
    dsp: Variable,
    rsp: Variable,
    prev: Variable,
    p9: Variable,
    word: Variable,
    now: Variable,
    hazards: Variable,
    first: Variable,
}

/// The code generator: one function, a head block a word (the limit check)
/// and its body.
struct Gen<'a> {
    b: FunctionBuilder<'a>,
    key: &'a Key,
    v: Vars,
    /// The parameters: registers, counts, RAM, time.
    st: Value,
    counts: Value,
    limit: Value,
    head: Vec<Option<Block>>,
    again: Vec<Option<Block>>,
    exit: Block,
    dispatch: Block,
    /// The codes that leave before each slot, as values of the entry block.
    left: [Value; 4],
    /// The mid-word entries: (word address << 2 | slot, block).
    mid: Vec<(u32, Block)>,
    /// Opcode counts retired since the last flush, by code.
    pending: [i64; 32],
}

/// What a slot's opcode left the word as.
enum Went {
    /// On to the next slot.
    On,
    /// The code left for the interpreter before it: the next slot is
    /// reached only from the interpreter.
    Left,
    /// The word ended.
    Ended,
}

const I32: types::Type = types::I32;
const I64: types::Type = types::I64;

/// The `word` variable before native code has run a word.
const NO_WORD: u32 = u32::MAX;

/// How wide a core's field is ([`Core::LAYOUT`]).
#[derive(Clone, Copy)]
enum Width {
    Byte,
    U32,
    U64,
}

fn mf() -> MemFlagsData {
    MemFlagsData::trusted()
}

/// Whether the word `raw` restarts in native code at a taken `unext`: it
/// has one on its path, and P does not move inside it (`@p`, `!p`: the
/// restarted word would read on from another P; the interpreter does that).
fn restarts(raw: u32) -> bool {
    let ops = Bundle::slot_opcodes(raw);
    let end = ops.iter().position(|o| o.ends_word()).unwrap_or(3);
    let path = &ops[..=end];
    path.contains(&Opcode::Unext) && !path.iter().any(|&o| matches!(o, Opcode::FetchP | Opcode::StoreP))
}

/// P after `p` in memory: the low 7 bits count and wrap.
fn incr(p: u32) -> u32 {
    (p & !0x7F) | ((p + 1) & 0x7F)
}

impl<'a> Gen<'a> {
    /// Build the whole function; returns the P values it covers.
    fn build(mut b: FunctionBuilder<'a>, key: &'a Key, config: cranelift_codegen::isa::TargetFrontendConfig) -> u128 {
        let entry = b.create_block();
        b.append_block_params_for_function_params(entry);
        b.switch_to_block(entry);
        let params = b.block_params(entry).to_vec();
        let (st, counts, now_at, limit, slot) = (params[0], params[1], params[2], params[3], params[4]);
        let v = Vars {
            t: b.declare_var(I32),
            s: b.declare_var(I32),
            r: b.declare_var(I32),
            a: b.declare_var(I32),
            b: b.declare_var(I32),
            p: b.declare_var(I32),
            dsp: b.declare_var(I64),
            rsp: b.declare_var(I64),
            prev: b.declare_var(I32),
            p9: b.declare_var(I32),
            word: b.declare_var(I32),
            now: b.declare_var(I64),
            hazards: b.declare_var(I64),
            first: b.declare_var(I64),
        };
        let fields = Self::fields(&v);
        for &(var, off, width) in &fields {
            let off = off as i32;
            let x = match width {
                Width::Byte => b.ins().uload8(I32, mf(), st, off),
                Width::U32 => b.ins().load(I32, mf(), st, off),
                Width::U64 => b.ins().load(I64, mf(), st, off),
            };
            b.def_var(var, x);
        }
        // The word run last: none yet at a boundary, else the core's.
        let none = b.ins().iconst(I32, i64::from(NO_WORD));
        let current = b.ins().load(I32, mf(), st, Core::LAYOUT.iaddr as i32);
        let at_boundary = b.ins().icmp_imm_u(IntCC::Equal, slot, 4);
        let word = b.ins().select(at_boundary, none, current);
        b.def_var(v.word, word);
        let now = b.ins().load(I64, mf(), now_at, 0);
        b.def_var(v.now, now);
        let mut covers = 0u128;
        let mut head = vec![None; 128];
        let mut again = vec![None; 128];
        for pv in 0..128usize {
            if (key.entries >> pv) & 1 != 0 {
                covers |= 1 << pv;
                head[pv] = Some(b.create_block());
                if restarts(key.word(pv & 63)) {
                    again[pv] = Some(b.create_block());
                }
            }
        }
        let exit = b.create_block();
        b.append_block_param(exit, I32);
        let (dispatch, middle) = (b.create_block(), b.create_block());
        let left = [1, 2, 3, 4].map(|c| b.ins().iconst(I32, c));
        b.ins().brif(at_boundary, dispatch, &[], middle, &[]);
        let mut g = Gen { b, key, v, st, counts, limit, head, again, exit, dispatch, left, mid: vec![], pending: [0; 32] };

        // The switch on P: a compiled word's head, else out at the boundary.
        g.b.switch_to_block(dispatch);
        let p = g.b.use_var(v.p);
        let mut switch = Switch::new();
        for (pv, block) in g.head.iter().enumerate() {
            if let Some(block) = block {
                switch.set_entry(pv as u128, *block);
            }
        }
        let elsewhere = g.b.create_block();
        switch.emit(&mut g.b, p, elsewhere);
        g.b.switch_to_block(elsewhere);
        g.leave(0);

        for pv in 0..128u32 {
            if g.head[pv as usize].is_some() {
                g.word(pv);
            }
        }

        // The switch on the word and slot the interpreter stopped at.
        g.b.switch_to_block(middle);
        let word = g.b.use_var(v.word);
        let at = g.b.ins().ishl_imm_u(word, 2);
        let at = g.b.ins().bor(at, slot);
        let mut switch = Switch::new();
        for &(at, block) in &g.mid {
            switch.set_entry(u128::from(at), block);
        }
        let elsewhere = g.b.create_block();
        switch.emit(&mut g.b, at, elsewhere);
        g.b.switch_to_block(elsewhere);
        let code = g.b.ins().iadd_imm_s(slot, 1);
        g.b.ins().jump(exit, &[code.into()]);

        // Out: the registers back, the word run last (if it ran one) as I
        // and its opcodes, and the slot to go on from.
        g.b.switch_to_block(exit);
        let code = g.b.block_params(exit)[0];
        for &(var, off, width) in &fields {
            let x = g.b.use_var(var);
            match width {
                Width::Byte => g.b.ins().istore8(mf(), x, st, off as i32),
                Width::U32 | Width::U64 => g.b.ins().store(mf(), x, st, off as i32),
            };
        }
        let now = g.b.use_var(v.now);
        g.b.ins().store(mf(), now, now_at, 0);
        let (fetched, out) = (g.b.create_block(), g.b.create_block());
        let word = g.b.use_var(v.word);
        let ran = g.b.ins().icmp_imm_u(IntCC::NotEqual, word, i64::from(NO_WORD));
        g.b.ins().brif(ran, fetched, &[], out, &[]);
        g.b.switch_to_block(fetched);
        g.b.ins().store(mf(), word, st, Core::LAYOUT.iaddr as i32);
        let at = g.ram_at(word, Core::LAYOUT.ram);
        let i = g.b.ins().load(I32, mf(), at, 0);
        g.b.ins().store(mf(), i, st, Core::LAYOUT.i as i32);
        let at = g.ram_at(word, Core::LAYOUT.ram_decoded);
        let ops = g.b.ins().load(I32, mf(), at, 0);
        g.b.ins().store(mf(), ops, st, Core::LAYOUT.decoded as i32);
        g.b.ins().jump(out, &[]);
        g.b.switch_to_block(out);
        let slot = g.b.ins().iadd_imm_s(code, -1);
        let four = g.b.ins().iconst(I32, 4);
        let slot = g.b.ins().select(code, slot, four);
        g.b.ins().istore8(mf(), slot, st, Core::LAYOUT.slot as i32);
        g.b.ins().return_(&[]);
        g.b.seal_all_blocks();
        g.b.finalize(config);
        covers
    }

    /// The core's fields loaded at entry and stored at exit: variable, offset, width.
    fn fields(v: &Vars) -> [(Variable, usize, Width); 12] {
        let l = Core::LAYOUT;
        [
            (v.t, l.t, Width::U32),
            (v.s, l.s, Width::U32),
            (v.r, l.r, Width::U32),
            (v.a, l.a, Width::U32),
            (v.b, l.b, Width::U32),
            (v.p, l.p, Width::U32),
            (v.dsp, l.dsp, Width::U64),
            (v.rsp, l.rsp, Width::U64),
            (v.prev, l.prev, Width::Byte),
            (v.p9, l.p9_flipped, Width::Byte),
            (v.hazards, l.hazards, Width::U64),
            (v.first, l.first_hazard, Width::U64),
        ]
    }

    /// Leave the native code with `code` (the counts flushed first).
    fn leave(&mut self, code: u32) {
        self.flush();
        let c = self.b.ins().iconst(I32, i64::from(code));
        self.b.ins().jump(self.exit, &[c.into()]);
    }

    /// Leave before slot `k` of the word at `pv`, P being `p`, for the
    /// interpreter to run from there.
    fn leave_mid(&mut self, pv: u32, k: usize, p: u32) {
        self.set_p(p);
        if k > 0 {
            let ops = Bundle::slot_opcodes(self.key.word(pv as usize & 63));
            self.set_prev(ops[k - 1]);
        }
        self.leave(1 + k as u32);
    }

    fn set_p(&mut self, p: u32) {
        let x = self.b.ins().iconst(I32, i64::from(p));
        self.b.def_var(self.v.p, x);
    }

    fn set_prev(&mut self, op: Opcode) {
        let x = self.b.ins().iconst(I32, i64::from(op.code()));
        self.b.def_var(self.v.prev, x);
    }

    fn set_p9(&mut self, flipped: bool) {
        let x = self.b.ins().iconst(I32, i64::from(flipped));
        self.b.def_var(self.v.p9, x);
    }

    /// Add the counts retired since the last flush.
    fn flush(&mut self) {
        for c in 0..32 {
            let n = std::mem::take(&mut self.pending[c]);
            if n > 0 {
                let off = (8 * c) as i32;
                let x = self.b.ins().load(I64, mf(), self.counts, off);
                let x = self.b.ins().iadd_imm_s(x, n);
                self.b.ins().store(mf(), x, self.counts, off);
            }
        }
    }

    /// `op` retired: its count and its time.
    fn retire(&mut self, op: Opcode) {
        let c = op.code() as usize & 31;
        self.pending[c] += 1;
        let now = self.b.use_var(self.v.now);
        let now = self.b.ins().iadd_imm_s(now, self.key.durations[c] as i64);
        self.b.def_var(self.v.now, now);
    }

    /// Go to the word at P `dest` (P set): its head, or out at the boundary.
    fn goto(&mut self, dest: u32) {
        self.set_p(dest);
        match self.head.get(dest as usize).copied().flatten() {
            Some(block) => {
                self.flush();
                self.b.ins().jump(block, &[]);
            }
            None => self.leave(0),
        }
    }

    /// Go to whatever P holds now, through the switch.
    fn goto_dynamic(&mut self) {
        self.flush();
        self.b.ins().jump(self.dispatch, &[]);
    }

    /// The address of stack entry `sp` (a `usize`) of the stack at `base`.
    fn stack_at(&mut self, base: usize, sp: Value) -> Value {
        let off = self.b.ins().ishl_imm_u(sp, 2);
        let at = self.b.ins().iadd(self.st, off);
        self.b.ins().iadd_imm_s(at, base as i64)
    }

    /// The address of the 4-byte entry `index & 0x3F` of the table at `base`
    /// (RAM, or its decoded opcodes).
    fn ram_at(&mut self, index: Value, base: usize) -> Value {
        let i = self.b.ins().band_imm_u(index, 0x3F);
        let off = self.b.ins().ishl_imm_u(i, 2);
        let off = self.b.ins().uextend(I64, off);
        let at = self.b.ins().iadd(self.st, off);
        self.b.ins().iadd_imm_s(at, base as i64)
    }

    /// Push `below` (S or R) onto the circular stack at `base` indexed by `sp`.
    fn spill(&mut self, sp: Variable, base: usize, below: Value) {
        let at = self.b.use_var(sp);
        let up = self.b.ins().iadd_imm_s(at, 1);
        let up = self.b.ins().band_imm_u(up, 7);
        let at = self.stack_at(base, up);
        self.b.ins().store(mf(), below, at, 0);
        self.b.def_var(sp, up);
    }

    /// Pop the circular stack at `base` indexed by `sp`: the entry that
    /// becomes S or R.
    fn fill(&mut self, sp: Variable, base: usize) -> Value {
        let at = self.b.use_var(sp);
        let entry = self.stack_at(base, at);
        let x = self.b.ins().load(I32, mf(), entry, 0);
        let down = self.b.ins().iadd_imm_s(at, 7);
        let down = self.b.ins().band_imm_u(down, 7);
        self.b.def_var(sp, down);
        x
    }

    fn push(&mut self, x: Value) {
        let v = self.v;
        let (s, t) = (self.b.use_var(v.s), self.b.use_var(v.t));
        self.spill(v.dsp, Core::LAYOUT.ds, s);
        self.b.def_var(v.s, t);
        self.b.def_var(v.t, x);
    }

    fn pop(&mut self) -> Value {
        let v = self.v;
        let (s, t) = (self.b.use_var(v.s), self.b.use_var(v.t));
        let below = self.fill(v.dsp, Core::LAYOUT.ds);
        self.b.def_var(v.t, s);
        self.b.def_var(v.s, below);
        t
    }

    fn rpush(&mut self, x: Value) {
        let v = self.v;
        let r = self.b.use_var(v.r);
        self.spill(v.rsp, Core::LAYOUT.rs, r);
        self.b.def_var(v.r, x);
    }

    fn rpop(&mut self) -> Value {
        let v = self.v;
        let r = self.b.use_var(v.r);
        let below = self.fill(v.rsp, Core::LAYOUT.rs);
        self.b.def_var(v.r, below);
        r
    }

    /// RAM word `index & 0x3F`, read now.
    fn ram_word(&mut self, index: Value) -> Value {
        let at = self.ram_at(index, Core::LAYOUT.ram);
        self.b.ins().load(I32, mf(), at, 0)
    }

    /// A branch on `cond`: true goes on in a new block, false runs `other`
    /// (which must end its block) first.
    fn unless(&mut self, cond: Value, other: impl FnOnce(&mut Self)) {
        self.flush();
        let (yes, no) = (self.b.create_block(), self.b.create_block());
        self.b.ins().brif(cond, yes, &[], no, &[]);
        self.b.switch_to_block(no);
        other(self);
        self.b.switch_to_block(yes);
    }

    /// The word at P `pv`: its head (the limit check) and its body.
    fn word(&mut self, pv: u32) {
        let raw = self.key.word(pv as usize & 63);
        let ops = Bundle::slot_opcodes(raw);
        let end = ops.iter().position(|o| o.ends_word()).unwrap_or(3);
        let cost: u64 = ops[..=end].iter().map(|o| self.key.durations[o.code() as usize & 31]).sum();
        let p_next = incr(pv);
        let body = self.b.create_block();
        for (entry, is_head) in [(self.head[pv as usize], true), (self.again[pv as usize], false)] {
            let Some(entry) = entry else { continue };
            self.b.switch_to_block(entry);
            let now = self.b.use_var(self.v.now);
            let done = self.b.ins().iadd_imm_s(now, cost as i64);
            let fits = self.b.ins().icmp(IntCC::UnsignedLessThanOrEqual, done, self.limit);
            self.unless(fits, |g| {
                if is_head {
                    g.set_p(pv);
                    g.leave(0);
                } else {
                    g.leave_mid(pv, 0, p_next);
                }
            });
            self.b.ins().jump(body, &[]);
        }
        self.b.switch_to_block(body);
        let at = self.b.ins().iconst(I32, i64::from(pv));
        self.b.def_var(self.v.word, at);
        let mut p = p_next;
        // Whether the block being built goes on into the next slot.
        let mut open = true;
        // Where the interpreter may hand a core back mid-word: after an
        // access it left to the interpreter (slot, block, P there).
        let mut entries = vec![];
        for (k, &op) in ops.iter().enumerate().take(end + 1) {
            if k > 0 && ops[k - 1].class() == s40_isa::Class::Memory && ops[k - 1] != Opcode::FetchP {
                let here = self.b.create_block();
                if open {
                    self.flush();
                    self.b.ins().jump(here, &[]);
                }
                self.b.switch_to_block(here);
                entries.push((k, here, p));
                open = true;
            } else if !open {
                break;
            }
            match self.slot(pv, k, op, raw, &mut p) {
                Went::On => {}
                Went::Left => open = false,
                Went::Ended => {
                    open = false;
                    break;
                }
            }
        }
        if open {
            self.set_prev(ops[3]);
            self.goto(p);
        }
        for (k, block, p) in entries {
            let cost: u64 = ops[k..=end].iter().map(|o| self.key.durations[o.code() as usize & 31]).sum();
            let entry = self.b.create_block();
            self.mid.push(((pv << 2) | k as u32, entry));
            self.b.switch_to_block(entry);
            let at = self.b.ins().iconst(I32, i64::from(pv));
            self.b.def_var(self.v.word, at);
            let now = self.b.use_var(self.v.now);
            let done = self.b.ins().iadd_imm_s(now, cost as i64);
            let fits = self.b.ins().icmp(IntCC::UnsignedLessThanOrEqual, done, self.limit);
            let here = self.b.use_var(self.v.p);
            let same_p = self.b.ins().icmp_imm_u(IntCC::Equal, here, i64::from(p));
            let go = self.b.ins().band(fits, same_p);
            self.b.ins().brif(go, block, &[], self.exit, &[self.left[k].into()]);
        }
    }

    /// Whether a `+` or `+*` in slot `k` after static `prev` is a hazard:
    /// `Some(true/false)` when known now, `None` when it depends on the
    /// opcode run before the word (slot 0).
    fn hazard_known(op: Opcode, k: usize, prev: Option<Opcode>) -> Option<bool> {
        if op == Opcode::Add && k == 3 {
            return Some(false);
        }
        prev.map(|prev| !matches!(prev, Opcode::Nop | Opcode::Unext))
    }

    /// The hazard check before a `+` or `+*` in slot `k`: counts it, or
    /// leaves for the interpreter to trap. `Went::Left` when it always leaves.
    fn hazard(&mut self, pv: u32, k: usize, op: Opcode, raw: u32, p: u32) -> Went {
        let mode = self.key.hazard;
        if mode == HazardCheck::Off {
            return Went::On;
        }
        let prev = (k > 0).then(|| Bundle::slot_opcodes(raw)[k - 1]);
        let here = (((pv as i64) << 8) | k as i64) + 1;
        let unsettled = match Self::hazard_known(op, k, prev) {
            Some(false) => return Went::On,
            Some(true) => None,
            None => {
                // Settled after `.` and `unext`, and after a control opcode
                // unless it flipped P9.
                use Opcode::*;
                let prev = self.b.use_var(self.v.prev);
                let mut calm = self.b.ins().iconst(types::I8, 0);
                for q in [Nop, Unext] {
                    let is = self.b.ins().icmp_imm_u(IntCC::Equal, prev, i64::from(q.code()));
                    calm = self.b.ins().bor(calm, is);
                }
                let mut control = self.b.ins().iconst(types::I8, 0);
                for q in [Ret, Ex, Jump, Call, Next, If, MinusIf] {
                    let is = self.b.ins().icmp_imm_u(IntCC::Equal, prev, i64::from(q.code()));
                    control = self.b.ins().bor(control, is);
                }
                let p9 = self.b.use_var(self.v.p9);
                let kept = self.b.ins().icmp_imm_u(IntCC::Equal, p9, 0);
                let calm_control = self.b.ins().band(control, kept);
                let calm = self.b.ins().bor(calm, calm_control);
                Some(self.b.ins().bxor_imm_u(calm, 1))
            }
        };
        match (mode, unsettled) {
            (HazardCheck::Trap, None) => {
                self.leave_mid(pv, k, p);
                Went::Left
            }
            (HazardCheck::Trap, Some(u)) => {
                let calm = self.b.ins().bxor_imm_u(u, 1);
                self.unless(calm, |g| g.leave_mid(pv, k, p));
                Went::On
            }
            (_, u) => {
                let h = self.b.use_var(self.v.hazards);
                let f = self.b.use_var(self.v.first);
                let none = self.b.ins().icmp_imm_u(IntCC::Equal, f, 0);
                let at = self.b.ins().iconst(I64, here);
                let (h, set) = match u {
                    Some(u) => {
                        let one = self.b.ins().uextend(I64, u);
                        (self.b.ins().iadd(h, one), self.b.ins().band(none, u))
                    }
                    None => (self.b.ins().iadd_imm_s(h, 1), none),
                };
                let f = self.b.ins().select(set, at, f);
                self.b.def_var(self.v.hazards, h);
                self.b.def_var(self.v.first, f);
                Went::On
            }
        }
    }

    /// The opcode `op` in slot `k` of the word at `pv` (raw `raw`), P being
    /// `*p` (moved by `@p`).
    fn slot(&mut self, pv: u32, k: usize, op: Opcode, raw: u32, p: &mut u32) -> Went {
        use Opcode::*;
        let v = self.v;
        let dest = |p: u32| Bundle::destination(k, raw & [0x3FF, 0xFF, 0x7, 0][k], p);
        match op {
            Nop => {}
            Dup => {
                let t = self.b.use_var(v.t);
                self.push(t);
            }
            Over => {
                let s = self.b.use_var(v.s);
                self.push(s);
            }
            A => {
                let a = self.b.use_var(v.a);
                self.push(a);
            }
            Drop => {
                self.pop();
            }
            Inv => {
                let t = self.b.use_var(v.t);
                let x = self.b.ins().bxor_imm_u(t, MASK);
                self.b.def_var(v.t, x);
            }
            TwoStar => {
                let t = self.b.use_var(v.t);
                let x = self.b.ins().ishl_imm_u(t, 1);
                let x = self.b.ins().band_imm_u(x, MASK);
                self.b.def_var(v.t, x);
            }
            TwoSlash => {
                let t = self.b.use_var(v.t);
                let x = self.b.ins().ushr_imm_u(t, 1);
                let sign = self.b.ins().band_imm_u(t, SIGN);
                let x = self.b.ins().bor(x, sign);
                self.b.def_var(v.t, x);
            }
            And | Xor | Add => {
                if op == Add {
                    if let Went::Left = self.hazard(pv, k, op, raw, *p) {
                        return Went::Left;
                    }
                }
                let t = self.b.use_var(v.t);
                let s = self.b.use_var(v.s);
                let x = match op {
                    And => self.b.ins().band(s, t),
                    Xor => self.b.ins().bxor(s, t),
                    _ => {
                        let sum = self.b.ins().iadd(s, t);
                        self.b.ins().band_imm_u(sum, MASK)
                    }
                };
                self.pop();
                self.b.def_var(v.t, x);
            }
            MulStep => {
                if let Went::Left = self.hazard(pv, k, op, raw, *p) {
                    return Went::Left;
                }
                self.mul_step();
            }
            ToR => {
                let x = self.pop();
                self.rpush(x);
            }
            FromR => {
                let x = self.rpop();
                self.push(x);
            }
            AStore => {
                let x = self.pop();
                self.b.def_var(v.a, x);
            }
            BStore => {
                let x = self.pop();
                let x = self.b.ins().band_imm_u(x, 0x1FF);
                self.b.def_var(v.b, x);
            }
            FetchP => {
                let i = self.b.ins().iconst(I32, i64::from(*p));
                let x = self.ram_word(i);
                self.push(x);
                *p = incr(*p);
            }
            Fetch | FetchPlus | FetchB => {
                let at = self.b.use_var(if op == FetchB { v.b } else { v.a });
                let off_ram = self.b.ins().band_imm_u(at, 0x180);
                let in_ram = self.b.ins().icmp_imm_u(IntCC::Equal, off_ram, 0);
                let here = *p;
                self.unless(in_ram, |g| g.leave_mid(pv, k, here));
                let x = self.ram_word(at);
                self.push(x);
                if op == FetchPlus {
                    let a = self.b.use_var(v.a);
                    let high = self.b.ins().band_imm_u(a, MASK & !0x7F);
                    let low = self.b.ins().iadd_imm_s(a, 1);
                    let low = self.b.ins().band_imm_u(low, 0x7F);
                    let a = self.b.ins().bor(high, low);
                    self.b.def_var(v.a, a);
                }
            }
            Store | StorePlus | StoreB | StoreP => {
                // Stores go through the interpreter, which decodes and watches RAM.
                self.leave_mid(pv, k, *p);
                if op == StoreP {
                    // Into RAM (P is there): P moves on, for the slots after.
                    *p = incr(*p);
                }
                return Went::Left;
            }
            Jump | Call => {
                let d = dest(*p);
                if op == Call {
                    let back = self.b.ins().iconst(I32, i64::from(*p));
                    self.rpush(back);
                }
                self.retire(op);
                self.set_prev(op);
                self.set_p9((*p ^ d) & 0x200 != 0);
                self.goto(d);
                return Went::Ended;
            }
            Ret | Ex => {
                let r = if op == Ret {
                    self.rpop()
                } else {
                    let r = self.b.use_var(v.r);
                    let back = self.b.ins().iconst(I32, i64::from(*p));
                    self.b.def_var(v.r, back);
                    r
                };
                let to = self.b.ins().band_imm_u(r, 0x3FF);
                self.b.def_var(v.p, to);
                // P9 was clear (P < 0x80): it flipped when the new P has it.
                let p9 = self.b.ins().ushr_imm_u(to, 9);
                self.b.def_var(v.p9, p9);
                self.retire(op);
                self.set_prev(op);
                self.goto_dynamic();
                return Went::Ended;
            }
            Next | If | MinusIf => {
                let d = dest(*p);
                let fall = *p;
                self.retire(op);
                self.set_prev(op);
                let taken = match op {
                    Next => {
                        let r = self.b.use_var(v.r);
                        self.b.ins().icmp_imm_u(IntCC::NotEqual, r, 0)
                    }
                    If => {
                        let t = self.b.use_var(v.t);
                        self.b.ins().icmp_imm_u(IntCC::Equal, t, 0)
                    }
                    _ => {
                        let t = self.b.use_var(v.t);
                        let sign = self.b.ins().band_imm_u(t, SIGN);
                        self.b.ins().icmp_imm_u(IntCC::Equal, sign, 0)
                    }
                };
                self.unless(taken, |g| {
                    if op == Next {
                        g.rpop();
                    }
                    g.set_p9(false);
                    g.goto(fall);
                });
                if op == Next {
                    let r = self.b.use_var(v.r);
                    let r = self.b.ins().iadd_imm_s(r, -1);
                    let r = self.b.ins().band_imm_u(r, MASK);
                    self.b.def_var(v.r, r);
                }
                self.set_p9((fall ^ d) & 0x200 != 0);
                self.goto(d);
                return Went::Ended;
            }
            Unext => {
                self.retire(op);
                let r = self.b.use_var(v.r);
                let done = self.b.ins().icmp_imm_u(IntCC::Equal, r, 0);
                let here = *p;
                self.unless(done, |g| {
                    let r = g.b.use_var(v.r);
                    let r = g.b.ins().iadd_imm_s(r, -1);
                    let r = g.b.ins().band_imm_u(r, MASK);
                    g.b.def_var(v.r, r);
                    g.set_prev(Unext);
                    match g.again[pv as usize] {
                        Some(again) => {
                            g.flush();
                            g.b.ins().jump(again, &[]);
                        }
                        _ => g.leave_mid(pv, 0, here),
                    }
                });
                self.rpop();
                return Went::On;
            }
        }
        self.retire(op);
        Went::On
    }

    /// `+*` with P9 clear (no carry in or out), as DB001 §2.3.3.
    fn mul_step(&mut self) {
        let v = self.v;
        let (t, s, a) = (self.b.use_var(v.t), self.b.use_var(v.s), self.b.use_var(v.a));
        let a_hi = self.b.ins().ushr_imm_u(a, 1);
        // A even: shift T:A right.
        let t_lo = self.b.ins().band_imm_u(t, 1);
        let t_lo = self.b.ins().ishl_imm_u(t_lo, 17);
        let a_even = self.b.ins().bor(a_hi, t_lo);
        let t_half = self.b.ins().ushr_imm_u(t, 1);
        let t_sign = self.b.ins().band_imm_u(t, SIGN);
        let t_even = self.b.ins().bor(t_half, t_sign);
        // A odd: add S to T in 19 bits, then shift.
        let sext = |g: &mut Self, x: Value| {
            let sign = g.b.ins().band_imm_u(x, SIGN);
            let sign = g.b.ins().ishl_imm_u(sign, 1);
            g.b.ins().bor(x, sign)
        };
        let (ss, ts) = (sext(self, s), sext(self, t));
        let sum = self.b.ins().iadd(ss, ts);
        let sum = self.b.ins().band_imm_u(sum, 0x7FFFF);
        let s_lo = self.b.ins().band_imm_u(sum, 1);
        let s_lo = self.b.ins().ishl_imm_u(s_lo, 17);
        let a_odd = self.b.ins().bor(s_lo, a_hi);
        let t_odd = self.b.ins().ushr_imm_u(sum, 1);
        let odd = self.b.ins().band_imm_u(a, 1);
        let t = self.b.ins().select(odd, t_odd, t_even);
        let a = self.b.ins().select(odd, a_odd, a_even);
        self.b.def_var(v.t, t);
        self.b.def_var(v.a, a);
    }
}

#[cfg(test)]
mod tests;
