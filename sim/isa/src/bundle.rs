//! [`Bundle`]: the decoded form of an instruction word.
//!
//! Heads up! read `ISA.md` §2 (DB001 §2.3.1, §2.4.4) first.
//!
//! A word holds four slots: bits 17–13, 12–8, 7–3 (five bits each) and 2–0
//! (three bits: the top of a code whose low two bits are 0). The stored word is
//! the raw slot bits XOR 0x15555, except that an address field (everything
//! after a jump, call, next, if or -if) is stored un-encoded.
//!
//! Invariants:
//! * every 18-bit word parses to exactly one `Bundle`, and `parse` never fails
//!   or panics (dead slots after `;` or `ex` are kept as opcodes, so nothing is
//!   lost);
//! * every `Bundle` that [`Bundle::new`] accepts emits to a word that parses
//!   back to it: `parse(emit(b)) == b` and `emit(parse(w)) == w`.

use crate::opcode::Opcode;
use crate::word::Word;
use std::fmt;

mod field {
    /// Bit position of each slot's lowest bit.
    pub(super) const SHIFT: [u32; 4] = [13, 8, 3, 0];
    /// Address field width after a jump in slot 0, 1, 2: the raw field is
    /// everything below the opcode (13, 8, 3 bits), of which slot 0 uses the low 10.
    pub(super) const WIDTH: [u32; 3] = [13, 8, 3];
}

/// Why a bundle cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The opcode cannot be stored in slot 3 (its low two bits are not 0).
    NotInSlot3(Opcode),
    /// An address-taking opcode in slot 3, where no field fits.
    AddressInSlot3(Opcode),
    /// More than four slots, or slots after an address-taking opcode.
    TooManySlots,
    /// Fewer than four opcodes and no address opcode to end the word.
    TooFewSlots,
    /// The address field does not fit the bits the slot leaves.
    FieldTooWide {
        /// The slot the address opcode sits in.
        slot: usize,
        /// The field value asked for.
        field: u32,
    },
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::NotInSlot3(op) => write!(f, "`{op}` cannot go in slot 3 (only ; unext @p !p +* + dup . can)"),
            EncodeError::AddressInSlot3(op) => write!(f, "`{op}` takes an address and cannot go in slot 3"),
            EncodeError::TooManySlots => write!(f, "a word holds four slots, and nothing after an address"),
            EncodeError::TooFewSlots => write!(f, "a word needs four opcodes unless an address opcode ends it"),
            EncodeError::FieldTooWide { slot, field } => write!(
                f,
                "address 0x{field:X} does not fit the {} bits left after slot {slot}",
                field::WIDTH[*slot]
            ),
        }
    }
}

impl std::error::Error for EncodeError {}

/// A decoded instruction word: one to four opcodes, and the raw address field
/// when the last opcode takes one.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Bundle {
    ops: [Opcode; 4],
    len: u8,
    field: u16,
}

impl Bundle {
    /// A bundle of `ops`; `field` is the raw address field, used only when the
    /// last opcode takes an address (give 0 otherwise).
    pub fn new(ops: &[Opcode], field: u32) -> Result<Bundle, EncodeError> {
        let mut out = [Opcode::Nop; 4];
        for (slot, &op) in ops.iter().enumerate() {
            if slot >= 4 {
                return Err(EncodeError::TooManySlots);
            }
            if slot == 3 {
                if op.takes_address() {
                    return Err(EncodeError::AddressInSlot3(op));
                }
                if !op.fits_slot3() {
                    return Err(EncodeError::NotInSlot3(op));
                }
            }
            if op.takes_address() && slot + 1 != ops.len() {
                return Err(EncodeError::TooManySlots);
            }
            out[slot] = op;
        }
        let last = *ops.last().ok_or(EncodeError::TooFewSlots)?;
        let field = if last.takes_address() {
            let slot = ops.len() - 1;
            if field >> field::WIDTH[slot] != 0 {
                return Err(EncodeError::FieldTooWide { slot, field });
            }
            field as u16
        } else if ops.len() < 4 {
            return Err(EncodeError::TooFewSlots);
        } else {
            0
        };
        Ok(Bundle { ops: out, len: ops.len() as u8, field })
    }

