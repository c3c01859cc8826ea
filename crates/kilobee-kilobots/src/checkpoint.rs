//! Checkpoints of a running swarm: the whole state that the next loops
//! depend on (world and bodies with the solver's caches, the medium or the
//! robot model, every robot's random stream, LED, loop counter and
//! controller state), saved and put back so that the swarm runs on exactly
//! as it did from there: a run is deterministic from its seed, so any loop
//! is reached again by restoring the checkpoint before it and stepping.
//!
//! Controllers say how they are saved ([`Checkpoint`]): the Rust ones are
//! plain data and save a clone; a C program's robot saves its memory block
//! and puts it back in place (kilobee-kilolib), since the loaded program
//! keeps addresses into it.
//!
//! # Example
//!
//! ```
//! use kilobee_kilobots::{params::Params, swarm};
//! use kilobee_model::{Dance, Model, Site, Swarm};
//! use kilobee_space::Arena;
//!
//! let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed)?;
//! let swarm = Swarm::new(20, vec![4, 8, 8], 2)?;
//! let mut e = swarm::bees(&model, &swarm, &Arena::new(15.0, 3.3)?, None, &Params::default(), 7, 0)?;
//! for _ in 0..100 {
//!     e.step();
//! }
//! let saved = e.checkpoint();
//! for _ in 0..300 {
//!     e.step();
//! }
//! let later = e.bodies().positions().to_vec();
//! e.restore(&saved);
//! for _ in 0..300 {
//!     e.step();
//! }
//! assert_eq!(e.bodies().positions(), &later[..]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::mem::size_of;

use kilobee_random::stream::StreamRng;

use crate::bee::Bee;
use crate::controller::{Controller, Led};
use crate::emulator::{Emulator, Log, reorder_vec};
use crate::medium::Medium;
use crate::robot_model::RobotModel;
use crate::walk::WalkController;
use crate::world::World;

/// A controller whose state can be saved and put back.
pub trait Checkpoint {
    /// The saved state.
    type Saved: Send;

    /// The controller's state now. `&mut`: a C robot first moves its image
    /// out of the loaded program into its own memory.
    fn save(&mut self) -> Self::Saved;

    /// Puts `saved` back (a state this controller saved), in place.
    fn restore(&mut self, saved: &Self::Saved);

    /// Bytes `saved` holds, inline and on the heap.
    fn saved_bytes(_saved: &Self::Saved) -> usize {
        size_of::<Self::Saved>()
    }
}

impl Checkpoint for Bee {
    type Saved = Bee;

    fn save(&mut self) -> Bee {
        self.clone()
    }

    fn restore(&mut self, saved: &Bee) {
        self.clone_from(saved);
    }

    fn saved_bytes(saved: &Bee) -> usize {
        // The settings are shared (one Arc per swarm).
        size_of::<Bee>() + saved.heap_bytes()
    }
}

impl Checkpoint for WalkController {
    type Saved = WalkController;

    fn save(&mut self) -> WalkController {
        self.clone()
    }

    fn restore(&mut self, saved: &WalkController) {
        self.clone_from(saved);
    }
}

/// The state of a swarm at one loop ([`Emulator::checkpoint`]); controllers
/// by slot as storage was then, with the robot ids of the slots in
/// `world`'s bodies.
pub struct Snapshot<S> {
    world: World,
    medium: Medium,
    controllers: Vec<S>,
    rngs: Vec<StreamRng>,
    leds: Vec<Led>,
    printed: Vec<(u32, u32)>,
    ticks: u64,
    loop_s: Option<f64>,
    robot: Option<Box<RobotModel>>,
    log: Option<Log>,
    bytes: usize,
}

impl<S> Snapshot<S> {
    /// The emulator's step count when it was taken ([`Emulator::ticks`]).
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Bytes it holds, inline and on the heap: world, medium or robot model,
    /// per-robot arrays and controller states (the caches' lists counted at
    /// their capacity).
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}

