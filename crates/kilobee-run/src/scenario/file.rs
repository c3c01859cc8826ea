//! The scenario file's TOML layout: what serde reads and writes, before any
//! range check. Every key is optional (`model` unless a robot runs the bee
//! rule); unknown keys are errors.

use std::collections::BTreeMap;

use kilobee_kilobots::params::{
    CollisionParams, ControllerKind, DecisionParams, Define, IrParams, LedStates, ProgramFiles, RobotParams, WalkParams,
};
use kilobee_model::Dance;
use kilobee_swarm::well_mixed::EngineKind;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{Level, Record};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileScenario {
    pub level: Option<Level>,
    pub seed: Option<Seed>,
    pub replicates: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kilobee_version: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<FileModel>,
    #[serde(default)]
    pub swarm: FileSwarm,
    #[serde(default)]
    pub time: FileTime,
    #[serde(default)]
    pub arena: FileArena,
    #[serde(default)]
    pub network: FileNetwork,
    #[serde(default)]
    pub robot: RobotParams,
    #[serde(default)]
    pub ir: IrParams,
    #[serde(default)]
    pub walk: WalkParams,
    #[serde(default)]
    pub decision: DecisionParams,
    #[serde(default)]
    pub collision: CollisionParams,
    #[serde(default)]
    pub record: Record,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub group: Vec<FileGroup>,
    /// SHA-256 of each C program file, by absolute path, as resolved.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub program_sha256: BTreeMap<String, String>,
}

/// One `[[group]]` table: robots with their own program, placement and
/// camera status. Unset program keys fall back to `[decision]`'s.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileGroup {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerKind>,
    #[serde(default, skip_serializing_if = "ProgramFiles::is_none")]
    pub program: ProgramFiles,
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub defines: BTreeMap<String, Define>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub led_states: Option<LedStates>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial: Option<Vec<u64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub positions: Option<GroupPositions>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counted: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loop_s: Option<f64>,
}

/// A group's fixed positions: a list of `[x, y]` (cm) or a CSV file with
/// columns `x,y` (relative to the scenario file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub(super) enum GroupPositions {
    File(String),
    List(Vec<[f64; 2]>),
}

/// A seed: any u64. TOML integers stop at i64::MAX, so larger seeds (those
/// derived per sweep point or study run) are written as a decimal string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Seed(pub u64);

impl Serialize for Seed {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match i64::try_from(self.0) {
            Ok(i) => s.serialize_i64(i),
            Err(_) => s.serialize_str(&self.0.to_string()),
        }
    }
}

impl<'de> Deserialize<'de> for Seed {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Seed;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a whole number in [0, 18446744073709551615] (larger than 2^63 - 1 as a decimal string)")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Seed, E> {
                Ok(Seed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Seed, E> {
                u64::try_from(v).map(Seed).map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Seed, E> {
                v.parse().map(Seed).map_err(|_| E::invalid_value(serde::de::Unexpected::Str(v), &self))
            }
        }
        d.deserialize_any(Visitor)
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileArena {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    pub bot_diameter: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub positions: Option<String>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileNetwork {
    pub r_int: Option<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileModel {
    pub lambda: f64,
    pub dance: Option<Dance>,
    pub sites: Vec<FileSite>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSite {
    pub quality: f64,
    pub discovery: f64,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSwarm {
    pub n: Option<u64>,
    pub initial: Option<Vec<u64>>,
    pub engine: Option<EngineKind>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileTime {
    pub steps: Option<u64>,
    pub transient: Option<u64>,
}