    /// Decode a stored word. Never fails: see the module invariants.
    pub fn parse(word: Word) -> Bundle {
        let raw = word.get();
        let mut ops = Bundle::slot_opcodes(raw);
        for slot in 0..3 {
            if ops[slot].takes_address() {
                ops[slot + 1..].fill(Opcode::Nop);
                let field = raw & ((1 << field::WIDTH[slot]) - 1);
                return Bundle { ops, len: slot as u8 + 1, field: field as u16 };
            }
        }
        Bundle { ops, len: 4, field: 0 }
    }

    /// The opcode each of the four slots of stored word `raw` (18 bits) would
    /// hold, as the interpreter reads them: the slots after an address-taking
    /// opcode come out as whatever their address bits spell, and never run.
    #[inline(always)]
    pub fn slot_opcodes(raw: u32) -> [Opcode; 4] {
        let x = raw ^ Word::XOR;
        [
            Opcode::ALL[((x >> field::SHIFT[0]) & 0x1F) as usize],
            Opcode::ALL[((x >> field::SHIFT[1]) & 0x1F) as usize],
            Opcode::ALL[((x >> field::SHIFT[2]) & 0x1F) as usize],
            Opcode::ALL[((x & 0x7) << 2) as usize],
        ]
    }

    /// Encode to the stored word.
    pub fn emit(&self) -> Word {
        let mut x = 0u32;
        for (slot, op) in self.ops().iter().enumerate() {
            let code = op.code() as u32;
            x |= if slot == 3 { code >> 2 } else { code << field::SHIFT[slot] };
        }
        let enc = x ^ Word::XOR;
        match self.address_slot() {
            Some(slot) => {
                let mask = (1u32 << field::WIDTH[slot]) - 1;
                Word::masked((enc & !mask) | self.field as u32)
            }
            None => Word::masked(enc),
        }
    }

    /// The opcodes, in slot order.
    pub fn ops(&self) -> &[Opcode] {
        &self.ops[..self.len as usize]
    }

    /// The slot of the address-taking opcode that ends the word, if any.
    pub fn address_slot(&self) -> Option<usize> {
        let last = self.len as usize - 1;
        self.ops[last].takes_address().then_some(last)
    }

    /// The raw address field (0 when there is none).
    pub fn field(&self) -> u32 {
        self.field as u32
    }

    /// The destination P for an address opcode in `slot` when the incremented
    /// P is `p_next` (ISA.md §2): slot 0 replaces P's 10 bits; slot 1 replaces
    /// bits 7–0 and clears P8; slot 2 replaces bits 2–0 and clears P8. P9 is
    /// kept by slots 1 and 2.
    pub const fn destination(slot: usize, field: u32, p_next: u32) -> u32 {
        match slot {
            0 => field & 0x3FF,
            1 => (p_next & 0x200) | (field & 0xFF),
            _ => (p_next & 0x2F8) | (field & 0x7),
        }
    }

    /// The field that makes an address opcode in `slot` reach `dest` from
    /// incremented P `p_next`, or `None` when it cannot.
    pub const fn field_for(slot: usize, dest: u32, p_next: u32) -> Option<u32> {
        let field = match slot {
            0 => dest,
            1 => dest & 0xFF,
            _ => dest & 0x7,
        };
        if slot < 3 && Bundle::destination(slot, field, p_next) == dest {
            Some(field)
        } else {
            None
        }
    }
}

impl fmt::Debug for Bundle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Bundle({self})")
    }
}

