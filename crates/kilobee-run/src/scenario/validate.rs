//! From the file's layout to a typed [`Scenario`]: every default filled in
//! and every range checked, one check per function, each error naming the
//! field, the value and the allowed range.

use std::path::Path;

use kilobee_kilobots::params::{ControllerKind, Params};
use kilobee_model::{Dance, Model, ParamError, Site, Swarm};
use kilobee_space::Arena;
use kilobee_swarm::well_mixed::{EngineKind, MAX_AGENTS};

use super::file::{FileArena, FileGroup, FileScenario, FileSwarm};
use super::group::{self, Group};
use super::paths;
use super::positions::{self, Positions};
use super::{Level, MAX_N, MAX_REPLICATES, MAX_STEPS, Overrides, Record, Scenario};

/// Largest `record.trajectory_every`, loops.
const MAX_TRAJECTORY_EVERY: u64 = 100_000_000;

/// Validates `raw` (relative paths from `dir`) with `overrides` applied.
pub(super) fn resolve(raw: FileScenario, overrides: &Overrides, dir: &Path) -> Result<Scenario, ParamError> {
    let level = overrides.level.or(raw.level).unwrap_or(Level::WellMixed);
    let model = match &raw.model {
        Some(m) => {
            let sites = m.sites.iter().map(|s| Site::new(s.quality, s.discovery)).collect();
            Some(Model::new(sites, m.lambda, m.dance.unwrap_or(Dance::Geometric))?)
        }
        None => None,
    };
    // Without a model the observed states are the camera's colours.
    let states = model.as_ref().map_or(COLOURS, |m| m.k() + 1);
    let replicates = overrides.replicates.or(raw.replicates).unwrap_or(1);
    in_range("replicates", replicates, 1, MAX_REPLICATES)?;
    let kilobots =
        Params { robot: raw.robot, ir: raw.ir, walk: raw.walk, decision: raw.decision, collision: raw.collision };
    kilobots.validate()?;
    let (n, swarm, groups) = if raw.group.is_empty() {
        one_group(&raw.swarm, &kilobots, model.as_ref(), states)?
    } else {
        listed_groups(&raw.group, &raw.swarm, &raw.arena, &kilobots, level, states, dir)?
    };
    check_model(model.as_ref(), level, &groups)?;
    check_memory(level, n)?;
    check_led_states(&groups, &raw.group, states, model.is_some())?;
    let engine = raw.swarm.engine.unwrap_or_default();
    check_engine(engine, n)?;
    let steps = raw.time.steps.unwrap_or(300);
    in_range("time.steps", steps, 1, MAX_STEPS)?;
    let transient = raw.time.transient.unwrap_or(50.min(steps));
    if transient > steps {
        return Err(ParamError::new("time.transient", transient, format!("[0, time.steps = {steps}]")));
    }
    let arena = arena(&raw.arena, n)?;
    group::check_positions(&groups, &arena)?;
    let positions = match &raw.arena.positions {
        None => None,
        Some(given) => Some(given_positions(&paths::existing_file("arena.positions", given, dir)?, &arena, n)?),
    };
    let r_int = raw.network.r_int.unwrap_or(6.5);
    if !(r_int.is_finite() && r_int >= 0.0) {
        return Err(ParamError::new("network.r_int", r_int, "a finite number >= 0 (cm)"));
    }
    // Beyond the arena's diameter every pair is linked: larger values change
    // nothing but the work of finding the pairs.
    if r_int > 2.0 * arena.radius() {
        return Err(ParamError::new(
            "network.r_int",
            r_int,
            format!("at most the arena's diameter, 2 R = {} cm (every pair is linked there)", 2.0 * arena.radius()),
        ));
    }
    check_record(&raw.record, &kilobots)?;
    if level == Level::Kilobots {
        check_emulated(n, steps, &kilobots)?;
    }
    if matches!(level, Level::Quenched | Level::Kilobots) && positions.is_none() {
        let random = groups.iter().filter(|g| g.positions.is_none()).map(|g| g.count()).sum();
        check_random_placement(random, &arena)?;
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
        grouped: !raw.group.is_empty(),
        groups,
        origin: String::new(),
        programs: Vec::new(),
        program_sha256: Default::default(),
        recorded_sha256: Default::default(),
    })
}

/// Camera colour classes a run without a model counts (off, red, green,
/// blue, white, yellow, magenta, cyan).
pub(super) const COLOURS: usize = 8;

/// The swarm of a file without groups: `[swarm]` as one implicit group.
fn one_group(
    raw: &FileSwarm,
    kilobots: &Params,
    model: Option<&Model>,
    states: usize,
) -> Result<(u64, Swarm, Vec<Group>), ParamError> {
    let n = raw.n.unwrap_or(35);
    in_range("swarm.n", n, 1, MAX_N)?;
    let swarm = match (&raw.initial, model) {
        (Some(_), None) => {
            return Err(ParamError::new("swarm.initial", "(set)", "unset without a [model] (states are LED colours)"));
        }
        (Some(initial), Some(_)) => Swarm::new(n, initial.clone(), states - 1)?,
        (None, _) => Swarm::uncommitted(n, states - 1)?,
    };
    let group = Group::implicit(n, &kilobots.decision, swarm.initial().to_vec(), kilobots.robot.loop_s);
    Ok((n, swarm, vec![group]))
}

