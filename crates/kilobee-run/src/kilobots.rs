//! Runs of the kilobots level: one emulated swarm per replicate, with the
//! per-window fractions and, optionally streamed, the detections of uncommitted
//! robots, trajectories and time-integrated contact networks.

use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use kilobee_kilobots::bee::{Bee, Detection};
use kilobee_kilobots::contacts::{ContactRecorder, Network};
use kilobee_kilobots::controller::Controller;
use kilobee_kilobots::emulator::Emulator;
use kilobee_kilobots::params::ControllerKind;
use kilobee_kilobots::swarm::{self, BuildError};
use kilobee_kilobots::walk::WalkController;
use kilobee_model::Outcome;
use kilobee_model::stats::{Moments, StationaryStats};

use crate::output::push_f64;
use crate::run::{Replicate, RunError, push_row};
use crate::scenario::Scenario;

/// A per-replicate recording: in memory, or in a spool file when a spool
/// directory is given, so a long run never holds its recordings in memory.
pub(crate) enum Buffer {
    Memory(Vec<u8>),
    File(PathBuf, BufWriter<File>),
}

impl Buffer {
    fn new(spool: Option<&Path>, name: &str, replicate: u64) -> io::Result<Self> {
        Ok(match spool {
            None => Buffer::Memory(Vec::new()),
            Some(dir) => {
                let path = dir.join(format!(".{name}.{replicate}.tmp"));
                Buffer::File(path.clone(), BufWriter::new(File::create(path)?))
            }
        })
    }

    /// Appends the recording to `sink`; the spool file goes when `self` drops.
    pub(crate) fn drain_into(mut self, sink: &mut dyn Write) -> io::Result<()> {
        match &mut self {
            Buffer::Memory(v) => sink.write_all(v),
            Buffer::File(path, w) => {
                w.flush()?;
                let mut f = File::open(&*path)?;
                io::copy(&mut f, sink).map(|_| ())
            }
        }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if let Buffer::File(path, _) = self {
            let _ = fs::remove_file(path);
        }
    }
}

impl Write for Buffer {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Buffer::Memory(v) => v.write(buf),
            Buffer::File(_, w) => w.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Buffer::Memory(_) => Ok(()),
            Buffer::File(_, w) => w.flush(),
        }
    }
}

/// Which optional files a run writes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wants {
    pub detections: bool,
    pub trajectory: bool,
    pub contacts: bool,
}

/// Robot programs whose per-window detections can be read out.
trait Recorded: Controller {
    fn detection(&mut self) -> Option<Detection>;
}

impl Recorded for Bee {
    fn detection(&mut self) -> Option<Detection> {
        self.take_detection()
    }
}

impl Recorded for WalkController {
    fn detection(&mut self) -> Option<Detection> {
        None
    }
}

/// Header of `detections.csv`.
pub fn detections_header(k: usize) -> String {
    let mut h = String::from("replicate,window,robot,detected");
    for j in 1..=k {
        let _ = write!(h, ",site_{j}");
    }
    h
}

pub const TRAJECTORY_HEADER: &str = "replicate,loop,robot,x,y,heading,led";
pub const CONTACTS_HEADER: &str = "replicate,window,delta_t,i,j,distance";

fn build_error(e: BuildError) -> RunError {
    match e {
        BuildError::Param(p) => RunError::Param(p),
        BuildError::Placement(p) => RunError::Placement(p),
    }
}

/// Something to do with a replicate's emulated swarm, whatever its controller.
trait WithSwarm {
    type Out;
    fn with<C: Recorded>(self, e: Emulator<C>) -> Result<Self::Out, RunError>;
}

/// Builds replicate `replicate`'s swarm with the scenario's controller and hands it to `job`.
fn with_swarm<J: WithSwarm>(scenario: &Scenario, replicate: u64, job: J) -> Result<J::Out, RunError> {
    let positions = scenario.positions.as_ref().map(|p| p.points.as_slice());
    let p = &scenario.kilobots;
    match p.decision.controller {
        ControllerKind::Bee => job.with(
            swarm::bees(&scenario.model, &scenario.swarm, &scenario.arena, positions, p, scenario.seed, replicate)
                .map_err(build_error)?,
        ),
        ControllerKind::Walk => job.with(
            swarm::walkers(scenario.swarm.n(), &scenario.arena, positions, p, scenario.seed, replicate)
                .map_err(build_error)?,
        ),
    }
}

pub(crate) fn replicate(
    scenario: &Scenario,
    replicate: u64,
    wants: Wants,
    spool: Option<&Path>,
) -> Result<Replicate, RunError> {
    struct Run<'a> {
        scenario: &'a Scenario,
        replicate: u64,
        wants: Wants,
        spool: Option<&'a Path>,
    }
    impl WithSwarm for Run<'_> {
        type Out = Replicate;
        fn with<C: Recorded>(self, e: Emulator<C>) -> Result<Replicate, RunError> {
            simulate(self.scenario, self.replicate, e, self.wants, self.spool)
        }
    }
    with_swarm(scenario, replicate, Run { scenario, replicate, wants, spool })
}

