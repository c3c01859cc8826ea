//! robots/Makefile builds every shipped program for the Kilobot's ATmega328P
//! and each fits the chip: code under 28 KB of the 32 KB of flash (kilolib's
//! bootloader starts at 0x7000) and static data under 1.5 KB of the 2 KB of
//! SRAM (the stack needs the rest). CI has avr-gcc but no kilolib, so `make
//! check` compiles against kilobee's headers through the include path a
//! kilolib build uses; with `KILOBEE_KILOLIB` set to a kilolib checkout that
//! has `build/kilolib.a`, the programs are also linked with it. Needs make and
//! Debian's gcc-avr, avr-libc and binutils-avr, which the README's test
//! command installs when missing.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, SystemTime};

const FLASH: u64 = 28 * 1024;
const SRAM: u64 = 1536;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn kilobee_include() -> PathBuf {
    root().join("c/include")
}

/// The shipped programs, by name, in order.
fn programs() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("../../robots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 2, "{names:?}");
    names
}

/// A copy of robots/ (sources and Makefile, no build outputs) in a fresh
/// temporary directory, so that tests build side by side.
fn robots_copy(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kilobee-avr-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(root().join("../../robots")).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    dir
}

/// Waits until the file system's clock, which lags by up to a scheduler
/// tick, is past every file under `dir`/build: make compares modification
/// times, and a change in the same tick as the last build would go unseen.
fn settle(dir: &Path) {
    let newest = std::fs::read_dir(dir.join("build"))
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap().modified().unwrap())
        .max()
        .unwrap();
    while SystemTime::now() < newest + Duration::from_millis(25) {
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// `make ARGS` in `dir` with kilobee's headers; its standard output.
fn make(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("make")
        .arg("-C")
        .arg(dir)
        .arg(format!("KILOBEE_INCLUDE={}", kilobee_include().display()))
        .args(args)
        .output()
        .expect("make runs: install make, gcc-avr, avr-libc and binutils-avr (the README's test command does)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "make {args:?}:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// avr-size's rows for files ending in `ext`: (program, text, data, bss).
fn sizes(stdout: &str, ext: &str) -> Vec<(String, u64, u64, u64)> {
    stdout
        .lines()
        .filter_map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            let name = f.get(5)?.strip_prefix("build/")?.strip_suffix(ext)?;
            let n = |i: usize| f[i].parse::<u64>().ok();
            Some((name.to_string(), n(0)?, n(1)?, n(2)?))
        })
        .collect()
}

/// Every program is listed once and fits the chip.
fn assert_fit(rows: &[(String, u64, u64, u64)], what: &str) {
    let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    assert_eq!(names, programs(), "{what}: every program in robots/ is in the Makefile's PROGRAMS");
    for (name, text, data, bss) in rows {
        eprintln!("{name} ({what}): flash {} B, SRAM {} B", text + data, data + bss);
        assert!(text + data < FLASH, "{name} ({what}): {} B of flash", text + data);
        assert!(data + bss < SRAM, "{name} ({what}): {} B of static data", data + bss);
    }
}

#[test]
fn make_check_builds_every_shipped_program_for_the_atmega328p_and_each_fits() {
    let dir = robots_copy("check");
    // -Werror through CFLAGS, which adds to the robot's flags (-mmcu stays).
    let out = make(&dir, &["check", "CFLAGS=-Werror"]);
    assert_fit(&sizes(&out, ".o"), "object, kilobee's headers");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn with_kilolib_given_a_program_reads_kilolib_s_headers_and_only_kilombo_h_from_kilobee() {
    // A stand-in kilolib checkout: kilobee's copies of kilolib's headers,
    // found through -I$(KILOLIB) as the real ones would be. Each object's
    // dependency file then says where every header came from.
    // Needs kilombo.h to include <kilolib.h> through the include path (the
    // header rework of issue 20); fails while it includes "kilolib.h".
    let dir = robots_copy("include");
    let kilolib = dir.join("stand-in-kilolib");
    std::fs::create_dir_all(&kilolib).unwrap();
    for entry in std::fs::read_dir(kilobee_include()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".h") && name != "kilombo.h" && name != "jansson.h" {
            std::fs::copy(&path, kilolib.join(&name)).unwrap();
        }
    }
    make(&dir, &["objects", &format!("KILOLIB={}", kilolib.display())]);
    let include = std::fs::canonicalize(kilobee_include()).unwrap();
    for name in programs() {
        let deps = std::fs::read_to_string(dir.join(format!("build/{name}.d"))).unwrap();
        let headers: Vec<PathBuf> = deps
            .split_whitespace()
            .filter(|w| w.ends_with(".h"))
            .map(|w| std::fs::canonicalize(dir.join(w)).unwrap_or_else(|e| panic!("{name}: {w}: {e}")))
            .collect();
        let from_kilobee: Vec<&PathBuf> = headers.iter().filter(|h| h.starts_with(&include)).collect();
        assert!(
            from_kilobee.iter().all(|h| h.file_name().unwrap() == "kilombo.h"),
            "{name}.c reads {from_kilobee:?} from kilobee, not the kilolib given"
        );
        assert!(
            headers.iter().any(|h| h.starts_with(&kilolib) && h.file_name().unwrap() == "kilolib.h"),
            "{name}.c does not read the given kilolib's kilolib.h: {headers:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn new_defines_rebuild_the_objects_and_the_same_ones_do_not() {
    let dir = robots_copy("defines");
    let bee = dir.join("build/bee.o");
    let first = make(&dir, &["objects", "DEFINES=-DLAMBDA=90"]);
    assert!(first.contains("-DLAMBDA=90") && first.contains("build/bee.o"), "{first}");
    let lambda_90 = std::fs::read(&bee).unwrap();
    let again = make(&dir, &["objects", "DEFINES=-DLAMBDA=90"]);
    assert!(!again.contains("avr-gcc"), "same defines, nothing to compile:\n{again}");
    settle(&dir);
    let changed = make(&dir, &["objects", "DEFINES=-DLAMBDA=10"]);
    assert!(changed.contains("-DLAMBDA=10") && changed.contains("build/bee.o"), "{changed}");
    assert_ne!(std::fs::read(&bee).unwrap(), lambda_90, "bee.o follows LAMBDA");
    settle(&dir);
    make(&dir, &["objects", "DEFINES=-DLAMBDA=90"]);
    assert_eq!(std::fs::read(&bee).unwrap(), lambda_90);
    // A shared header is a dependency too (botsseen.c includes bee.c, which
    // includes walk.h).
    let walk_h = dir.join("walk.h");
    let text = std::fs::read_to_string(&walk_h).unwrap();
    settle(&dir);
    std::fs::write(&walk_h, format!("{text}/* edited */\n")).unwrap();
    let edited = make(&dir, &["objects", "DEFINES=-DLAMBDA=90"]);
    for name in ["bee", "botsseen", "walk"] {
        assert!(edited.contains(&format!("build/{name}.o")), "{name}.o after walk.h changed:\n{edited}");
    }
    assert!(!edited.contains("build/beacon.o"), "beacon.c does not include walk.h:\n{edited}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn linked_with_the_real_kilolib_every_program_fits_and_new_defines_rebuild_the_hex() {
    let Some(kilolib) = std::env::var_os("KILOBEE_KILOLIB").filter(|k| !k.is_empty()) else {
        eprintln!("skipped: set KILOBEE_KILOLIB to a kilolib checkout with build/kilolib.a to link the programs");
        return;
    };
    // Absolute: make runs in the copy's directory.
    let kilolib = std::fs::canonicalize(&kilolib)
        .unwrap_or_else(|e| panic!("KILOBEE_KILOLIB={}: {e}", Path::new(&kilolib).display()));
    let kilolib = format!("KILOLIB={}", kilolib.display());
    let dir = robots_copy("kilolib");
    let out = make(&dir, &["check", &kilolib, "CFLAGS=-Werror"]);
    assert_fit(&sizes(&out, ".o"), "object, kilolib's headers");
    assert_fit(&sizes(&out, ".elf"), "linked with kilolib.a");
    let hex = dir.join("build/bee.hex");
    make(&dir, &[&kilolib, "DEFINES=-DLAMBDA=90"]);
    for name in programs() {
        assert!(dir.join(format!("build/{name}.hex")).is_file(), "{name}.hex");
    }
    let lambda_90 = std::fs::read(&hex).unwrap();
    settle(&dir);
    make(&dir, &[&kilolib, "DEFINES=-DLAMBDA=10"]);
    assert_ne!(std::fs::read(&hex).unwrap(), lambda_90, "bee.hex follows LAMBDA");
    std::fs::remove_dir_all(&dir).unwrap();
}
