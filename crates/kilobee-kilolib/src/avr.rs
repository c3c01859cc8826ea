//! The program compiled for the robot's ATmega328P with avr-gcc, when it is
//! installed: its warnings (16-bit `int` shows here) and its sizes, without
//! kilolib.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::KilolibError;
use crate::cc;

/// avr-gcc's flags: kilolib's, with every warning.
pub const FLAGS: [&str; 11] = [
    "-mmcu=atmega328p",
    "-Os",
    "-Wall",
    "-Wextra",
    "-funsigned-char",
    "-funsigned-bitfields",
    "-fpack-struct",
    "-fshort-enums",
    "-DF_CPU=8000000",
    // Zero-initialised globals count in .bss, where avr-size sees them.
    "-fno-common",
    "-c",
];

/// The ATmega328P's SRAM, bytes.
pub const SRAM: u64 = 2048;

/// The program compiled for the ATmega328P (`#ifdef SIMULATOR` code left
/// out), without kilolib.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AvrCheck {
    /// avr-gcc's warnings, and its errors when a file does not compile for
    /// the robot.
    pub warnings: String,
    /// Whether every file compiled.
    pub compiled: bool,
    /// Flash of the compiled objects: text + data, bytes.
    pub flash: u64,
    /// Static SRAM of the compiled objects: data + bss, bytes.
    pub sram: u64,
}

impl AvrCheck {
    /// The check as the cache keeps it.
    pub(crate) fn to_text(&self) -> String {
        format!("compiled {}\nflash {}\nsram {}\n\n{}", u8::from(self.compiled), self.flash, self.sram, self.warnings)
    }

    /// [`AvrCheck::to_text`] read back.
    pub(crate) fn from_text(text: &str) -> Option<AvrCheck> {
        let (head, warnings) = text.split_once("\n\n")?;
        let mut values = head.lines().map(|l| l.split_once(' ').and_then(|(_, v)| v.parse::<u64>().ok()));
        let (compiled, flash, sram) = (values.next()??, values.next()??, values.next()??);
        Some(AvrCheck { warnings: warnings.to_string(), compiled: compiled == 1, flash, sram })
    }
}

/// avr-gcc's version line, or `None` when avr-gcc or avr-size is not on the
/// PATH (then there is no check).
pub fn version() -> Option<String> {
    let out = Command::new("avr-gcc").arg("--version").output().ok()?;
    Command::new("avr-size").arg("--version").output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).lines().next().unwrap_or("").to_string())
}

/// Compiles every `.c` of `files` for the ATmega328P into `dir`, against
/// kilobee's headers in `include`.
///
/// # Errors
///
/// As [`cc::run`] (a file that does not compile for the robot is reported in
/// the check, not as an error).
pub fn check(
    files: &[PathBuf],
    defines: &[(String, String)],
    include: &Path,
    dir: &Path,
    seconds: u64,
) -> Result<AvrCheck, KilolibError> {
    let mut check = AvrCheck { warnings: String::new(), compiled: true, flash: 0, sram: 0 };
    for (i, f) in files.iter().filter(|f| f.extension().is_some_and(|e| e == "c")).enumerate() {
        let object = dir.join(format!("avr{i}.o"));
        let mut cmd = Command::new("avr-gcc");
        cmd.args(FLAGS);
        for (k, v) in defines {
            cmd.arg(format!("-D{k}={v}"));
        }
        for parent in files.iter().filter_map(|f| f.parent()) {
            cmd.arg("-I").arg(parent);
        }
        cmd.arg("-I").arg(include).arg(f).arg("-o").arg(&object);
        let ran = cc::run(cmd, &f.display().to_string(), &dir.join(format!("avr{i}.log")), seconds)?;
        push_text(&mut check.warnings, &ran.output);
        if !ran.ok {
            check.compiled = false;
            continue;
        }
        let mut size = Command::new("avr-size");
        size.arg(&object);
        let ran = cc::run(size, &object.display().to_string(), &dir.join(format!("avr{i}.size")), seconds)?;
        // Berkeley format: a header, then "text data bss dec hex file".
        let fields: Vec<u64> = ran
            .output
            .lines()
            .nth(1)
            .map(|l| l.split_whitespace().take(3).filter_map(|x| x.parse().ok()).collect())
            .unwrap_or_default();
        if let [text, data, bss] = fields[..] {
            check.flash += text + data;
            check.sram += data + bss;
        }
    }
    Ok(check)
}

/// Appends `text` to `all` on a line of its own.
pub(crate) fn push_text(all: &mut String, text: &str) {
    if text.trim().is_empty() {
        return;
    }
    if !all.is_empty() {
        all.push('\n');
    }
    all.push_str(text.trim_end());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_reads_back_from_the_cache() {
        let c = AvrCheck { warnings: "a.c:3: warning: x\n\nmore".into(), compiled: false, flash: 1164, sram: 177 };
        assert_eq!(AvrCheck::from_text(&c.to_text()), Some(c));
    }
}
