//! Running the C compiler: which one, under a time limit, and what its
//! linker's complaints mean.

use std::fs::File;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::KilolibError;

/// The time limit of one compiler run when `KILOBEE_CC_TIMEOUT` is unset.
pub const DEFAULT_TIMEOUT_S: u64 = 120;

/// The C compiler: `$CC`, else `cc`.
pub fn compiler() -> String {
    std::env::var("CC").ok().filter(|c| !c.trim().is_empty()).unwrap_or_else(|| "cc".into())
}

/// The time limit of one compiler run: `KILOBEE_CC_TIMEOUT` seconds, else
/// [`DEFAULT_TIMEOUT_S`].
///
/// # Errors
///
/// [`KilolibError::Environment`] when it is not a whole number of seconds
/// from 1 on.
pub fn timeout() -> Result<u64, KilolibError> {
    let Ok(value) = std::env::var("KILOBEE_CC_TIMEOUT") else { return Ok(DEFAULT_TIMEOUT_S) };
    match value.trim().parse::<u64>() {
        Ok(s) if s > 0 => Ok(s),
        _ => Err(KilolibError::Environment {
            name: "KILOBEE_CC_TIMEOUT".into(),
            value,
            allowed: "a whole number of seconds from 1 on".into(),
        }),
    }
}

/// What a finished compiler run said.
pub struct Ran {
    /// Whether it exited with status 0.
    pub ok: bool,
    /// Its standard output and error, as text.
    pub output: String,
}

/// Runs `cmd` (a compiler run on `what`) with its output in `log`, killing
/// it after `seconds`.
///
/// # Errors
///
/// [`KilolibError::Compiler`] when it cannot be started,
/// [`KilolibError::CompilerTimeout`] when it runs too long,
/// [`KilolibError::Read`] when its output cannot be kept.
pub fn run(mut cmd: Command, what: &str, log: &Path, seconds: u64) -> Result<Ran, KilolibError> {
    let program = cmd.get_program().to_string_lossy().into_owned();
    let io = |e: std::io::Error| KilolibError::Read { file: log.display().to_string(), message: e.to_string() };
    let out = File::create(log).map_err(io)?;
    let err = out.try_clone().map_err(io)?;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .map_err(|e| KilolibError::Compiler { compiler: program.clone(), message: e.to_string() })?;
    let deadline = Instant::now() + Duration::from_secs(seconds);
    let mut pause = Duration::from_millis(1);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if Instant::now() >= deadline => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(KilolibError::CompilerTimeout { compiler: program, seconds, file: what.into() });
            }
            Ok(None) => {
                std::thread::sleep(pause);
                pause = (pause * 2).min(Duration::from_millis(20));
            }
            Err(e) => return Err(KilolibError::Compiler { compiler: program, message: e.to_string() }),
        }
    };
    let output = String::from_utf8_lossy(&std::fs::read(log).map_err(io)?).trim_end().to_string();
    Ok(Ran { ok: status.success(), output })
}

/// The names a linker reports as undefined references (GNU ld: "undefined
/// reference to `name'"; the loader: "undefined symbol: name"), each once, in
/// the order reported.
pub fn undefined_symbols(message: &str) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for line in message.lines() {
        let name = if let Some(i) = line.find("undefined reference to ") {
            let rest = &line[i + "undefined reference to ".len()..];
            rest.trim_start_matches(['`', '\'', '"', '\u{2018}']).split(['\'', '`', '"', '\u{2019}']).next()
        } else if let Some(i) = line.find("undefined symbol: ") {
            line[i + "undefined symbol: ".len()..].split([' ', ',', '\t']).next()
        } else {
            None
        };
        if let Some(name) = name.map(str::trim).filter(|n| !n.is_empty())
            && !names.iter().any(|n| n == name)
        {
            names.push(name.to_string());
        }
    }
    names
}

/// The error of a link (or load) that failed on undefined names: no `main`
/// when that is all that is missing, else every name. `None` when the
/// message names none.
pub fn undefined_error(message: &str, files: &str) -> Option<KilolibError> {
    let symbols = undefined_symbols(message);
    match symbols.as_slice() {
        [] => None,
        [main] if main == "main" => Some(KilolibError::NoMain { files: files.into() }),
        _ => Some(KilolibError::Undefined { symbols, files: files.into() }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_names_are_read_from_the_linker_and_the_loader() {
        let ld = "/usr/bin/ld: a.o: in function `loop':\na.c:(.text+0x1b): undefined reference to `set_colour'\n\
                  /usr/bin/ld: a.c:(.text+0x2b): undefined reference to `set_colour'\n\
                  /usr/bin/ld: b.c:(.text+0x9): undefined reference to `rand_hardd'\ncollect2: error: ld returned 1 exit status";
        assert_eq!(undefined_symbols(ld), ["set_colour", "rand_hardd"]);
        let dl = "/tmp/x/program.so: undefined symbol: kilo_foo";
        assert_eq!(undefined_symbols(dl), ["kilo_foo"]);
        assert_eq!(
            undefined_error(ld, "a.c"),
            Some(KilolibError::Undefined {
                symbols: vec!["set_colour".into(), "rand_hardd".into()],
                files: "a.c".into()
            })
        );
        let main = "host.o: in function `kilobee_main':\nhost.c:(.text+0x5): undefined reference to `main'";
        assert_eq!(undefined_error(main, "a.c"), Some(KilolibError::NoMain { files: "a.c".into() }));
        assert_eq!(undefined_error("a.c:1: error: expected ';'", "a.c"), None);
    }

    #[test]
    fn a_compiler_past_its_time_limit_is_stopped_and_named() {
        let log = std::env::temp_dir().join(format!("kilobee-cc-{}.log", std::process::id()));
        let mut slow = Command::new("sleep");
        slow.arg("30");
        let started = Instant::now();
        let e = run(slow, "bee.c", &log, 1).err().unwrap();
        assert!(started.elapsed() < Duration::from_secs(10));
        assert_eq!(e, KilolibError::CompilerTimeout { compiler: "sleep".into(), seconds: 1, file: "bee.c".into() });
        assert!(e.to_string().contains("KILOBEE_CC_TIMEOUT"), "{e}");
        let mut quick = Command::new("sh");
        quick.args(["-c", "echo said; exit 3"]);
        let ran = run(quick, "x.c", &log, 5).unwrap();
        assert!(!ran.ok && ran.output == "said");
        let _ = std::fs::remove_file(&log);
    }

    #[test]
    fn the_undefined_error_names_each_function_and_where_the_api_is_listed() {
        let e = KilolibError::Undefined { symbols: vec!["set_colour".into()], files: "a.c".into() };
        let text = e.to_string();
        assert!(text.contains("set_colour") && text.contains("docs/emulator.md"), "{text}");
        assert!(!text.contains('\n'), "{text}");
    }
}
