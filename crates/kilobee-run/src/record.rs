//! What one replicate records while it runs, as typed values: the fractions
//! of every time point and, at the kilobots level, detections, poses,
//! contacts and (C programs) the robots' serial lines and botinfo texts. A [`Recorder`] receives them in time order; writers serialise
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
    /// The lines robots' programs printed (C programs).
    pub serial: bool,
    /// The programs' botinfo texts at each trajectory frame (C programs with
    /// a `botinfo` callback; only with `trajectory`).
    pub botinfo: bool,
}

impl Wants {
    /// Every recording the scenario asks for.
    pub const ALL: Wants = Wants { detections: true, trajectory: true, contacts: true, serial: true, botinfo: true };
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
    /// Which records reach the recorder (detections are counted anyway).
    wants: Wants,
    transient: u64,
    f: Vec<f64>,
    stats: StationaryStats,
    detected: Moments,
}

impl<'a, R: Recorder + ?Sized> Tally<'a, R> {
    /// Statistics of `k` sites with best site `best` from time point
    /// `transient` on, in front of `recorder`, which receives the
    /// detections, serial lines and botinfo texts `wants` asks for (and
    /// every other record).
    pub fn new(recorder: &'a mut R, k: usize, best: usize, transient: u64, wants: Wants) -> Self {
        Tally {
            recorder,
            wants,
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
        if self.wants.detections { self.recorder.detection(robot, d) } else { Ok(()) }
    }

    fn pose(&mut self, pose: &Pose) -> io::Result<()> {
        self.recorder.pose(pose)
    }

    fn contact(&mut self, contact: &Contact) -> io::Result<()> {
        self.recorder.contact(contact)
    }

    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        if self.wants.serial { self.recorder.serial(robot, loop_index, line) } else { Ok(()) }
    }

    fn botinfo(&mut self, robot: u32, loop_index: u64, text: &str) -> io::Result<()> {
        if self.wants.botinfo { self.recorder.botinfo(robot, loop_index, text) } else { Ok(()) }
    }
}

/// A line a robot's program printed (its serial log), as recorded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Serial {
    /// The loop it was printed in (0-based).
    pub loop_index: u64,
    /// The robot's id.
    pub robot: u32,
    /// The line, without its line break.
    pub line: String,
}

/// A robot's `botinfo` text at one trajectory frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Botinfo {
    /// The frame's loop (0-based).
    pub loop_index: u64,
    /// The robot's id.
    pub robot: u32,
    /// The text the program's botinfo callback printed.
    pub text: String,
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
    /// Lines the robots printed (loop, then robot order), when wanted.
    pub serial: Vec<Serial>,
    /// Botinfo texts (frame, then robot order), when wanted.
    pub botinfo: Vec<Botinfo>,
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
            serial: Vec::new(),
            botinfo: Vec::new(),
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

    fn serial(&mut self, robot: u32, loop_index: u64, line: &str) -> io::Result<()> {
        self.serial.push(Serial { loop_index, robot, line: line.to_string() });
        Ok(())
    }

    fn botinfo(&mut self, robot: u32, loop_index: u64, text: &str) -> io::Result<()> {
        self.botinfo.push(Botinfo { loop_index, robot, text: text.to_string() });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tally_hands_on_fractions_and_keeps_statistics_from_the_transient() {
        let mut rep = Replicate::new(0, 2, 2);
        let mut tally = Tally::new(&mut rep, 2, 2, 1, Wants { serial: true, ..Wants::default() });
        tally.counts(0, &[1, 1, 2]).unwrap();
        tally.counts(1, &[0, 1, 3]).unwrap();
        for (window, detected) in [(0, 5), (1, 7)] {
            tally.detection(3, &Detection { window, detected, per_site: vec![1, 2] }).unwrap();
        }
        tally.serial(1, 4, "hello, robot").unwrap();
        tally.botinfo(1, 4, "not wanted").unwrap();
        let stats = tally.finish();
        assert_eq!(rep.serial, [Serial { loop_index: 4, robot: 1, line: "hello, robot".into() }]);
        assert!(rep.botinfo.is_empty());
        assert_eq!(rep.series, [[0.25, 0.25, 0.5], [0.0, 0.25, 0.75]]);
        // Detections not wanted: counted, not recorded.
        assert!(rep.detections.is_empty());
        assert_eq!((stats.detected.count, stats.detected.mean), (1, 7.0));
        assert_eq!(stats.stationary.samples(), 1);
        assert_eq!(stats.stationary.mean(), [0.0, 0.25, 0.75]);
    }
}
