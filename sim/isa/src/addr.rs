//! Addresses: the 9-bit decode into RAM, ROM and I/O, the 7-bit incrementer,
//! and the comm-port addresses.
//!
//! Heads up! read `ISA.md` §1.1–§1.2 (DB001 §2.2, §3) first.
//!
//! * 0x000–0x07F is RAM (64 words, mirrored once), 0x080–0x0FF ROM (mirrored),
//!   0x100–0x1FF I/O.
//! * Incrementing touches only the low 7 bits (0x03F → 0x040, 0x07F → 0x000)
//!   and never an I/O address.
//! * Port addresses decode generically: `sel = (addr ^ 0x155)`, bit 7 Right,
//!   6 Down, 5 Left, 4 Up, 3 io ([D] in ISA.md §1.2).

use std::fmt;

/// Bit 8 of an address: set for I/O space.
pub const IO_SPACE: u32 = 0x100;
/// The io control/status register.
pub const IO_REG: u16 = 0x15D;
/// The multiport-execute address every idle core jumps to (`rdlu`).
pub const RDLU: u16 = 0x1A5;

/// Where a 9-bit address lands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    /// RAM word 0..64.
    Ram(usize),
    /// ROM word 0..64.
    Rom(usize),
    /// The io register.
    Io,
    /// One or more comm ports.
    Ports(PortSet),
    /// An I/O address with no defined meaning (may hang the node, DB001 §2.4.3).
    Undefined(u16),
}

impl Region {
    /// Decode the low 9 bits of `addr`.
    /// RAM, where most accesses and nearly every fetch go, is told apart
    /// first, by one test of bits 7 and 8.
    #[inline(always)]
    pub const fn of(addr: u32) -> Region {
        let a = addr & 0x1FF;
        if a & 0x180 == 0 {
            Region::Ram((a & 0x3F) as usize)
        } else if a & IO_SPACE == 0 {
            Region::Rom((a & 0x3F) as usize)
        } else {
            let sel = a ^ 0x155;
            if sel == 0x008 {
                Region::Io
            } else if sel & 0x0F == 0 && sel & 0xF0 != 0 && sel & 0x100 == 0 {
                Region::Ports(PortSet((sel >> 4) as u8))
            } else {
                Region::Undefined(a as u16)
            }
        }
    }
}

/// The incremented form of `addr`: the low 7 bits count and wrap, every other
/// bit is kept, and an I/O address (bit 8 set) does not change (DB001 §2.2).
///
/// [U] For A, DB001 shows a 7-bit incrementer, so bits 7–17 are kept here; one
/// public simulator clears A's bits 10–17 instead (ISA.md §1.1).
pub const fn incr(addr: u32) -> u32 {
    if addr & IO_SPACE != 0 {
        addr
    } else {
        incr_memory(addr)
    }
}

/// [`incr`] of an address known to be in RAM or ROM (bit 8 clear): the
/// interpreter's fetch, or its memory read or write, has just told the
/// region apart.
#[inline(always)]
pub const fn incr_memory(addr: u32) -> u32 {
    (addr & !0x7F) | ((addr + 1) & 0x7F)
}

/// One of a core's four comm ports, by its F18A name (not a compass direction;
/// see [`crate::addr`] docs and ISA.md §1.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Port {
    /// `right`, 0x1D5.
    Right,
    /// `down`, 0x115.
    Down,
    /// `left`, 0x175.
    Left,
    /// `up`, 0x145.
    Up,
}

impl Port {
    /// All four, in the priority order a multiport read resolves in.
    pub const ALL: [Port; 4] = [Port::Right, Port::Down, Port::Left, Port::Up];

    /// Index 0..4 in [`Port::ALL`].
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Name as written in programs.
    pub const fn name(self) -> &'static str {
        match self {
            Port::Right => "right",
            Port::Down => "down",
            Port::Left => "left",
            Port::Up => "up",
        }
    }

    /// The single-port address.
    pub const fn addr(self) -> u16 {
        PortSet::single(self).addr()
    }
}

impl fmt::Display for Port {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of ports, as one multiport address selects them. Bit `i` is
/// `Port::ALL[i]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct PortSet(u8);

/// The ports of a [`PortSet`], highest bit (right) first: one step per port
/// in the set, not per port of the core.
#[derive(Clone, Copy, Debug)]
pub struct PortIter(u8);

impl Iterator for PortIter {
    type Item = Port;

    #[inline]
    fn next(&mut self) -> Option<Port> {
        if self.0 == 0 {
            return None;
        }
        let high = 7 - self.0.leading_zeros() as usize;
        self.0 &= !(1 << high);
        Some(Port::ALL[3 - high])
    }
}

impl PortSet {
    /// The set holding just `p`.
    pub const fn single(p: Port) -> PortSet {
        PortSet(1 << (3 - p as u8))
    }

    /// The set from bits R=8, D=4, L=2, U=1 (as `sel >> 4`).
    pub const fn from_bits(bits: u8) -> PortSet {
        PortSet(bits & 0xF)
    }

    /// The four bits (R=8, D=4, L=2, U=1).
    pub const fn bits(self) -> u8 {
        self.0
    }

    /// True when `p` is in the set.
    pub const fn contains(self, p: Port) -> bool {
        self.0 & PortSet::single(p).0 != 0
    }