impl<C: Controller + Checkpoint> Emulator<C> {
    /// The whole state of the swarm now.
    ///
    /// # Complexity
    ///
    /// O(N) copies: the state, nothing more (a C robot's memory block
    /// included).
    pub fn checkpoint(&mut self) -> Snapshot<C::Saved> {
        let controllers: Vec<C::Saved> = self.controllers.iter_mut().map(Checkpoint::save).collect();
        let n = controllers.len();
        let per_robot = size_of::<StreamRng>() + size_of::<Led>() + size_of::<(u32, u32)>();
        let bytes = size_of::<Snapshot<C::Saved>>()
            + self.world.heap_bytes()
            + self.medium.heap_bytes()
            + self.robot.as_deref().map_or(0, |m| size_of::<RobotModel>() + m.heap_bytes())
            + self.log.as_ref().map_or(0, |l| size_of::<Log>() + l.heard.capacity() * 48)
            + n * per_robot
            + controllers.iter().map(C::saved_bytes).sum::<usize>();
        Snapshot {
            world: self.world.clone(),
            medium: self.medium.clone(),
            controllers,
            rngs: self.rngs.clone(),
            leds: self.leds.clone(),
            printed: self.printed.clone(),
            ticks: self.ticks,
            loop_s: self.loop_s,
            robot: self.robot.clone(),
            log: self.log.clone(),
            bytes,
        }
    }

    /// Puts the swarm back to `saved`, which this emulator took: storage
    /// is put back in the slot order it had then (controllers are moved,
    /// not rebuilt: a C robot's memory stays where the program expects it)
    /// and every controller restored in place.
    ///
    /// # Panics
    ///
    /// When `saved` holds another number of robots.
    ///
    /// # Complexity
    ///
    /// O(N) copies.
    pub fn restore(&mut self, saved: &Snapshot<C::Saved>) {
        assert_eq!(saved.controllers.len(), self.controllers.len(), "a checkpoint of another swarm");
        // Slot k held robot saved_ids[k]; that robot is now in slots[id].
        let now = self.world.bodies().slots();
        let order: Vec<u32> = saved.world.bodies().ids.iter().map(|&id| now[id as usize]).collect();
        self.controllers = reorder_vec(std::mem::take(&mut self.controllers), &order);
        for (c, s) in self.controllers.iter_mut().zip(&saved.controllers) {
            c.restore(s);
        }
        self.world.clone_from(&saved.world);
        self.medium.clone_from(&saved.medium);
        self.rngs.clone_from(&saved.rngs);
        self.leds.clone_from(&saved.leds);
        self.printed.clone_from(&saved.printed);
        self.ticks = saved.ticks;
        self.loop_s = saved.loop_s;
        self.robot.clone_from(&saved.robot);
        self.log.clone_from(&saved.log);
    }
}

#[cfg(test)]
mod tests {
    use kilobee_model::{Dance, Model, Site, Swarm};
    use kilobee_space::Arena;

    use super::*;
    use crate::params::{IrModel, Params};
    use crate::swarm;

    /// Every bit of the state the next loops read, as text: Debug prints
    /// each float in full, so equal text is equal bits.
    fn digest<C: Controller + std::fmt::Debug>(e: &Emulator<C>) -> String {
        let ids: Vec<u32> = (0..e.bodies().len() as u32).collect();
        let by_id: Vec<String> = ids
            .iter()
            .map(|&id| {
                let k = e.bodies().slot(id);
                format!("{:?} {:?} {:?} {:?}", e.controllers()[k], e.rngs[k], e.leds()[k], e.printed[k])
            })
            .collect();
        format!("{} {:?} {:?} {:?} {by_id:?}", e.ticks(), e.world.bodies(), e.medium, e.robot_model())
    }

