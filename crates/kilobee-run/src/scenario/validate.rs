//! From the file's layout to a typed [`Scenario`]: every default filled in
//! and every range checked, one check per function, each error naming the
//! field, the value and the allowed range.

use std::path::Path;

use kilobee_kilobots::params::Params;
use kilobee_model::{Dance, Model, ParamError, Site, Swarm};
use kilobee_space::Arena;
use kilobee_swarm::well_mixed::{EngineKind, MAX_AGENTS};

use super::file::{FileArena, FileScenario};
use super::positions::{self, Positions};
use super::{Level, MAX_N, MAX_REPLICATES, MAX_STEPS, Overrides, Record, Scenario};

/// Largest `record.trajectory_every`, loops.
const MAX_TRAJECTORY_EVERY: u64 = 100_000_000;

/// Validates `raw` (relative paths from `dir`) with `overrides` applied.
pub(super) fn resolve(raw: FileScenario, overrides: &Overrides, dir: &Path) -> Result<Scenario, ParamError> {
    let dance = raw.model.dance.unwrap_or(Dance::Geometric);
    let sites = raw.model.sites.iter().map(|s| Site::new(s.quality, s.discovery)).collect();
    let model = Model::new(sites, raw.model.lambda, dance)?;
    let replicates = overrides.replicates.or(raw.replicates).unwrap_or(1);
    in_range("replicates", replicates, 1, MAX_REPLICATES)?;
    let n = raw.swarm.n.unwrap_or(35);
    in_range("swarm.n", n, 1, MAX_N)?;
    let swarm = match raw.swarm.initial {
        Some(initial) => Swarm::new(n, initial, model.k())?,
        None => Swarm::uncommitted(n, model.k())?,
    };
    let engine = raw.swarm.engine.unwrap_or_default();
    check_engine(engine, n)?;
    let steps = raw.time.steps.unwrap_or(300);
    in_range("time.steps", steps, 1, MAX_STEPS)?;
    let transient = raw.time.transient.unwrap_or(50.min(steps));
    if transient > steps {
        return Err(ParamError::new("time.transient", transient, format!("[0, time.steps = {steps}]")));
    }
    let arena = arena(&raw.arena, n)?;
    let positions = match &raw.arena.positions {
        None => None,
        Some(given) => Some(given_positions(&dir.join(given), &arena, n)?),
    };
    let r_int = raw.network.r_int.unwrap_or(6.5);
    if !(r_int.is_finite() && r_int >= 0.0) {
        return Err(ParamError::new("network.r_int", r_int, "a finite number >= 0 (cm)"));
    }
    let level = overrides.level.or(raw.level).unwrap_or(Level::WellMixed);
    let kilobots =
        Params { robot: raw.robot, ir: raw.ir, walk: raw.walk, decision: raw.decision, collision: raw.collision };
    kilobots.validate()?;
    check_record(&raw.record, &kilobots)?;
    if level == Level::Kilobots {
        check_emulated(n, steps, &kilobots)?;
    }
    if matches!(level, Level::Quenched | Level::Kilobots) && positions.is_none() {
        check_random_placement(n, &arena)?;
    }
    let seed = overrides.seed.or(raw.seed.map(|s| s.0)).unwrap_or(1);
    Ok(Scenario {
        level,
        seed,
        replicates,
        model,
        swarm,
        engine,
        steps,
        transient,
        arena,
        r_int,
        positions,
        kilobots,
        record: raw.record,
        origin: String::new(),
        program: None,
    })
}

fn in_range(field: &str, value: u64, min: u64, max: u64) -> Result<(), ParamError> {
    if (min..=max).contains(&value) { Ok(()) } else { Err(ParamError::new(field, value, format!("[{min}, {max}]"))) }
}

fn check_engine(engine: EngineKind, n: u64) -> Result<(), ParamError> {
    if engine == EngineKind::Agents && n > MAX_AGENTS {
        return Err(ParamError::new(
            "swarm.n",
            n,
            format!("[1, {MAX_AGENTS}] with swarm.engine = \"agents\" (\"counts\" has no such limit)"),
        ));
    }
    Ok(())
}

/// The arena from its radius, or from a density and N; not both.
fn arena(raw: &FileArena, n: u64) -> Result<Arena, ParamError> {
    let d = raw.bot_diameter.unwrap_or(3.3);
    match (raw.radius, raw.density) {
        (Some(_), Some(density)) => {
            Err(ParamError::new("arena.density", density, "unset when arena.radius is given (give one of the two)"))
        }
        (_, Some(density)) => Arena::with_density(n, density, d),
        (radius, None) => Arena::new(radius.unwrap_or(20.0), d),
    }
}

fn given_positions(path: &Path, arena: &Arena, n: u64) -> Result<Positions, ParamError> {
    let points = positions::read(path)?;
    arena.validate(&points, n, "arena.positions")?;
    let path = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string();
    Ok(Positions { path, points })
}

fn check_record(record: &Record, kilobots: &Params) -> Result<(), ParamError> {
    if record.trajectory_every > MAX_TRAJECTORY_EVERY {
        return Err(ParamError::new("record.trajectory_every", record.trajectory_every, "[0, 10^8] loops"));
    }
    let window = kilobots.decision.window;
    if let Some(&dt) = record.contacts_delta_t.iter().find(|&&dt| dt > window) {
        return Err(ParamError::new("record.contacts_delta_t", dt, format!("[0, decision.window = {window}] loops")));
    }
    if !(record.contacts_r_max.is_finite() && record.contacts_r_max > 0.0) {
        return Err(ParamError::new("record.contacts_r_max", record.contacts_r_max, "a finite number > 0 (cm)"));
    }
    Ok(())
}

/// Limits of the emulator: robot ids and loop counters.
fn check_emulated(n: u64, steps: u64, kilobots: &Params) -> Result<(), ParamError> {
    if n > u32::MAX as u64 / 2 {
        return Err(ParamError::new("swarm.n", n, "at most 2^31 robots"));
    }
    if steps.saturating_mul(kilobots.decision.window) > 1 << 40 {
        return Err(ParamError::new("time.steps", steps, "at most 2^40 loops in all (steps x decision.window)"));
    }
    Ok(())
}

/// Random sequential addition cannot place discs beyond its jamming coverage.
fn check_random_placement(n: u64, arena: &Arena) -> Result<(), ParamError> {
    use kilobee_space::arena::RSA_JAMMING;
    let d = arena.bot_diameter();
    let fraction = n as f64 * (0.5 * d).powi(2) / arena.radius().powi(2);
    if fraction > RSA_JAMMING {
        return Err(ParamError::new(
            "swarm.n",
            n,
            format!(
                "at most {} discs of diameter {d} cm in an arena of radius {} cm (random packing covers at most {})",
                (RSA_JAMMING * arena.radius().powi(2) / (0.5 * d).powi(2)).floor(),
                arena.radius(),
                RSA_JAMMING
            ),
        ));
    }
    if n > u32::MAX as u64 / 2 {
        return Err(ParamError::new("swarm.n", n, "at most 2^31 agents at the quenched level"));
    }
    Ok(())
}
