//! The memory a run may plan to use: runs whose estimate exceeds it are
//! refused before anything is allocated (exit code 2 and the estimate),
//! rather than aborting part way. 16 GiB unless the environment variable
//! `KILOBEE_MAX_MEMORY_BYTES` sets another limit.

/// Default of [`max_memory_bytes`]: 16 GiB.
pub const DEFAULT_MAX_MEMORY_BYTES: u64 = 16 << 30;

/// The environment variable that sets [`max_memory_bytes`] (a whole number of bytes).
pub const MAX_MEMORY_VAR: &str = "KILOBEE_MAX_MEMORY_BYTES";

/// Largest memory estimate a run may have: `KILOBEE_MAX_MEMORY_BYTES` when
/// set to a whole number, otherwise [`DEFAULT_MAX_MEMORY_BYTES`].
pub fn max_memory_bytes() -> u64 {
    std::env::var(MAX_MEMORY_VAR).ok().and_then(|v| v.trim().parse().ok()).unwrap_or(DEFAULT_MAX_MEMORY_BYTES)
}

/// `bytes` in words: `1.5 GiB`, `640 KiB`, `12 B`.
pub fn bytes_in_words(bytes: u64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < units.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} B") } else { format!("{value:.1} {}", units[unit]) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_words() {
        assert_eq!(bytes_in_words(12), "12 B");
        assert_eq!(bytes_in_words(1536), "1.5 KiB");
        assert_eq!(bytes_in_words(16 << 30), "16.0 GiB");
        assert_eq!(bytes_in_words(u64::MAX), "16.0 EiB");
    }
}
