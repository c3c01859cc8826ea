//! Building an emulated swarm for one replicate: positions, bodies with their
//! per-robot variation, the medium and the controllers, each from its own
//! random stream of `(seed, replicate)`.

use std::ops::Range;

use kilobee_model::{Model, ParamError, Swarm};
use kilobee_random::stream::{self, StreamRng};
use kilobee_space::{Arena, PlacementError, Point};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

use crate::bee::{Bee, BeeSettings};
use crate::controller::Controller;
use crate::emulator::Emulator;
use crate::medium::Medium;
use crate::params::{IrModel, Params};
use crate::robot_model::RobotModel;
use crate::walk::WalkController;
use crate::world::World;

/// Why a swarm could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    /// A parameter out of its allowed range ([`Params::validate`]).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// Random positions could not be placed (the swarm too dense for the
    /// arena).
    #[error(transparent)]
    Placement(#[from] PlacementError),
}

fn factor<R: Rng + ?Sized>(rng: &mut R, spread: f64) -> f64 {
    let z: f64 = StandardNormal.sample(rng);
    (1.0 + spread * z).clamp(0.5, 1.5)
}

/// The world of replicate `replicate`: given or random positions, random
/// headings, per-robot speed and turning factors.
///
/// # Errors
///
/// When random positions cannot be placed.
pub fn world(
    n: u64,
    arena: &Arena,
    positions: Option<&[Point]>,
    params: &Params,
    seed: u64,
    replicate: u64,
) -> Result<World, PlacementError> {
    let positions: Vec<Point> = match positions {
        Some(p) => p.to_vec(),
        None => spatial_order(arena.place(n, &mut stream::rng(seed, replicate, stream::PLACEMENT))?, arena.radius()),
    };
    Ok(world_at(arena, &positions, params, seed, replicate))
}

/// The world of replicate `replicate` with robot `i` at `fixed[i]` when it is
/// given (a beacon at the centre, robots at set places) and the others at
/// random positions that also keep clear of the fixed robots
/// ([`Arena::place_among`], from the placement stream), ordered along the
/// Z-order curve among themselves and handed to the other ids in id order;
/// headings and factors as [`world`]. With no position given this is
/// `world(n, arena, None, ..)`, with every one given `world(n, arena,
/// Some(..), ..)`, draw for draw.
///
/// # Errors
///
/// When the random positions cannot be placed.
pub fn world_placed(
    arena: &Arena,
    fixed: &[Option<Point>],
    params: &Params,
    seed: u64,
    replicate: u64,
) -> Result<World, PlacementError> {
    let given: Vec<Point> = fixed.iter().flatten().copied().collect();
    let m = (fixed.len() - given.len()) as u64;
    let random = if m == 0 {
        Vec::new()
    } else {
        let placed = arena.place_among(m, &given, &mut stream::rng(seed, replicate, stream::PLACEMENT))?;
        spatial_order(placed, arena.radius())
    };
    let mut random = random.into_iter();
    let positions: Vec<Point> =
        fixed.iter().map(|p| p.unwrap_or_else(|| random.next().expect("one random position per free robot"))).collect();
    Ok(world_at(arena, &positions, params, seed, replicate))
}

/// The world with robots at `positions`, their headings and factors drawn
/// from the bodies stream, robot by robot.
fn world_at(arena: &Arena, positions: &[Point], params: &Params, seed: u64, replicate: u64) -> World {
    let mut rng = stream::rng(seed, replicate, stream::BODIES);
    let mut headings = Vec::with_capacity(positions.len());
    let mut speed = Vec::with_capacity(positions.len());
    let mut turn = Vec::with_capacity(positions.len());
    let omega = params.robot.turn_rate.to_radians();
    for _ in 0..positions.len() {
        headings.push(rng.random::<f64>() * std::f64::consts::TAU);
        speed.push(params.robot.speed * factor(&mut rng, params.robot.speed_spread));
        turn.push(omega * factor(&mut rng, params.robot.turn_spread));
    }
    World::new(arena.radius(), arena.bot_diameter(), params, positions, &headings, &speed, &turn)
}

/// Random positions renumbered along a Z-order (Morton) curve of 8 cm cells,
/// so that robots close in space are close in memory. The positions are i.i.d.,
/// so this is only a relabelling.
fn spatial_order(mut points: Vec<Point>, radius: f64) -> Vec<Point> {
    points.sort_by_key(|&p| crate::world::morton(p, radius, 8.0));
    points
}

/// Robot `i`'s initial state in replicate `replicate`, as [`bees`] assigns
/// them: random order with random positions, rank order with given ones.
pub fn initial_states(swarm: &Swarm, given_positions: bool, seed: u64, replicate: u64) -> Vec<u8> {
    if given_positions {
        swarm.states_by_rank()
    } else {
        shuffled_states(swarm, &mut stream::rng(seed, replicate, stream::STATES))
    }
}

