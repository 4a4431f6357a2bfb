//! Does a JIT pay over s40's interpreter? A measurement on the one-core ALU
//! loop of `sim/engine/benches/engine.rs`, not a part of the simulator.
//!
//! It compiles a core's 64 RAM words with cranelift into one native
//! function: a block per word, entered by a switch on P, a word's opcodes
//! run on registers kept in SSA values, a constant jump a direct branch to
//! its word's block, the time checked once a word (the whole word must end
//! by the limit, as [`s40_core::Core::run`] would not stop inside it) and
//! the opcode counts added once a word, folded by opcode. It handles what
//! the loop needs and a little more: `. dup over drop inv 2* 2/ and xor +`,
//! `@p` (a literal, read when compiling: nothing here stores into RAM) and
//! `jump`, with P9 clear (so `+` has no carry in) and carry hazards counted
//! as under `HazardCheck::Warn`. Any other word leaves the native code, as
//! does a word that would pass the limit.
//!
//! It then runs the interpreter to the same opcode count and requires the
//! same T, S, data stack, time, counts and hazard count; it exits non-zero
//! when they differ. Figures are per opcode, wall clock; for instruction
//! counts run one side alone (`native` or `interpreter`, no check) under
//! `valgrind --tool=callgrind` at two lengths and take the difference (which
//! leaves the compile and the start out).
//!
//! Usage: `cargo run --release --manifest-path sim/jit-spike/Cargo.toml --
//! [OPCODES [native|interpreter]]` (default 10,000,000, both and the check).

use cranelift_codegen::ir::condcodes::IntCC;
use cranelift_codegen::ir::{types, AbiParam, InstBuilder, MemFlagsData, Value};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext, Switch, Variable};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{default_libcall_names, Linkage, Module};
use s40_core::{Core, CostTable, Picos, Step};
use s40_isa::{Bundle, Opcode, Word};
use std::mem::offset_of;
use std::time::Instant;

/// The ALU loop of the engine's benchmark.
const ALU_LOOP: &str = ": main 1 begin dup + dup + dup + again";
const MASK: i64 = 0x3FFFF;

/// What the native code reads and writes.
#[repr(C)]
#[derive(Clone, Debug, Default)]
struct State {
    t: u32,
    s: u32,
    p: u32,
    dsp: u32,
    ds: [u32; 8],
    /// The code of the opcode run last (carry hazard at slot 0).
    prev: u32,
    now: u64,
    limit: u64,
    hazards: u64,
    /// The first hazard as ((word address << 8) | slot) + 1; 0 for none.
    first: u64,
    counts: [u64; 32],
}

/// How the native code left: the next word is not compiled, or would pass the limit.
const LEFT_UNCOMPILED: i64 = 1;
const LEFT_AT_LIMIT: i64 = 2;

fn compilable(op: Opcode) -> bool {
    use Opcode::*;
    matches!(op, Nop | Dup | Over | Drop | Inv | TwoStar | TwoSlash | And | Xor | Add | FetchP | Jump)
}

/// The registers the native code keeps in SSA values between words.
struct Regs {
    t: Variable,
    s: Variable,
    dsp: Variable,
    p: Variable,
    prev: Variable,
    now: Variable,
    hazards: Variable,
    first: Variable,
}

/// Compiled RAM: the module owns the code `run` points into.
struct Compiled {
    _module: JITModule,
    run: extern "C" fn(*mut State) -> u32,
}

