//! Building an emulated swarm for one replicate: positions, bodies with their
//! per-robot variation, the medium and the controllers, each from its own
//! random stream of `(seed, replicate)`.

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
use crate::params::Params;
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
    Ok(World::new(arena.radius(), arena.bot_diameter(), params, &positions, &headings, &speed, &turn))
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
    for i in (1..states.len()).rev() {
        let j = rng.random_range(0..=i);
        states.swap(i, j);
    }
    states
}

fn emulator<C: Controller>(
    world: World,
    params: &Params,
    seed: u64,
    replicate: u64,
    controllers: Vec<C>,
) -> Emulator<C> {
    let n = controllers.len();
    let medium = Medium::new(
        n,
        params.loops(params.ir.period),
        params.ir.range,
        params.ir.success,
        params.ir.distance_noise,
        stream::rng(seed, replicate, stream::MEDIUM),
    );
    let rngs: Vec<StreamRng> = (0..n as u64).map(|i| stream::rng(seed, replicate, stream::ROBOT + i)).collect();
    Emulator::new(world, medium, controllers, rngs, params.collision.reorder_every)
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
    Ok(emulator(world, params, seed, replicate, controllers))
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
    Ok(emulator(world, params, seed, replicate, controllers))
}
