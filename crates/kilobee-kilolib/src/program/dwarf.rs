//! The program's debug information (DWARF: every program is built with
//! `-g`): the fields of Kilombo's user data, flattened, and how each of the
//! program's globals reads. Read once, at load.

use std::borrow::Cow;
use std::collections::HashMap;

use gimli::{AttributeValue, DebuggingInformationEntry, Dwarf, EndianSlice, LittleEndian, Unit, UnitOffset, constants};
use object::{Object, ObjectSection};

type R<'a> = EndianSlice<'a, LittleEndian>;

/// How a variable's bytes read, from its base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Encoding {
    /// A two's complement integer (`int8_t`, `int`, `signed char`).
    Signed,
    /// An unsigned integer (`uint8_t`, `unsigned`, `_Bool`, an enum of
    /// unsigned values).
    Unsigned,
    /// C's plain `char` (unsigned on the robot); an array of them is text.
    Char,
    /// An IEEE float (`float`, `double`).
    Float,
    /// An address.
    Pointer,
    /// Anything else (a union, a bitfield's struct, a large array): bytes.
    Other,
}

/// One field of the user data: a member of a scalar type, named by its path
/// (`message.data[3]`, `inner.a`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Its path from the struct: members joined by `.`, elements of arrays
    /// of up to [`ELEMENTS`] as `[i]`; larger arrays and `char` arrays whole.
    pub name: String,
    /// Byte offset in the user data.
    pub offset: usize,
    /// Bytes.
    pub size: usize,
    /// How its bytes read.
    pub encoding: Encoding,
}

/// Arrays of up to this many elements are split into their elements.
pub const ELEMENTS: u64 = 16;

/// What the DWARF says of the program's data.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Types {
    /// The fields of `kilobee_userdata` (`REGISTER_USERDATA(T)`'s `T`), in
    /// declaration order; empty without user data or DWARF.
    pub userdata: Vec<Field>,
    /// The encoding of each file-scope variable of the program, by name (a
    /// name defined with different types in two files is left out).
    pub globals: HashMap<String, Encoding>,
}

/// The types in `file`'s DWARF. Debug information is optional: a library
/// without it, or whose DWARF cannot be read, has no types (the debugger
/// then shows bytes), so this never fails.
///
/// # Complexity
///
/// O(size of the DWARF).
pub fn read(file: &object::File) -> Types {
    if file.section_by_name(".debug_info").is_none() {
        return Types::default();
    }
    read_dwarf(file).unwrap_or_default()
}

fn read_dwarf(file: &object::File) -> Result<Types, gimli::Error> {
    let sections = gimli::DwarfSections::load(|id| -> Result<Cow<[u8]>, gimli::Error> {
        Ok(file.section_by_name(id.name()).and_then(|s| s.uncompressed_data().ok()).unwrap_or(Cow::Borrowed(&[])))
    })?;
    let dwarf = sections.borrow(|s| EndianSlice::new(s, LittleEndian));
    let mut types = Types::default();
    let mut clash = Vec::new();
    let mut units = dwarf.units();
    while let Some(header) = units.next()? {
        let unit = dwarf.unit(header)?;
        let c = Ctx { dwarf: &dwarf, unit: &unit };
        let mut entries = unit.entries();
        let mut variables = Vec::new();
        while let Some(e) = entries.next_dfs()? {
            if e.depth() == 1
                && e.tag() == constants::DW_TAG_variable
                && let (Some(name), Some(ty)) = (c.name(e), type_of(e))
            {
                variables.push((name, ty));
            }
        }
        for (name, ty) in variables {
            if name == "kilobee_userdata" && types.userdata.is_empty() {
                c.flatten(ty, "", 0, &mut types.userdata, 0)?;
            }
            let encoding = c.top(ty)?;
            match types.globals.insert(name.clone(), encoding) {
                Some(other) if other != encoding => clash.push(name),
                _ => {}
            }
        }
    }
    for name in clash {
        types.globals.remove(&name);
    }
    Ok(types)
}

fn type_of(e: &DebuggingInformationEntry<R>) -> Option<UnitOffset> {
    match e.attr_value(constants::DW_AT_type) {
        Some(AttributeValue::UnitRef(o)) => Some(o),
        _ => None,
    }
}

