//! Output files that appear complete or not at all.
//!
//! Each file is written as `.NAME.tmp` beside its final name and renamed when
//! every file of the output is complete. Dropping an [`OutputDir`] or
//! [`AtomicFile`] without committing removes the temporary files (and the
//! directory, if this run created it and left it empty). A commit that fails
//! part way puts back what was there before: all the new files or none.
//!
//! Every temporary file alive is also listed process-wide ([`track`]), so
//! that an interrupted program removes them ([`remove_tracked`], called by
//! the binary's SIGINT/SIGTERM handler), and [`OutputDir::create`] removes
//! the `.NAME.tmp` and `.NAME.old` files an earlier, killed run left.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files alive in this process, removed on an interrupt.
static TRACKED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Output directories this process created, removed on an interrupt when
/// nothing else is in them.
static CREATED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Set by [`remove_tracked`]: the process is ending.
static ENDING: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Lists `path`, a temporary file just created, for [`remove_tracked`]
/// (after it, while the process ends, the file is removed at once).
pub fn track(path: &Path) {
    let mut t = TRACKED.lock().unwrap_or_else(|e| e.into_inner());
    if ENDING.load(std::sync::atomic::Ordering::Relaxed) {
        let _ = fs::remove_file(path);
        return;
    }
    t.push(path.to_path_buf());
}

/// Takes `path` off the list (renamed or removed).
pub fn untrack(path: &Path) {
    let mut t = TRACKED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = t.iter().rposition(|p| p == path) {
        t.swap_remove(i);
    }
}

/// Removes every temporary file still listed (on an interrupt: nothing
/// else will), returning how many were there.
pub fn remove_tracked() -> usize {
    let mut t = TRACKED.lock().unwrap_or_else(|e| e.into_inner());
    ENDING.store(true, std::sync::atomic::Ordering::Relaxed);
    let paths = std::mem::take(&mut *t);
    drop(t);
    let removed = paths.iter().filter(|p| fs::remove_file(p).is_ok()).count();
    for dir in CREATED.lock().unwrap_or_else(|e| e.into_inner()).iter().rev() {
        let _ = fs::remove_dir(dir);
    }
    removed
}

/// Whether `name` is a temporary or set-aside file of this module's making.
fn is_leftover(name: &str) -> bool {
    name.starts_with('.') && (name.ends_with(".tmp") || name.ends_with(".old"))
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// A directory of output files committed together.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    created: bool,
    pending: Vec<(PathBuf, PathBuf)>,
    committed: bool,
    /// Names of files of this kind of output ([`OutputDir::owns`]).
    owned: Vec<String>,
}

impl OutputDir {
    /// Opens (creating if needed) the output directory.
    ///
    /// # Errors
    ///
    /// When the directory cannot be created.
    pub fn create(dir: impl Into<PathBuf>) -> io::Result<Self> {
        let dir = dir.into();
        let created = !dir.exists();
        fs::create_dir_all(&dir)?;
        if created {
            CREATED.lock().unwrap_or_else(|e| e.into_inner()).push(dir.clone());
        }
        // What a killed run left (spools, temporary and set-aside files).
        for e in fs::read_dir(&dir)?.flatten() {
            if e.file_name().to_str().is_some_and(is_leftover) && e.file_type().is_ok_and(|t| t.is_file()) {
                fs::remove_file(e.path())?;
            }
        }
        Ok(OutputDir { dir, created, pending: Vec::new(), committed: false, owned: Vec::new() })
    }

    /// Declares the files an output of this kind may hold: on commit, those
    /// of them this output did not write (an earlier output's) are removed,
    /// so that the directory holds one output.
    pub fn owns(&mut self, names: &[&str]) {
        self.owned.extend(names.iter().map(|n| n.to_string()));
    }

    /// The directory, as given to [`OutputDir::create`].
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// A buffered writer for `name` inside the directory, under a temporary name.
    ///
    /// # Errors
    ///
    /// When the file cannot be created.
    pub fn file(&mut self, name: &str) -> io::Result<BufWriter<File>> {
        let target = self.dir.join(name);
        let temp = temp_path(&target);
        let file = File::create(&temp)?;
        track(&temp);
        self.pending.push((temp, target));
        Ok(BufWriter::new(file))
    }