/// Initial states of `swarm` in a random order (Fisher–Yates on `rng`): with
/// spatially ordered robots, assigning by rank would cluster the states.
fn shuffled_states<R: Rng + ?Sized>(swarm: &Swarm, rng: &mut R) -> Vec<u8> {
    let mut states = swarm.states_by_rank();
    shuffle(&mut states, rng);
    states
}

fn shuffle<R: Rng + ?Sized>(states: &mut [u8], rng: &mut R) {
    for i in (1..states.len()).rev() {
        let j = rng.random_range(0..=i);
        states.swap(i, j);
    }
}

/// One group of robots for [`group_initial_states`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupStates<'a> {
    /// The group's robot ids.
    pub ids: Range<u32>,
    /// Its robots per state `[n_0, n_1, ..]`, summing to the ids' count.
    pub initial: &'a [u64],
    /// States by rank (the group's robots are at given positions, as
    /// [`initial_states`] does with given positions) rather than shuffled.
    pub by_rank: bool,
}

/// Each robot's initial state, by id, for robots in groups: group by group
/// in the order given, its states by rank, or shuffled (Fisher–Yates) from
/// the one states stream of the replicate, which the groups share in turn.
/// A single group of every robot gives [`initial_states`]. Ids in no group
/// start in state 0.
///
/// # Panics
///
/// When a group's counts do not sum to its number of ids (the scenario
/// checks it).
pub fn group_initial_states(groups: &[GroupStates<'_>], seed: u64, replicate: u64) -> Vec<u8> {
    let n = groups.iter().map(|g| g.ids.end).max().unwrap_or(0) as usize;
    let mut states = vec![0u8; n];
    let mut rng = stream::rng(seed, replicate, stream::STATES);
    for g in groups {
        let own = &mut states[g.ids.start as usize..g.ids.end as usize];
        assert_eq!(g.initial.iter().sum::<u64>(), own.len() as u64, "group {:?}: counts {:?}", g.ids, g.initial);
        let mut at = 0;
        for (state, &count) in g.initial.iter().enumerate() {
            own[at..at + count as usize].fill(state as u8);
            at += count as usize;
        }
        if !g.by_rank {
            shuffle(own, &mut rng);
        }
    }
    states
}

/// The emulator of `world` under `params.ir.model`: the ideal medium, or the
/// robot model's clocks and channel ([`RobotModel`]).
fn emulator<C: Controller>(
    world: World,
    params: &Params,
    seed: u64,
    replicate: u64,
    controllers: Vec<C>,
) -> Result<Emulator<C>, BuildError> {
    let n = controllers.len();
    let rngs: Vec<StreamRng> = (0..n as u64).map(|i| stream::rng(seed, replicate, stream::ROBOT + i)).collect();
    if params.ir.model == IrModel::Robot {
        let model = RobotModel::new(params, world.bodies().slots(), seed, replicate)?;
        return Ok(Emulator::robot(world, model, controllers, rngs, params.collision.reorder_every));
    }
    let medium = Medium::new(
        n,
        params.loops(params.ir.period),
        params.ir.range,
        params.ir.success,
        params.ir.distance_noise,
        stream::rng(seed, replicate, stream::MEDIUM),
    );
    let mut e = Emulator::new(world, medium, controllers, rngs, params.collision.reorder_every);
    e.loop_s = Some(params.robot.loop_s);
    Ok(e)
}

/// A swarm running the bee decision controller. With random positions the
/// initial states are assigned in random order; with given positions robot `i`
/// (row i of the file) starts in the state of its rank in `swarm.initial()`.
///
/// # Errors
///
/// Invalid parameters, or positions that cannot be placed.
pub fn bees(
    model: &Model,
    swarm: &Swarm,
    arena: &Arena,
    positions: Option<&[Point]>,
    params: &Params,
    seed: u64,
    replicate: u64,
) -> Result<Emulator<Bee>, BuildError> {
    params.validate()?;
    let world = world(swarm.n(), arena, positions, params, seed, replicate)?;
    let settings = BeeSettings::new(model, params);
    let states = initial_states(swarm, positions.is_some(), seed, replicate);
    let controllers = states.into_iter().map(|s| Bee::new(settings.clone(), s)).collect();
    emulator(world, params, seed, replicate, controllers)
}

/// A swarm in which every robot runs the persistent random walk.
///
/// # Errors
///
/// Invalid parameters, or positions that cannot be placed.
pub fn walkers(
    n: u64,
    arena: &Arena,
    positions: Option<&[Point]>,
    params: &Params,
    seed: u64,
    replicate: u64,
) -> Result<Emulator<WalkController>, BuildError> {
    programs(n, arena, positions, params, seed, replicate, |_| WalkController::new(params))
}

/// A swarm of `fixed.len()` robots placed as [`world_placed`] places them,
/// robot `i` running `program(i)`: robots of several groups, each group
/// with its own controller (an enum of them).
///
/// # Errors
///
/// Invalid parameters, or positions that cannot be placed.
pub fn placed_programs<C: Controller>(
    arena: &Arena,
    fixed: &[Option<Point>],
    params: &Params,
    seed: u64,
    replicate: u64,
    program: impl FnMut(u64) -> C,
) -> Result<Emulator<C>, BuildError> {
    params.validate()?;
    let world = world_placed(arena, fixed, params, seed, replicate)?;
    let controllers = (0..fixed.len() as u64).map(program).collect();
    emulator(world, params, seed, replicate, controllers)
}

/// A swarm in which robot `i` runs `program(i)`: any controller, with the
/// bodies, medium and random streams every swarm of this seed gets.
///
/// # Errors
///
/// Invalid parameters, or positions that cannot be placed.
pub fn programs<C: Controller>(
    n: u64,
    arena: &Arena,
    positions: Option<&[Point]>,
    params: &Params,
    seed: u64,
    replicate: u64,
    program: impl FnMut(u64) -> C,
) -> Result<Emulator<C>, BuildError> {
    params.validate()?;
    let world = world(n, arena, positions, params, seed, replicate)?;
    let controllers = (0..n).map(program).collect();
    emulator(world, params, seed, replicate, controllers)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn same(a: &World, b: &World) -> bool {
        // Debug prints every float in full: equal text is equal bits.
        format!("{a:?}") == format!("{b:?}")
    }

    #[test]
    fn placing_with_nothing_or_everything_fixed_is_the_plain_world() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        let params = Params::default();
        for replicate in 0..5 {
            let free = world_placed(&arena, &[None; 35], &params, 11, replicate).unwrap();
            assert!(same(&free, &world(35, &arena, None, &params, 11, replicate).unwrap()));
            let given: Vec<Point> = free.bodies().positions().to_vec();
            let fixed: Vec<Option<Point>> = given.iter().copied().map(Some).collect();
            let all = world_placed(&arena, &fixed, &params, 11, replicate).unwrap();
            assert!(same(&all, &world(35, &arena, Some(&given), &params, 11, replicate).unwrap()));
        }
    }

    #[test]
    fn fixed_robots_keep_their_place_and_the_others_avoid_them() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        let params = Params::default();
        let mut fixed = vec![None; 38];
        fixed[0] = Some([0.0, 0.0]);
        fixed[36] = Some([6.0, 0.0]);
        fixed[37] = Some([-6.0, 0.0]);
        for replicate in 0..20 {
            let w = world_placed(&arena, &fixed, &params, 3, replicate).unwrap();
            let b = w.bodies();
            let at: Vec<Point> = (0..38u32).map(|id| b.position(b.slot(id))).collect();
            assert_eq!([at[0], at[36], at[37]], [[0.0, 0.0], [6.0, 0.0], [-6.0, 0.0]]);
            assert!(arena.validate(&at, 38, "placed").is_ok(), "replicate {replicate}");
            // The random ones are in Z-order among themselves, by id.
            let keys: Vec<u64> = at[1..36].iter().map(|&p| crate::world::morton(p, 20.0, 8.0)).collect();
            assert!(keys.is_sorted(), "replicate {replicate}");
        }
    }

    #[test]
    fn groups_get_their_states_from_one_shared_stream() {
        let swarm = Swarm::new(35, vec![5, 15, 15], 2).unwrap();
        let one = [GroupStates { ids: 0..35, initial: swarm.initial(), by_rank: false }];
        assert_eq!(group_initial_states(&one, 9, 2), initial_states(&swarm, false, 9, 2));
        let ranked = [GroupStates { ids: 0..35, by_rank: true, ..one[0].clone() }];
        assert_eq!(group_initial_states(&ranked, 9, 2), initial_states(&swarm, true, 9, 2));
        // A beacon by rank, then 35 bees shuffled: the bees' states as if alone
        // (the beacon draws nothing), then two relays shuffled after them.
        let groups = [
            GroupStates { ids: 0..1, initial: &[1], by_rank: true },
            GroupStates { ids: 1..36, initial: swarm.initial(), by_rank: false },
            GroupStates { ids: 36..38, initial: &[1, 1], by_rank: false },
        ];
        let states = group_initial_states(&groups, 9, 2);
        assert_eq!(states.len(), 38);
        assert_eq!(states[0], 0);
        assert_eq!(states[1..36], initial_states(&swarm, false, 9, 2));
        let mut relays = states[36..].to_vec();
        relays.sort_unstable();
        assert_eq!(relays, [0, 1]);
        // Different replicates shuffle differently.
        assert_ne!(group_initial_states(&groups, 9, 3)[1..36], states[1..36]);
    }
}