    /// The ports in the set, in [`Port::ALL`] order.
    pub fn iter(self) -> PortIter {
        PortIter(self.0)
    }

    /// The port when the set holds exactly one. Computed, not matched: on the
    /// engine's hot path a branch on which port it is would mispredict.
    #[inline]
    pub const fn only(self) -> Option<Port> {
        if self.0.is_power_of_two() {
            Some(Port::ALL[3 - self.0.trailing_zeros() as usize])
        } else {
            None
        }
    }

    /// True when the set holds more than one port.
    pub const fn is_multi(self) -> bool {
        self.0.count_ones() > 1
    }

    /// The I/O address selecting exactly this set.
    pub const fn addr(self) -> u16 {
        (((self.0 as u16) << 4) ^ 0x155) | IO_SPACE as u16
    }

    /// Parse a port name: `right down left up`, the four-letter multiport
    /// form (`rdlu`, `r-l-`, `-d-u` …) or an arrayForth alias
    /// (`center top side corner`).
    pub fn from_name(name: &str) -> Option<PortSet> {
        match name {
            "right" => return Some(PortSet::single(Port::Right)),
            "down" => return Some(PortSet::single(Port::Down)),
            "left" => return Some(PortSet::single(Port::Left)),
            "up" => return Some(PortSet::single(Port::Up)),
            "center" => return Some(PortSet(0xF)),
            "top" => return Some(PortSet(0xE)),
            "side" => return Some(PortSet(0xD)),
            "corner" => return Some(PortSet(0xC)),
            _ => {}
        }
        let b = name.as_bytes();
        if b.len() != 4 {
            return None;
        }
        let mut bits = 0u8;
        for (i, (&c, letter)) in b.iter().zip(*b"rdlu").enumerate() {
            if c == letter {
                bits |= 8 >> i;
            } else if c != b'-' {
                return None;
            }
        }
        (bits != 0).then_some(PortSet(bits))
    }

    /// Name in the four-letter multiport form (`r---`, `rdlu`).
    pub fn name(self) -> String {
        let letters = *b"rdlu";
        (0..4)
            .map(|i| if self.0 & (8 >> i) != 0 { letters[i] as char } else { '-' })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn port_addresses_match_isa_md() {
        assert_eq!(Port::Right.addr(), 0x1D5);
        assert_eq!(Port::Down.addr(), 0x115);
        assert_eq!(Port::Left.addr(), 0x175);
        assert_eq!(Port::Up.addr(), 0x145);
        let table = [
            ("--lu", 0x165), ("-d-u", 0x105), ("-dl-", 0x135), ("-dlu", 0x125),
            ("r--u", 0x1C5), ("r-l-", 0x1F5), ("r-lu", 0x1E5), ("rd--", 0x195),
            ("rd-u", 0x185), ("rdl-", 0x1B5), ("rdlu", 0x1A5),
        ];
        for (name, addr) in table {
            let set = PortSet::from_name(name).unwrap();
            assert_eq!(set.addr(), addr, "{name}");
            assert_eq!(Region::of(addr as u32), Region::Ports(set), "{name}");
            assert_eq!(set.name(), name);
        }
        assert_eq!(PortSet::from_name("center").unwrap().addr(), RDLU);
        assert_eq!(PortSet::from_name("top").unwrap().addr(), 0x1B5);
        assert_eq!(PortSet::from_name("side").unwrap().addr(), 0x185);
        assert_eq!(PortSet::from_name("corner").unwrap().addr(), 0x195);
        assert_eq!(PortSet::from_name("----"), None);
        assert_eq!(PortSet::from_name("rxlu"), None);
    }

    #[test]
    fn port_sets_list_their_ports_in_priority_order() {
        for bits in 0..16 {
            let set = PortSet::from_bits(bits);
            let want: Vec<Port> = Port::ALL.into_iter().filter(|&p| set.contains(p)).collect();
            assert_eq!(set.iter().collect::<Vec<_>>(), want, "{}", set.name());
            assert_eq!(set.only(), (want.len() == 1).then(|| want[0]), "{}", set.name());
        }
    }

    #[test]
    fn regions_decode() {
        assert_eq!(Region::of(0x000), Region::Ram(0));
        assert_eq!(Region::of(0x07F), Region::Ram(63));
        assert_eq!(Region::of(0x080), Region::Rom(0));
        assert_eq!(Region::of(0x0FF), Region::Rom(63));
        assert_eq!(Region::of(0x15D), Region::Io);
        assert_eq!(Region::of(0x100), Region::Undefined(0x100));
        assert_eq!(Region::of(0x141), Region::Undefined(0x141), "data port has no handshake: not modelled");
        assert_eq!(Region::of(0x3_F000 | 0x0A9), Region::Rom(0x29), "only 9 bits decode");
    }

    #[test]
    fn increment_rules() {
        assert_eq!(incr(0x03F), 0x040);
        assert_eq!(incr(0x07F), 0x000);
        assert_eq!(incr(0x0BF), 0x0C0);
        assert_eq!(incr(0x0FF), 0x080);
        assert_eq!(incr(0x1D5), 0x1D5, "no increment in I/O space");
        assert_eq!(incr(0x27F), 0x200, "P9 kept");
        assert_eq!(incr(0x3FE7F), 0x3FE00, "A keeps bits 7-17");
    }
}