fn compile(ram: &[u32; 64], time: &[u64; 32]) -> Compiled {
    let mut flags = settings::builder();
    flags.set("opt_level", "speed").expect("a cranelift setting");
    let isa = cranelift_native::builder().expect("a host cranelift targets").finish(settings::Flags::new(flags)).expect("the host's ISA");
    let mut module = JITModule::new(JITBuilder::with_isa(isa, default_libcall_names()));
    let mut ctx = module.make_context();
    let ptr = module.target_config().pointer_type();
    ctx.func.signature.params.push(AbiParam::new(ptr));
    ctx.func.signature.returns.push(AbiParam::new(types::I32));
    let mut fbc = FunctionBuilderContext::new();
    let mut b = FunctionBuilder::new(&mut ctx.func, &mut fbc);
    let (i32t, i64t) = (types::I32, types::I64);
    let mf = MemFlagsData::trusted();
    let entry = b.create_block();
    b.append_block_params_for_function_params(entry);
    b.switch_to_block(entry);
    let st = b.block_params(entry)[0];
    let r = Regs {
        t: b.declare_var(i32t),
        s: b.declare_var(i32t),
        dsp: b.declare_var(i32t),
        p: b.declare_var(i32t),
        prev: b.declare_var(i32t),
        now: b.declare_var(i64t),
        hazards: b.declare_var(i64t),
        first: b.declare_var(i64t),
    };
    let fields = [
        (r.t, offset_of!(State, t), i32t),
        (r.s, offset_of!(State, s), i32t),
        (r.dsp, offset_of!(State, dsp), i32t),
        (r.p, offset_of!(State, p), i32t),
        (r.prev, offset_of!(State, prev), i32t),
        (r.now, offset_of!(State, now), i64t),
        (r.hazards, offset_of!(State, hazards), i64t),
        (r.first, offset_of!(State, first), i64t),
    ];
    for &(v, off, ty) in &fields {
        let x = b.ins().load(ty, mf, st, off as i32);
        b.def_var(v, x);
    }
    let limit = b.ins().load(i64t, mf, st, offset_of!(State, limit) as i32);
    let words: Vec<_> = (0..64).map(|_| b.create_block()).collect();
    let exit = b.create_block();
    b.append_block_param(exit, i32t);
    let dispatch = b.create_block();
    b.ins().jump(dispatch, &[]);

    b.switch_to_block(dispatch);
    let p = b.use_var(r.p);
    let mut switch = Switch::new();
    for (a, &block) in words.iter().enumerate() {
        switch.set_entry(a as u128, block);
    }
    let elsewhere = b.create_block();
    switch.emit(&mut b, p, elsewhere);
    b.switch_to_block(elsewhere);
    let code = b.ins().iconst(i32t, LEFT_UNCOMPILED);
    b.ins().jump(exit, &[code.into()]);

    for a in 0..64u32 {
        b.switch_to_block(words[a as usize]);
        word(&mut b, &r, st, limit, exit, &words, dispatch, a, ram, time);
    }

    b.switch_to_block(exit);
    let code = b.block_params(exit)[0];
    for &(v, off, _) in &fields {
        let x = b.use_var(v);
        b.ins().store(mf, x, st, off as i32);
    }
    b.ins().return_(&[code]);
    b.seal_all_blocks();
    b.finalize(module.target_config());
    let id = module.declare_function("ram", Linkage::Local, &ctx.func.signature).expect("declared");
    module.define_function(id, &mut ctx).expect("compiled");
    module.clear_context(&mut ctx);
    module.finalize_definitions().expect("linked");
    let code = module.get_finalized_function(id);
    // SAFETY: `code` is the function just defined with this signature, and
    // the module that owns it lives as long as `Compiled`.
    let run = unsafe { std::mem::transmute::<*const u8, extern "C" fn(*mut State) -> u32>(code) };
    Compiled { _module: module, run }
}