/// Disassembly syntax, which the assembler reads back: `{ @p dup . + }` or
/// `{ dup call 0x12 }`.
impl fmt::Display for Bundle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("{")?;
        for op in self.ops() {
            write!(f, " {op}")?;
        }
        if self.address_slot().is_some() {
            write!(f, " 0x{:02X}", self.field)?;
        }
        f.write_str(" }")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use Opcode::*;

    #[test]
    fn isa_md_constants() {
        let ret = Bundle::parse(Word::masked(0x15555));
        assert_eq!(ret.ops()[0], Ret);
        let nops = Bundle::parse(Word::masked(0x2C9B2));
        assert_eq!(nops.ops(), [Nop; 4]);
        assert_eq!(nops.emit().get(), 0x2C9B2);
        let warm = Bundle::parse(Word::masked(0x134A9));
        assert_eq!(warm.ops(), [Call]);
        assert_eq!(Bundle::destination(0, warm.field(), 0), 0x0A9);
        assert_eq!(Bundle::new(&[Call], 0x0A9).unwrap().emit().get() & 0x3FF, 0x0A9);
    }

    #[test]
    fn slot3_restriction() {
        assert_eq!(Bundle::new(&[Nop, Nop, Nop, Drop], 0), Err(EncodeError::NotInSlot3(Drop)));
        assert_eq!(Bundle::new(&[Nop, Nop, Nop, Jump], 0), Err(EncodeError::AddressInSlot3(Jump)));
        assert!(Bundle::new(&[Nop, Nop, Nop, Unext], 0).is_ok());
        assert_eq!(Bundle::new(&[Nop, Nop], 0), Err(EncodeError::TooFewSlots));
    }

    #[test]
    fn field_widths() {
        assert!(Bundle::new(&[Jump], 0x1FFF).is_ok());
        assert_eq!(Bundle::new(&[Jump], 0x2000), Err(EncodeError::FieldTooWide { slot: 0, field: 0x2000 }));
        assert_eq!(Bundle::new(&[Dup, Jump], 0x100), Err(EncodeError::FieldTooWide { slot: 1, field: 0x100 }));
        assert_eq!(Bundle::new(&[Dup, Dup, Jump], 0x8), Err(EncodeError::FieldTooWide { slot: 2, field: 8 }));
    }

    #[test]
    fn destinations_follow_slot_rules() {
        assert_eq!(Bundle::destination(0, 0x2D5, 0x011), 0x2D5, "slot 0 may set P9");
        assert_eq!(Bundle::destination(1, 0x12, 0x211), 0x212, "slot 1 keeps P9");
        assert_eq!(Bundle::destination(1, 0x12, 0x111), 0x012, "slot 1 clears P8");
        assert_eq!(Bundle::destination(2, 0x5, 0x01A), 0x01D, "slot 2 replaces 3 bits");
        assert_eq!(Bundle::field_for(2, 0x20, 0x01A), None, "slot 2 cannot leave its 8-word block");
        assert_eq!(Bundle::field_for(1, 0x1A5, 0x01A), None, "slot 1 cannot reach I/O");
        assert_eq!(Bundle::field_for(0, 0x1A5, 0x01A), Some(0x1A5));
    }

    fn any_bundle() -> impl Strategy<Value = Bundle> {
        let op = (0u8..32).prop_map(|c| Opcode::from_code(c).unwrap());
        (proptest::collection::vec(op, 1..=4), 0u32..0x2000).prop_filter_map("valid", |(ops, field)| {
            let n = ops.iter().position(|o| o.takes_address()).map_or(ops.len(), |i| i + 1);
            let ops = &ops[..n];
            let width = [13, 8, 3, 0][ops.len() - 1];
            Bundle::new(ops, field & ((1u32 << width) - 1)).ok()
        })
    }

    proptest! {
        #[test]
        fn parse_emit_round_trip(b in any_bundle()) {
            prop_assert_eq!(Bundle::parse(b.emit()), b);
        }

        #[test]
        fn emit_parse_round_trip(w in 0u32..(1 << 18)) {
            prop_assert_eq!(Bundle::parse(Word::masked(w)).emit().get(), w);
        }
    }
}
