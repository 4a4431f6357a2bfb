//! Fuzz target `asm`: arbitrary UTF-8 source through the assembler. A refusal
//! must print; a program must list, and its image must disassemble to source
//! that assembles back to the same image.
#![no_main]

use libfuzzer_sys::fuzz_target;
use s40_asm::{assemble, disassemble, Symbols};
use s40_isa::Port;
use std::collections::BTreeMap;

fn symbols() -> Symbols {
    let constants = BTreeMap::from([
        ("n".to_string(), 3),
        ("len".to_string(), 55),
        ("rounds".to_string(), 54),
        ("neg".to_string(), -7),
        ("big".to_string(), 1 << 40),
    ]);
    let ports = BTreeMap::from([
        ("in".to_string(), Port::Left.addr()),
        ("out".to_string(), Port::Right.addr()),
        ("succ".to_string(), Port::Up.addr()),
    ]);
    Symbols { constants, ports }
}

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    match assemble("fuzz.fs", src, &symbols()) {
        Ok(p) => {
            let _ = p.listing();
            for addr in 0..p.size() as u16 {
                let _ = p.line_of(addr);
            }
            let image = p.image();
            let text = disassemble(&image);
            let again = assemble("disasm.fs", &text, &Symbols::default())
                .unwrap_or_else(|e| panic!("disassembly of an assembled program is refused: {e}\n{text}"));
            assert_eq!(again.image(), image, "disassembly does not assemble back to the image\n{text}");
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