/// The block of the word at RAM address `a`.
#[allow(clippy::too_many_arguments)]
fn word(b: &mut FunctionBuilder, r: &Regs, st: Value, limit: Value, exit: cranelift_codegen::ir::Block, words: &[cranelift_codegen::ir::Block], dispatch: cranelift_codegen::ir::Block, a: u32, ram: &[u32; 64], time: &[u64; 32]) {
    let (i32t, i64t) = (types::I32, types::I64);
    let mf = MemFlagsData::trusted();
    let ops = Bundle::slot_opcodes(ram[a as usize]);
    let end = ops.iter().position(|o| o.ends_word()).unwrap_or(3);
    let path = &ops[..=end];
    if !path.iter().all(|&o| compilable(o)) {
        let code = b.ins().iconst(i32t, LEFT_UNCOMPILED);
        b.ins().jump(exit, &[code.into()]);
        return;
    }
    let cost: u64 = path.iter().map(|o| time[o.code() as usize]).sum();
    let now = b.use_var(r.now);
    let done = b.ins().iadd_imm_s(now, cost as i64);
    let over = b.ins().icmp(IntCC::UnsignedGreaterThan, done, limit);
    let body = b.create_block();
    let code = b.ins().iconst(i32t, LEFT_AT_LIMIT);
    b.ins().brif(over, exit, &[code.into()], body, &[]);
    b.switch_to_block(body);
    b.def_var(r.now, done);
    let incr = |p: u32| (p & !0x7F) | ((p + 1) & 0x7F);
    let mut p_next = incr(a);
    let ds_at = |b: &mut FunctionBuilder, dsp: Value| {
        let off = b.ins().ishl_imm_u(dsp, 2);
        let off = b.ins().uextend(i64t, off);
        b.ins().iadd(st, off)
    };
    let push = |b: &mut FunctionBuilder, v: Value| {
        let dsp = b.use_var(r.dsp);
        let up = b.ins().iadd_imm_s(dsp, 1);
        let up = b.ins().band_imm_u(up, 7);
        let at = ds_at(b, up);
        let s = b.use_var(r.s);
        b.ins().store(mf, s, at, offset_of!(State, ds) as i32);
        b.def_var(r.dsp, up);
        let t = b.use_var(r.t);
        b.def_var(r.s, t);
        b.def_var(r.t, v);
    };
    let pop = |b: &mut FunctionBuilder| {
        let dsp = b.use_var(r.dsp);
        let at = ds_at(b, dsp);
        let below = b.ins().load(i32t, mf, at, offset_of!(State, ds) as i32);
        let s = b.use_var(r.s);
        b.def_var(r.t, s);
        b.def_var(r.s, below);
        let down = b.ins().iadd_imm_s(dsp, 7);
        let down = b.ins().band_imm_u(down, 7);
        b.def_var(r.dsp, down);
    };
    // A hazard counted; `when` (a flag) decides it at run time, else it is certain.
    let hazard = |b: &mut FunctionBuilder, k: usize, when: Option<Value>| {
        let h = b.use_var(r.hazards);
        let h1 = b.ins().iadd_imm_s(h, 1);
        let f = b.use_var(r.first);
        let none = b.ins().icmp_imm_u(IntCC::Equal, f, 0);
        let here = b.ins().iconst(i64t, (((a as i64) << 8) | k as i64) + 1);
        let (h, set) = match when {
            Some(w) => (b.ins().select(w, h1, h), b.ins().band(none, w)),
            None => (h1, none),
        };
        let f = b.ins().select(set, here, f);
        b.def_var(r.hazards, h);
        b.def_var(r.first, f);
    };
    for (k, &op) in path.iter().enumerate() {
        use Opcode::*;
        match op {
            Nop => {}
            Dup => {
                let t = b.use_var(r.t);
                push(b, t);
            }
            Over => {
                let s = b.use_var(r.s);
                push(b, s);
            }
            Drop => pop(b),
            Inv => {
                let t = b.use_var(r.t);
                let x = b.ins().bxor_imm_u(t, MASK);
                b.def_var(r.t, x);
            }
            TwoStar => {
                let t = b.use_var(r.t);
                let x = b.ins().ishl_imm_u(t, 1);
                let x = b.ins().band_imm_u(x, MASK);
                b.def_var(r.t, x);
            }
            TwoSlash => {
                let t = b.use_var(r.t);
                let x = b.ins().ushr_imm_u(t, 1);
                let sign = b.ins().band_imm_u(t, 0x20000);
                let x = b.ins().bor(x, sign);
                b.def_var(r.t, x);
            }
            And | Xor | Add => {
                // The carry hazard: `+` in slot 3 is exempt; after `.` or
                // `unext` the inputs have settled, and after a control
                // opcode too here, since P9 stays clear.
                if op == Add && k < 3 {
                    if k > 0 {
                        if !matches!(path[k - 1], Nop | Unext) {
                            hazard(b, k, None);
                        }
                    } else {
                        let prev = b.use_var(r.prev);
                        let mut settled = b.ins().iconst(types::I8, 0);
                        for calm in [Nop, Unext, Ret, Ex, Jump, Call, Next, If, MinusIf] {
                            let is = b.ins().icmp_imm_u(IntCC::Equal, prev, calm.code() as i64);
                            settled = b.ins().bor(settled, is);
                        }
                        let unsettled = b.ins().bxor_imm_u(settled, 1);
                        hazard(b, k, Some(unsettled));
                    }
                }
                let t = b.use_var(r.t);
                let s = b.use_var(r.s);
                let x = match op {
                    And => b.ins().band(s, t),
                    Xor => b.ins().bxor(s, t),
                    _ => {
                        let sum = b.ins().iadd(s, t);
                        b.ins().band_imm_u(sum, MASK)
                    }
                };
                pop(b);
                b.def_var(r.t, x);
            }
            FetchP => {
                let literal = ram[(p_next & 0x3F) as usize];
                p_next = incr(p_next);
                let v = b.ins().iconst(i32t, literal as i64);
                push(b, v);
            }
            Jump => p_next = Bundle::destination(k, ram[a as usize] & [0x3FF, 0xFF, 0x7][k], p_next),
            _ => unreachable!("only compilable opcodes reach here"),
        }
    }
    let mut folded = [0i64; 32];
    for &op in path {
        folded[op.code() as usize] += 1;
    }
    for (c, &n) in folded.iter().enumerate().filter(|(_, &n)| n > 0) {
        let off = (offset_of!(State, counts) + 8 * c) as i32;
        let x = b.ins().load(i64t, mf, st, off);
        let x = b.ins().iadd_imm_s(x, n);
        b.ins().store(mf, x, st, off);
    }
    let prev = b.ins().iconst(i32t, path[end].code() as i64);
    b.def_var(r.prev, prev);
    let p = b.ins().iconst(i32t, p_next as i64);
    b.def_var(r.p, p);
    match words.get(p_next as usize) {
        Some(&next) => b.ins().jump(next, &[]),
        None => b.ins().jump(dispatch, &[]),
    };
}

