//! One full 384x288 SAD frame of the synthetic scene, simulated: the wall
//! time the stereo targets speak of, for the chain-winner mapping (with
//! `pe.fs` and with the streaming PE) and for the paper's mapping, on each
//! engine. Loading and the reference are outside the timed loop;
//! `load_sad_frame` times loading and building the default frame alone.
//! `board_frame` simulates the 4-stripe frame on the 4-chip board (one
//! simulation of 160 cores), the board on 2 threads (a chip group each) and
//! the same 4 stripes on 4 chips one by one.
//! `analysis` times the chain-winner frame with its happens-before graph
//! recorded (against `sad_frame/sad-synthetic-wta/direct`, the plain run),
//! its critical path and slack from the graph, and one what-if re-timing.
//!
//! `cargo bench -p s40-scenarios`

use criterion::{criterion_group, criterion_main, Criterion};
use s40_engine::{Engine, NoObserver};
use s40_mapping::Folder;
use s40_scenarios::{Experiment, Inputs, Kinds};
use std::path::Path;

fn frame(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("stereo");
    let mut g = c.benchmark_group("sad_frame");
    g.sample_size(10).measurement_time(std::time::Duration::from_secs(40));
    for name in ["sad-synthetic-wta.json", "sad-synthetic-wta-stream.json", "sad-synthetic.json"] {
        let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let files = Folder { base: dir.clone() };
        let input = s40_mapping::InputFile::parse(name, text).unwrap_or_else(|e| panic!("{e}"));
        let mut exp = Experiment::load(&input, Inputs::new(&files, &dir), &Kinds::builtin()).unwrap_or_else(|e| panic!("{e}"));
        for (engine, which) in [("direct", Engine::Direct), ("reference", Engine::Reference)] {
            exp.set_engine(which);
            g.bench_function(format!("{}/{engine}", name.trim_end_matches(".json")), |b| b.iter(|| exp.run().map(|m| m.report.steps).unwrap_or(0)));
        }
    }
    g.finish();
    let mut g = c.benchmark_group("board_frame");
    g.sample_size(10).measurement_time(std::time::Duration::from_secs(30));
    let name = "sad-synthetic-4stripes.json";
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let files = Folder { base: dir.clone() };
    let s = s40_scenarios::stereo::load(name, &text, &dir, None, &files).unwrap_or_else(|e| panic!("{e}"));
    let run = |chip: &s40_mapping::LoadedRun| {
        let mut sim = chip.build().unwrap_or_else(|e| panic!("{e}"));
        sim.run(&mut NoObserver).map(|f| f.end.0).unwrap_or(0)
    };
    g.bench_function("4-stripes/board", |b| b.iter(|| run(&s.run)));
    let threaded = s.run.builder.clone().threads(2).thread_atoms(s.run.chips_joined());
    g.bench_function("4-stripes/board-2-threads", |b| {
        b.iter(|| {
            let mut sim = threaded.clone().build().unwrap_or_else(|e| panic!("{e}"));
            sim.run(&mut NoObserver).map(|f| f.end.0).unwrap_or(0)
        })
    });
    g.bench_function("4-stripes/4-chips-one-by-one", |b| b.iter(|| s.parts.iter().map(|p| run(&p.alone)).sum::<u64>()));
    g.finish();
    let name = "sad-synthetic-wta.json";
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let input = s40_mapping::InputFile::parse(name, text).unwrap_or_else(|e| panic!("{e}"));
    let exp = Experiment::load(&input, Inputs::new(&files, &dir), &Kinds::builtin()).unwrap_or_else(|e| panic!("{e}"));
    let mut g = c.benchmark_group("analysis");
    g.sample_size(10).measurement_time(std::time::Duration::from_secs(40));
    g.bench_function("sad-synthetic-wta/recorded", |b| b.iter(|| exp.run_recorded(exp.build().unwrap_or_else(|e| panic!("{e}")), &mut NoObserver).1.map_or(0, |g| g.accesses())));
    let graph = exp.run_recorded(exp.build().unwrap_or_else(|e| panic!("{e}")), &mut NoObserver).1.unwrap_or_else(|| panic!("no graph"));
    g.bench_function("sad-synthetic-wta/critical-path", |b| b.iter(|| graph.critical_path().length));
    let what_if: s40_scenarios::analysis::WhatIf = "pe3=0.8".parse().unwrap_or_else(|e| panic!("{e}"));
    let changed = s40_scenarios::analysis::apply(exp.scenario.chip(), &[what_if]).unwrap_or_else(|e| panic!("{e}")).costs();
    g.bench_function("sad-synthetic-wta/what-if", |b| b.iter(|| graph.end_with(&changed)));
    g.finish();
    // Loading the default frame: scenario, scene, placement typed and
    // configured, programs assembled, the chip built.
    let name = "sad-synthetic.json";
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let files = Folder { base: dir.clone() };
    c.bench_function("load_sad_frame", |b| {
        b.iter(|| {
            let input = s40_mapping::InputFile::parse(name, text.clone()).unwrap_or_else(|e| panic!("{e}"));
            let exp = Experiment::load(&input, Inputs::new(&files, &dir), &Kinds::builtin()).unwrap_or_else(|e| panic!("{e}"));
            exp.build().map(|s| s.transfers()).unwrap_or(0)
        })
    });
}

criterion_group!(benches, frame);
criterion_main!(benches);
