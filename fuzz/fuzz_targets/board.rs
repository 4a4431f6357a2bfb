//! Fuzz target `board`: arbitrary bytes as a board file, read with the
//! repository's profiles in memory; a board that is taken builds (a chip of
//! it, every SerDes link checked by the engine too) and, with a relay on
//! each end of every SerDes link, runs twice to the same result, and on
//! threads to it too.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_engine::{ChipBuilder, CoreSetup};
use s40_fuzz::{run_once, run_twice, MemFiles};
use s40_mapping::BoardSpec;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let spec = match BoardSpec::parse("board.json", text, &MemFiles::repo()) {
        Ok(s) => s,
        Err(e) => {
            let _ = e.to_string();
            return;
        }
    };
    let links: Vec<_> = spec.board.links().collect();
    let mut b = ChipBuilder::new(spec.profile.clone()).board(spec.board.chips.clone(), &links).step_limit(2_000);
    // Each SerDes end reads its link and writes it back: words cross nothing
    // but the run must end the documented way, the same on both engines.
    let shape = b.board_shape().clone();
    for &(x, y) in &links {
        for end in [x, y] {
            let port = shape.port_of(end, shape.serdes_side(end));
            let image = s40_asm::assemble("e.fs", "needs p\n: main p b! begin @b !b again\n", &{
                let mut syms = s40_asm::Symbols::default();
                syms.ports.insert("p".into(), port.addr());
                syms
            });
            if let Ok(p) = image {
                b = b.core(CoreSetup { core: end, role: format!("end{}", end.0), image: p.image(), entry: p.entry, source: None });
            }
        }
    }
    match b.clone().build() {
        Ok(_) => {
            // On threads, a chip each (up to 3): the one-thread outcome.
            let one = run_twice(b.clone());
            assert_eq!(run_once(b.threads(3)), one, "the board ran otherwise on threads");
        }
        Err(e) => panic!("a board the board file took was refused by the engine: {e}"),
    }
});
