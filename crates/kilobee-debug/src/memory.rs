//! A robot's memory as the debugger shows it: for a C program its own
//! globals and statics by name (from the shared library's ELF symbol table,
//! which kilobee-kilolib reads on load: object symbols in `.data` through
//! `.bss`) with their values, read as their types say when the program's
//! DWARF has them, and its Kilombo user data (`*mydata`) as bytes followed
//! by each of its fields as `mydata.FIELD` (from the DWARF); for the Rust
//! bee its decision state; for a walker its walk.

use kilobee_kilobots::bee::Bee;
use kilobee_kilobots::walk::Walk;
use kilobee_kilolib::program::{CRobot, Encoding};
use serde::Serialize;

use crate::robot::Robot;

/// One variable of a C program and its value in one robot's memory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Global {
    /// Its name in the program (a static's name as the compiler emits it).
    pub name: String,
    /// Its size, bytes.
    pub size: usize,
    /// Its bytes in memory order, as hex.
    pub hex: String,
    /// Read as a little-endian unsigned integer (sizes 1, 2 and 4; 8 too
    /// for an unsigned or pointer type; not for a type known signed).
    pub unsigned: Option<u64>,
    /// Read as a little-endian two's complement integer (sizes 1, 2 and 4;
    /// 8 too for a signed type; not for a type known unsigned).
    pub signed: Option<i64>,
    /// Read as an IEEE float (sizes 4 and 8), for a `float` or `double`.
    pub float: Option<f64>,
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
            None => text(bytes),
        };
        Global { name: name.to_string(), size: bytes.len(), hex, unsigned, signed, float: None, text }
    }

    /// The variable `name` holding `bytes`, read as its type's `encoding`
    /// says: a signed type signed only, an unsigned type or a pointer
    /// unsigned only, a float as a float, a `char` array as text, anything
    /// else as hex.
    pub fn typed(name: &str, bytes: &[u8], encoding: Encoding) -> Self {
        let plain = Global::new(name, bytes);
        let word = <[u8; 8]>::try_from(bytes).ok();
        match encoding {
            Encoding::Signed => {
                Global { unsigned: None, signed: plain.signed.or(word.map(i64::from_le_bytes)), text: None, ..plain }
            }
            Encoding::Unsigned | Encoding::Pointer => {
                Global { signed: None, unsigned: plain.unsigned.or(word.map(u64::from_le_bytes)), text: None, ..plain }
            }
            Encoding::Char if bytes.len() == 1 => Global { signed: None, ..plain },
            Encoding::Char => Global { text: text(bytes), ..plain },
            Encoding::Float => {
                let float = match *bytes {
                    [a, b, c, d] => Some(f64::from(f32::from_le_bytes([a, b, c, d]))),
                    _ => word.map(f64::from_le_bytes),
                };
                Global { unsigned: None, signed: None, float, text: None, ..plain }
            }
            Encoding::Other => Global { unsigned: None, signed: None, text: None, ..plain },
        }
    }

    /// Kilombo's user data: a struct, never read as text.
    fn user_data(name: &str, bytes: &[u8]) -> Self {
        Global { text: None, ..Global::new(name, bytes) }
    }

    /// Whether the variable holds `value`, read unsigned, signed or as a
    /// float.
    pub fn holds(&self, value: i64) -> bool {
        self.signed == Some(value)
            || self.unsigned.is_some_and(|u| i64::try_from(u) == Ok(value))
            || self.float == Some(value as f64)
    }
}

/// The printable ASCII text of a C string up to its first NUL, when every
/// byte before it prints and there is one.
fn text(bytes: &[u8]) -> Option<String> {
    let s = bytes.iter().position(|&b| b == 0).map(|end| &bytes[..end]);
    s.filter(|s| !s.is_empty() && s.iter().all(|b| (0x20..0x7f).contains(b)))
        .map(|s| String::from_utf8_lossy(s).into_owned())
}

/// Robot `c`'s global `name`, read as its type when the DWARF has it.
fn variable(c: &CRobot, name: &str) -> Option<Global> {
    let bytes = c.global(name)?;
    Some(match c.program().encoding(name) {
        Some(encoding) => Global::typed(name, &bytes, encoding),
        None => Global::new(name, &bytes),
    })
}

