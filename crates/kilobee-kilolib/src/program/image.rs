//! Where a compiled program keeps its writable data: the `.data` through
//! `.bss` of the library (a robot's SRAM image), read from the ELF section
//! headers, with the symbols in it.

use std::collections::HashMap;
use std::path::Path;

use object::{Object, ObjectSection, ObjectSymbol, SectionKind, SymbolKind};

use crate::KilolibError;

/// The writable data of a library, in its own addresses (before relocation
/// by the load base).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageLayout {
    /// Address of the first byte (`.data`'s start, rounded down to a word).
    pub start: u64,
    /// Bytes up to the end of `.bss` (rounded up to a word).
    pub len: usize,
    /// Address of `kilobee_h` (host.c: the resident robot's host state).
    pub host: u64,
    /// Address of `kilobee_boot` (host.c), whose loaded address gives the
    /// load base.
    pub boot: u64,
    /// Address of Kilombo's `mydata` pointer and of the user data
    /// (`kilobee_userdata`, with its size), when the program registers one.
    pub userdata: Option<(u64, u64, usize)>,
    /// Whether the program sets Kilombo's `obstacles` callback anywhere
    /// (kilombo.h marks every `SET_CALLBACK` in the library).
    pub obstacles: bool,
    /// The named variables of the image: name to (address, size).
    pub symbols: HashMap<String, (u64, usize)>,
    /// What the program's debug information says of its data.
    pub types: super::dwarf::Types,
}

fn load_error(e: impl std::fmt::Display) -> KilolibError {
    KilolibError::Load { message: e.to_string() }
}

/// The writable data of the library at `path`.
///
/// # Errors
///
/// [`KilolibError::ThreadLocal`] when the program has a `__thread` variable;
/// [`KilolibError::Load`] when the file cannot be read or parsed, or lacks
/// `kilobee_host` or writable data.
pub fn read(path: &Path) -> Result<ImageLayout, KilolibError> {
    let bytes = std::fs::read(path).map_err(load_error)?;
    let file = object::File::parse(&*bytes).map_err(load_error)?;
    if let Some(sym) = file.symbols().find(|s| s.kind() == SymbolKind::Tls && !s.is_undefined()) {
        return Err(KilolibError::ThreadLocal { symbol: sym.name().unwrap_or("?").to_string() });
    }
    let tls = file.sections().find(|s| {
        matches!(s.kind(), SectionKind::Tls | SectionKind::UninitializedTls)
            || s.name().is_ok_and(|n| n.starts_with(".tdata") || n.starts_with(".tbss"))
    });
    if let Some(s) = tls {
        return Err(KilolibError::ThreadLocal { symbol: s.name().unwrap_or("?").to_string() });
    }
    let section = |name: &str| file.section_by_name(name).map(|s| (s.address(), s.size()));
    let (data, bss) = (section(".data"), section(".bss"));
    let start = data.or(bss).ok_or_else(|| load_error("the library has no .data or .bss"))?.0;
    let end = bss.or(data).map(|(a, n)| a + n).unwrap_or(start);
    // Whole words: the swap copies words (the region's page extends past
    // its end).
    let (start, end) = (start & !7, (end + 7) & !7);
    let find = |name: &str| file.symbols().find(|s| s.name() == Ok(name)).map(|s| (s.address(), s.size() as usize));
    let missing = |name: &str| load_error(format!("the library lacks {name} (not built by kilobee)"));
    let host = find("kilobee_h").ok_or_else(|| missing("kilobee_h"))?.0;
    let boot = find("kilobee_boot").ok_or_else(|| missing("kilobee_boot"))?.0;
    let userdata = match (find("mydata"), find("kilobee_userdata")) {
        (Some((p, 8)), Some((u, n))) => Some((p, u, n)),
        _ => None,
    };
    let mut symbols = HashMap::new();
    let mut obstacles = false;
    for sym in file.symbols() {
        let name = sym.name().unwrap_or("");
        obstacles |= name.starts_with("kilobee_uses_obstacles");
        if matches!(sym.kind(), SymbolKind::Data | SymbolKind::Unknown)
            && (start..end).contains(&sym.address())
            && !name.is_empty()
        {
            symbols.insert(name.to_string(), (sym.address(), sym.size() as usize));
        }
    }
    if !(start..end).contains(&host) {
        return Err(load_error("kilobee_h is not in the library's writable data"));
    }
    let types = super::dwarf::read(&file);
    Ok(ImageLayout { start, len: (end - start) as usize, host, boot, userdata, obstacles, symbols, types })
}

/// Variables no swap needs: the C runtime's own (`completed.0`: its
/// destructors ran), which no robot's program touches, and `kilo_ticks`,
/// which every call into the program sets on entry.
fn unswapped(name: &str) -> bool {
    name.starts_with("completed.") || name == "kilo_ticks"
}

impl ImageLayout {
    /// The parts of the region a swap copies, as (offset, words): the words
    /// of every variable of the region (each symbol with a size: gcc names
    /// every object it emits, statics and compound literals included),
    /// merged where they touch, but the user data when `mydata` is
    /// redirected to each robot's own. Padding and the C runtime's unsized
    /// markers are not copied.
    pub fn spans(&self, redirect: bool) -> Vec<(usize, usize)> {
        let start = self.start as usize;
        let skip = if redirect { self.userdata.map(|(_, u, n)| (u as usize, n)) } else { None };
        let mut words: Vec<(usize, usize)> = self
            .symbols
            .iter()
            .filter(|(name, (a, n))| *n > 0 && skip != Some((*a as usize, *n)) && !unswapped(name))
            .map(|(_, &(a, n))| ((a as usize - start) & !7, (a as usize - start + n + 7) & !7))
            .collect();
        words.sort_unstable();
        let mut merged: Vec<(usize, usize)> = Vec::new();
        for (a, b) in words {
            match merged.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => merged.push((a, b)),
            }
        }
        // Whole 16-byte blocks (swapped as such), grown within the region.
        for span in &mut merged {
            if (span.1 - span.0) % 16 != 0 {
                if span.1 + 8 <= self.len {
                    span.1 += 8;
                } else if span.0 >= 8 {
                    span.0 -= 8;
                }
            }
        }
        merged.into_iter().map(|(a, b)| (a, (b - a) / 8)).collect()
    }
}
