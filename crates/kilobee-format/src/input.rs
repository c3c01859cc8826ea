//! Files named by the user, read with two checks first: a regular file (not
//! a device such as `/dev/zero`, a pipe or a directory, which could be read
//! for ever), and at most [`max_bytes`] long (1 GiB unless the environment
//! variable `KILOBEE_MAX_INPUT_BYTES` sets another limit).
//!
//! ```
//! let path = std::env::temp_dir().join(format!("kilobee-input-doc-{}", std::process::id()));
//! std::fs::write(&path, "x,y\n1,2\n").unwrap();
//! assert_eq!(kilobee_format::input::read_to_string(&path).unwrap(), "x,y\n1,2\n");
//! assert!(kilobee_format::input::read_to_string(std::path::Path::new("/dev/zero")).is_err());
//! std::fs::remove_file(&path).unwrap();
//! ```

use std::fs::{self, File};
use std::io;
use std::path::Path;

/// Default of [`max_bytes`]: 1 GiB.
pub const DEFAULT_MAX_BYTES: u64 = 1 << 30;

/// The environment variable that sets [`max_bytes`] (a whole number of bytes).
pub const MAX_BYTES_VAR: &str = "KILOBEE_MAX_INPUT_BYTES";

/// Longest input file read: `KILOBEE_MAX_INPUT_BYTES` when set to a whole
/// number, otherwise [`DEFAULT_MAX_BYTES`].
pub fn max_bytes() -> u64 {
    std::env::var(MAX_BYTES_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(DEFAULT_MAX_BYTES)
}

/// Checks that `path` is a regular file of at most [`max_bytes`] bytes, and
/// opens it.
///
/// # Errors
///
/// The error of opening it, or [`io::ErrorKind::InvalidInput`] saying what
/// it is instead (the caller names the path).
pub fn open(path: &Path) -> io::Result<File> {
    open_within(path, max_bytes())
}

/// [`open`] with the limit given.
fn open_within(path: &Path, limit: u64) -> io::Result<File> {
    let file = File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        let what = if meta.is_dir() { "a directory" } else { "a device, pipe or socket" };
        return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("{what}, not a regular file")));
    }
    if meta.len() > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} bytes, more than the limit of {limit} ({MAX_BYTES_VAR} raises it)", meta.len()),
        ));
    }
    Ok(file)
}

/// [`open`], then the whole file.
///
/// # Errors
///
/// As [`open`], or a failed read.
pub fn read(path: &Path) -> io::Result<Vec<u8>> {
    let mut file = open(path)?;
    let mut bytes = Vec::new();
    io::Read::read_to_end(&mut file, &mut bytes)?;
    Ok(bytes)
}

/// [`read`] as UTF-8 text.
///
/// # Errors
///
/// As [`read`], or [`io::ErrorKind::InvalidData`] for text that is not UTF-8.
pub fn read_to_string(path: &Path) -> io::Result<String> {
    String::from_utf8(read(path)?).map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// Whether `path` exists as something [`open`] would refuse for its kind.
pub fn is_irregular(path: &Path) -> bool {
    fs::metadata(path).is_ok_and(|m| !m.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_directories_are_refused_and_files_read() {
        let e = read(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(e.to_string(), "a device, pipe or socket, not a regular file");
        let e = read(&std::env::temp_dir()).unwrap_err();
        assert_eq!(e.to_string(), "a directory, not a regular file");
        assert!(is_irregular(Path::new("/dev/null")) && !is_irregular(Path::new("/no/such/file")));
        let path = std::env::temp_dir().join(format!("kilobee-input-{}", std::process::id()));
        fs::write(&path, [0xff, 0xfe]).unwrap();
        assert_eq!(read(&path).unwrap(), [0xff, 0xfe]);
        assert_eq!(read_to_string(&path).unwrap_err().to_string(), "not UTF-8 text");
        let e = open_within(&path, 1).unwrap_err();
        assert_eq!(e.to_string(), "2 bytes, more than the limit of 1 (KILOBEE_MAX_INPUT_BYTES raises it)");
        fs::remove_file(&path).unwrap();
    }
}
