//! Fuzz target `placement`: arbitrary bytes as a placement, loaded (through
//! `load_any`, which must pick the placement loader for an object with
//! `roles` and no `kind`) with the repository's
//! programs and small profiles in memory, mapped, built, and run (with a small
//! step limit) twice to the same result.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_fuzz::{run_twice, MemFiles};
use s40_mapping::{grid_map, load_any, load_placement, FileKind, InputFile};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let files = MemFiles::repo();
    let direct = load_placement("placement.json", text, &files);
    // An object with `roles` and no `kind` is a placement; one with `kind` is a scenario.
    if let Some(input) = InputFile::parse("placement.json", text.to_string()).ok().filter(|i| i.kind() == FileKind::Placement) {
        let any = load_any(&input, &files);
        assert_eq!(any.as_ref().map(|r| &r.roles).map_err(|e| e.to_string()), direct.as_ref().map(|r| &r.roles).map_err(|e| e.to_string()));
    }
    match direct {
        Ok(run) => {
            let _ = grid_map(run.builder.profile(), &run);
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