/// The fields of robot `c`'s user data `userdata` as `mydata.FIELD`.
fn fields<'a>(c: &'a CRobot, userdata: &'a [u8]) -> impl Iterator<Item = Global> + 'a {
    c.program().userdata_fields().iter().filter_map(move |f| {
        let bytes = userdata.get(f.offset..f.offset + f.size)?;
        Some(Global::typed(&format!("mydata.{}", f.name), bytes, f.encoding))
    })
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
/// then its user data as `mydata` (Kilombo's `*mydata`) when it has one,
/// followed by its fields as `mydata.FIELD` in declaration order.
///
/// # Complexity
///
/// O(bytes of the program's variables and fields).
pub fn globals(c: &CRobot) -> Vec<Global> {
    let mut out: Vec<Global> = c
        .program()
        .variables()
        .iter()
        .filter(|(name, size)| *size > 0 && own(name))
        .filter_map(|(name, _)| variable(c, name))
        .collect();
    let userdata = c.userdata();
    if !userdata.is_empty() {
        out.push(Global::user_data("mydata", &userdata));
        out.extend(fields(c, &userdata));
    }
    out
}

/// Robot `c`'s variable `name`: one of [`globals`] (a field of its user
/// data as `mydata.FIELD`), or byte `k` of its user data as `mydata[k]`.
pub fn global(c: &CRobot, name: &str) -> Option<Global> {
    if let Some(k) = name.strip_prefix("mydata[").and_then(|r| r.strip_suffix(']')) {
        let k: usize = k.trim().parse().ok()?;
        return c.userdata().get(k).map(|&b| Global::new(name, &[b]));
    }
    if let Some(field) = name.strip_prefix("mydata.") {
        let f = c.program().userdata_fields().iter().find(|f| f.name == field)?;
        let userdata = c.userdata();
        let bytes = userdata.get(f.offset..f.offset + f.size)?;
        return Some(Global::typed(name, bytes, f.encoding));
    }
    if name == "mydata" {
        let userdata = c.userdata();
        return (!userdata.is_empty()).then(|| Global::user_data(name, &userdata));
    }
    own(name).then(|| variable(c, name)).flatten()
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
    fn a_typed_variable_reads_as_its_encoding_only() {
        let g = Global::typed("s", &[0xfe, 0xff], Encoding::Signed);
        assert_eq!((g.unsigned, g.signed, g.float), (None, Some(-2), None));
        assert!(g.holds(-2) && !g.holds(0xfffe));
        let g = Global::typed("u", &[0xfe, 0xff], Encoding::Unsigned);
        assert_eq!((g.unsigned, g.signed), (Some(0xfffe), None));
        assert!(g.holds(0xfffe) && !g.holds(-2));
        let g = Global::typed("l", &(-5i64).to_le_bytes(), Encoding::Signed);
        assert_eq!((g.unsigned, g.signed), (None, Some(-5)));
        let g = Global::typed("p", &0x1234_5678_9abc_u64.to_le_bytes(), Encoding::Pointer);
        assert_eq!((g.unsigned, g.signed), (Some(0x1234_5678_9abc), None));
        let g = Global::typed("f", &1.5f32.to_le_bytes(), Encoding::Float);
        assert_eq!((g.unsigned, g.signed, g.float), (None, None, Some(1.5)));
        assert!(!g.holds(1) && Global::typed("f", &2.0f32.to_le_bytes(), Encoding::Float).holds(2));
        let g = Global::typed("d", &(-0.25f64).to_le_bytes(), Encoding::Float);
        assert_eq!(g.float, Some(-0.25));
        assert_eq!(Global::typed("c", b"hi\0\0", Encoding::Char).text.as_deref(), Some("hi"));
        let g = Global::typed("c", b"A", Encoding::Char);
        assert_eq!((g.unsigned, g.signed, g.text), (Some(65), None, None));
        let g = Global::typed("o", &[1, 2, 3, 4], Encoding::Other);
        assert_eq!((g.unsigned, g.signed, g.float, g.text, g.hex.as_str()), (None, None, None, None, "01020304"));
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
