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

use std::collections::HashMap;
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
    /// [`ScenarioError::Program`], naming the scenario's file, when the
    /// compiler is missing, the program does not compile or cannot be loaded.
    pub fn attach(&mut self, scenario: Scenario) -> Result<Scenario, ScenarioError> {
        let Some(source) = scenario.program_source() else { return Ok(scenario) };
        if let Some(p) = self.loaded.get(&source) {
            return Ok(scenario.with_program(p.clone()));
        }
        let (program, notes) = compile::build(&source)
            .and_then(|build| Ok((Program::load(&build.library)?, build.notes())))
            .map_err(|error| ScenarioError::Program { file: scenario.origin().to_string(), error })?;
        self.notes.extend(notes);
        self.notes.push(format!(
            "{}: {} B of memory per robot (its copy of the program's globals and statics)",
            source.files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", "),
            program.footprint()
        ));
        self.builds += 1;
        self.loaded.insert(source, program.clone());
        Ok(scenario.with_program(program))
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