fn main() {
    let side = std::env::args().nth(2).unwrap_or_default();
    let opcodes: u64 = std::env::args().nth(1).map_or(Ok(10_000_000), |a| a.replace('_', "").parse()).unwrap_or_else(|e| {
        eprintln!("s40-jit-spike: the opcode count: {e}");
        std::process::exit(2)
    });
    let program = s40_asm::assemble("alu.fs", ALU_LOOP, &s40_asm::Symbols::default()).expect("the ALU loop assembles");
    let image = program.image();
    let costs = CostTable::db001();
    let time = costs.time.map(|t| t.0);
    let mut ram = [0x134A9; 64];
    for (i, w) in image.iter().enumerate() {
        ram[i] = w.get();
    }
    if side == "interpreter" {
        let mut core = Core::with_program(&image, program.entry);
        core.set_costs(&costs);
        let (mut now, mut counts) = (Picos(0), [0u64; 32]);
        core.run(&mut now, Picos(opcodes * time[Opcode::Dup.code() as usize]), &mut counts);
        println!("interpreter: {} opcodes", counts.iter().sum::<u64>());
        return;
    }
    let started = Instant::now();
    let compiled = compile(&ram, &time);
    let compile_time = started.elapsed();
    // The limit: `opcodes` ALU opcodes' time (the loop's jumps cost more,
    // so somewhat fewer run).
    let limit = opcodes * time[Opcode::Dup.code() as usize];
    let mut st = State { t: 0x15555, s: 0x15555, ds: [0x15555; 8], p: program.entry as u32, prev: Opcode::Nop.code() as u32, limit, ..State::default() };
    let started = Instant::now();
    let left = (compiled.run)(&mut st);
    let native = started.elapsed();
    let ran: u64 = st.counts.iter().sum();
    if side == "native" {
        println!("native: {ran} opcodes");
        return;
    }

    // The interpreter to the same opcode: `Core::run` to just before the
    // native code's time, then one opcode at a time.
    let mut core = Core::with_program(&image, program.entry);
    core.set_costs(&costs);
    let (mut now, mut counts) = (Picos(0), [0u64; 32]);
    let started = Instant::now();
    core.run(&mut now, Picos(st.now.saturating_sub(time[Opcode::Jump.code() as usize])), &mut counts);
    let interpreted = started.elapsed();
    while counts.iter().sum::<u64>() < ran {
        match core.step() {
            Step::Retired(op) => {
                counts[op.code() as usize] += 1;
                now.0 += time[op.code() as usize];
            }
            other => panic!("the ALU loop stopped: {other:?}"),
        }
    }
    let first = (st.first > 0).then(|| (((st.first - 1) >> 8) as u16, ((st.first - 1) & 0xFF) as u8));
    let stack: [Word; 8] = std::array::from_fn(|k| Word::masked(st.ds[(st.dsp as usize + 8 - k) & 7]));
    let same = (core.t().get(), core.s().get(), core.data_stack(), now.0, counts, core.hazards(), core.first_hazard())
        == (st.t, st.s, stack, st.now, st.counts, st.hazards, first);
    let per = |d: std::time::Duration| d.as_nanos() as f64 / ran as f64;
    println!("{ran} opcodes of `{ALU_LOOP}` (left the native code: {})", if left as i64 == LEFT_AT_LIMIT { "at the limit" } else { "at an uncompiled word" });
    println!("native       {:>8.3} ns an opcode (compiled in {compile_time:.1?})", per(native));
    println!("interpreter  {:>8.3} ns an opcode", per(interpreted));
    println!("same T, S, stack, time, counts and hazards: {}", if same { "yes" } else { "NO" });
    if !same {
        std::process::exit(1);
    }
}
