//! The built-in demo: its output against an independent computation, and its
//! pinned figures.

use s40_engine::{NoObserver, Simulation};
use s40_mapping::load_run;

/// The demo chip, built from the files in the repository.
pub fn demo() -> Simulation {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/scenarios/demo/run.json")).unwrap();
    let files = crate::support::Mem(
        ["relay", "demo/square", "demo/accumulate"]
            .iter()
            .map(|n| {
                let path = format!("../../programs/{n}.fs");
                let src = std::fs::read_to_string(format!("{root}/programs/{n}.fs")).unwrap();
                (path, src)
            })
            .collect(),
    );
    load_run("run.json", &text, &files).unwrap().builder.build().unwrap()
}

#[test]
fn demo_outputs_running_sums_of_squares() {
    let mut sim = demo();
    let f = sim.run(&mut NoObserver).unwrap();
    let got: Vec<u32> = f.sinks[0].words.iter().map(|(_, w)| w.get()).collect();
    let expect: Vec<u32> = (1u64..=100)
        .scan(0u64, |sum, x| {
            *sum = (*sum + x * x) % (1 << 18);
            Some(*sum as u32)
        })
        .collect();
    assert_eq!(got, expect);
    assert!(f.undelivered.is_empty());
}
