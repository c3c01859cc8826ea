//! The step before a run of a C-controller scenario: build its program
//! (`decision.program` with its defines) and load it, once per distinct
//! source, however many scenarios share it (the points of a sweep, the
//! replicates of a run).
//!
//! Reading a scenario never compiles: [`load`] (one scenario) or
//! [`Programs`] (many) is called explicitly by whoever runs it.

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
        let program = compile::build(&source)
            .and_then(|lib| Program::load(&lib))
            .map_err(|error| ScenarioError::Program { file: scenario.origin().to_string(), error })?;
        self.builds += 1;
        self.loaded.insert(source, program.clone());
        Ok(scenario.with_program(program))
    }

    /// How many programs were built and loaded.
    pub fn builds(&self) -> usize {
        self.builds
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
