//! Building a C program for the emulator: the program's files compiled with
//! the robot's C semantics, kilobee's host runtime compiled with the host's,
//! linked into a shared library with every symbol defined, and cached by a
//! hash of everything the bytes depend on, including every file the compiler
//! read (its dependency output).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

pub use crate::avr::AvrCheck;
use crate::{KilolibError, avr, cc, deps};

/// kilobee's headers, compiled in so programs build from any directory:
/// kilolib's layout and names, plus Kilombo's `kilombo.h` and a `jansson.h`.
pub const HEADERS: [(&str, &str); 6] = [
    ("kilolib.h", include_str!("../c/include/kilolib.h")),
    ("message.h", include_str!("../c/include/message.h")),
    ("message_crc.h", include_str!("../c/include/message_crc.h")),
    ("debug.h", include_str!("../c/include/debug.h")),
    ("kilombo.h", include_str!("../c/include/kilombo.h")),
    ("jansson.h", include_str!("../c/include/jansson.h")),
];
const HOST: &str = include_str!("../c/host.c");
/// kilolib's calibration tables (`kilo_irhigh`, `kilo_irlow`), linked only
/// into programs that name them.
const IR: &str = include_str!("../c/ir.c");
/// The names whose use by the program links `c/ir.c`.
pub const IR_TABLES: [&str; 2] = ["kilo_irhigh", "kilo_irlow"];

/// The flags of the program's files: the robot's C semantics (unsigned
/// `char` and bitfields, packed structs, short enums, kilolib's `-std`),
/// every usual warning (kept as warnings: an implicit declaration is caught
/// at link time).
pub const PROGRAM_FLAGS: [&str; 16] = [
    "-std=gnu11",
    "-O2",
    // Debug information for the debugger's field names and types (GCC's
    // code is the same with and without it).
    "-g",
    "-fPIC",
    "-fno-semantic-interposition",
    // Nothing of the program is looked up at run time but main's caller.
    "-fvisibility=hidden",
    "-Wall",
    "-Wno-error=implicit-function-declaration",
    "-Wno-error=int-conversion",
    "-funsigned-char",
    "-funsigned-bitfields",
    "-fpack-struct",
    "-fshort-enums",
    "-DSIMULATOR",
    "-DKILOBEE_HOST",
    "-c",
];

/// The flags of `c/host.c`: the host's C (it includes libc headers and
/// shares structs with Rust by layout).
pub const HOST_FLAGS: [&str; 9] = [
    "-std=gnu11",
    "-O2",
    "-fPIC",
    "-fno-semantic-interposition",
    // Variables in the order host.c defines them (what a swap copies).
    "-fno-toplevel-reorder",
    "-Wall",
    "-DSIMULATOR",
    "-DKILOBEE_HOST",
    "-c",
];

/// The link: a shared library in which every symbol is defined (`-z defs`)
/// and bound at load (`-z now`), the program's printing sent to its robot's
/// serial log.
pub const LINK_FLAGS: [&str; 9] = [
    "-shared",
    "-Wl,-z,defs",
    "-Wl,-z,now",
    "-Wl,--wrap=printf",
    "-Wl,--wrap=vprintf",
    "-Wl,--wrap=puts",
    "-Wl,--wrap=putchar",
    // glibc's putchar at -O2 is an inline putc(c, stdout).
    "-Wl,--wrap=putc",
    "-Wl,--wrap=fputc",
];

/// A program to build: its files and `-D` defines.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Source {
    /// The program's files: `.c` files are compiled, and each file's
    /// directory is searched for includes (so a header may be listed too).
    pub files: Vec<PathBuf>,
    /// `(NAME, value)` pairs, passed as `-DNAME=value`.
    pub defines: Vec<(String, String)>,
}

impl Source {
    /// The program's files, comma-separated, for messages.
    pub fn names(&self) -> String {
        self.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
    }
}

/// A built program: the library and what the build said (kept in the cache,
/// so a cached build says it again).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Build {
    /// The shared library, for [`crate::program::Program::load`].
    pub library: PathBuf,
    /// The program's files, comma-separated.
    pub files: String,
    /// The host compiler's warnings (empty when none).
    pub warnings: String,
    /// The ATmega328P check, when avr-gcc and avr-size are installed.
    pub avr: Option<AvrCheck>,
    /// Every file the compiler read for the program (its dependency output,
    /// absolute, sorted): a change to any of them rebuilds.
    pub inputs: Vec<PathBuf>,
}

