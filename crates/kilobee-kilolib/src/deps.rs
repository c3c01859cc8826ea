//! The files a compiler run read: its dependency output (`-MD -MF`), kept
//! beside the cached library, and the digest of their contents that tells
//! whether the library is still what those files make.

use std::fs;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::KilolibError;

/// The prerequisites of a make rule written by `-MD -MF` (`target: a b \`
/// lines, spaces in names escaped as `\ `), in order.
pub fn parse(rule: &str) -> Vec<PathBuf> {
    let joined = rule.replace("\\\n", " ").replace("\\\r\n", " ");
    let mut files = Vec::new();
    for line in joined.lines() {
        // A target's colon is followed by a space (a Windows drive's is not).
        let Some(colon) = line.find(": ").or_else(|| line.strip_suffix(':').map(str::len)) else { continue };
        let mut name = String::new();
        let mut chars = line[colon + 1..].chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '\\' if chars.peek() == Some(&' ') => name.push(chars.next().unwrap_or(' ')),
                ' ' | '\t' => {
                    if !name.is_empty() {
                        files.push(PathBuf::from(std::mem::take(&mut name)));
                    }
                }
                c => name.push(c),
            }
        }
        if !name.is_empty() {
            files.push(PathBuf::from(name));
        }
    }
    files
}

/// `files` made absolute (as the compiler resolved them from the current
/// directory), sorted, each once.
pub fn normalise(files: impl IntoIterator<Item = PathBuf>) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = files.into_iter().map(|f| fs::canonicalize(&f).unwrap_or(f)).collect();
    out.sort();
    out.dedup();
    out
}

/// Feeds `hash` with each file's name, length and contents, in order.
///
/// # Errors
///
/// [`KilolibError::Read`] for a file that cannot be read.
pub fn digest(files: &[PathBuf], hash: &mut Sha256) -> Result<(), KilolibError> {
    for f in files {
        let text =
            fs::read(f).map_err(|e| KilolibError::Read { file: f.display().to_string(), message: e.to_string() })?;
        hash.update(f.as_os_str().as_encoded_bytes());
        hash.update(b"\0");
        hash.update((text.len() as u64).to_le_bytes());
        hash.update(&text);
    }
    Ok(())
}

/// The digest of `files` in lower-case hex, or `None` when one of them is
/// gone or unreadable (a stale list).
pub fn digest_hex(files: &[PathBuf]) -> Option<String> {
    let mut hash = Sha256::new();
    digest(files, &mut hash).ok()?;
    Some(hex(hash))
}

/// A finished hash in lower-case hex.
pub fn hex(hash: Sha256) -> String {
    use std::fmt::Write as _;
    let mut key = String::with_capacity(64);
    for b in hash.finalize() {
        let _ = write!(key, "{b:02x}");
    }
    key
}

/// The list kept in a cache entry: one path per line.
pub fn read_list(path: &Path) -> Option<Vec<PathBuf>> {
    let text = fs::read_to_string(path).ok()?;
    Some(text.lines().filter(|l| !l.is_empty()).map(PathBuf::from).collect())
}

/// `files` as [`read_list`] reads them.
pub fn write_list(files: &[PathBuf]) -> String {
    let mut text = String::new();
    for f in files {
        text.push_str(&f.to_string_lossy());
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dependency_rule_gives_every_prerequisite() {
        let rule = "/tmp/o/0.o: /r/bee.c /usr/include/stdc-predef.h \\\n /r/../common/params.h /r/my\\ file.h\n";
        let files = parse(rule);
        let names: Vec<&str> = files.iter().map(|p| p.to_str().unwrap()).collect();
        assert_eq!(names, ["/r/bee.c", "/usr/include/stdc-predef.h", "/r/../common/params.h", "/r/my file.h"]);
    }

    #[test]
    fn the_digest_follows_the_contents_and_a_lost_file_makes_the_list_stale() {
        let dir = std::env::temp_dir().join(format!("kilobee-deps-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let f = dir.join("params.h");
        fs::write(&f, "#define LAMBDA 60\n").unwrap();
        let list = normalise([f.clone(), f.clone()]);
        assert_eq!(list.len(), 1);
        let before = digest_hex(&list).unwrap();
        fs::write(&f, "#define LAMBDA 90\n").unwrap();
        assert_ne!(digest_hex(&list).unwrap(), before);
        assert_eq!(
            read_list(&{
                let p = dir.join("deps");
                fs::write(&p, write_list(&list)).unwrap();
                p
            }),
            Some(list.clone())
        );
        fs::remove_file(&f).unwrap();
        assert_eq!(digest_hex(&list), None);
        fs::remove_dir_all(&dir).unwrap();
    }
}