/// The swarm of a file with `[[group]]` tables: the counted robots, with
/// their initial states summed over the counted groups.
fn listed_groups(
    raw_groups: &[FileGroup],
    raw_swarm: &FileSwarm,
    raw_arena: &FileArena,
    kilobots: &Params,
    level: Level,
    states: usize,
    dir: &Path,
) -> Result<(u64, Swarm, Vec<Group>), ParamError> {
    if level != Level::Kilobots {
        return Err(ParamError::new("group", level.name(), "[[group]] tables only at level = \"kilobots\""));
    }
    let groups = group::resolve(raw_groups, kilobots, states, dir)?;
    let total: u64 = groups.iter().map(Group::count).sum();
    if let Some(n) = raw_swarm.n.filter(|&n| n != total) {
        return Err(ParamError::new("swarm.n", n, format!("{total}, the robots of the groups (or leave it out)")));
    }
    if raw_swarm.initial.is_some() {
        return Err(ParamError::new(
            "swarm.initial",
            "(set)",
            "unset with [[group]] tables (give each group's initial)",
        ));
    }
    if raw_arena.positions.is_some() {
        return Err(ParamError::new(
            "arena.positions",
            "(set)",
            "unset with [[group]] tables (give each group's positions)",
        ));
    }
    let mut initial = vec![0u64; states];
    for g in groups.iter().filter(|g| g.counted) {
        initial.iter_mut().zip(&g.initial).for_each(|(a, b)| *a += b);
    }
    let counted: u64 = initial.iter().sum();
    if counted == 0 {
        return Err(ParamError::new("group", "no group counted", "at least one group with counted = true"));
    }
    Ok((total, Swarm::new(counted, initial, states - 1)?, groups))
}

/// A model is needed by the bee rule and by every level but the emulator.
fn check_model(model: Option<&Model>, level: Level, groups: &[Group]) -> Result<(), ParamError> {
    if model.is_some() {
        return Ok(());
    }
    if level != Level::Kilobots {
        return Err(ParamError::new("model", "(unset)", format!("a [model] table at level = \"{}\"", level.name())));
    }
    if let Some(g) = groups.iter().find(|g| g.controller == ControllerKind::Bee) {
        return Err(ParamError::new(
            "model",
            "(unset)",
            format!("a [model] table: robots of {} run the bee rule (controller = \"bee\")", g.name),
        ));
    }
    Ok(())
}

/// Memory a run plans per emulated robot and per quenched agent, bytes:
/// about twice what was measured (0.5 KiB and 64 B a robot or agent, at
/// N = 50 000 and 10^6).
const BYTES_PER_ROBOT: u64 = 1024;
const BYTES_PER_AGENT: u64 = 128;

/// Refuses a spatial swarm whose memory estimate exceeds the limit
/// (`kilobee_format::limits`), before anything is allocated.
fn check_memory(level: Level, n: u64) -> Result<(), ParamError> {
    let per = match level {
        Level::Kilobots => BYTES_PER_ROBOT,
        Level::Quenched => BYTES_PER_AGENT,
        _ => return Ok(()),
    };
    let (need, limit) = (n.saturating_mul(per), kilobee_format::limits::max_memory_bytes());
    if need > limit {
        use kilobee_format::limits::{MAX_MEMORY_VAR, bytes_in_words};
        return Err(ParamError::new(
            "swarm.n",
            n,
            format!(
                "at most {} at level = \"{}\": about {} needed against the limit of {} ({MAX_MEMORY_VAR} raises it)",
                limit / per,
                level.name(),
                bytes_in_words(need),
                bytes_in_words(limit)
            ),
        ));
    }
    Ok(())
}

/// With a model, the camera counts LED colours as its states: each colour a
/// counted group maps away from the default must name one of the `states`
/// (checked here rather than when the first frame is counted; the defaults
/// stay, so that one site's swarm keeps blue = 2 for robots that never show it).
fn check_led_states(groups: &[Group], raw: &[FileGroup], states: usize, model: bool) -> Result<(), ParamError> {
    if !model {
        return Ok(());
    }
    for (i, g) in groups.iter().enumerate().filter(|(_, g)| g.counted) {
        let colours = g.led_states.to_colours();
        let defaults = kilobee_kilobots::params::LedStates::default().to_colours();
        if let Some(c) = (0..colours.len()).find(|&c| colours[c] != defaults[c] && usize::from(colours[c]) >= states) {
            let own = raw.get(i).is_some_and(|r| r.led_states.is_some());
            let table = if own { format!("group.{i}.led_states") } else { "decision.led_states".to_string() };
            return Err(ParamError::new(
                format!("{table}.{}", kilobee_format::led::COLOURS[c]),
                colours[c],
                format!("a state from 0 to {} (uncommitted, then one per site of [model])", states - 1),
            ));
        }
    }
    Ok(())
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