    /// Renames every file to its final name, all or none: files of an earlier
    /// output are first moved aside (`.NAME.old`), and restored if a rename
    /// fails.
    ///
    /// # Errors
    ///
    /// When a rename fails; the directory then holds what it held before
    /// (and the temporary files are removed).
    pub fn commit(mut self) -> io::Result<()> {
        let pending = std::mem::take(&mut self.pending);
        let old = |target: &Path| {
            let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            target.with_file_name(format!(".{name}.old"))
        };
        // Moved aside: (target, its old copy); renamed: targets now new.
        let mut aside: Vec<(PathBuf, PathBuf)> = Vec::new();
        let mut renamed: Vec<PathBuf> = Vec::new();
        let mut result = Ok(());
        for (temp, target) in &pending {
            if target.exists() {
                let o = old(target);
                if let Err(e) = fs::rename(target, &o) {
                    result = Err(e);
                    break;
                }
                aside.push((target.clone(), o));
            }
            if let Err(e) = fs::rename(temp, target) {
                result = Err(e);
                break;
            }
            renamed.push(target.clone());
        }
        if result.is_err() {
            for target in &renamed {
                let _ = fs::remove_file(target);
            }
            for (target, o) in &aside {
                let _ = fs::rename(o, target);
            }
            self.pending = pending;
            return result;
        }
        for (_, o) in &aside {
            let _ = fs::remove_file(o);
        }
        for (temp, _) in &pending {
            untrack(temp);
        }
        for name in &self.owned {
            let path = self.dir.join(name);
            if !pending.iter().any(|(_, target)| *target == path) && path.is_file() {
                fs::remove_file(&path)?;
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        for (temp, _) in &self.pending {
            let _ = fs::remove_file(temp);
            untrack(temp);
        }
        if !self.committed && self.created {
            let _ = fs::remove_dir(&self.dir);
        }
    }
}

/// One output file written under a temporary name and renamed on commit.
#[derive(Debug)]
pub struct AtomicFile {
    temp: PathBuf,
    target: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `path`: the bytes go to `.NAME.tmp` beside it until
    /// [`AtomicFile::commit`].
    ///
    /// # Errors
    ///
    /// When the temporary file cannot be created.
    pub fn create(path: impl Into<PathBuf>) -> io::Result<Self> {
        let target = path.into();
        let temp = temp_path(&target);
        let writer = Some(BufWriter::new(File::create(&temp)?));
        track(&temp);
        Ok(AtomicFile { temp, target, writer })
    }

    /// The buffered writer of the temporary file.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("not committed")
    }

    /// Flushes and renames the file to its final name.
    ///
    /// # Errors
    ///
    /// When flushing or renaming fails.
    pub fn commit(mut self) -> io::Result<()> {
        let mut w = self.writer.take().expect("not committed");
        let done = w.flush().and_then(|()| {
            drop(w);
            fs::rename(&self.temp, &self.target)
        });
        if done.is_err() {
            let _ = fs::remove_file(&self.temp);
        }
        untrack(&self.temp);
        done
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.temp);
            untrack(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("kilobee-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&p);
        p
    }

    #[test]
    fn uncommitted_directory_leaves_nothing() {
        let dir = scratch("drop");
        {
            let mut out = OutputDir::create(&dir).unwrap();
            writeln!(out.file("a.csv").unwrap(), "x").unwrap();
        }
        assert!(!dir.exists());
    }

    #[test]
    fn committed_directory_has_only_final_names() {
        let dir = scratch("commit");
        let mut out = OutputDir::create(&dir).unwrap();
        {
            let mut w = out.file("a.csv").unwrap();
            writeln!(w, "x").unwrap();
            w.flush().unwrap();
        }
        out.commit().unwrap();
        let names: Vec<String> =
            fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        assert_eq!(names, ["a.csv"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn atomic_file() {
        let dir = scratch("file");
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        {
            let mut f = AtomicFile::create(&path).unwrap();
            writeln!(f.writer(), "half").unwrap();
        }
        assert!(fs::read_dir(&dir).unwrap().next().is_none());
        let mut f = AtomicFile::create(&path).unwrap();
        writeln!(f.writer(), "whole").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "whole\n");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_commit_leaves_all_old_files_or_all_new_ones() {
        let dir = scratch("half");
        fs::create_dir_all(&dir).unwrap();
        fs::write(dir.join("a.csv"), "old a\n").unwrap();
        fs::write(dir.join("b.csv"), "old b\n").unwrap();
        let mut out = OutputDir::create(&dir).unwrap();
        for name in ["a.csv", "b.csv", "c.csv"] {
            let mut w = out.file(name).unwrap();
            writeln!(w, "new").unwrap();
            w.flush().unwrap();
        }
        // The second rename fails: its temporary file is gone.
        fs::remove_file(dir.join(".b.csv.tmp")).unwrap();
        assert!(out.commit().is_err());
        let mut names: Vec<String> =
            fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        assert_eq!(names, ["a.csv", "b.csv"]);
        assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), "old a\n");
        assert_eq!(fs::read_to_string(dir.join("b.csv")).unwrap(), "old b\n");
        // A whole commit replaces every file.
        let mut out = OutputDir::create(&dir).unwrap();
        for name in ["a.csv", "b.csv"] {
            let mut w = out.file(name).unwrap();
            writeln!(w, "new").unwrap();
            w.flush().unwrap();
        }
        out.commit().unwrap();
        assert_eq!(fs::read_to_string(dir.join("b.csv")).unwrap(), "new\n");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 2);
        fs::remove_dir_all(&dir).unwrap();
    }
}
