//! Fuzz target `runfile`: arbitrary bytes as a run file, loaded with the
//! repository's programs and small profiles in memory, built, and run (with
//! a small step limit) twice to the same result.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_fuzz::{run_twice, MemFiles};
use s40_mapping::load_run;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let files = MemFiles::repo();
    match load_run("run.json", text, &files) {
        Ok(run) => {
            if let Err(e) = run.build() {
                let _ = e.to_string();
            }
            run_twice(run.builder.clone().step_limit(2_000));
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
