//! Files a scenario names (C programs, positions): resolved relative to the
//! scenario file, written back absolute, and each program file's SHA-256
//! recorded (`[program_sha256]`), so that a resolved scenario read from a
//! run directory says which program file has moved or changed since.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use kilobee_kilobots::params::ProgramFiles;
use kilobee_model::ParamError;

use super::{Scenario, ScenarioError};
use crate::fingerprint::sha256_hex_bytes;

/// `program`'s paths, made absolute from the scenario's directory `dir` (so
/// a resolved scenario reads back from anywhere). A file that does not
/// exist keeps `dir` joined to its given path, which
/// [`Scenario::check_program_files`] reports.
pub(super) fn absolute_program_files(program: &mut ProgramFiles, dir: &Path) {
    let files = program.files();
    if files.is_empty() {
        return;
    }
    let shown = files
        .iter()
        .map(|f| {
            let p = dir.join(f);
            std::fs::canonicalize(&p).unwrap_or(p).display().to_string()
        })
        .collect();
    *program = ProgramFiles::Many(shown);
}

/// `given` (field `field`) joined to the scenario's directory `dir`, when
/// a file is there.
///
/// # Errors
///
/// A [`ParamError`] naming the field, the path as given and the file looked
/// for, when there is none.
pub(super) fn existing_file(field: &str, given: &str, dir: &Path) -> Result<PathBuf, ParamError> {
    let path = dir.join(given);
    if path.is_file() {
        return Ok(path);
    }
    let allowed = match Path::new(given).is_absolute() {
        _ if kilobee_format::input::is_irregular(&path) => {
            "a regular file (this is a device, pipe or directory)".to_string()
        }
        true => "an existing file (no such file)".to_string(),
        false => format!(
            "a file relative to the scenario's directory {} (no file {})",
            absolute(dir).display(),
            absolute(&path).display()
        ),
    };
    Err(ParamError::new(field, given, allowed))
}

/// `path` made absolute from the working directory, with `.` and `..`
/// resolved lexically (the file need not exist).
fn absolute(path: &Path) -> PathBuf {
    let joined = match path.is_absolute() {
        true => path.to_path_buf(),
        false => std::env::current_dir().unwrap_or_default().join(path),
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// SHA-256 of each readable file of the C groups' programs, by path.
pub(super) fn program_sha256(scenario: &Scenario) -> BTreeMap<String, String> {
    let files = scenario.groups().iter().filter_map(|g| g.source.as_ref()).flat_map(|s| s.files.iter());
    files.filter_map(|f| Some((f.display().to_string(), sha256_hex_bytes(&std::fs::read(f).ok()?)))).collect()
}

impl Scenario {
    /// Every file of group `g`'s C program exists: the step before building
    /// it (reading a scenario does not need its program, so does not check).
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] naming the field (`decision.program` or
    /// `group.N.program`), the path as the file gave it and the file looked
    /// for, in one line.
    pub fn check_program_files(&self, g: usize) -> Result<(), ScenarioError> {
        let Some(source) = self.group_source(g) else { return Ok(()) };
        let Some(missing) = source.files.iter().find(|f| !f.is_file()) else { return Ok(()) };
        let field = match self.grouped && self.groups[g].program != self.kilobots.decision.program {
            true => format!("group.{g}.program"),
            false => "decision.program".to_string(),
        };
        let origin = Path::new(&self.origin);
        let dir = origin.parent().unwrap_or(Path::new(""));
        let message = match missing.strip_prefix(dir) {
            Ok(given) if !dir.as_os_str().is_empty() || missing.is_relative() => format!(
                "{field}: {} does not resolve relative to {} (no file {})",
                given.display(),
                absolute(origin).display(),
                absolute(missing).display()
            ),
            _ => format!("{field}: no file {} (moved or removed?)", missing.display()),
        };
        Err(ScenarioError::Invalid { file: self.origin.clone(), message })
    }

    /// The program files whose contents differ from the SHA-256 the
    /// scenario file recorded (`[program_sha256]`, as a run directory's
    /// scenario.toml has), or that are gone: one line each, naming the file.
    pub fn program_changes(&self) -> Vec<String> {
        let mut changes = Vec::new();
        for (path, recorded) in &self.recorded_sha256 {
            let used = self
                .groups
                .iter()
                .filter_map(|g| g.source.as_ref())
                .any(|s| s.files.iter().any(|f| f == Path::new(path)));
            match self.program_sha256.get(path) {
                _ if !used => {}
                None => changes.push(format!("{path}: the program file is gone since this scenario was written")),
                Some(now) if now != recorded => changes.push(format!(
                    "{path}: the program file changed since this scenario was written (sha256 {} then, {} now)",
                    &recorded[..recorded.len().min(12)],
                    &now[..12]
                )),
                Some(_) => {}
            }
        }
        changes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_lexically() {
        assert_eq!(absolute(Path::new("/tmp/x/../robots/./bee.c")), PathBuf::from("/tmp/robots/bee.c"));
        assert!(absolute(Path::new("a.c")).is_absolute());
        let e = existing_file("arena.positions", "../p.csv", Path::new("/nowhere/x")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "arena.positions = ../p.csv: allowed a file relative to the scenario's directory /nowhere/x (no file /nowhere/p.csv)"
        );
    }
}
