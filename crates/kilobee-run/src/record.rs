//! What one replicate records while it runs, as typed values: the fractions
//! of every time point (without a model: the robots per camera colour) and,
//! at the kilobots level, detections, poses, contacts and (C programs) the
//! robots' serial lines and botinfo texts. A [`Recorder`] receives them in
//! time order; writers serialise them ([`crate::files`]) and [`Replicate`]
//! keeps them in memory. [`Tally`] sits in front of the writer at every
//! level: robots per state to fractions to the stationary statistics
//! ([`Stationary`]), in one place.

use std::io;

pub use kilobee_kilobots::bee::Detection;
use kilobee_kilobots::record::fractions_into;
pub use kilobee_kilobots::record::{Contact, Pose};
use kilobee_model::Outcome;
use kilobee_model::stats::{Moments, StationaryStats};

use crate::scenario::Scenario;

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

/// Stationary statistics of whole counts per observed state (a camera's
/// robots per LED colour), over time points and replicates: the run without
/// a decision model has no fractions, `Q` or outcomes to keep.
#[derive(Debug, Clone, PartialEq)]
pub struct CountStats {
    /// Moments of each state's count over all time points and replicates.
    pub counts: Vec<Moments>,
    /// Per-replicate time averages of each count (one sample per replicate),
    /// giving the standard error of the stationary mean.
    pub replicate_means: Vec<Moments>,
}

impl CountStats {
    /// Empty statistics of `states` counts.
    pub fn new(states: usize) -> Self {
        CountStats { counts: vec![Moments::default(); states], replicate_means: vec![Moments::default(); states] }
    }

    /// Adds one stationary time point's counts.
    pub fn push(&mut self, counts: &[u64]) {
        for (m, &c) in self.counts.iter_mut().zip(counts) {
            m.push(c as f64);
        }
    }

    /// Closes a single replicate's time points (after its last `push`).
    pub fn end_replicate(&mut self) {
        for (r, m) in self.replicate_means.iter_mut().zip(&self.counts) {
            r.push(m.mean);
        }
    }

    /// Merges another replicate's statistics after these.
    pub fn merge(&mut self, other: &CountStats) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            a.merge(b);
        }
        for (a, b) in self.replicate_means.iter_mut().zip(&other.replicate_means) {
            a.merge(b);
        }
    }

    /// Stationary time points seen.
    pub fn samples(&self) -> u64 {
        self.counts.first().map_or(0, |m| m.count)
    }

    /// Replicates closed with [`CountStats::end_replicate`].
    pub fn replicates(&self) -> u64 {
        self.replicate_means.first().map_or(0, |m| m.count)
    }

    /// Mean count of each state.
    pub fn mean(&self) -> Vec<f64> {
        self.counts.iter().map(|m| m.mean).collect()
    }

    /// Standard deviation of each count over the pooled time points.
    pub fn std(&self) -> Vec<f64> {
        self.counts.iter().map(Moments::std).collect()
    }

    /// Standard error of each mean count from the spread of replicate time
    /// averages; `None` with fewer than two replicates.
    pub fn sem(&self) -> Option<Vec<f64>> {
        self.replicate_means.iter().map(Moments::sem).collect()
    }
}

/// The stationary statistics a run keeps: of the decision model's fractions,
/// or, without a model, of the camera's counts per LED colour.
#[derive(Debug, Clone, PartialEq)]
pub enum Stationary {
    /// Fractions, `Q` and outcomes of a run of the decision model.
    Model(StationaryStats),
    /// Robots per camera colour of a run without a model.
    Camera(CountStats),
}

impl Stationary {
    /// Empty statistics for `scenario`: of its model, or of its camera
    /// colours when it has none.
    pub fn of(scenario: &Scenario) -> Self {
        match scenario.model() {
            Some(m) => Stationary::Model(StationaryStats::new(m.k(), m.best_site())),
            None => Stationary::Camera(CountStats::new(scenario.states())),
        }
    }

    /// The model's statistics; `None` for a camera run.
    pub fn model(&self) -> Option<&StationaryStats> {
        match self {
            Stationary::Model(s) => Some(s),
            Stationary::Camera(_) => None,
        }
    }

