//! Building a C program for the emulator: the program's files, kilobee's
//! headers and host runtime, compiled by the system C compiler into a shared
//! library, cached by a hash of everything the bytes depend on.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

use crate::KilolibError;

/// kilobee's C side, compiled in so programs build from any directory.
pub const HEADERS: [(&str, &str); 4] = [
    ("kilolib.h", include_str!("../c/include/kilolib.h")),
    ("message.h", include_str!("../c/include/message.h")),
    ("kilombo.h", include_str!("../c/include/kilombo.h")),
    ("jansson.h", include_str!("../c/include/jansson.h")),
];
const HOST: &str = include_str!("../c/host.c");

/// Compiler flags of every emulator build (part of the cache key).
const CFLAGS: [&str; 8] =
    ["-std=gnu11", "-O2", "-fPIC", "-fno-semantic-interposition", "-shared", "-w", "-DSIMULATOR", "-DKILOBEE_HOST"];

/// A program to build: its files and `-D` defines.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Source {
    /// The program's files: `.c` files are compiled, and each file's
    /// directory is searched for includes (so a header may be listed too).
    pub files: Vec<PathBuf>,
    /// `(NAME, value)` pairs, passed as `-DNAME=value`.
    pub defines: Vec<(String, String)>,
}

/// The C compiler: `$CC`, else `cc`.
fn compiler() -> String {
    std::env::var("CC").ok().filter(|c| !c.trim().is_empty()).unwrap_or_else(|| "cc".into())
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

/// Feeds `hash` with every file a build of `source` may read: the program's
/// files and every `.c` and `.h` file beside them (a program may include its
/// neighbours: `botsseen.c` includes `bee.c`), in a fixed order.
///
/// # Errors
///
/// [`KilolibError::Read`] for a missing or unreadable file.
pub fn source_digest(source: &Source, hash: &mut Sha256) -> Result<(), KilolibError> {
    let read = |f: &Path| {
        fs::read(f).map_err(|e| KilolibError::Read { file: f.display().to_string(), message: e.to_string() })
    };
    let mut files: Vec<PathBuf> = Vec::new();
    for f in &source.files {
        read(f)?;
        // Which files are the program (the neighbours below are shared).
        hash.update(b"program ");
        hash.update(f.as_os_str().as_encoded_bytes());
        hash.update(b"\n");
        files.push(f.clone());
        if let Some(dir) = f.parent().and_then(|d| fs::read_dir(d).ok()) {
            files.extend(dir.flatten().map(|e| e.path()).filter(|p| is_c_file(p)));
        }
    }
    files.sort();
    files.dedup();
    for f in &files {
        let text = read(f)?;
        hash.update(f.as_os_str().as_encoded_bytes());
        hash.update((text.len() as u64).to_le_bytes());
        hash.update(&text);
    }
    Ok(())
}

/// The SHA-256 of [`source_digest`] and the defines, in lower-case hex.
///
/// # Errors
///
/// As [`source_digest`].
pub fn source_fingerprint(source: &Source) -> Result<String, KilolibError> {
    let mut hash = Sha256::new();
    hash_source(source, &mut hash)?;
    Ok(hex(hash))
}

/// The program's files and neighbours, then its defines.
fn hash_source(source: &Source, hash: &mut Sha256) -> Result<(), KilolibError> {
    source_digest(source, hash)?;
    for (k, v) in &source.defines {
        hash.update(format!("-D{k}={v}\n").as_bytes());
    }
    Ok(())
}

/// The digest in lower-case hex.
fn hex(hash: Sha256) -> String {
    let mut key = String::new();
    for b in hash.finalize() {
        let _ = write!(key, "{b:02x}");
    }
    key
}

/// Compiles `source` (or finds it in the cache) and returns the shared library.
///
/// # Errors
///
/// [`KilolibError::Read`] for a missing file, [`KilolibError::Compiler`] when
/// no C compiler runs, [`KilolibError::Compile`] with the compiler's message.
pub fn build(source: &Source) -> Result<PathBuf, KilolibError> {
    let cc = compiler();
    let version = Command::new(&cc)
        .arg("--version")
        .output()
        .map_err(|e| KilolibError::Compiler { compiler: cc.clone(), message: e.to_string() })?;
    let mut hash = Sha256::new();
    hash.update(&version.stdout);
    hash.update(CFLAGS.join(" ").as_bytes());
    for (name, text) in HEADERS.iter().chain([&("host.c", HOST)]) {
        hash.update(name.as_bytes());
        hash.update(text.as_bytes());
    }
    hash_source(source, &mut hash)?;
    let key = hex(hash);
    let dir = cache_dir().join(&key[..32]);
    let lib = dir.join("program.so");
    if lib.exists() {
        return Ok(lib);
    }
    let io = |e: std::io::Error| KilolibError::Read { file: dir.display().to_string(), message: e.to_string() };
    fs::create_dir_all(dir.join("include")).map_err(io)?;
    for (name, text) in HEADERS {
        fs::write(dir.join("include").join(name), text).map_err(io)?;
    }
    fs::write(dir.join("host.c"), HOST).map_err(io)?;
    // Built under a name of this process, then renamed: concurrent runs never
    // load a half-written library.
    static BUILDS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let temp = dir.join(format!(".program.{}.{n}.so", std::process::id()));
    let mut cmd = Command::new(&cc);
    cmd.args(CFLAGS).arg("-I").arg(dir.join("include"));
    for (k, v) in &source.defines {
        cmd.arg(format!("-D{k}={v}"));
    }
    for f in &source.files {
        if f.extension().is_some_and(|e| e == "c") {
            cmd.arg(f);
        }
        if let Some(parent) = f.parent() {
            cmd.arg("-I").arg(parent);
        }
    }
    cmd.arg(dir.join("host.c")).arg("-o").arg(&temp).arg("-lm");
    let out = cmd.output().map_err(|e| KilolibError::Compiler { compiler: cc.clone(), message: e.to_string() })?;
    if !out.status.success() {
        let _ = fs::remove_file(&temp);
        let message = String::from_utf8_lossy(&out.stderr).trim().to_string();
        let files = source.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ");
        return Err(KilolibError::Compile { files, message });
    }
    // Another build of the same program may have landed first: either is whole.
    fs::rename(&temp, &lib).map_err(io)?;
    Ok(lib)
}

/// Whether `path` names a C source or header file.
pub fn is_c_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "c" || e == "h")
}
