//! Fuzz target `profile`: arbitrary bytes as a chip profile. An accepted
//! profile must serialise to JSON it accepts again with the same shape and
//! costs, and must build and run an empty chip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_engine::{ChipBuilder, ChipProfile};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match ChipProfile::from_json("profile.json", text) {
        Ok(p) => {
            let _ = p.cost_table();
            let json = serde_json::to_string(&p).unwrap_or_else(|e| panic!("accepted profile does not serialise: {e}"));
            let again = ChipProfile::from_json("again.json", &json).unwrap_or_else(|e| panic!("serialised profile refused: {e}\n{json}"));
            assert_eq!((again.grid, &again.io_cores, &again.serdes_cores, again.step_ps, again.classes), (p.grid, &p.io_cores, &p.serdes_cores, p.step_ps, p.classes));
            s40_fuzz::run_twice(ChipBuilder::new(p).step_limit(100));
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
