//! Fuzz target `image`: arbitrary bytes as an image file through
//! `Gray::read` (PGM and PNG). A decoded image must have width x height
//! pixels, and must read back the same from the PGM and PNG it writes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_scenarios::Gray;
use std::path::PathBuf;
use std::sync::OnceLock;

/// This process's scratch file (one fuzz job writes it at a time).
fn scratch() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| std::env::temp_dir().join(format!("s40-fuzz-image-{}", std::process::id())))
}

fn read_bytes(bytes: &[u8]) -> Result<Gray, s40_scenarios::ScenarioError> {
    std::fs::write(scratch(), bytes).unwrap_or_else(|e| panic!("cannot write {}: {e}", scratch().display()));
    Gray::read(scratch())
}

fuzz_target!(|data: &[u8]| {
    match read_bytes(data) {
        Ok(g) => {
            assert_eq!(g.pixels.len(), g.width * g.height, "{}x{} image with {} pixels", g.width, g.height, g.pixels.len());
            let pgm = read_bytes(&g.pgm()).unwrap_or_else(|e| panic!("written PGM refused: {e}"));
            assert_eq!(pgm, g, "PGM round trip changed the image");
            let png = read_bytes(&g.png()).unwrap_or_else(|e| panic!("written PNG refused: {e}"));
            assert_eq!(png, g, "PNG round trip changed the image");
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