    /// The camera's counts; `None` for a run of the model.
    pub fn camera(&self) -> Option<&CountStats> {
        match self {
            Stationary::Model(_) => None,
            Stationary::Camera(c) => Some(c),
        }
    }

    /// Stationary time points seen.
    pub fn samples(&self) -> u64 {
        match self {
            Stationary::Model(s) => s.samples(),
            Stationary::Camera(c) => c.samples(),
        }
    }

    /// Replicates closed.
    pub fn replicates(&self) -> u64 {
        match self {
            Stationary::Model(s) => s.replicates(),
            Stationary::Camera(c) => c.replicates(),
        }
    }

    /// Closes a single replicate's time points.
    pub fn end_replicate(&mut self) {
        match self {
            Stationary::Model(s) => s.end_replicate(),
            Stationary::Camera(c) => c.end_replicate(),
        }
    }

    /// Merges another replicate's statistics after these (of the same kind:
    /// every replicate of a run is).
    pub fn merge(&mut self, other: &Stationary) {
        match (self, other) {
            (Stationary::Model(a), Stationary::Model(b)) => a.merge(b),
            (Stationary::Camera(a), Stationary::Camera(b)) => a.merge(b),
            _ => unreachable!("the replicates of one run keep one kind of statistics"),
        }
    }
}

/// The statistics of one replicate, computed while it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplicateStats {
    /// Stationary statistics from the transient on (one replicate closed).
    pub stationary: Stationary,
    /// Distinct robots detected per uncommitted robot and window, from the
    /// transient on (kilobots, programs that report detections; empty otherwise).
    pub detected: Moments,
}

impl ReplicateStats {
    /// Empty statistics for a replicate of `scenario`.
    pub fn of(scenario: &Scenario) -> Self {
        ReplicateStats { stationary: Stationary::of(scenario), detected: Moments::default() }
    }
}

/// The statistics of one replicate in front of its recorder: turns robots
/// per state into fractions for the recorder and, from the transient on,
/// into the stationary statistics (a camera run without a model: hands on
/// the whole counts and keeps their statistics); counts the distinct robots
/// detected; hands everything else on as it is.
pub struct Tally<'a, R: ?Sized> {
    recorder: &'a mut R,
    /// Which records reach the recorder (detections are counted anyway).
    wants: Wants,
    transient: u64,
    f: Vec<f64>,
    stats: ReplicateStats,
}

impl<'a, R: Recorder + ?Sized> Tally<'a, R> {
    /// `stats` (empty) kept from time point `transient` on, in front of
    /// `recorder`, which receives the detections, serial lines and botinfo
    /// texts `wants` asks for (and every other record).
    pub fn new(recorder: &'a mut R, stats: ReplicateStats, transient: u64, wants: Wants) -> Self {
        Tally { recorder, wants, transient, f: Vec::new(), stats }
    }

    /// The replicate's statistics, closed.
    pub fn finish(mut self) -> ReplicateStats {
        self.stats.stationary.end_replicate();
        self.stats
    }
}

