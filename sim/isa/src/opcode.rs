//! The opcode table: the one place the 32 opcodes are defined.
//!
//! Heads up! read `ISA.md` §3 (DB001 §2.3.3–2.3.5, Fig. 3) first.
//!
//! `isa!` emits [`Opcode`] with its code, DB001 name, old colorForth name,
//! [`Class`] (which picks its cost in a chip profile) and whether it carries an
//! address field. Slot-3 legality is not a column: DB001 §2.3.1 defines it as
//! "the low two bits of the code are 0", and [`Opcode::fits_slot3`] computes
//! exactly that; a test checks it against ISA.md's list of eight.

use std::fmt;

/// Cost class of an opcode: a chip profile gives each class a duration and an
/// energy (ISA.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Class {
    /// Register, stack and arithmetic opcodes (0x10–0x1F): ≈1.5 ns.
    Alu,
    /// Memory and port reads and writes (0x08–0x0F): ≈5.1 ns.
    Memory,
    /// Control transfers, including the fetch of the new word: ≈5.1 ns.
    Control,
    /// `unext`, the in-word loop: ≈2.0 ns.
    Unext,
}

impl Class {
    /// Every class, in table order.
    pub const ALL: [Class; 4] = [Class::Alu, Class::Memory, Class::Control, Class::Unext];

    /// Position in [`Class::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name used in chip profiles.
    pub const fn name(self) -> &'static str {
        match self {
            Class::Alu => "alu",
            Class::Memory => "memory",
            Class::Control => "control",
            Class::Unext => "unext",
        }
    }
}

macro_rules! isa {
    ($( $variant:ident = $code:literal, $name:literal, $old:literal, $class:ident, $addr:literal, $doc:literal; )*) => {
        /// One of the 32 five-bit opcodes (ISA.md §3).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[repr(u8)]
        pub enum Opcode {
            $( #[doc = $doc] $variant = $code, )*
        }

        impl Opcode {
            /// Every opcode, in code order (index = code).
            pub const ALL: [Opcode; 32] = [$(Opcode::$variant),*];

            /// The five-bit code.
            pub const fn code(self) -> u8 {
                self as u8
            }

            /// DB001 name, as the assembler and disassembler spell it.
            pub const fn name(self) -> &'static str {
                match self { $(Opcode::$variant => $name,)* }
            }

            /// Old arrayForth/colorForth name where DB001 renamed the opcode.
            pub const fn old_name(self) -> Option<&'static str> {
                match self { $(Opcode::$variant => if $old.is_empty() { None } else { Some($old) },)* }
            }

            /// Cost class.
            pub const fn class(self) -> Class {
                match self { $(Opcode::$variant => Class::$class,)* }
            }

            /// True for jump, call, next, if and -if: the rest of the word is
            /// their address field (ISA.md §2).
            pub const fn takes_address(self) -> bool {
                match self { $(Opcode::$variant => $addr,)* }
            }

            /// One-line description (for `s40 isa` and the docs).
            pub const fn summary(self) -> &'static str {
                match self { $(Opcode::$variant => $doc,)* }
            }
        }
    };
}

