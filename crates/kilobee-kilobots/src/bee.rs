//! The honeybee decision controller on a robot (docs/emulator.md, the bee controller).
//!
//! All robots share decision windows of `window` loops (synchronised clocks).
//! A dancer walks and advertises its site (LED green for site 1, blue for site
//! 2); an uncommitted robot stops (LED red) and records the distinct robots it
//! hears during the window and the state each advertised. At the end of a
//! window an uncommitted robot sets `f_j = (heard dancing for j) / (heard)`, or 0
//! if it heard none, and commits with `p_j`. A dance lasts `q_j` windows (fixed)
//! or ends at each window end with probability `1/q_j` (geometric); then the
//! robot stops, forgets what it heard, and listens for a full window.

use std::mem::size_of;
use std::sync::Arc;

use kilobee_model::{Dance, Model};
use kilobee_random::uniform;

use crate::controller::{Controller, Kilo, Led, Message, Motion, Reception};
use crate::params::Params;
use crate::walk::{Walk, WalkLoops};

/// What an uncommitted robot heard in one window.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Detection {
    /// The window that just ended (0-based).
    pub window: u64,
    /// Distinct robots heard.
    pub detected: u32,
    /// Of those, how many advertised each site `1..=k`.
    pub per_site: Vec<u32>,
}

/// Shared settings of every bee controller in a swarm.
#[derive(Debug, Clone)]
pub struct BeeSettings {
    /// The decision rule: commitment probabilities and dance durations.
    pub model: Model,
    /// Decision window, loops (`decision.window`).
    pub window: u64,
    /// Messages with an estimated distance above this are ignored, cm
    /// (`decision.max_distance`).
    pub max_distance: f64,
    /// The random walk a dancer follows, in loops.
    pub walk: WalkLoops,
}

impl BeeSettings {
    /// The settings of `model` with the window, distance filter and walk of
    /// `params`, shared by every robot of the swarm.
    pub fn new(model: &Model, params: &Params) -> Arc<Self> {
        Arc::new(BeeSettings {
            model: model.clone(),
            window: params.decision.window,
            max_distance: params.decision.max_distance,
            walk: WalkLoops::new(params),
        })
    }
}

/// One robot's decision program.
#[derive(Debug, Clone)]
pub struct Bee {
    settings: Arc<BeeSettings>,
    site: u8,
    /// Windows left in a fixed dance.
    windows_left: u32,
    walk: Walk,
    /// Loops until the next window boundary (a countdown spares a division per loop).
    to_boundary: u64,
    /// Distinct senders heard this window, with the state each advertised first.
    heard: Vec<(u32, u8)>,
    /// Boxed: read once a window, so the per-loop state stays small.
    last: Option<Box<Detection>>,
}

impl Bee {
    /// A robot starting in `site` (0 = uncommitted); a dancer starts a fresh dance.
    pub fn new(settings: Arc<BeeSettings>, site: u8) -> Self {
        let mut bee = Bee {
            settings,
            site: 0,
            to_boundary: 0,
            windows_left: 0,
            walk: Walk::default(),
            heard: Vec::new(),
            last: None,
        };
        if site != 0 {
            bee.commit(site);
        }
        bee
    }

    /// 0 = uncommitted, j = dancing for site j.
    pub fn site(&self) -> u8 {
        self.site
    }

    /// Windows left in a fixed dance (0 when uncommitted; unused by a
    /// geometric dance).
    pub fn windows_left(&self) -> u32 {
        self.windows_left
    }

    /// Loops until the next window boundary.
    pub fn loops_to_boundary(&self) -> u64 {
        self.to_boundary
    }

    /// The distinct robots heard this window, with the state each
    /// advertised first (an uncommitted robot's tally).
    pub fn heard(&self) -> &[(u32, u8)] {
        &self.heard
    }

    /// The dancer's random walk: its current leg and loops left in it.
    pub fn walk(&self) -> &Walk {
        &self.walk
    }

    /// Bytes the robot holds on the heap (its tally and last detection).
    pub(crate) fn heap_bytes(&self) -> usize {
        8 * self.heard.capacity() + self.last.as_ref().map_or(0, |d| size_of::<Detection>() + 4 * d.per_site.capacity())
    }

    /// The detection of the window that ended at the last boundary, if this
    /// robot was listening; taken once.
    pub fn take_detection(&mut self) -> Option<Detection> {
        self.last.take().map(|d| *d)
    }

    fn commit(&mut self, site: u8) {
        self.site = site;
        self.windows_left = self.settings.model.quality(site as usize) as u32;
        self.walk.restart();
    }

    // Once a window: kept out of line so that `tick` inlines into the loop.
    #[cold]
    #[inline(never)]
    fn end_of_window(&mut self, kilo: &mut Kilo) {
        let window = kilo.ticks() / self.settings.window - 1;
        if self.site != 0 {
            let stop = match self.settings.model.dance() {
                Dance::Fixed => {
                    self.windows_left -= 1;
                    self.windows_left == 0
                }
                Dance::Geometric => uniform(kilo.rng()) < self.settings.model.stop_rate(self.site as usize),
            };
            if stop {
                self.site = 0;
                self.heard.clear();
            }
            return;
        }
        let k = self.settings.model.k();
        let mut per_site = vec![0u32; k];
        for &(_, s) in &self.heard {
            if (1..=k).contains(&(s as usize)) {
                per_site[s as usize - 1] += 1;
            }
        }
        let detected = self.heard.len() as u32;
        let f: Vec<f64> =
            per_site.iter().map(|&c| if detected == 0 { 0.0 } else { c as f64 / detected as f64 }).collect();
        let mut p = vec![0.0; k];
        self.settings.model.commit_probabilities(&f, &mut p);
        let u = uniform(kilo.rng());
        let mut cumulative = 0.0;
        let mut chosen = 0;
        for (j, &p) in p.iter().enumerate() {
            cumulative += p;
            if u < cumulative {
                chosen = j as u8 + 1;
                break;
            }
        }
        self.heard.clear();
        self.last = Some(Box::new(Detection { window, detected, per_site }));
        if chosen != 0 {
            self.commit(chosen);
        }
    }
}

impl Controller for Bee {
    fn setup(&mut self, kilo: &mut Kilo) {
        kilo.set_motion(Motion::Stop);
        let w = self.settings.window;
        self.to_boundary = (w - kilo.ticks() % w) % w;
    }

    #[inline]
    fn tick(&mut self, kilo: &mut Kilo) {
        if self.to_boundary == 0 {
            if kilo.ticks() > 0 {
                self.end_of_window(kilo);
            }
            self.to_boundary = self.settings.window;
        }
        self.to_boundary -= 1;
        let motion = if self.site == 0 { Motion::Stop } else { self.walk.tick(&self.settings.walk, kilo.rng()) };
        kilo.set_motion(motion);
        kilo.set_led(Led::of_state(self.site));
    }

    fn message_tx(&mut self, kilo: &mut Kilo) -> Option<Message> {
        let mut data = [0u8; 9];
        data[..4].copy_from_slice(&kilo.uid().to_le_bytes());
        data[4] = self.site;
        Some(Message::new(data))
    }

    fn message_rx(&mut self, _: &mut Kilo, message: &Message, reception: &Reception) {
        if self.site != 0 || reception.distance > self.settings.max_distance {
            return;
        }
        let id = u32::from_le_bytes([message.data[0], message.data[1], message.data[2], message.data[3]]);
        if !self.heard.iter().any(|&(h, _)| h == id) {
            self.heard.push((id, message.data[4]));
        }
    }

    fn observed_state(&self) -> u8 {
        self.site
    }
}
