//! `kilobee debug`: bad flags are one line and exit code 2 with nothing
//! written; `--screenshot` drives the page in headless Chromium and writes
//! one PNG, atomically.

// Not every helper is used here.
#[allow(dead_code)]
mod common;

use common::{kilobee, s, scratch, stderr};
use std::path::Path;

fn gradient() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/gradient.toml").display().to_string()
}

#[test]
fn bad_flags_name_the_flag_and_the_range_with_exit_code_2() {
    let g = gradient();
    let cases: [(&[&str], &str); 3] = [
        (&["--replicate", "5"], "error: --replicate = 5: allowed 0..=0 (the scenario's replicates)\n"),
        (&["--checkpoint-every", "0"], "error: --checkpoint-every = 0: allowed 1 or more loops\n"),
        (
            &["--size", "10x10", "--screenshot", "x.png"],
            "error: --size = 10x10: allowed WIDTHxHEIGHT, each in [200, 8000] pixels\n",
        ),
    ];
    for (flags, message) in cases {
        let mut args = vec!["debug", g.as_str(), "--no-open"];
        args.extend_from_slice(flags);
        let o = kilobee(&args);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {}", stderr(&o));
        assert_eq!(stderr(&o), message);
    }
    let symmetric = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/symmetric.toml");
    let o = kilobee(&["debug", s(&symmetric), "--no-open"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("kilobee debug runs kilobots-level scenarios"), "{}", stderr(&o));
}

#[test]
fn a_screenshot_of_a_scripted_session_is_written_whole() {
    let dir = scratch("debug-screenshot");
    let png = dir.as_ref().join("debug.png");
    let o = kilobee(&["debug", &gradient(), "--screenshot", s(&png), "--script", "step:300,back:100,click:0"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout), format!("wrote {} (loop 200)\n", png.display()));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // Nothing else left beside it.
    let names: Vec<_> = std::fs::read_dir(dir.as_ref()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, [std::ffi::OsString::from("debug.png")]);
}
