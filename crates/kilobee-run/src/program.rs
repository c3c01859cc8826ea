//! The step before a run of a C-controller scenario: build its program
//! (`decision.program` with its defines) and load it, once per distinct
//! source, however many scenarios share it (the points of a sweep, the
//! replicates of a run).
//!
//! Reading a scenario never compiles: [`load`] (one scenario) or
//! [`Programs`] (many) is called explicitly by whoever runs it. What a build
//! has to say (the compiler's warnings, avr-gcc's warnings and the program's
//! size on the ATmega328P, whether its static data fits the robot's SRAM) is
//! kept as notes, once per distinct source, for the caller to show
//! ([`Programs::take_notes`]).

use std::collections::{HashMap, HashSet};
use std::path::PathBuf;
use std::sync::Arc;

use kilobee_kilolib::compile::{self, Source};
use kilobee_kilolib::program::Program;

use crate::scenario::{Scenario, ScenarioError};

/// Loaded programs by source: each distinct source is compiled (or found in
/// kilobee's compile cache) and loaded once.
#[derive(Default)]
pub struct Programs {
    loaded: HashMap<Source, Arc<Program>>,
    /// Compile-and-load steps done (one per distinct source).
    builds: usize,
    /// What the builds said, not yet taken.
    notes: Vec<String>,
    /// Program files already noted as changed since their scenario was written.
    noted: HashSet<String>,
}

impl Programs {
    /// No programs loaded yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// `scenario` with its C program attached, building and loading it on
    /// first use; scenarios without one come back unchanged.
    ///
    /// # Errors
    ///
    /// [`ScenarioError::Invalid`] when a program file does not resolve
    /// ([`Scenario::check_program_files`]) or a define is in none of its
    /// files; [`ScenarioError::Program`], naming the scenario's file, when the
    /// compiler is missing, the program does not compile or cannot be loaded.
    /// A program file changed since the scenario recorded its SHA-256 is a
    /// note ([`Scenario::program_changes`]).
    pub fn attach(&mut self, mut scenario: Scenario) -> Result<Scenario, ScenarioError> {
        for change in scenario.program_changes() {
            if self.noted.insert(change.clone()) {
                self.notes.push(format!("{change}: the run uses the file as it is now"));
            }
        }
        for g in 0..scenario.groups().len() {
            let Some(source) = scenario.group_source(g).cloned() else { continue };
            scenario.check_program_files(g)?;
            let program = match self.loaded.get(&source) {
                Some(p) => p.clone(),
                None => self.build(&scenario, g, source)?,
            };
            scenario = scenario.with_program(g, program);
        }
        Ok(scenario)
    }

    /// Builds and loads group `g`'s `source`, checking its defines, and keeps its notes.
    fn build(&mut self, scenario: &Scenario, g: usize, source: Source) -> Result<Arc<Program>, ScenarioError> {
        let file = scenario.origin().to_string();
        let build = compile::build(&source).map_err(|error| ScenarioError::Program { file: file.clone(), error })?;
        check_defines(scenario, g, &source, &build.inputs)?;
        let program =
            Program::load(&build.library).map_err(|error| ScenarioError::Program { file: file.clone(), error })?;
        self.notes.extend(build.notes());
        self.notes.push(format!(
            "{}: {} B of memory per robot (its copy of the program's globals and statics)",
            source.names(),
            program.footprint()
        ));
        self.builds += 1;
        self.loaded.insert(source, program.clone());
        Ok(program)
    }

    /// How many programs were built and loaded.
    pub fn builds(&self) -> usize {
        self.builds
    }

    /// The notes of the builds since last asked, one each (a note may span
    /// lines; each names the program's files): compiler warnings of the
    /// host build, the program's flash and static SRAM on the ATmega328P
    /// with avr-gcc's warnings (when avr-gcc is installed), and a note when
    /// its static data exceeds the robot's 2 KB of SRAM, and the memory each
    /// emulated robot has for its copy of the program. Each distinct
    /// source says its notes once, even when found in kilobee's cache, so
    /// the command can print them once to stderr.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }
}

/// `scenario` with its C program built, loaded and attached (unchanged when
/// it has none).
///
/// # Errors
///
/// As [`Programs::attach`].
pub fn load(scenario: Scenario) -> Result<Scenario, ScenarioError> {
    Programs::new().attach(scenario)
}

/// As [`load`], with the build's notes ([`Programs::take_notes`]).
///
/// # Errors
///
/// As [`Programs::attach`].
pub fn load_with_notes(scenario: Scenario) -> Result<(Scenario, Vec<String>), ScenarioError> {
    let mut programs = Programs::new();
    let scenario = programs.attach(scenario)?;
    Ok((scenario, programs.take_notes()))
}

/// Every define of group `g` is a name some file of its program reads: a
/// name in none of them is a typo (`LAMDA` for `LAMBDA`), which the compiler
/// cannot see, since an unused `-D` is silently ignored.
fn check_defines(scenario: &Scenario, g: usize, source: &Source, inputs: &[PathBuf]) -> Result<(), ScenarioError> {
    // The compiler's dependency list has every header; the listed files stand in without it.
    let files = if inputs.is_empty() { &source.files[..] } else { inputs };
    let texts: Vec<String> = files.iter().filter_map(|f| std::fs::read_to_string(f).ok()).collect();
    for (name, _) in &source.defines {
        if !texts.iter().any(|t| mentions(t, name)) {
            let field = match scenario.has_groups() {
                true => format!("group.{g}.defines.{name}"),
                false => format!("decision.defines.{name}"),
            };
            return Err(ScenarioError::Invalid {
                file: scenario.origin().to_string(),
                message: format!(
                    "{field}: {name} appears in none of the program's files ({}): a misspelt define?",
                    source.names()
                ),
            });
        }
    }
    Ok(())
}

/// Whether `text` has `name` as a whole identifier.
fn mentions(text: &str, name: &str) -> bool {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(name).any(|(i, _)| {
        let before = text[..i].chars().next_back().is_none_or(|c| !ident(c));
        let after = text[i + name.len()..].chars().next().is_none_or(|c| !ident(c));
        before && after
    })
}

#[cfg(test)]
mod tests {
    use super::mentions;

    #[test]
    fn names_are_whole_identifiers() {
        let text = "#ifndef LAMBDA\n#define LAMBDA 60\nint x = MY_LAMBDA2;";
        assert!(mentions(text, "LAMBDA"));
        assert!(!mentions(text, "LAMDA"));
        assert!(!mentions(text, "LAMBDA2"));
        assert!(!mentions(text, "MY"));
        assert!(mentions(text, "MY_LAMBDA2"));
    }
}
