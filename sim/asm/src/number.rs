//! Numbers as the dialect spells them: [`parse_number`], and the range each
//! use of a number must fit.
//!
//! A number is decimal (`42`), hex (`0x2A`, `0X2a`) or binary (`0b101010`,
//! `0B101010`), with an optional leading `-` (`-0x5` is −5). Nothing else is a
//! number: no `+` sign, no sign after the prefix, no empty digits.
//!
//! Every number or caller's constant is checked against the range of its use,
//! so no value is ever cut to fit: a literal, a data word or an `[if]` test
//! must be one 18-bit word, −2^17 ..= 2^18 − 1, signed or unsigned spelling
//! ([`s40_isa::Word::from_i64`]); the narrower uses have the ranges below.

use crate::program::RAM_WORDS;
use std::ops::RangeInclusive;

/// A `jump` or `call` target: the 10-bit address a slot-0 field holds (ISA.md §2).
pub(crate) const TARGET: RangeInclusive<i64> = 0..=0x3FF;

/// The address field written in a `{ … }` word: at most the 13 bits a
/// slot-0 jump leaves (the slot's own width is checked when the word is built).
pub(crate) const FIELD: RangeInclusive<i64> = 0..=0x1FFF;

/// An `org` address: a word of RAM.
pub(crate) const ORG: RangeInclusive<i64> = 0..=RAM_WORDS as i64 - 1;

/// A `zeros` count: at most every word of RAM.
pub(crate) const ZEROS: RangeInclusive<i64> = 0..=RAM_WORDS as i64;

/// Sign, radix and digits of `text` when it is spelled as a number.
fn spelling(text: &str) -> Option<(bool, u32, &str)> {
    let (neg, body) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    let (radix, digits) = if let Some(hex) = body.strip_prefix("0x").or_else(|| body.strip_prefix("0X")) {
        (16, hex)
    } else if let Some(bin) = body.strip_prefix("0b").or_else(|| body.strip_prefix("0B")) {
        (2, bin)
    } else {
        (10, body)
    };
    let all_digits = !digits.is_empty() && digits.chars().all(|c| c.is_digit(radix));
    all_digits.then_some((neg, radix, digits))
}

/// True when `text` is spelled as a number (see the module docs), whether or
/// not its value fits an `i64`.
pub(crate) fn is_number(text: &str) -> bool {
    spelling(text).is_some()
}

/// The value of `text` as the dialect reads a number: decimal, `0x`/`0X` hex
/// or `0b`/`0B` binary, with an optional leading `-`; `parse_number("-0x5")`
/// is `Some(-5)`. `None` when `text` is not a number, or when its magnitude
/// exceeds `i64::MAX`. The value is not range-checked: each use has its own
/// range (an 18-bit word, a 10-bit jump target, …), which the assembler
/// checks where the number is used. Callers that take numbers for the
/// assembler (command-line constants, say) parse them with this function so
/// they accept exactly what source text accepts.
pub fn parse_number(text: &str) -> Option<i64> {
    let (neg, radix, digits) = spelling(text)?;
    let v = i64::from_str_radix(digits, radix).ok()?;
    Some(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spellings_of_numbers() {
        assert_eq!(parse_number("42"), Some(42));
        assert_eq!(parse_number("-0x5"), Some(-5));
        assert_eq!(parse_number("0X1f"), Some(31));
        assert_eq!(parse_number("0b101"), Some(5));
        assert_eq!(parse_number("-0B11"), Some(-3));
        assert_eq!(parse_number("4294967296"), Some(1 << 32));
        assert_eq!(parse_number("-9223372036854775807"), Some(-i64::MAX));
    }

    #[test]
    fn what_is_not_a_number() {
        for text in ["", "-", "0x", "0b", "+5", "0x+5", "0x-5", "-0x-5", "--5", "0b2", "1e3", "2*", "2/", "-if", "0xg"] {
            assert_eq!(parse_number(text), None, "{text}");
            assert!(!is_number(text), "{text}");
        }
    }

    #[test]
    fn too_large_for_i64_is_still_spelled_as_a_number() {
        assert_eq!(parse_number("9223372036854775808"), None);
        assert!(is_number("9223372036854775808"));
        assert!(is_number("-0xFFFFFFFFFFFFFFFFFF"));
    }
}
