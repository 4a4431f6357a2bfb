//! The placement search on the chain-winner SAD placement with every role
//! free (33 roles, 34 links on the 40-core grid): one annealing restart of
//! 200,000 moves, on one thread, so the figure is moves per second of the
//! annealer alone (no routing, no runs).
//!
//! `cargo bench -p s40-mapping`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use s40_mapping::place::{search, Anneal, Weights};
use s40_mapping::{Folder, Placement};
use std::path::Path;

fn anneal(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/stereo");
    let text = std::fs::read_to_string(dir.join("placement-wta.json")).unwrap_or_else(|e| panic!("{e}"));
    let mut p = Placement::parse("placement-wta.json", &text).unwrap_or_else(|e| panic!("{e}"));
    p.free_roles("placement-wta.json", &["all".to_string()]).unwrap_or_else(|e| panic!("{e}"));
    let problem = p.problem("placement-wta.json", &Folder { base: dir }).unwrap_or_else(|e| panic!("{e}"));
    let weights = Weights::uniform(&problem, 1.0);
    let moves = 200_000;
    let mut g = c.benchmark_group("place");
    g.throughput(Throughput::Elements(moves));
    g.sample_size(20);
    g.bench_function("anneal_wta_200k_moves", |b| {
        b.iter(|| search(&problem, &weights, &Anneal { seed: 1, restarts: 1, moves }, 1, None).map_or(0, |f| f.len()))
    });
    g.finish();
}

criterion_group!(benches, anneal);
criterion_main!(benches);
