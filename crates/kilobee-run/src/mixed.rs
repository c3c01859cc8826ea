//! The controller of a swarm of several groups ([`crate::scenario`]'s
//! `[[group]]` tables): each robot runs its group's controller, so one
//! emulator holds Rust bees, walkers and C programs side by side. The
//! debugger (`kilobee-debug`) runs every swarm with it
//! ([`crate::kilobots::mixed_swarm`]), and saves and restores it
//! ([`Checkpoint`]).

use kilobee_kilobots::bee::{Bee, Detection};
use kilobee_kilobots::checkpoint::Checkpoint;
use kilobee_kilobots::controller::{Controller, Kilo, Message, Reception};
use kilobee_kilobots::record::{Fault, Recorded};
use kilobee_kilobots::walk::WalkController;
use kilobee_kilolib::program::{CRobot, CRobotSaved};

/// One robot's controller in a swarm of groups.
pub enum Mixed {
    /// The Rust bee decision rule.
    Bee(Bee),
    /// The persistent random walk alone.
    Walk(WalkController),
    /// A C program.
    C(CRobot),
}

/// `$body` with `$c` bound to the robot's controller, whatever it is.
macro_rules! each {
    ($self:expr, $c:ident => $body:expr) => {
        match $self {
            Mixed::Bee($c) => $body,
            Mixed::Walk($c) => $body,
            Mixed::C($c) => $body,
        }
    };
}

impl Controller for Mixed {
    fn setup(&mut self, kilo: &mut Kilo) {
        each!(self, c => c.setup(kilo))
    }

    #[inline]
    fn tick(&mut self, kilo: &mut Kilo) {
        each!(self, c => c.tick(kilo))
    }

    #[inline]
    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        each!(self, c => c.message_tx(kilo))
    }

    #[inline]
    fn message_rx(&mut self, kilo: &mut Kilo, message: &Message, reception: &Reception) {
        each!(self, c => c.message_rx(kilo, message, reception))
    }

    #[inline]
    fn observed_state(&self) -> u8 {
        each!(self, c => c.observed_state())
    }
}

impl Recorded for Mixed {
    // A group may run a C program.
    const PRINTS: bool = true;

    fn prints(&self) -> bool {
        matches!(self, Mixed::C(_))
    }

    fn detection(&mut self) -> Option<Detection> {
        each!(self, c => c.detection())
    }

    fn fault(&mut self) -> Option<Fault> {
        each!(self, c => c.fault())
    }

    #[inline]
    fn colour(&self) -> Option<u8> {
        each!(self, c => c.colour())
    }

    #[inline]
    fn serial(&mut self, lines: &mut Vec<String>) {
        each!(self, c => c.serial(lines))
    }

    fn botinfo(&mut self) -> Option<String> {
        each!(self, c => c.botinfo())
    }
}

/// A robot's saved state ([`Checkpoint`]).
#[derive(Debug)]
pub enum MixedSaved {
    /// A bee's.
    Bee(Bee),
    /// A walker's.
    Walk(WalkController),
    /// A C robot's memory and host state.
    C(CRobotSaved),
}

impl Checkpoint for Mixed {
    type Saved = MixedSaved;

    fn save(&mut self) -> MixedSaved {
        match self {
            Mixed::Bee(c) => MixedSaved::Bee(c.save()),
            Mixed::Walk(c) => MixedSaved::Walk(c.save()),
            Mixed::C(c) => MixedSaved::C(c.save()),
        }
    }

    /// # Panics
    ///
    /// When `saved` is another kind of controller's (a checkpoint of
    /// another swarm).
    fn restore(&mut self, saved: &MixedSaved) {
        match (self, saved) {
            (Mixed::Bee(c), MixedSaved::Bee(s)) => c.restore(s),
            (Mixed::Walk(c), MixedSaved::Walk(s)) => c.restore(s),
            (Mixed::C(c), MixedSaved::C(s)) => c.restore(s),
            _ => panic!("a checkpoint of another swarm"),
        }
    }

    fn saved_bytes(saved: &MixedSaved) -> usize {
        use std::mem::size_of;
        // The enum is as large as its largest variant, whichever it holds.
        let heap = match saved {
            MixedSaved::Bee(s) => Bee::saved_bytes(s) - size_of::<Bee>(),
            MixedSaved::Walk(s) => WalkController::saved_bytes(s) - size_of::<WalkController>(),
            MixedSaved::C(s) => CRobot::saved_bytes(s) - size_of::<CRobotSaved>(),
        };
        size_of::<MixedSaved>() + heap
    }
}

impl Mixed {
    /// A short name of the controller: `bee`, `walk`, or `C (LIBRARY)`.
    pub fn kind(&self) -> String {
        match self {
            Mixed::Bee(_) => "bee".into(),
            Mixed::Walk(_) => "walk".into(),
            Mixed::C(c) => {
                let library = c.program().library();
                format!("C ({})", library.file_name().unwrap_or_default().to_string_lossy())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_kilobots::bee::BeeSettings;
    use kilobee_kilobots::params::Params;
    use kilobee_kilobots::record::{Collect, Plan, record};
    use kilobee_kilobots::swarm;
    use kilobee_model::{Dance, Model, Site, Swarm};
    use kilobee_space::Arena;

    #[test]
    fn rust_controllers_in_a_mixed_swarm_record_as_alone() {
        let model = Model::new(vec![Site::new(7.0, 0.3), Site::new(10.0, 0.3)], 0.6, Dance::Fixed).unwrap();
        let swarm_ = Swarm::new(20, vec![4, 8, 8], 2).unwrap();
        let arena = Arena::new(15.0, 3.3).unwrap();
        let params = Params::default();
        let plan = Plan { trajectory_every: 100, ..Plan::windows(2, 100, 4) };
        let mut alone = Collect::default();
        record(&mut swarm::bees(&model, &swarm_, &arena, None, &params, 5, 1).unwrap(), &plan, &mut alone).unwrap();
        let settings = BeeSettings::new(&model, &params);
        let states = swarm::initial_states(&swarm_, false, 5, 1);
        let mut e = swarm::placed_programs(&arena, &[None; 20], &params, 5, 1, |i| {
            Mixed::Bee(Bee::new(settings.clone(), states[i as usize]))
        })
        .unwrap();
        let mut mixed = Collect::default();
        record(&mut e, &plan, &mut mixed).unwrap();
        assert_eq!(mixed, alone);
        // Walkers among bees: the walkers count as state 0 and detect nothing.
        let mut e = swarm::placed_programs(&arena, &[None; 20], &params, 5, 1, |i| {
            if i < 15 {
                Mixed::Bee(Bee::new(settings.clone(), states[i as usize]))
            } else {
                Mixed::Walk(WalkController::new(&params))
            }
        })
        .unwrap();
        let mut walkers = Collect::default();
        record(&mut e, &Plan { counted: Some((0..20).map(|i| i < 15).collect()), ..plan }, &mut walkers).unwrap();
        assert!(walkers.windows.iter().all(|c| c.iter().sum::<u64>() == 15));
        assert!(walkers.detections.iter().all(|d| d.0 < 15));
        assert!(
            walkers.poses.iter().filter(|p| p.robot >= 15).all(|p| p.led == kilobee_kilobots::controller::Led::White)
        );
    }
}
