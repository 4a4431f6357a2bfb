//! [`Word`]: one raw 18-bit machine word.
//!
//! Invariant: the value inside a `Word` is always below 2^18. Constructors either
//! reject ([`Word::new`]) or mask ([`Word::masked`]) anything wider, so no code
//! that holds a `Word` needs to mask again. A `Word` says nothing about whether it
//! is code or data; [`crate::Bundle::parse`] gives the decoded view of code.

use std::fmt;

/// One 18-bit word of RAM, ROM, a register or a port transfer.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Word(u32);

impl Word {
    /// Number of bits in a word.
    pub const BITS: u32 = 18;
    /// Mask of the 18 valid bits.
    pub const MASK: u32 = (1 << Self::BITS) - 1;
    /// Sign bit (bit 17).
    pub const SIGN: u32 = 1 << (Self::BITS - 1);
    /// The pattern every stored instruction word is XORed with (ISA.md §2).
    pub const XOR: u32 = 0x15555;
    /// The zero word.
    pub const ZERO: Word = Word(0);

    /// The word `value`, or `None` when it does not fit 18 bits.
    pub const fn new(value: u32) -> Option<Word> {
        if value <= Self::MASK {
            Some(Word(value))
        } else {
            None
        }
    }

    /// The low 18 bits of `value`.
    pub const fn masked(value: u32) -> Word {
        Word(value & Self::MASK)
    }

    /// A signed number in two's complement, or `None` when it needs more than
    /// 18 bits. Accepts −2^17 ..= 2^18 − 1, so both signed and unsigned
    /// spellings of a bit pattern are allowed.
    pub const fn from_i64(value: i64) -> Option<Word> {
        if value < -(Self::SIGN as i64) || value > Self::MASK as i64 {
            None
        } else {
            Some(Word((value as u32) & Self::MASK))
        }
    }

    /// The raw 18-bit value.
    pub const fn get(self) -> u32 {
        self.0
    }

    /// The value read as an 18-bit two's-complement number.
    pub const fn signed(self) -> i32 {
        ((self.0 << (32 - Self::BITS)) as i32) >> (32 - Self::BITS)
    }
}

impl fmt::Debug for Word {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Word(0x{:05X})", self.0)
    }
}

impl fmt::Display for Word {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "0x{:05X}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_rejects_wide_values() {
        assert_eq!(Word::new(0x3FFFF).map(Word::get), Some(0x3FFFF));
        assert_eq!(Word::new(0x40000), None);
        assert_eq!(Word::masked(0x40001).get(), 1);
    }

    #[test]
    fn signed_round_trip() {
        assert_eq!(Word::from_i64(-1).unwrap().get(), 0x3FFFF);
        assert_eq!(Word::from_i64(-1).unwrap().signed(), -1);
        assert_eq!(Word::from_i64(-131072).unwrap().get(), 0x20000);
        assert_eq!(Word::from_i64(-131073), None);
        assert_eq!(Word::from_i64(262144), None);
        assert_eq!(Word::masked(0x1FFFF).signed(), 131071);
    }
}
