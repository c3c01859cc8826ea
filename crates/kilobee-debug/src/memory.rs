//! A robot's memory as the debugger shows it: for a C program its own
//! globals and statics by name (from the shared library's ELF symbol table,
//! which kilobee-kilolib reads on load: object symbols in `.data` through
//! `.bss`) with their values, and its Kilombo user data (`*mydata`) as
//! bytes; for the Rust bee its decision state; for a walker its walk.

use kilobee_kilobots::bee::Bee;
use kilobee_kilobots::walk::Walk;
use kilobee_kilolib::program::CRobot;
use serde::Serialize;

use crate::robot::Robot;

/// One variable of a C program and its value in one robot's memory.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Global {
    /// Its name in the program (a static's name as the compiler emits it).
    pub name: String,
    /// Its size, bytes.
    pub size: usize,
    /// Its bytes in memory order, as hex.
    pub hex: String,
    /// Read as a little-endian unsigned integer (sizes 1, 2 and 4).
    pub unsigned: Option<u64>,
    /// Read as a little-endian two's complement integer (sizes 1, 2 and 4).
    pub signed: Option<i64>,
    /// A C string (a `char` array): the printable ASCII text up to the
    /// first NUL, when every byte before it is printable and there is one;
    /// only for sizes other than 1, 2 and 4 (those read as integers), and
    /// never for `mydata` (a struct).
    pub text: Option<String>,
}

impl Global {
    /// The variable `name` of `size` bytes holding `bytes`.
    pub fn new(name: &str, bytes: &[u8]) -> Self {
        let hex = bytes.iter().map(|b| format!("{b:02x}")).collect();
        let (unsigned, signed) = match *bytes {
            [a] => (Some(u64::from(a)), Some(i64::from(a as i8))),
            [a, b] => {
                let v = u16::from_le_bytes([a, b]);
                (Some(u64::from(v)), Some(i64::from(v as i16)))
            }
            [a, b, c, d] => {
                let v = u32::from_le_bytes([a, b, c, d]);
                (Some(u64::from(v)), Some(i64::from(v as i32)))
            }
            _ => (None, None),
        };
        let text = match unsigned {
            Some(_) => None,
            None => {
                let s = bytes.iter().position(|&b| b == 0).map(|end| &bytes[..end]);
                s.filter(|s| !s.is_empty() && s.iter().all(|b| (0x20..0x7f).contains(b)))
                    .map(|s| String::from_utf8_lossy(s).into_owned())
            }
        };
        Global { name: name.to_string(), size: bytes.len(), hex, unsigned, signed, text }
    }

    /// Kilombo's user data: a struct, never read as text.
    fn user_data(name: &str, bytes: &[u8]) -> Self {
        Global { text: None, ..Global::new(name, bytes) }
    }

    /// Whether the variable holds `value`, read unsigned or signed.
    pub fn holds(&self, value: i64) -> bool {
        self.signed == Some(value) || self.unsigned.is_some_and(|u| i64::try_from(u) == Ok(value))
    }
}

/// Whether a variable of the library is the program's own, not the C
/// runtime's or the host runtime's: kilolib's and Kilombo's variables
/// (`kilo_*`, `mydata`), kilobee's host (`kilobee_*`) and the compiler's
/// (`completed.0`, names starting with `_`) are left out.
pub fn own(name: &str) -> bool {
    !(name.starts_with("kilo_")
        || name.starts_with("kilobee_")
        || name.starts_with('_')
        || name.starts_with("completed.")
        || name == "mydata")
}

/// The program's own variables in robot `c`'s memory, in address order,
/// then its user data as `mydata` (Kilombo's `*mydata`) when it has one.
///
/// # Complexity
///
/// O(bytes of the program's variables).
pub fn globals(c: &CRobot) -> Vec<Global> {
    let mut out: Vec<Global> = c
        .program()
        .variables()
        .iter()
        .filter(|(name, size)| *size > 0 && own(name))
        .filter_map(|(name, _)| c.global(name).map(|bytes| Global::new(name, &bytes)))
        .collect();
    let userdata = c.userdata();
    if !userdata.is_empty() {
        out.push(Global::user_data("mydata", &userdata));
    }
    out
}

