//! What one replicate records while it runs, as typed values: the fractions
//! of every time point and, at the kilobots level, detections, poses and
//! contacts. A [`Recorder`] receives them in time order; writers serialise
//! them ([`crate::files`]) and [`Replicate`] keeps them in memory.

use std::io;

pub use kilobee_kilobots::bee::Detection;
pub use kilobee_kilobots::record::{Contact, Pose};
use kilobee_model::stats::{Moments, StationaryStats};

/// Which optional recordings of the kilobots level a run makes (the
/// fractions are always recorded). Trajectories also need
/// `record.trajectory_every > 0`, contacts `record.contacts_delta_t`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wants {
    pub detections: bool,
    pub trajectory: bool,
    pub contacts: bool,
}

impl Wants {
    pub const ALL: Wants = Wants { detections: true, trajectory: true, contacts: true };
}

/// Receives one replicate's records in time order.
pub trait Recorder {
    /// `f_0..f_k` at time point `step` (a step; a window at the kilobots level).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn fractions(&mut self, step: u64, f: &[f64]) -> io::Result<()>;

    /// An uncommitted robot's detections in a window (kilobots).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn detection(&mut self, _robot: u32, _d: &Detection) -> io::Result<()> {
        Ok(())
    }

    /// A robot's pose at one loop (kilobots).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn pose(&mut self, _pose: &Pose) -> io::Result<()> {
        Ok(())
    }

    /// A link of a time-integrated contact network (kilobots).
    ///
    /// # Errors
    ///
    /// When the record cannot be stored.
    fn contact(&mut self, _contact: &Contact) -> io::Result<()> {
        Ok(())
    }
}

/// Drops every record (for statistics alone).
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;

impl Recorder for Discard {
    fn fractions(&mut self, _step: u64, _f: &[f64]) -> io::Result<()> {
        Ok(())
    }
}

/// The statistics of one replicate, computed while it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplicateStats {
    /// Stationary statistics from the transient on (one replicate closed).
    pub stationary: StationaryStats,
    /// Distinct robots detected per uncommitted robot and window, from the
    /// transient on (kilobots; empty otherwise).
    pub detected: Moments,
}

/// One replicate held in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Replicate {
    pub replicate: u64,
    /// `f_0..f_k` per time point, from time point 0.
    pub series: Vec<Vec<f64>>,
    /// `(robot, detection)` per uncommitted robot and window.
    pub detections: Vec<(u32, Detection)>,
    pub trajectory: Vec<Pose>,
    pub contacts: Vec<Contact>,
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
