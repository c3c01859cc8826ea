//! What one replicate records while it runs, as typed values: the fractions
//! of every time point and, at the kilobots level, detections, poses and
//! contacts. A [`Recorder`] receives them in time order; writers serialise
//! them ([`crate::files`]) and [`Replicate`] keeps them in memory. [`Tally`]
//! sits in front of the writer at every level: robots per state to fractions
//! to the stationary statistics, in one place.

use std::io;

pub use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::record::fractions_into;
pub use kilobee_kilobots::record::{Contact, Pose};
use kilobee_model::Outcome;
use kilobee_model::stats::{Moments, StationaryStats};

/// Which optional recordings of the kilobots level a run makes (the
/// fractions are always recorded). Trajectories also need
/// `record.trajectory_every > 0`, contacts `record.contacts_delta_t`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wants {
    /// Every uncommitted robot's detections of each window.
    pub detections: bool,
    /// Every robot's position, heading and LED every `record.trajectory_every` loops.
    pub trajectory: bool,
    /// The time-integrated contact networks of each window.
    pub contacts: bool,
}

impl Wants {
    /// Every recording the scenario asks for.
    pub const ALL: Wants = Wants { detections: true, trajectory: true, contacts: true };
}

/// Receives one replicate's records in time order: the emulator's
/// [`kilobee_kilobots::record::Observer`], the one trait from every level to
/// the files, under this crate's name. Writers implement
/// [`Recorder::fractions`] and what else they keep; [`Tally`] wraps one with
/// the statistics.
pub use kilobee_kilobots::record::Observer as Recorder;

/// Drops every record (for statistics alone).
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;

impl Recorder for Discard {}

/// The statistics of one replicate, computed while it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplicateStats {
    /// Stationary statistics from the transient on (one replicate closed).
    pub stationary: StationaryStats,
    /// Distinct robots detected per uncommitted robot and window, from the
    /// transient on (kilobots; empty otherwise).
    pub detected: Moments,
}

/// The statistics of one replicate in front of its recorder: turns robots
/// per state into fractions for the recorder and, from the transient on,
/// into the stationary statistics; counts the distinct robots detected; hands
/// everything else on as it is.
pub struct Tally<'a, R: ?Sized> {
    recorder: &'a mut R,
    /// Whether detections reach the recorder (they are counted anyway).
    detections: bool,
    transient: u64,
    f: Vec<f64>,
    stats: StationaryStats,
    detected: Moments,
}

impl<'a, R: Recorder + ?Sized> Tally<'a, R> {
    /// Statistics of `k` sites with best site `best` from time point
    /// `transient` on, in front of `recorder`.
    pub fn new(recorder: &'a mut R, k: usize, best: usize, transient: u64, detections: bool) -> Self {
        Tally {
            recorder,
            detections,
            transient,
            f: Vec::with_capacity(k + 1),
            stats: StationaryStats::new(k, best),
            detected: Moments::default(),
        }
    }

    /// The replicate's statistics, closed.
    pub fn finish(mut self) -> ReplicateStats {
        self.stats.end_replicate();
        ReplicateStats { stationary: self.stats, detected: self.detected }
    }
}

impl<R: Recorder + ?Sized> Recorder for Tally<'_, R> {
    fn counts(&mut self, t: u64, counts: &[u64]) -> io::Result<()> {
        fractions_into(counts, &mut self.f);
        self.recorder.fractions(t, &self.f)?;
        if t >= self.transient {
            // Outcomes from the counts: integers compare exactly.
            self.stats.push(&self.f, Outcome::classify(&counts[1..]));
        }
        Ok(())
    }

    /// Fractions without counts (the mean field).
    fn fractions(&mut self, t: u64, f: &[f64]) -> io::Result<()> {
        self.recorder.fractions(t, f)?;
        if t >= self.transient {
            self.stats.push(f, Outcome::classify(&f[1..]));
        }
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        if d.window >= self.transient {
            self.detected.push(d.detected as f64);
        }
        if self.detections { self.recorder.detection(robot, d) } else { Ok(()) }
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.recorder.pose(pose)
    }

    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.recorder.contact(contact)
    }
}

/// One replicate held in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Replicate {
    /// Its index, from 0.
    pub replicate: u64,
    /// `f_0..f_k` per time point, from time point 0.
    pub series: Vec<Vec<f64>>,
    /// `(robot, detection)` per uncommitted robot and window.
    pub detections: Vec<(u32, Detection)>,
    /// Poses, when the trajectory was wanted.
    pub trajectory: Vec<Pose>,
    /// Contact links, when contacts were wanted.
    pub contacts: Vec<Contact>,
    /// Its stationary statistics.
    pub stats: ReplicateStats,
}

impl Replicate {
    /// An empty record of replicate `replicate` for `k` sites with best site `best`.
    pub fn new(replicate: u64, k: usize, best: usize) -> Self {
        Replicate {
            replicate,
            series: Vec::new(),
            detections: Vec::new(),
            trajectory: Vec::new(),
            contacts: Vec::new(),
            stats: ReplicateStats { stationary: StationaryStats::new(k, best), detected: Moments::default() },
        }
    }
}

impl Recorder for Replicate {
    fn fractions(&mut self, _step: u64, f: &[f64]) -> io::Result<()> {
        self.series.push(f.to_vec());
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        self.detections.push((robot, d.clone()));
        Ok(())
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.trajectory.push(*pose);
        Ok(())
    }

    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.contacts.push(*contact);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tally_hands_on_fractions_and_keeps_statistics_from_the_transient() {
        let mut rep = Replicate::new(0, 2, 2);
        let mut tally = Tally::new(&mut rep, 2, 2, 1, false);
        tally.counts(0, &[1, 1, 2]).unwrap();
        tally.counts(1, &[0, 1, 3]).unwrap();
        for (window, detected) in [(0, 5), (1, 7)] {
            tally.detection(3, &Detection { window, detected, per_site: vec![1, 2] }).unwrap();
        }
        let stats = tally.finish();
        assert_eq!(rep.series, [[0.25, 0.25, 0.5], [0.0, 0.25, 0.75]]);
        // Detections not wanted: counted, not recorded.
        assert!(rep.detections.is_empty());
        assert_eq!((stats.detected.count, stats.detected.mean), (1, 7.0));
        assert_eq!(stats.stationary.samples(), 1);
        assert_eq!(stats.stationary.mean(), [0.0, 0.25, 0.75]);
    }
}