impl Build {
    /// What the build has to say, one note each (a note may span lines): the
    /// host compiler's warnings, the ATmega328P sizes and avr-gcc's warnings,
    /// and whether the static data fits the robot's 2 KB of SRAM.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if !self.warnings.is_empty() {
            notes.push(format!("{}: compiler warnings (host build):\n{}", self.files, self.warnings));
        }
        if let Some(a) = &self.avr {
            let what = if a.compiled { "" } else { " (not every file compiles for the robot)" };
            notes.push(format!(
                "{}: on the ATmega328P (avr-gcc, without kilolib{what}): flash {} B, static SRAM {} B",
                self.files, a.flash, a.sram
            ));
            if !a.warnings.is_empty() {
                notes.push(format!("{}: avr-gcc for the ATmega328P says:\n{}", self.files, a.warnings));
            }
            if a.sram > avr::SRAM {
                notes.push(format!(
                    "{}: {} B of static data outside #ifdef SIMULATOR code, more than the ATmega328P's {} B of SRAM: it cannot run on a Kilobot",
                    self.files,
                    a.sram,
                    avr::SRAM
                ));
            }
        }
        notes
    }
}

/// The cache directory: `$KILOBEE_CACHE`, else `$XDG_CACHE_HOME/kilobee`,
/// else `~/.cache/kilobee`, else the system's temporary directory.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("KILOBEE_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("kilobee");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("kilobee");
    }
    std::env::temp_dir().join("kilobee-cache")
}

/// A name unique to this process and call, for files renamed into place.
fn unique(prefix: &str) -> String {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!(".{prefix}.{}.{n}", std::process::id())
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> KilolibError + '_ {
    move |e| KilolibError::Read { file: path.display().to_string(), message: e.to_string() }
}

/// Writes `text` to `path` through a temporary file and a rename, so that a
/// reader never sees it half written.
fn write_atomic(path: &Path, text: &[u8]) -> Result<(), KilolibError> {
    let temp = path.with_file_name(unique("write"));
    fs::write(&temp, text).map_err(io_error(path))?;
    fs::rename(&temp, path).map_err(io_error(path))
}

/// kilobee's headers in the cache, under a name of their contents (written
/// once).
fn headers_dir() -> Result<PathBuf, KilolibError> {
    let mut hash = Sha256::new();
    for (name, text) in HEADERS {
        hash.update(name.as_bytes());
        hash.update(text.as_bytes());
    }
    let dir = cache_dir().join(format!("include-{}", &deps::hex(hash)[..16]));
    if !dir.join(HEADERS[HEADERS.len() - 1].0).exists() {
        fs::create_dir_all(&dir).map_err(io_error(&dir))?;
        for (name, text) in HEADERS {
            write_atomic(&dir.join(name), text.as_bytes())?;
        }
    }
    Ok(dir)
}

/// The `-D`, `-I` arguments of a program file's compilation.
fn program_args(cmd: &mut Command, source: &Source, include: &Path) {
    for (k, v) in &source.defines {
        cmd.arg(format!("-D{k}={v}"));
    }
    cmd.arg("-I").arg(include);
    for parent in source.files.iter().filter_map(|f| f.parent()) {
        cmd.arg("-I").arg(if parent.as_os_str().is_empty() { Path::new(".") } else { parent });
    }
}

/// The program's `.c` files.
fn c_files(source: &Source) -> impl Iterator<Item = &PathBuf> {
    source.files.iter().filter(|f| f.extension().is_some_and(|e| e == "c"))
}

/// The cache key of `source`: compilers, flags, kilobee's C side, the
/// program's files by name and contents, and its defines.
fn key(source: &Source, cc: &str, avr: Option<&str>) -> Result<String, KilolibError> {
    let version = Command::new(cc)
        .arg("--version")
        .output()
        .map_err(|e| KilolibError::Compiler { compiler: cc.into(), message: e.to_string() })?;
    let mut hash = Sha256::new();
    hash.update(&version.stdout);
    for flags in [&PROGRAM_FLAGS[..], &HOST_FLAGS, &LINK_FLAGS, &avr::FLAGS] {
        hash.update(flags.join(" ").as_bytes());
        hash.update(b"\n");
    }
    hash.update(avr.unwrap_or("no avr-gcc").as_bytes());
    for (name, text) in HEADERS.iter().chain([&("host.c", HOST), &("ir.c", IR)]) {
        hash.update(name.as_bytes());
        hash.update(text.as_bytes());
    }
    for f in &source.files {
        // Which files are the program, as given.
        hash.update(b"program ");
        hash.update(f.as_os_str().as_encoded_bytes());
        hash.update(b"\n");
    }
    deps::digest(&deps::normalise(source.files.iter().cloned()), &mut hash)?;
    for (k, v) in &source.defines {
        hash.update(format!("-D{k}={v}\n").as_bytes());
    }
    Ok(deps::hex(hash))
}

