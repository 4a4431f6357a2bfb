//! Warnings: code that assembles but may not run as written. Today there is
//! one, the F18A carry timing hazard, and this module owns its rule.
//!
//! ISA.md §3 "Timing hazard rule" (DB001 §2.3.3, §2.4.2): `+` and `+*` need
//! the previously executed opcode to have left S, T and P9 unchanged, else the
//! carry may have rippled only about 9 bits; a `+` (not `+*`) in slot 3 is
//! exempt, because the fetch of the next word stretches its time.
//!
//! What the packer checks, exactly: a `+` in slot 1 or 2, or a `+*` in
//! slot 1, 2 or 3, whose previous slot in the same word holds an opcode that
//! may change S, T or P9. Only `.` (nothing) and `unext` (R only) leave all
//! three alone; every other opcode that can precede another in a word pushes,
//! pops or rewrites T (DB001 Fig. 3), and `;`, `ex` and the address opcodes
//! end the word, so no opcode after them runs.
//!
//! Slot 0 is checked where the word before runs into it: a `+` or `+*` in
//! slot 0 of a word whose preceding code word (past its literals) ends, in
//! slot 3, with an opcode that may change S, T or P9, which is then the
//! opcode executed before it whenever the code falls into the word. A word
//! entered only by a jump, a call's return or `unext` is settled by that
//! control opcode; what a jump does to P9 the assembler cannot tell, so the
//! run-time check (`s40_core::HazardCheck`) is the complete one. These sites
//! are warned about, never fixed: the `.` would go into the word before.

use s40_isa::Opcode;
use std::fmt;
use thiserror::Error;

/// What a warning is about.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum AsmWarningKind {
    /// A `+` or `+*` right after an opcode that changes its inputs.
    #[error(
        "`{op}` right after `{after}` in the same word: the carry may not ripple (F18A timing hazard); put `.` before it"
    )]
    CarryHazard {
        /// The `+` or `+*`.
        op: Opcode,
        /// The opcode in the slot before it.
        after: Opcode,
    },
    /// A `+` or `+*` in slot 0 that the word before runs into, after an
    /// opcode that changes its inputs.
    #[error(
        "`{op}` at the start of a word the word before runs into, right after its `{after}`: the carry may not ripple (F18A timing hazard); put `.` before it"
    )]
    CarryHazardAcross {
        /// The `+` or `+*`.
        op: Opcode,
        /// The last opcode of the word before.
        after: Opcode,
    },
}

/// One warning with its place in the source and in the image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AsmWarning {
    /// The file (as the caller named it).
    pub file: String,
    /// Line and column, 1-based, of the token the warning is about.
    pub at: (u32, u32),
    /// Address of the word it concerns.
    pub addr: usize,
    /// Slot of that word.
    pub slot: usize,
    /// What it is about.
    pub kind: AsmWarningKind,
}

/// `file:line:col: message`, as [`crate::AsmError`] prints.
impl fmt::Display for AsmWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (line, col) = self.at;
        write!(f, "{}:{line}:{col}: {}", self.file, self.kind)
    }
}

/// True when `op` leaves S, T and P9 as they were.
const fn keeps_adder_inputs(op: Opcode) -> bool {
    matches!(op, Opcode::Nop | Opcode::Unext)
}

/// The kind of hazard when `op` sits in `slot` of a word right after `prev`
/// (see the module docs for the rule), or `None` when there is none.
pub(crate) fn carry_hazard(prev: Opcode, op: Opcode, slot: usize) -> Option<AsmWarningKind> {
    let needs_settled_inputs = match op {
        Opcode::Add => slot < 3,
        Opcode::MulStep => true,
        _ => false,
    };
    let hazard = slot > 0 && needs_settled_inputs && !keeps_adder_inputs(prev) && !prev.ends_word();
    hazard.then_some(AsmWarningKind::CarryHazard { op, after: prev })
}

/// The hazard when `op` opens a word (slot 0) that code falls into from a
/// word whose opcodes are `before` (slot by slot), or `None`.
pub(crate) fn carry_hazard_across(before: [Opcode; 4], op: Opcode) -> Option<AsmWarningKind> {
    // A word that ends early (a jump, a call, a return, `if`...) reaches the
    // next word, if at all, through that control opcode, which is settled.
    if before.iter().any(|o| o.ends_word()) || !matches!(op, Opcode::Add | Opcode::MulStep) {
        return None;
    }
    let after = before[3];
    (!keeps_adder_inputs(after)).then_some(AsmWarningKind::CarryHazardAcross { op, after })
}

#[cfg(test)]
mod tests {
    use super::*;
    use Opcode::*;

    #[test]
    fn only_nop_and_unext_keep_the_adder_inputs() {
        let safe: Vec<Opcode> = Opcode::ALL.into_iter().filter(|&p| carry_hazard(p, Add, 1).is_none()).collect();
        assert_eq!(safe, [Ret, Ex, Jump, Call, Unext, Next, If, MinusIf, Nop]);
    }

    #[test]
    fn slot_rules() {
        assert!(carry_hazard(TwoStar, Add, 0).is_none(), "slot 0 is not checked");
        assert!(carry_hazard(TwoStar, Add, 2).is_some());
        assert!(carry_hazard(TwoStar, Add, 3).is_none(), "`+` in slot 3 is exempt");
        assert!(carry_hazard(Dup, MulStep, 3).is_some(), "`+*` in slot 3 is not");
        assert!(carry_hazard(Dup, Drop, 1).is_none());
    }

    #[test]
    fn across_a_word_only_a_full_word_before_counts() {
        assert!(carry_hazard_across([Dup, Dup, Dup, Dup], Add).is_some());
        assert!(carry_hazard_across([Dup, Dup, Dup, Dup], MulStep).is_some());
        assert!(carry_hazard_across([Dup, Nop, Nop, Nop], Add).is_none(), "padded with `.`");
        assert!(carry_hazard_across([Dup, Dup, Unext, Nop], Add).is_none());
        assert!(carry_hazard_across([Dup, Next, Nop, Nop], Add).is_none(), "reached through `next`");
        assert!(carry_hazard_across([Dup, Dup, Dup, Dup], Drop).is_none());
    }

    #[test]
    fn message_names_both_opcodes() {
        let w = AsmWarning {
            file: "t.fs".into(),
            at: (1, 8),
            addr: 0,
            slot: 2,
            kind: carry_hazard(TwoStar, Add, 2).unwrap(),
        };
        assert_eq!(
            w.to_string(),
            "t.fs:1:8: `+` right after `2*` in the same word: the carry may not ripple (F18A timing hazard); put `.` before it"
        );
    }
}