impl<R: Recorder + ?Sized> Recorder for Tally<'_, R> {
    fn counts(&mut self, t: u64, counts: &[u64]) -> io::Result<()> {
        match &mut self.stats.stationary {
            Stationary::Model(stats) => {
                fractions_into(counts, &mut self.f);
                self.recorder.fractions(t, &self.f)?;
                if t >= self.transient {
                    // Outcomes from the counts: integers compare exactly.
                    stats.push(&self.f, Outcome::classify(&counts[1..]));
                }
            }
            Stationary::Camera(stats) => {
                self.recorder.counts(t, counts)?;
                if t >= self.transient {
                    stats.push(counts);
                }
            }
        }
        Ok(())
    }

    /// Fractions without counts (the mean field, which always has a model).
    fn fractions(&mut self, t: u64, f: &[f64]) -> io::Result<()> {
        self.recorder.fractions(t, f)?;
        if t >= self.transient
            && let Stationary::Model(stats) = &mut self.stats.stationary
        {
            stats.push(f, Outcome::classify(&f[1..]));
        }
        Ok(())
    }

    fn detection(&mut self, robot: u32, d: &Detection) -> io::Result<()> {
        if d.window >= self.transient {
            self.stats.detected.push(d.detected as f64);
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
    /// `f_0..f_k` per time point, from time point 0 (empty without a model).
    pub series: Vec<Vec<f64>>,
    /// Robots per camera colour per window, from window 0, of a run without
    /// a model (empty with one).
    pub counts: Vec<Vec<u64>>,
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
    /// An empty record of replicate `replicate` of `scenario`.
    pub fn new(replicate: u64, scenario: &Scenario) -> Self {
        Replicate {
            replicate,
            series: Vec::new(),
            counts: Vec::new(),
            detections: Vec::new(),
            trajectory: Vec::new(),
            contacts: Vec::new(),
            serial: Vec::new(),
            botinfo: Vec::new(),
            stats: ReplicateStats::of(scenario),
        }
    }
}

impl Recorder for Replicate {
    /// Whole counts: what a [`Tally`] hands on for a camera run.
    fn counts(&mut self, _window: u64, counts: &[u64]) -> io::Result<()> {
        self.counts.push(counts.to_vec());
        Ok(())
    }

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
    use crate::scenario::Overrides;

    /// A kilobots scenario without a model: 5 walkers counted by colour.
    fn camera() -> Scenario {
        let text = "level = \"kilobots\"\n[swarm]\nn = 5\n[decision]\ncontroller = \"walk\"\n";
        Scenario::from_toml(text, "camera.toml", &Overrides::default()).unwrap()
    }

    #[test]
    fn a_tally_hands_on_fractions_and_keeps_statistics_from_the_transient() {
        let s = Scenario::example();
        let mut rep = Replicate::new(0, &s);
        let mut tally = Tally::new(&mut rep, ReplicateStats::of(&s), 1, Wants { serial: true, ..Wants::default() });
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
        assert!(rep.counts.is_empty());
        // Detections not wanted: counted, not recorded.
        assert!(rep.detections.is_empty());
        assert_eq!((stats.detected.count, stats.detected.mean), (1, 7.0));
        let model = stats.stationary.model().unwrap();
        assert_eq!(model.samples(), 1);
        assert_eq!(model.mean(), [0.0, 0.25, 0.75]);
        assert!(stats.stationary.camera().is_none());
    }

    #[test]
    fn a_camera_tally_hands_on_whole_counts_and_their_statistics() {
        let s = camera();
        let mut rep = Replicate::new(0, &s);
        let mut tally = Tally::new(&mut rep, ReplicateStats::of(&s), 1, Wants::default());
        let windows = [[5, 0, 0, 0, 0, 0, 0, 0], [1, 2, 0, 0, 2, 0, 0, 0], [0, 3, 0, 1, 0, 1, 0, 0]];
        for (w, c) in windows.iter().enumerate() {
            tally.counts(w as u64, c).unwrap();
        }
        let stats = tally.finish();
        assert_eq!(rep.counts, windows);
        assert!(rep.series.is_empty(), "no fractions without a model");
        assert!(stats.stationary.model().is_none());
        let c = stats.stationary.camera().unwrap();
        assert_eq!((c.samples(), c.replicates()), (2, 1));
        // Windows 1 and 2: off 1, 0; red 2, 3; blue 0, 1; white 2, 0; yellow 0, 1.
        assert_eq!(c.mean(), [0.5, 2.5, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0]);
        let h = 0.5f64.sqrt();
        assert_eq!(c.std(), [h, h, 0.0, h, 2.0f64.sqrt(), h, 0.0, 0.0]);
        assert_eq!(c.sem(), None, "one replicate");
        // A second replicate whose mean red count is 1.5: sem of (2.5, 1.5).
        let mut other = CountStats::new(8);
        other.push(&[0, 1, 0, 0, 0, 0, 0, 0]);
        other.push(&[0, 2, 0, 0, 0, 0, 0, 0]);
        other.end_replicate();
        let mut total = Stationary::of(&s);
        total.merge(&stats.stationary);
        total.merge(&Stationary::Camera(other));
        let t = total.camera().unwrap();
        assert_eq!((t.samples(), t.replicates()), (4, 2));
        assert_eq!(t.mean()[1], 2.0);
        assert!((t.sem().unwrap()[1] - 0.5).abs() < 1e-15);
    }
}