/// Robot `c`'s variable `name`: one of [`globals`], or byte `k` of its user
/// data as `mydata[k]`.
pub fn global(c: &CRobot, name: &str) -> Option<Global> {
    if let Some(k) = name.strip_prefix("mydata[").and_then(|r| r.strip_suffix(']')) {
        let k: usize = k.trim().parse().ok()?;
        return c.userdata().get(k).map(|&b| Global::new(name, &[b]));
    }
    if name == "mydata" {
        let userdata = c.userdata();
        return (!userdata.is_empty()).then(|| Global::user_data(name, &userdata));
    }
    own(name).then(|| c.global(name).map(|bytes| Global::new(name, &bytes))).flatten()
}

/// What a robot's controller holds, as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Memory {
    /// The Rust bee's decision state.
    Bee {
        /// 0 uncommitted, `j` dancing for site `j`.
        site: u8,
        /// Windows left in a fixed dance.
        windows_left: u32,
        /// Loops until the next window boundary.
        loops_to_boundary: u64,
        /// Distinct robots heard this window and the state each advertised.
        heard: Vec<(u32, u8)>,
        /// The dancer's walk: its leg and loops left in it.
        walk: String,
    },
    /// A walker's walk.
    Walk {
        /// Its leg and loops left in it.
        walk: String,
    },
    /// A C program's variables.
    C {
        /// The program's own globals and statics, then `mydata`.
        globals: Vec<Global>,
    },
}

fn walk_text(w: &Walk) -> String {
    format!("{:?}, {} loops left", w.leg(), w.loops_left())
}

fn bee(b: &Bee) -> Memory {
    Memory::Bee {
        site: b.site(),
        windows_left: b.windows_left(),
        loops_to_boundary: b.loops_to_boundary(),
        heard: b.heard().to_vec(),
        walk: walk_text(b.walk()),
    }
}

/// What robot `r`'s controller holds now.
pub fn of(r: &Robot) -> Memory {
    match r {
        Robot::Bee(b) => bee(b),
        Robot::Walk(w) => Memory::Walk { walk: walk_text(w.walk()) },
        Robot::C(c) => Memory::C { globals: globals(c) },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_of_1_2_and_4_bytes_read_both_ways_and_others_as_hex_only() {
        let g = Global::new("a", &[0xff]);
        assert_eq!((g.unsigned, g.signed, g.hex.as_str()), (Some(255), Some(-1), "ff"));
        let g = Global::new("b", &[0x34, 0x12]);
        assert_eq!((g.unsigned, g.signed), (Some(0x1234), Some(0x1234)));
        let g = Global::new("c", &[0, 0, 0, 0x80]);
        assert_eq!((g.unsigned, g.signed), (Some(0x8000_0000), Some(-0x8000_0000)));
        assert!(g.holds(-0x8000_0000) && g.holds(0x8000_0000) && !g.holds(0));
        let g = Global::new("d", &[1, 2, 3]);
        assert_eq!((g.unsigned, g.signed, g.hex.as_str(), g.size), (None, None, "010203", 3));
        assert!(!g.holds(0x030201));
        assert_eq!(g.text, None);
        // A char array: its text up to the NUL; not without one, nor with
        // bytes that do not print, nor for an integer's size.
        assert_eq!(Global::new("e", b"gradient 3\0\0\xff").text.as_deref(), Some("gradient 3"));
        assert_eq!(Global::new("f", b"abc").text, None);
        assert_eq!(Global::new("g", b"a\x01c\0").text, None);
        assert_eq!(Global::new("h", b"\0\0\0\0\0").text, None);
        assert_eq!(Global::new("i", b"ab\0\0").text, None);
    }

    #[test]
    fn the_runtimes_variables_are_not_the_programs() {
        for name in ["kilo_uid", "kilo_ticks", "kilobee_h", "kilobee_userdata", "mydata", "completed.0", "__dso_handle"]
        {
            assert!(!own(name), "{name}");
        }
        for name in ["botinfo_text", "counter", "colours.0", "seed_uid"] {
            assert!(own(name), "{name}");
        }
    }
}
