//! Headless Chromium on a session's page (found as `kilobee view` finds it:
//! [`kilobee_view::browser::chromium`]): the DOM after a scripted session
//! (`#script=...`, the page's test hook) or a screenshot of it, for the
//! tests and `kilobee debug --screenshot`.

use std::path::Path;
use std::process::Command;

pub use kilobee_view::browser::BrowserError;

fn run(url: &str, extra: &[String]) -> Result<Vec<u8>, BrowserError> {
    let exe = kilobee_view::browser::chromium()?;
    let profile = std::env::temp_dir().join(format!(
        "kilobee-debug-chromium-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    // Quiet and offline but for the session's own address; the virtual time
    // budget waits for the page's requests and its script.
    let out = Command::new(exe)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run"])
        .args(["--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--virtual-time-budget=20000")
        .args(extra)
        .arg(url)
        .output()
        .map_err(|e| BrowserError::Failed { page: url.to_string(), message: e.to_string() })?;
    let _ = std::fs::remove_dir_all(&profile);
    if !out.status.success() {
        let message = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("no message").to_string();
        return Err(BrowserError::Failed { page: url.to_string(), message });
    }
    Ok(out.stdout)
}

/// The page's DOM at `url` after its script ran.
///
/// # Errors
///
/// The browser is missing or fails.
pub fn dom(url: &str) -> Result<String, BrowserError> {
    Ok(String::from_utf8_lossy(&run(url, &["--dump-dom".into()])?).into_owned())
}

/// A `width` x `height` PNG screenshot of the page at `url` into `png`.
///
/// # Errors
///
/// The browser is missing or fails, or writes no file.
pub fn screenshot(url: &str, png: &Path, width: u32, height: u32) -> Result<(), BrowserError> {
    let png = std::path::absolute(png).unwrap_or_else(|_| png.to_path_buf());
    run(url, &[format!("--screenshot={}", png.display()), format!("--window-size={width},{height}")])?;
    if png.exists() {
        Ok(())
    } else {
        Err(BrowserError::Failed { page: url.to_string(), message: "no screenshot written".into() })
    }
}

/// The JSON the page's script wrote into `<pre id="result">`, unescaped.
pub fn result(dom: &str) -> Option<String> {
    let start = dom.find("<pre id=\"result\">")? + "<pre id=\"result\">".len();
    let end = dom[start..].find("</pre>")? + start;
    let text = &dom[start..end];
    Some(text.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))
}