fn simulate<C: Recorded>(
    scenario: &Scenario,
    replicate: u64,
    mut e: Emulator<C>,
    wants: Wants,
    spool: Option<&Path>,
) -> Result<Replicate, RunError> {
    let model = &scenario.model;
    let k = model.k();
    let window = scenario.kilobots.decision.window;
    let every = scenario.record.trajectory_every;
    let mut detections = if wants.detections { Some(Buffer::new(spool, "detections", replicate)?) } else { None };
    let mut trajectory =
        if wants.trajectory && every > 0 { Some(Buffer::new(spool, "trajectory", replicate)?) } else { None };
    let mut contacts = if wants.contacts && !scenario.record.contacts_delta_t.is_empty() {
        Some(Buffer::new(spool, "contacts", replicate)?)
    } else {
        None
    };
    let mut recorder = contacts.as_ref().map(|_| {
        ContactRecorder::new(
            window,
            &scenario.record.contacts_delta_t,
            scenario.record.contacts_r_max,
            scenario.kilobots.collision.skin,
        )
    });
    let mut stats = StationaryStats::new(k, model.best_site());
    let mut detected = Moments::default();
    let mut csv = String::new();
    let mut line = String::new();
    let n = scenario.swarm.n();
    let mut counts = vec![0u64; k + 1];
    let mut f = vec![0.0; k + 1];
    let loops = scenario.steps * window;
    for l in 0..=loops {
        e.step();
        if let Some(out) = trajectory.as_mut()
            && l % every == 0
        {
            let slots = e.slots();
            let b = &e.world.bodies;
            for (id, &slot) in slots.iter().enumerate() {
                let k = slot as usize;
                line.clear();
                let _ = write!(line, "{replicate},{l},{id},");
                push_f64(&mut line, b.pos[k][0]);
                line.push(',');
                push_f64(&mut line, b.pos[k][1]);
                line.push(',');
                push_f64(&mut line, b.heading(k));
                let _ = writeln!(line, ",{}", e.leds()[k].name());
                out.write_all(line.as_bytes())?;
            }
        }
        if let (Some(rec), Some(out)) = (recorder.as_mut(), contacts.as_mut())
            && let Some((w, nets)) = rec.observe(l, &e.world)
        {
            for (net, dt) in nets.iter().zip(&scenario.record.contacts_delta_t) {
                for &(i, j, d) in net {
                    line.clear();
                    let _ = write!(line, "{replicate},{w},{dt},{i},{j},");
                    push_f64(&mut line, d);
                    line.push('\n');
                    out.write_all(line.as_bytes())?;
                }
            }
        }
        if l % window != 0 {
            continue;
        }
        let w = l / window;
        counts.fill(0);
        for c in e.controllers() {
            counts[(c.observed_state() as usize).min(k)] += 1;
        }
        for (x, &c) in f.iter_mut().zip(&counts) {
            *x = c as f64 / n as f64;
        }
        push_row(&mut csv, replicate, w, &f);
        if w >= scenario.transient {
            stats.push(&f, Outcome::classify(&counts[1..]));
        }
        if w == 0 {
            continue;
        }
        let ids = e.world.bodies.ids.clone();
        let mut found: Vec<(u32, Detection)> = Vec::new();
        for (k, c) in e.controllers_mut().iter_mut().enumerate() {
            if let Some(d) = c.detection() {
                found.push((ids[k], d));
            }
        }
        found.sort_unstable_by_key(|f| f.0);
        for (robot, d) in found {
            if d.window >= scenario.transient {
                detected.push(d.detected as f64);
            }
            if let Some(out) = detections.as_mut() {
                line.clear();
                let _ = write!(line, "{replicate},{},{robot},{}", d.window, d.detected);
                for s in &d.per_site {
                    let _ = write!(line, ",{s}");
                }
                line.push('\n');
                out.write_all(line.as_bytes())?;
            }
        }
    }
    stats.end_replicate();
    Ok(Replicate { csv, stats, detected, detections, trajectory, contacts })
}

/// The time-integrated contact networks of replicate `replicate` for each
/// `delta_t`, for every window from the transient on: `result[d][w]`.
///
/// # Errors
///
/// When the swarm cannot be built.
pub fn contact_networks(scenario: &Scenario, replicate: u64, delta_t: &[u64]) -> Result<Vec<Vec<Network>>, RunError> {
    struct Networks<'a> {
        scenario: &'a Scenario,
        delta_t: &'a [u64],
    }
    impl WithSwarm for Networks<'_> {
        type Out = Vec<Vec<Network>>;
        fn with<C: Recorded>(self, e: Emulator<C>) -> Result<Self::Out, RunError> {
            Ok(networks_of(self.scenario, e, self.delta_t))
        }
    }
    with_swarm(scenario, replicate, Networks { scenario, delta_t })
}

fn networks_of<C: Controller>(scenario: &Scenario, mut e: Emulator<C>, delta_t: &[u64]) -> Vec<Vec<Network>> {
    let window = scenario.kilobots.decision.window;
    let mut rec =
        ContactRecorder::new(window, delta_t, scenario.record.contacts_r_max, scenario.kilobots.collision.skin);
    let mut out = vec![Vec::new(); delta_t.len()];
    for l in 0..=scenario.steps * window {
        e.step();
        if let Some((w, nets)) = rec.observe(l, &e.world)
            && w >= scenario.transient
        {
            for (o, net) in out.iter_mut().zip(nets) {
                o.push(net);
            }
        }
    }
    out
}
