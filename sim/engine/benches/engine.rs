//! Engine speed: (a) one core in a tight ALU loop, simulated opcodes per
//! second, through the bare interpreter and through each engine (the direct
//! one with and without native code); (b) a chain
//! of 2, 8 and all 40 cores passing words, transfers per second, on each engine.
//!
//! `cargo bench -p s40-engine`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use s40_asm::{assemble, Symbols};
use s40_core::{Core, Picos};
use s40_engine::{ChipBuilder, ChipProfile, CoreId, CoreSetup, DeviceKind, DeviceSetup, Engine, Grid, NoObserver, Side};

const ENGINES: [(&str, Engine); 2] = [("direct", Engine::Direct), ("reference", Engine::Reference)];
use s40_isa::Word;

const ALU_LOOP: &str = ": main 1 begin dup + dup + dup + again";
const OPS: u64 = 10_000_000;

fn alu(c: &mut Criterion) {
    let p = assemble("alu.fs", ALU_LOOP, &Symbols::default()).unwrap();
    let profile = ChipProfile::default_profile();
    let costs = profile.cost_table();
    let mut g = c.benchmark_group("a_alu_loop");
    g.throughput(Throughput::Elements(OPS));
    g.sample_size(20);
    g.bench_function("interpreter", |b| {
        b.iter(|| {
            let mut core = Core::with_program(&p.image(), p.entry);
            core.set_costs(&costs);
            let mut now = Picos::ZERO;
            let mut counts = [0u64; 32];
            core.run(&mut now, Picos(OPS * profile.step_ps - 1), &mut counts);
            counts.iter().sum::<u64>()
        })
    });
    // The direct engine runs the loop on native code; `direct-interpreter` without it.
    for (name, engine, native) in [("direct", Engine::Direct, true), ("direct-interpreter", Engine::Direct, false), ("reference", Engine::Reference, false)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = ChipBuilder::new(profile.clone())
                    .core(CoreSetup { core: CoreId(0), role: "alu".into(), image: p.image(), entry: p.entry, source: None })
                    .step_limit(OPS)
                    .engine(engine)
                    .build()
                    .unwrap();
                sim.set_native(native);
                let _ = sim.run(&mut NoObserver);
                sim.report().ops
            })
        });
    }
    g.finish();
}

/// The 40 cores in a snake from core 0 (source on its west) to core 39 (sink on its east).
fn snake(grid: Grid) -> Vec<(CoreId, Side, Side)> {
    let mut out = vec![];
    for y in 0..grid.rows {
        let xs: Vec<u16> = if y % 2 == 0 { (0..grid.columns).collect() } else { (0..grid.columns).rev().collect() };
        for (i, &x) in xs.iter().enumerate() {
            let forward = if y % 2 == 0 { Side::East } else { Side::West };
            let backward = if y % 2 == 0 { Side::West } else { Side::East };
            let input = if i == 0 && y > 0 { Side::South } else { backward };
            let output = if i + 1 == xs.len() && y + 1 < grid.rows { Side::North } else { forward };
            out.push((grid.at(x, y).unwrap(), input, output));
        }
    }
    out
}

/// A word stream from a source through the first `n` cores of the snake
/// (relays passing each word on) to a sink.
fn stream(n: usize, words: usize) -> ChipBuilder {
    let profile = ChipProfile::default_profile();
    let grid = profile.grid;
    let mut builder = ChipBuilder::new(profile.clone());
    let cores = snake(grid);
    let last = cores[n - 1].0;
    // The last core's output side faces the next core on the snake; a sink
    // needs an outward side, which the snake's ends and row ends have.
    let out_side = [Side::East, Side::West, Side::North, Side::South].into_iter().find(|&s| grid.is_outward(last, s)).unwrap_or(Side::East);
    for (k, &(id, input, output)) in cores.iter().take(n).enumerate() {
        let mut syms = Symbols::default();
        syms.ports.insert("in".into(), grid.port_of(id, input).addr());
        let output = if k + 1 == n { out_side } else { output };
        syms.ports.insert("out".into(), grid.port_of(id, output).addr());
        let p = assemble("pass.fs", ": main in b! out a! begin @b ! again", &syms).unwrap();
        builder = builder.core(CoreSetup { core: id, role: format!("p{id}"), image: p.image(), entry: p.entry, source: None });
    }
    let word_list: Vec<Word> = (0..words as u32).map(Word::masked).collect();
    builder
        .device(DeviceSetup {
            name: "in".into(),
            core: CoreId(0),
            side: Side::West,
            kind: DeviceKind::Source { words: word_list, interval: Picos::ZERO, start: Picos::ZERO },
        })
        .device(DeviceSetup { name: "out".into(), core: last, side: out_side, kind: DeviceKind::Sink { interval: Picos::ZERO } })
}

fn chain(c: &mut Criterion) {
    const WORDS: usize = 20_000;
    // 2 and 8 cores (a producer, relays, a consumer) and all 40.
    for n in [2, 8, 40] {
        let builder = stream(n, WORDS);
        let transfers = (WORDS * (n + 1)) as u64;
        let mut g = c.benchmark_group(format!("b_chain_{n}"));
        g.throughput(Throughput::Elements(transfers));
        g.sample_size(20);
        for (name, engine) in ENGINES {
            g.bench_function(name, |b| {
                b.iter(|| {
                    let mut sim = builder.clone().engine(engine).build().unwrap();
                    let f = sim.run(&mut NoObserver).unwrap();
                    assert_eq!(f.sinks[0].words.len(), WORDS);
                    assert_eq!(sim.transfers(), transfers);
                    sim.transfers()
                })
            });
        }
        g.finish();
    }
}

criterion_group!(benches, alu, chain);
criterion_main!(benches);
