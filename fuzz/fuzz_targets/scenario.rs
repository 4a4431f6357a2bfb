//! Fuzz target `scenario`: arbitrary bytes as a stereo or obstacle-avoidance
//! scenario, loaded with the repository's programs and placements in memory
//! and small image files in a private temporary folder, then built (no frame
//! is run). Inputs that would make large scenes, or read images outside that
//! folder, are skipped to keep executions fast and local.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_fuzz::MemFiles;
use s40_scenarios::stereo::{self, accuracy, interior_vs_reference};
use s40_scenarios::{reference, synthetic, Gray};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Pixels a synthetic scene may have (a 384 x 8 obstacle-avoidance pair fits).
const MAX_PIXELS: u64 = 4096;

/// The image folder: a 24 x 4 pair with truth, mask and reference, a PNG of
/// the left view, a pair too small for the window, an odd-sized view and a
/// file that is no image.
fn images() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("s40-fuzz-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot make {}: {e}", dir.display()));
        let scene = synthetic::default_scene(24, 4);
        let small = synthetic::default_scene(10, 3);
        let scaled = Gray { pixels: scene.disparity.pixels.iter().map(|p| p * 16).collect(), ..scene.disparity.clone() };
        let mask = Gray { pixels: (0..96).map(|i| (i % 3) as u8).collect(), width: 24, height: 4 };
        let files: [(&str, Vec<u8>); 10] = [
            ("left.pgm", scene.left.pgm()),
            ("right.pgm", scene.right.pgm()),
            ("gt.pgm", scaled.pgm()),
            ("mask.pgm", mask.pgm()),
            ("ref.pgm", scaled.pgm()),
            ("left.png", scene.left.png()),
            ("small-l.pgm", small.left.pgm()),
            ("small-r.pgm", small.right.pgm()),
            ("odd.pgm", Gray::new(25, 4).pgm()),
            ("junk.pgm", b"P5\n24 4\n255\nshort".to_vec()),
        ];
        for (name, bytes) in files {
            std::fs::write(dir.join(name), bytes).unwrap_or_else(|e| panic!("cannot write {name}: {e}"));
        }
        dir
    })
}

/// True when the loader may be given `v`: every synthetic scene is small and
/// every image name stays inside the image folder.
fn acceptable(v: &Value) -> bool {
    match v {
        Value::Object(map) => map.iter().all(|(k, x)| match (k.as_str(), x) {
            ("synthetic", Value::Object(s)) => {
                let dim = |key: &str| s.get(key).and_then(Value::as_u64);
                dim("width").zip(dim("height")).is_none_or(|(w, h)| w.saturating_mul(h) <= MAX_PIXELS)
            }
            ("files", Value::Object(f)) => f.values().all(|name| name.as_str().is_none_or(|n| !n.contains(['/', '\\']) && n != "..")),
            _ => acceptable(x),
        }),
        Value::Array(items) => items.iter().all(acceptable),
        _ => true,
    }
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if serde_json::from_str::<Value>(text).is_ok_and(|v| !acceptable(&v)) {
        return;
    }
    let files = MemFiles::repo();
    match stereo::load("scenario.json", text, images(), None, &files) {
        Ok(s) => {
            if let Err(e) = s.build() {
                let _ = e.to_string();
            }
            let expect = reference::stream(&s.left, &s.right, s.cost, s.disparities);
            let depth = reference::depth(&expect, s.left.width, s.left.height);
            let _ = accuracy(&s, &depth);
            let _ = interior_vs_reference(&s, &depth);
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