    fn bees(params: &Params) -> Emulator<Bee> {
        let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Geometric).unwrap();
        let swarm = Swarm::new(30, vec![6, 12, 12], 2).unwrap();
        swarm::bees(&model, &swarm, &Arena::new(15.0, 3.3).unwrap(), None, params, 3, 1).unwrap()
    }

    /// Runs `e` to step `l1`, saves, runs to `l2` noting the digest at
    /// every step, restores and runs to `l2` again: the same digests.
    fn rewinds_exactly<C: Controller + Checkpoint + std::fmt::Debug>(e: &mut Emulator<C>, l1: u64, l2: u64) {
        while e.ticks() < l1 {
            e.step();
        }
        let saved = e.checkpoint();
        assert_eq!(saved.ticks(), l1);
        let mut first = Vec::new();
        while e.ticks() < l2 {
            e.step();
            first.push(digest(e));
        }
        e.restore(&saved);
        assert_eq!(e.ticks(), l1);
        for (t, expect) in (l1 + 1..=l2).zip(&first) {
            e.step();
            assert_eq!(&digest(e), expect, "step {t}");
        }
        // Twice from the same checkpoint: it is not used up.
        e.restore(&saved);
        while e.ticks() < l2 {
            e.step();
        }
        assert_eq!(&digest(e), first.last().unwrap());
    }

    #[test]
    fn a_restored_swarm_of_bees_runs_on_as_it_did_under_both_channel_models() {
        let mut params = Params::default();
        // Storage reorders every 64 loops, several between save and restore.
        params.collision.reorder_every = 64;
        rewinds_exactly(&mut bees(&params), 300, 700);
        params.ir.model = IrModel::Robot;
        rewinds_exactly(&mut bees(&params), 300, 700);
    }

    #[test]
    fn a_restored_swarm_of_walkers_runs_on_as_it_did() {
        let params = Params::default();
        let arena = Arena::new(15.0, 3.3).unwrap();
        let mut e = swarm::walkers(25, &arena, None, &params, 5, 0).unwrap();
        rewinds_exactly(&mut e, 257, 600);
    }

    #[test]
    fn restoring_after_a_reorder_puts_the_slots_back() {
        let mut params = Params::default();
        params.collision.reorder_every = 10;
        let mut e = bees(&params);
        e.step();
        let saved = e.checkpoint();
        let ids = e.bodies().ids.clone();
        for _ in 0..200 {
            e.step();
        }
        assert_ne!(e.bodies().ids, ids, "storage was reordered");
        e.restore(&saved);
        assert_eq!(e.bodies().ids, ids);
        for (k, &id) in ids.iter().enumerate() {
            assert_eq!(e.slots()[id as usize] as usize, k);
        }
    }

    #[test]
    fn the_delivery_log_names_each_sender_and_changes_nothing() {
        for model in [IrModel::Ideal, IrModel::Robot] {
            let mut params = Params::default();
            params.ir.model = model;
            let (mut logged, mut plain) = (bees(&params), bees(&params));
            logged.log_deliveries(true);
            let mut heard = 0;
            for _ in 0..400 {
                logged.step();
                plain.step();
                for h in logged.deliveries() {
                    // A bee's message carries its id in its first 4 bytes.
                    assert_eq!(h.from, u32::from_le_bytes(h.message.data[..4].try_into().unwrap()), "{model:?}");
                    assert_ne!(h.from, h.to);
                    let (a, b) = (logged.bodies().slot(h.from), logged.bodies().slot(h.to));
                    let d = logged.world.bodies().position(a);
                    let r = logged.world.bodies().position(b);
                    if model == IrModel::Ideal {
                        assert!((d[0] - r[0]).hypot(d[1] - r[1]) <= params.ir.range + 1e-9);
                    }
                }
                heard += logged.deliveries().len();
            }
            assert!(heard > 400, "{model:?}: {heard} deliveries");
            assert_eq!(digest(&logged), digest(&plain), "{model:?}");
            assert!(plain.deliveries().is_empty());
        }
    }

    #[test]
    fn a_checkpoint_counts_its_bytes() {
        let mut e = bees(&Params::default());
        e.step();
        let saved = e.checkpoint();
        // At least the bodies' positions, headings, steps and the streams.
        let floor = 30 * (16 + 16 + 8 + 32);
        assert!(saved.bytes() > floor && saved.bytes() < 100 * floor, "{} bytes", saved.bytes());
    }
}