/// Compiles `source` (or finds it in the cache) into a shared library.
///
/// # Errors
///
/// [`KilolibError::Read`] for a missing file or an unwritable cache,
/// [`KilolibError::Compiler`] when no C compiler runs,
/// [`KilolibError::CompilerTimeout`] when it runs past its limit,
/// [`KilolibError::Environment`] for a bad `KILOBEE_CC_TIMEOUT`,
/// [`KilolibError::Compile`] with the compiler's message,
/// [`KilolibError::Undefined`] naming what the program uses and nobody
/// defines, [`KilolibError::NoMain`] without a `main`.
pub fn build(source: &Source) -> Result<Build, KilolibError> {
    let cc = cc::compiler();
    let seconds = cc::timeout()?;
    let avr_version = avr::version();
    let key = key(source, &cc, avr_version.as_deref())?;
    let dir = cache_dir().join(&key[..32]);
    if let Some(found) = cached(&dir, source) {
        return Ok(found);
    }
    let include = headers_dir()?;
    fs::create_dir_all(&dir).map_err(io_error(&dir))?;
    let work = dir.join(unique("build"));
    fs::create_dir_all(&work).map_err(io_error(&work))?;
    let built = compile_and_link(source, &cc, &include, &work, seconds).and_then(|(warnings, inputs)| {
        let avr = match avr_version {
            Some(_) => Some(avr::check(&source.files, &source.defines, &include, &work, seconds)?),
            None => None,
        };
        store(&dir, &work, source, warnings, avr, inputs)
    });
    let _ = fs::remove_dir_all(&work);
    if built.is_err() {
        // A failed first build leaves no entry (removing succeeds only when
        // nothing else is in it).
        let _ = fs::remove_dir(&dir);
    }
    built
}

/// The cached build of `source` in `dir`, if every file it read is as it was.
fn cached(dir: &Path, source: &Source) -> Option<Build> {
    let inputs = deps::read_list(&dir.join("deps"))?;
    let stem = format!("program-{}", &deps::digest_hex(&inputs)?[..16]);
    let library = dir.join(format!("{stem}.so"));
    let warnings = fs::read_to_string(dir.join(format!("{stem}.warnings"))).ok()?;
    let avr = fs::read_to_string(dir.join(format!("{stem}.avr"))).ok().and_then(|t| AvrCheck::from_text(&t));
    library.exists().then(|| Build { library, files: source.names(), warnings, avr, inputs })
}

/// Moves a finished build from `work` into the cache entry `dir`: the
/// library under the digest of its inputs, what the build said beside it,
/// then the list of inputs.
fn store(
    dir: &Path,
    work: &Path,
    source: &Source,
    warnings: String,
    avr: Option<AvrCheck>,
    inputs: Vec<PathBuf>,
) -> Result<Build, KilolibError> {
    let digest = deps::digest_hex(&inputs).ok_or_else(|| KilolibError::Read {
        file: source.names(),
        message: "a file the compiler read changed or vanished during the build".into(),
    })?;
    let stem = format!("program-{}", &digest[..16]);
    let library = dir.join(format!("{stem}.so"));
    // A concurrent build of the same inputs may have landed first: either is whole.
    fs::rename(work.join("program.so"), &library).map_err(io_error(&library))?;
    write_atomic(&dir.join(format!("{stem}.warnings")), warnings.as_bytes())?;
    if let Some(a) = &avr {
        write_atomic(&dir.join(format!("{stem}.avr")), a.to_text().as_bytes())?;
    }
    write_atomic(&dir.join("deps"), deps::write_list(&inputs).as_bytes())?;
    Ok(Build { library, files: source.names(), warnings, avr, inputs })
}

/// Compiles every `.c` of the program and `host.c` in `work`, links them
/// into `work/program.so`; returns the warnings and the files read.
fn compile_and_link(
    source: &Source,
    cc: &str,
    include: &Path,
    work: &Path,
    seconds: u64,
) -> Result<(String, Vec<PathBuf>), KilolibError> {
    let files = source.names();
    let mut warnings = String::new();
    let mut read = Vec::new();
    let mut objects = Vec::new();
    for (i, f) in c_files(source).enumerate() {
        let (object, rule) = (work.join(format!("{i}.o")), work.join(format!("{i}.d")));
        let mut cmd = Command::new(cc);
        cmd.args(PROGRAM_FLAGS).arg("-MD").arg("-MF").arg(&rule);
        program_args(&mut cmd, source, include);
        cmd.arg(f).arg("-o").arg(&object);
        let ran = cc::run(cmd, &f.display().to_string(), &work.join(format!("{i}.log")), seconds)?;
        if !ran.ok {
            return Err(KilolibError::Compile { files, message: ran.output });
        }
        avr::push_text(&mut warnings, &ran.output);
        read.extend(deps::parse(&fs::read_to_string(&rule).map_err(io_error(&rule))?));
        objects.push(object);
    }
    // The calibration tables come before host.c, beside the program's data
    // (one run of words for a swap), and only when the program names them.
    if names_ir_tables(&objects)? {
        objects.push(host_object(cc, include, work, seconds, "ir", IR)?);
    }
    objects.push(host_object(cc, include, work, seconds, "host", HOST)?);
    let mut cmd = Command::new(cc);
    cmd.args(LINK_FLAGS).args(&objects).arg("-o").arg(work.join("program.so")).arg("-lm");
    let ran = cc::run(cmd, "link", &work.join("link.log"), seconds)?;
    if !ran.ok {
        return Err(
            cc::undefined_error(&ran.output, &files).unwrap_or(KilolibError::Compile { files, message: ran.output })
        );
    }
    avr::push_text(&mut warnings, &ran.output);
    Ok((warnings, deps::normalise(read)))
}