fn udata(e: &DebuggingInformationEntry<R>, at: constants::DwAt) -> Option<u64> {
    e.attr_value(at).and_then(|v| v.udata_value())
}

/// Nesting deeper than this is read as bytes (and a malformed type loop
/// ends).
const DEPTH: usize = 16;

struct Ctx<'u, 'a> {
    dwarf: &'u Dwarf<R<'a>>,
    unit: &'u Unit<R<'a>>,
}

/// A child of a struct or an array.
struct Child {
    tag: constants::DwTag,
    name: Option<String>,
    ty: Option<UnitOffset>,
    location: Option<u64>,
    bitfield: bool,
    count: Option<u64>,
}

impl Ctx<'_, '_> {
    fn name(&self, e: &DebuggingInformationEntry<R>) -> Option<String> {
        let v = e.attr_value(constants::DW_AT_name)?;
        let s = self.dwarf.attr_string(self.unit, v).ok()?;
        Some(String::from_utf8_lossy(s.slice()).into_owned())
    }

    /// The type at `ty` past typedefs and qualifiers (`None`: `void`).
    fn strip(&self, mut ty: UnitOffset) -> Result<Option<DebuggingInformationEntry<R<'_>>>, gimli::Error> {
        for _ in 0..DEPTH {
            let e = self.unit.entry(ty)?;
            match e.tag() {
                constants::DW_TAG_typedef
                | constants::DW_TAG_const_type
                | constants::DW_TAG_volatile_type
                | constants::DW_TAG_restrict_type
                | constants::DW_TAG_atomic_type => match type_of(&e) {
                    Some(next) => ty = next,
                    None => return Ok(None),
                },
                _ => return Ok(Some(e)),
            }
        }
        Ok(None)
    }

    fn children(&self, at: UnitOffset) -> Result<Vec<Child>, gimli::Error> {
        let mut tree = self.unit.entries_tree(Some(at))?;
        let mut children = tree.root()?.children();
        let mut out = Vec::new();
        while let Some(node) = children.next()? {
            let e = node.entry();
            let upper = udata(e, constants::DW_AT_upper_bound);
            out.push(Child {
                tag: e.tag(),
                name: self.name(e),
                ty: type_of(e),
                location: udata(e, constants::DW_AT_data_member_location),
                bitfield: e.attr(constants::DW_AT_bit_size).is_some(),
                count: udata(e, constants::DW_AT_count).or(upper.map(|u| u + 1)),
            });
        }
        Ok(out)
    }

    /// A scalar type's encoding and size.
    fn scalar(&self, e: &DebuggingInformationEntry<R>) -> Result<Option<(Encoding, u64)>, gimli::Error> {
        let size = udata(e, constants::DW_AT_byte_size);
        Ok(match e.tag() {
            constants::DW_TAG_base_type => {
                let encoding = match e.attr_value(constants::DW_AT_encoding) {
                    _ if self.name(e).as_deref() == Some("char") => Encoding::Char,
                    Some(AttributeValue::Encoding(constants::DW_ATE_signed | constants::DW_ATE_signed_char)) => {
                        Encoding::Signed
                    }
                    Some(AttributeValue::Encoding(
                        constants::DW_ATE_unsigned | constants::DW_ATE_unsigned_char | constants::DW_ATE_boolean,
                    )) => Encoding::Unsigned,
                    Some(AttributeValue::Encoding(constants::DW_ATE_float)) => Encoding::Float,
                    _ => Encoding::Other,
                };
                size.map(|n| (encoding, n))
            }
            constants::DW_TAG_pointer_type => {
                Some((Encoding::Pointer, size.unwrap_or(u64::from(self.unit.encoding().address_size))))
            }
            // An enum reads as the integer type it is stored in.
            constants::DW_TAG_enumeration_type => {
                let under = match type_of(e) {
                    Some(t) => match self.strip(t)? {
                        Some(u) => self.scalar(&u)?.map(|(enc, _)| enc),
                        None => None,
                    },
                    None => None,
                };
                size.map(|n| (under.unwrap_or(Encoding::Other), n))
            }
            _ => None,
        })
    }

    /// Bytes of the type at `ty`.
    fn size(&self, ty: UnitOffset, depth: usize) -> Result<Option<u64>, gimli::Error> {
        let Some(e) = self.strip(ty)? else { return Ok(None) };
        if let Some(n) = udata(&e, constants::DW_AT_byte_size) {
            return Ok(Some(n));
        }
        if let Some((_, n)) = self.scalar(&e)? {
            return Ok(Some(n));
        }
        if e.tag() == constants::DW_TAG_array_type && depth < DEPTH {
            let Some(element) = type_of(&e) else { return Ok(None) };
            let counts: Option<Vec<u64>> = self
                .children(e.offset())?
                .iter()
                .filter(|c| c.tag == constants::DW_TAG_subrange_type)
                .map(|c| c.count)
                .collect();
            let element = self.size(element, depth + 1)?;
            return Ok(counts.zip(element).map(|(c, n)| c.iter().product::<u64>() * n));
        }
        Ok(None)
    }

    /// How a variable of the type at `ty` reads as a whole: a scalar's
    /// encoding, [`Encoding::Char`] for a `char` array, else
    /// [`Encoding::Other`].
    fn top(&self, ty: UnitOffset) -> Result<Encoding, gimli::Error> {
        let Some(e) = self.strip(ty)? else { return Ok(Encoding::Other) };
        if let Some((encoding, _)) = self.scalar(&e)? {
            return Ok(encoding);
        }
        if e.tag() == constants::DW_TAG_array_type
            && let Some(element) = type_of(&e).map(|t| self.strip(t)).transpose()?.flatten()
            && self.scalar(&element)?.is_some_and(|(enc, _)| enc == Encoding::Char)
        {
            return Ok(Encoding::Char);
        }
        Ok(Encoding::Other)
    }

    /// Pushes the fields of a `name` of the type at `ty` at byte `offset`.
    fn flatten(
        &self,
        ty: UnitOffset,
        name: &str,
        offset: u64,
        out: &mut Vec<Field>,
        depth: usize,
    ) -> Result<(), gimli::Error> {
        let Some(e) = self.strip(ty)? else { return Ok(()) };
        let mut push = |encoding, size: u64| {
            if size > 0 {
                out.push(Field { name: name.to_string(), offset: offset as usize, size: size as usize, encoding });
            }
        };
        if let Some((encoding, size)) = self.scalar(&e)? {
            push(encoding, size);
            return Ok(());
        }
        let size = self.size(ty, depth)?.unwrap_or(0);
        if depth >= DEPTH {
            push(Encoding::Other, size);
            return Ok(());
        }
        match e.tag() {
            constants::DW_TAG_structure_type => {
                for m in self.children(e.offset())? {
                    // A bitfield shares its bytes with its neighbours: it
                    // stays in the struct's bytes only.
                    if m.tag != constants::DW_TAG_member || m.bitfield {
                        continue;
                    }
                    let (Some(t), Some(at)) = (m.ty, m.location) else { continue };
                    let path = match (&m.name, name.is_empty()) {
                        (None, _) => name.to_string(),
                        (Some(m), true) => m.clone(),
                        (Some(m), false) => format!("{name}.{m}"),
                    };
                    self.flatten(t, &path, offset + at, out, depth + 1)?;
                }
            }
            constants::DW_TAG_array_type => {
                let counts: Vec<Option<u64>> = self
                    .children(e.offset())?
                    .iter()
                    .filter(|c| c.tag == constants::DW_TAG_subrange_type)
                    .map(|c| c.count)
                    .collect();
                let element = type_of(&e);
                let whole = self.top(ty)? == Encoding::Char;
                match (counts.as_slice(), element) {
                    ([Some(n)], Some(t)) if *n <= ELEMENTS && !whole => {
                        let step = self.size(t, depth + 1)?.unwrap_or(0);
                        for i in 0..*n {
                            self.flatten(t, &format!("{name}[{i}]"), offset + i * step, out, depth + 1)?;
                        }
                    }
                    _ => push(if whole { Encoding::Char } else { Encoding::Other }, size),
                }
            }
            _ => push(Encoding::Other, size),
        }
        Ok(())
    }
}
