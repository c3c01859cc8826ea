//! Headless Chromium: screenshots of a page and its DOM after the script ran
//! (for `kilobee view --screenshot` and the tests). Chromium is found on the
//! PATH as `chromium` (Debian's package) or `chromium-browser`, or given by
//! `KILOBEE_CHROMIUM`.

use std::path::{Path, PathBuf};
use std::process::Command;

use thiserror::Error;

/// Why the browser could not run.
#[derive(Debug, Error)]
pub enum BrowserError {
    /// No Chromium on the PATH and none at `KILOBEE_CHROMIUM`.
    #[error("chromium not found: install it (Debian: apt-get install chromium) or set KILOBEE_CHROMIUM to its path")]
    Missing,
    /// Chromium could not start, exited with an error, or wrote no screenshot.
    #[error("chromium failed on {page}: {message}")]
    Failed {
        /// The page's `file://` URL with its fragment.
        page: String,
        /// The last line Chromium wrote to stderr, or why it could not start.
        message: String,
    },
}

/// The browser to run.
///
/// # Errors
///
/// [`BrowserError::Missing`] when none is found.
pub fn chromium() -> Result<PathBuf, BrowserError> {
    let candidates: Vec<PathBuf> = std::env::var_os("KILOBEE_CHROMIUM")
        .map(PathBuf::from)
        .into_iter()
        .chain(["chromium", "chromium-browser", "google-chrome"].map(PathBuf::from))
        .collect();
    candidates
        .into_iter()
        .find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()))
        .ok_or(BrowserError::Missing)
}

fn run(page: &Path, fragment: &str, extra: &[String]) -> Result<Vec<u8>, BrowserError> {
    let exe = chromium()?;
    let profile =
        std::env::temp_dir().join(format!("kilobee-chromium-{}-{:?}", std::process::id(), std::thread::current().id()));
    let page_abs = std::fs::canonicalize(page).unwrap_or_else(|_| page.to_path_buf());
    let url = format!("file://{}#{fragment}", page_abs.display());
    // The flags keep a headless start quiet and offline (no sync, no updates).
    let out = Command::new(exe)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--virtual-time-budget=5000")
        .args(extra)
        .arg(&url)
        .output()
        .map_err(|e| BrowserError::Failed { page: url.clone(), message: e.to_string() })?;
    let _ = std::fs::remove_dir_all(&profile);
    if !out.status.success() {
        let message = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("no message").to_string();
        return Err(BrowserError::Failed { page: url, message });
    }
    Ok(out.stdout)
}

/// The page's DOM after its script ran, opened at `#fragment`.
///
/// # Errors
///
/// The browser is missing or fails.
pub fn dom(page: &Path, fragment: &str) -> Result<String, BrowserError> {
    Ok(String::from_utf8_lossy(&run(page, fragment, &["--dump-dom".into()])?).into_owned())
}

/// A `width` x `height` PNG screenshot of the page at `#fragment`.
///
/// # Errors
///
/// The browser is missing or fails.
pub fn screenshot(page: &Path, fragment: &str, png: &Path, width: u32, height: u32) -> Result<(), BrowserError> {
    let png_abs =
        if png.is_absolute() { png.to_path_buf() } else { std::env::current_dir().unwrap_or_default().join(png) };
    run(page, fragment, &[format!("--screenshot={}", png_abs.display()), format!("--window-size={width},{height}")])?;
    if png_abs.exists() {
        Ok(())
    } else {
        Err(BrowserError::Failed { page: page.display().to_string(), message: "no screenshot written".into() })
    }
}

/// The text of the element `<pre id="ID">` in a dumped DOM.
pub fn element_text<'a>(dom: &'a str, id: &str) -> Option<&'a str> {
    let open = format!("<pre id=\"{id}\">");
    let start = dom.find(&open)? + open.len();
    let end = dom[start..].find("</pre>")? + start;
    Some(&dom[start..end])
}

#[cfg(test)]
mod tests {
    #[test]
    fn element_text_finds_the_pre() {
        let dom = "<body><pre id=\"selfcheck\">{\"a\":1}</pre><pre id=\"tests\"></pre></body>";
        assert_eq!(super::element_text(dom, "selfcheck"), Some("{\"a\":1}"));
        assert_eq!(super::element_text(dom, "tests"), Some(""));
        assert_eq!(super::element_text(dom, "nope"), None);
    }
}
