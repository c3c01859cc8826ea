//! `--set KEY=VALUE`: a scenario key changed on the command line, with the
//! path rules of sweep axes and Python's `Scenario.with_`.

use anyhow::Result;
use clap::Args;
use kilobee_run::Scenario;

use crate::bad;

#[derive(Debug, Args, Default)]
pub struct SetArgs {
    /// Change a scenario key as if the file said so (repeatable): KEY a dotted
    /// path as sweep axes take them (record.trajectory_every, model.sites.0.discovery,
    /// group.1.defines.LAMBDA), VALUE a TOML value (0.5, 80, "c", [1, 2], true) or a bare word.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

impl SetArgs {
    /// The edits, in the order given.
    ///
    /// # Errors
    ///
    /// A bad-input error naming the first malformed `--set`.
    pub fn edits(&self) -> Result<Vec<(String, toml::Value)>> {
        self.set.iter().map(|a| kilobee_run::scenario::parse_assignment(a).map_err(bad)).collect()
    }

    /// The `--set` arguments as given.
    pub fn given(&self) -> &[String] {
        &self.set
    }
}

/// A note on stderr for each edited key no robot reads: the run goes ahead
/// (a sweep axis of such a key is refused instead).
pub fn note_unread(scenario: &Scenario, edits: &[(String, toml::Value)]) {
    for (key, _) in edits {
        if let Err(m) = scenario.reads(key) {
            eprintln!("note: --set {key}: {m}");
        }
    }
}