/// Compiles kilobee's `name.c` (`text`) with the host's flags into
/// `work/name.o`.
fn host_object(
    cc: &str,
    include: &Path,
    work: &Path,
    seconds: u64,
    name: &str,
    text: &str,
) -> Result<PathBuf, KilolibError> {
    let (file, object) = (work.join(format!("{name}.c")), work.join(format!("{name}.o")));
    fs::write(&file, text).map_err(io_error(&file))?;
    let mut cmd = Command::new(cc);
    cmd.args(HOST_FLAGS).arg("-I").arg(include).arg(&file).arg("-o").arg(&object);
    let ran = cc::run(cmd, &format!("{name}.c"), &work.join(format!("{name}.log")), seconds)?;
    if !ran.ok {
        return Err(KilolibError::Compile { files: format!("kilobee's {name}.c"), message: ran.output });
    }
    Ok(object)
}

/// Whether any of the program's `objects` uses kilolib's calibration tables
/// without defining them ([`IR_TABLES`]).
fn names_ir_tables(objects: &[PathBuf]) -> Result<bool, KilolibError> {
    use object::{Object, ObjectSymbol};
    for path in objects {
        let bytes = fs::read(path).map_err(io_error(path))?;
        let file = object::File::parse(&*bytes)
            .map_err(|e| KilolibError::Read { file: path.display().to_string(), message: e.to_string() })?;
        if file.symbols().any(|s| s.is_undefined() && s.name().is_ok_and(|n| IR_TABLES.contains(&n))) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// The SHA-256 of every file a build of `source` reads (found by the
/// compiler's dependency scan, `-M`), by name and contents, kilobee's
/// headers by contents, and the defines, in lower-case hex: it changes when
/// anything the program's bytes depend on changes, wherever the file is.
///
/// # Errors
///
/// [`KilolibError::Read`] for a missing or unreadable file,
/// [`KilolibError::Compiler`] / [`KilolibError::CompilerTimeout`] when the
/// scan cannot run, [`KilolibError::Compile`] when it fails.
pub fn source_fingerprint(source: &Source) -> Result<String, KilolibError> {
    let cc = cc::compiler();
    let seconds = cc::timeout()?;
    let include = headers_dir()?;
    let work = cache_dir().join(unique("scan"));
    fs::create_dir_all(&work).map_err(io_error(&work))?;
    let scanned = scan(source, &cc, &include, &work, seconds);
    let _ = fs::remove_dir_all(&work);
    let mut read = scanned?;
    read.retain(|f| !f.starts_with(&include));
    read.extend(deps::normalise(source.files.iter().cloned()));
    let read = deps::normalise(read);
    let mut hash = Sha256::new();
    deps::digest(&read, &mut hash)?;
    for (name, text) in HEADERS {
        hash.update(name.as_bytes());
        hash.update(text.as_bytes());
    }
    for (k, v) in &source.defines {
        hash.update(format!("-D{k}={v}\n").as_bytes());
    }
    Ok(deps::hex(hash))
}

/// The files the preprocessor reads for every `.c` of `source`.
fn scan(source: &Source, cc: &str, include: &Path, work: &Path, seconds: u64) -> Result<Vec<PathBuf>, KilolibError> {
    let mut read = Vec::new();
    for (i, f) in c_files(source).enumerate() {
        let rule = work.join(format!("{i}.d"));
        let mut cmd = Command::new(cc);
        // The program's flags but -c: -M stops after preprocessing.
        cmd.args(&PROGRAM_FLAGS[..PROGRAM_FLAGS.len() - 1]).args(["-M", "-MG", "-MF"]).arg(&rule);
        program_args(&mut cmd, source, include);
        cmd.arg(f);
        let ran = cc::run(cmd, &f.display().to_string(), &work.join(format!("{i}.log")), seconds)?;
        if !ran.ok {
            return Err(KilolibError::Compile { files: source.names(), message: ran.output });
        }
        read.extend(deps::parse(&fs::read_to_string(&rule).map_err(io_error(&rule))?));
    }
    Ok(read)
}

/// Whether `path` names a C source or header file.
pub fn is_c_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "c" || e == "h")
}