isa! {
    Ret    = 0x00, ";",     "",     Control, false, "P<-R, pop R; ends the word";
    Ex     = 0x01, "ex",    "",     Control, false, "swap P and R; ends the word";
    Jump   = 0x02, "jump",  "",     Control, true,  "P<-address field";
    Call   = 0x03, "call",  "",     Control, true,  "push P to R, P<-address field";
    Unext  = 0x04, "unext", "",     Unext,   false, "R=0: pop R, go on; else R-1 and restart the word at slot 0";
    Next   = 0x05, "next",  "",     Control, true,  "R=0: pop R, next word; else R-1 and jump";
    If     = 0x06, "if",    "",     Control, true,  "jump if T=0 (T not popped)";
    MinusIf= 0x07, "-if",   "",     Control, true,  "jump if T17=0 (T not popped)";
    FetchP = 0x08, "@p",    "",     Memory,  false, "push [P], P+1";
    FetchPlus = 0x09, "@+", "",     Memory,  false, "push [A], A+1";
    FetchB = 0x0A, "@b",    "",     Memory,  false, "push [B]";
    Fetch  = 0x0B, "@",     "",     Memory,  false, "push [A]";
    StoreP = 0x0C, "!p",    "",     Memory,  false, "[P]<-T, pop, P+1";
    StorePlus = 0x0D, "!+", "",     Memory,  false, "[A]<-T, pop, A+1";
    StoreB = 0x0E, "!b",    "",     Memory,  false, "[B]<-T, pop";
    Store  = 0x0F, "!",     "",     Memory,  false, "[A]<-T, pop";
    MulStep= 0x10, "+*",    "",     Alu,     false, "multiply step on T:A with S";
    TwoStar= 0x11, "2*",    "",     Alu,     false, "T<-T<<1 (logical)";
    TwoSlash=0x12, "2/",    "",     Alu,     false, "T<-T>>1 (arithmetic)";
    Inv    = 0x13, "inv",   "-",    Alu,     false, "T<-~T";
    Add    = 0x14, "+",     "",     Alu,     false, "T<-S+T, pop (plus carry when P9=1)";
    And    = 0x15, "and",   "",     Alu,     false, "T<-S&T, pop";
    Xor    = 0x16, "xor",   "or",   Alu,     false, "T<-S^T, pop";
    Drop   = 0x17, "drop",  "",     Alu,     false, "T<-S, pop";
    Dup    = 0x18, "dup",   "",     Alu,     false, "push T";
    FromR  = 0x19, "r>",    "pop",  Alu,     false, "push R, pop R";
    Over   = 0x1A, "over",  "",     Alu,     false, "push S";
    A      = 0x1B, "a",     "",     Alu,     false, "push A";
    Nop    = 0x1C, ".",     "",     Alu,     false, "nothing";
    ToR    = 0x1D, ">r",    "push", Alu,     false, "push T to R, pop";
    BStore = 0x1E, "b!",    "",     Alu,     false, "B<-T (low 9 bits), pop";
    AStore = 0x1F, "a!",    "",     Alu,     false, "A<-T, pop";
}

impl Opcode {
    /// The opcode with five-bit `code`, or `None` above 0x1F.
    pub const fn from_code(code: u8) -> Option<Opcode> {
        if code < 32 {
            Some(Opcode::ALL[code as usize])
        } else {
            None
        }
    }

    /// The opcode spelled `name` (DB001 name or old name).
    pub fn from_name(name: &str) -> Option<Opcode> {
        Opcode::ALL
            .into_iter()
            .find(|op| op.name() == name || op.old_name() == Some(name))
    }

    /// True when the opcode can sit in slot 3, which stores only the code's
    /// top three bits (DB001 §2.3.1): the low two bits must be 0.
    pub const fn fits_slot3(self) -> bool {
        self.code() & 0b11 == 0
    }

    /// True for `;` and `ex`, which drop the rest of the word (DB001 §2.3.1).
    pub const fn ends_word(self) -> bool {
        matches!(self, Opcode::Ret | Opcode::Ex) || self.takes_address()
    }
}

impl fmt::Display for Opcode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_codes_are_their_index() {
        for (i, op) in Opcode::ALL.iter().enumerate() {
            assert_eq!(op.code() as usize, i, "{op}");
            assert_eq!(Opcode::from_code(i as u8), Some(*op));
        }
        assert_eq!(Opcode::from_code(32), None);
    }

    #[test]
    fn names_round_trip_and_are_unique() {
        for op in Opcode::ALL {
            assert_eq!(Opcode::from_name(op.name()), Some(op));
            if let Some(old) = op.old_name() {
                assert_eq!(Opcode::from_name(old), Some(op));
            }
        }
        assert_eq!(Opcode::from_name("or"), Some(Opcode::Xor));
        assert_eq!(Opcode::from_name("-"), Some(Opcode::Inv));
        assert_eq!(Opcode::from_name("nosuch"), None);
    }

    #[test]
    fn slot3_holds_exactly_isa_md_eight() {
        let legal: Vec<&str> = Opcode::ALL
            .into_iter()
            .filter(|op| op.fits_slot3())
            .map(Opcode::name)
            .collect();
        assert_eq!(legal, [";", "unext", "@p", "!p", "+*", "+", "dup", "."]);
    }

    #[test]
    fn classes_follow_code_ranges() {
        for op in Opcode::ALL {
            let expect = match op.code() {
                0x04 => Class::Unext,
                0x00..=0x07 => Class::Control,
                0x08..=0x0F => Class::Memory,
                _ => Class::Alu,
            };
            assert_eq!(op.class(), expect, "{op}");
        }
    }
}
