//! The robot model (`ir.model = "robot"`, docs/channel.md): each robot's own
//! clock, loop and broadcast timer, and an infrared channel with per-robot
//! transmitter power, receiver sensitivity and distance calibration.
//!
//! Per-robot values are drawn once, in robot id order, from the replicate's
//! `CHANNEL` stream ([`RobotDraw`]); per-broadcast and per-message values from
//! its `MEDIUM` stream, in a fixed order: broadcasts in time order (ties by
//! id), and for each its next interval's jitter, then for each robot in
//! range, in id order, its reception and, when received, its signal noise.
//! Nothing depends on the storage order of the robots.

use kilobee_model::ParamError;
use kilobee_random::stream::{self, StreamRng};
use kilobee_random::uniform;
use rand_distr::{Distribution, StandardNormal};

use crate::channel;
use crate::controller::{IrCalibration, Message, Reception};
use crate::params::Params;
use crate::world::World;

/// kilolib's clock: 8 MHz / 1024 / 256 timer interrupts a second (30.52).
pub const CLOCK_HZ: f64 = 8e6 / 1024.0 / 256.0;

/// Fraction of a step by which times before a step's end count as the next
/// step's (see [`RobotModel::step_end`]).
const STEP_SLACK: f64 = 1e-9;

/// Largest and smallest clock rate a robot may draw.
const RATE_CLAMP: (f64, f64) = (0.9, 1.1);

/// `kilo_ticks` at `own` seconds of a robot's own clock: `floor(own * 30.52)`,
/// wrapping at 2^32 as the robots' 32-bit counter does (after 4.5 years).
#[inline]
pub fn clock_ticks(own: f64) -> u32 {
    ticks_at(own, CLOCK_HZ)
}

/// `mm / 10` for every byte: a reception's distance in cm, without a division.
static CM: [f64; 256] = {
    let mut t = [0.0; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = i as f64 / 10.0;
        i += 1;
    }
    t
};

/// `kilo_ticks` at swarm time `t` of a clock of `ticks_hz` ticks a swarm
/// second (`c_i * 30.52`): `floor(t * ticks_hz)`, 32 bits.
#[inline]
pub(crate) fn ticks_at(t: f64, ticks_hz: f64) -> u32 {
    (t * ticks_hz) as i64 as u32
}

/// What one robot drew when the swarm was built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotDraw {
    /// `c_i`: how fast its clock runs against the swarm's
    /// (`1 + robot.clock_spread * Z`, clamped to [0.9, 1.1]).
    pub clock_rate: f64,
    /// `a_i`: its transmitter power (`exp(ir.tx_spread * Z)`).
    pub tx_power: f64,
    /// `b_i`: its receiver sensitivity (`exp(ir.rx_spread * Z)`).
    pub rx_sensitivity: f64,
    /// `peak_i`: the fraction of messages it receives from a sender close by
    /// (`logistic(logit(ir.peak) + ir.peak_spread * Z)`; `ir.peak` itself
    /// when the spread is 0).
    pub peak: f64,
    /// `k_i`: how many times too long its distance estimates are
    /// (`exp(ir.distance_bias + ir.calibration_spread * Z)`); its
    /// calibration table is [`channel::calibration`]`(k_i)`.
    pub calibration_error: f64,
    /// Swarm time of its first broadcast, s (`U(0, ir.period)`).
    pub first_broadcast: f64,
}

impl RobotDraw {
    /// The draws of robots `0..n`, in id order, each `Z, Z, Z, Z, Z, U` in
    /// the order of the fields (drawn whatever the spreads, so that changing one
    /// parameter leaves the others' draws alone).
    pub fn all(params: &Params, n: usize, seed: u64, replicate: u64) -> Vec<RobotDraw> {
        let mut rng = stream::rng(seed, replicate, stream::CHANNEL);
        let ir = &params.ir;
        (0..n)
            .map(|_| {
                let mut z = || -> f64 { StandardNormal.sample(&mut rng) };
                let clock_rate = (1.0 + params.robot.clock_spread * z()).clamp(RATE_CLAMP.0, RATE_CLAMP.1);
                let tx_power = (ir.tx_spread * z()).exp();
                let rx_sensitivity = (ir.rx_spread * z()).exp();
                let peak = plateau(ir.peak, ir.peak_spread * z());
                let calibration_error = (ir.distance_bias + ir.calibration_spread * z()).exp();
                let first_broadcast = ir.period * uniform(&mut rng);
                RobotDraw { clock_rate, tx_power, rx_sensitivity, peak, calibration_error, first_broadcast }
            })
            .collect()
    }
}

/// `peak` moved by `shift` in logit: stays in [0, 1] (0 and 1 stay put), and
/// is `peak` exactly when `shift` is 0.
fn plateau(peak: f64, shift: f64) -> f64 {
    if shift == 0.0 {
        return peak;
    }
    let logit = (peak / (1.0 - peak)).ln() + shift;
    1.0 / (1.0 + (-logit).exp())
}

/// What a receiver's every message reads (by slot).
#[derive(Debug, Clone, Copy)]
struct Rx {
    /// `1 / sqrt(b_j)`.
    inv_sqrt: f64,
    /// `peak_j`.
    peak: f64,
}

/// One robot's running state (kept by storage slot): what every loop and
/// every message it gets reads, in half a cache line.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Clock {
    /// Swarm time at which its next loop starts, s.
    pub(crate) next_loop: f64,
    /// `loop_s / c_i`: a loop without printing in swarm time, s.
    pub(crate) base: f64,
    /// Loops it has started.
    pub(crate) loops: u64,
    /// `c_i * 30.52`: `kilo_ticks` per second of swarm time.
    pub(crate) ticks_hz: f64,
}

/// What a robot's printing loops, its timer and its broadcasts read (by slot).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rates {
    /// Its loop on its own clock before printing, s.
    pub(crate) loop_s: f64,
    /// `1 / c_i`.
    pub(crate) inv_rate: f64,
    /// `1 / sqrt(a_i)`.
    inv_tx: f64,
}

impl Clock {
    /// Ends the loop that started at `next_loop`: `bytes` printed since the
    /// last loop was timed lengthen it by `bytes * byte_s` on the robot's
    /// clock.
    #[inline]
    pub(crate) fn end_loop(&mut self, bytes: u32, byte_s: f64, rates: &Rates) {
        let length = if bytes == 0 { self.base } else { (rates.loop_s + f64::from(bytes) * byte_s) * rates.inv_rate };
        self.next_loop += length;
        self.loops += 1;
    }
}

/// A message on its way: receiver slot, message, what the receiver measured,
/// swarm time it was sent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Delivery {
    pub(crate) to: u32,
    pub(crate) message: Message,
    pub(crate) reception: Reception,
    pub(crate) time: f64,
}

/// The reception probability's constants (the plateau is the receiver's).
#[derive(Debug, Clone, Copy)]
struct Falloff {
    inv_reach2: f64,
    /// `1 / ir.softness`.
    exponent: f64,
    /// `floor(1 / ir.softness)`: `x^e` lies between `x^lo` and `x^(lo + 1)`.
    lo_exponent: u32,
}

/// `x^n` by repeated squaring, inline (`f64::powi` with an exponent known
/// only at run time calls libgcc's `__powidf2`).
#[inline]
fn powi(mut x: f64, mut n: u32) -> f64 {
    let mut r = 1.0;
    loop {
        if n & 1 == 1 {
            r *= x;
        }
        n >>= 1;
        if n == 0 {
            return r;
        }
        x *= x;
    }
}

impl Falloff {
    /// Whether a message of uniform draw `u < peak` (the receiver's
    /// plateau) is received at `x = (d / (reach sqrt(a b)))^2`: `u < peak /
    /// (1 + x^(1 / softness))`. Bounds of `x^(1 / softness)` by whole powers
    /// decide most draws without `powf`; the margins keep every decision the
    /// one `powf` gives, for any `peak` (the comparisons are of `u (1 +
    /// ...)` with `peak` itself).
    #[inline]
    fn received(&self, u: f64, x: f64, peak: f64) -> bool {
        let lo = powi(x, self.lo_exponent);
        let hi = lo * x;
        let (below, above) = if x <= 1.0 { (hi, lo) } else { (lo, hi) };
        if u * (1.0 + above * (1.0 + 1e-9)) < peak {
            true
        } else if u * (1.0 + below * (1.0 - 1e-9)) >= peak {
            false
        } else {
            u * (1.0 + x.powf(self.exponent)) < peak
        }
    }
}

/// The robot model's state of one swarm: clocks, gains, calibrations, the
/// broadcast schedule and the channel's random stream.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// By robot id.
    draws: Vec<RobotDraw>,
    /// By slot.
    pub(crate) clocks: Vec<Clock>,
    /// By slot.
    pub(crate) rates: Vec<Rates>,
    /// By slot.
    rx: Vec<Rx>,
    /// By slot.
    pub(crate) tables: Vec<IrCalibration>,
    /// The swarm's step, `robot.loop_s`, s.
    pub(crate) step_s: f64,
    /// Serial time of one byte, s (`10 / robot.serial_baud`, 0 when free).
    pub(crate) byte_s: f64,
    period: f64,
    jitter: f64,
    falloff: Falloff,
    range2: f64,
    signal_noise: f64,
    /// `(ir.falloff - 2) / 4`: the signal's `(d / d0)^(falloff / 2 - 1)` is
    /// `exp(bend ln(d^2 / d0^2))`; 0 is the inverse-square law.
    bend: f64,
    /// `1 / d0^2`, cm^-2 ([`channel::FALLOFF_AT`]).
    inv_d0_2: f64,
    rng: StreamRng,
    /// Broadcasts by the step they fall in (`floor(time / step_s)`), step
    /// `s` in `wheel[s % wheel.len()]`: (time, id), in no order.
    wheel: Vec<Vec<(f64, u32)>>,
    /// Broadcasts of this step, (time, id) in time order (ties by id).
    pub(crate) due: Vec<(f64, u32)>,
    /// Robots in range of one broadcast: (id, slot, squared distance).
    scratch: Vec<(u32, u32, f64)>,
    pub(crate) inbox: Vec<Delivery>,
}

impl RobotModel {
    /// The model of `n` robots, robot `id` in slot `slots[id]`, with its
    /// draws from `(seed, replicate)`'s `CHANNEL` stream and the `MEDIUM`
    /// stream for its messages. Every loop starts at swarm time 0 and lasts
    /// `robot.loop_s` on the robot's clock until [`crate::emulator::Emulator::set_loop_s`].
    ///
    /// # Errors
    ///
    /// Parameters out of range ([`Params::validate`]), or `ir.period`
    /// shorter than `robot.loop_s` (a timer that fires more than once a step).
    pub fn new(params: &Params, slots: &[u32], seed: u64, replicate: u64) -> Result<Self, ParamError> {
        params.validate()?;
        let (ir, robot) = (&params.ir, &params.robot);
        if ir.period < robot.loop_s {
            return Err(ParamError::new(
                "ir.period",
                ir.period,
                format!("at least robot.loop_s ({} s) under ir.model = \"robot\"", robot.loop_s),
            ));
        }
        let n = slots.len();
        let draws = RobotDraw::all(params, n, seed, replicate);
        let blank = Clock { next_loop: 0.0, base: robot.loop_s, loops: 0, ticks_hz: CLOCK_HZ };
        let mut clocks = vec![blank; n];
        let mut rates = vec![Rates { loop_s: robot.loop_s, inv_rate: 1.0, inv_tx: 1.0 }; n];
        let mut rx = vec![Rx { inv_sqrt: 1.0, peak: ir.peak }; n];
        let mut tables = vec![IrCalibration::default(); n];
        for (id, d) in draws.iter().enumerate() {
            let k = slots[id] as usize;
            let inv_rate = d.clock_rate.recip();
            clocks[k] = Clock { base: robot.loop_s * inv_rate, ticks_hz: d.clock_rate * CLOCK_HZ, ..blank };
            rates[k] = Rates { loop_s: robot.loop_s, inv_rate, inv_tx: d.tx_power.sqrt().recip() };
            rx[k] = Rx { inv_sqrt: d.rx_sensitivity.sqrt().recip(), peak: d.peak };
            tables[k] = channel::calibration(d.calibration_error);
        }
        // A broadcast is at most period / 0.9 + jitter ahead.
        let horizon = ((ir.period / RATE_CLAMP.0 + ir.jitter) / robot.loop_s).ceil() as usize + 2;
        let mut model = RobotModel {
            draws,
            clocks,
            rates,
            rx,
            tables,
            step_s: robot.loop_s,
            byte_s: if robot.serial_baud > 0.0 { 10.0 / robot.serial_baud } else { 0.0 },
            period: ir.period,
            jitter: ir.jitter,
            falloff: Falloff {
                inv_reach2: (ir.reach * ir.reach).recip(),
                exponent: ir.softness.recip(),
                lo_exponent: ir.softness.recip().floor().min(1e3) as u32,
            },
            range2: ir.range * ir.range,
            signal_noise: ir.signal_noise,
            bend: (ir.falloff - 2.0) / 4.0,
            inv_d0_2: (channel::FALLOFF_AT * channel::FALLOFF_AT).recip(),
            rng: stream::rng(seed, replicate, stream::MEDIUM),
            wheel: vec![Vec::new(); horizon],
            due: Vec::new(),
            scratch: Vec::new(),
            inbox: Vec::new(),
        };
        for id in 0..n {
            let t = model.draws[id].first_broadcast;
            let step = model.step_of(t);
            let w = model.wheel.len();
            model.wheel[(step % w as u64) as usize].push((t, id as u32));
        }
        Ok(model)
    }

    /// Bytes the model holds on the heap (what a checkpoint copies): the
    /// per-robot arrays, the broadcast wheel and the scratch lists' room.
    pub(crate) fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let n = self.clocks.len();
        let per_robot = size_of::<RobotDraw>() + size_of::<Clock>() + size_of::<Rates>() + size_of::<Rx>();
        let wheel: usize = self.wheel.iter().map(|w| 24 + 16 * w.capacity()).sum();
        n * (per_robot + size_of::<IrCalibration>())
            + wheel
            + 16 * self.due.capacity()
            + 24 * self.scratch.capacity()
            + size_of::<Delivery>() * self.inbox.capacity()
    }

    /// What each robot drew, by id.
    pub fn draws(&self) -> &[RobotDraw] {
        &self.draws
    }

    /// Loops each robot has started, by slot.
    pub fn loops(&self) -> impl Iterator<Item = u64> + '_ {
        self.clocks.iter().map(|c| c.loops)
    }

    /// The step a broadcast at swarm time `t` falls in. A time within
    /// 10^-9 of a step of the next step's start belongs to that step, so
    /// that rounding in sums of loop durations does not decide it.
    #[inline]
    fn step_of(&self, t: f64) -> u64 {
        (t / self.step_s + STEP_SLACK) as u64
    }

    /// Swarm time before which a loop starts in step `step`.
    #[inline]
    pub(crate) fn step_end(&self, step: u64) -> f64 {
        ((step + 1) as f64 - STEP_SLACK) * self.step_s
    }

    /// Sets each robot's loop on its own clock, by id (`slots[id]` its slot).
    ///
    /// # Errors
    ///
    /// A value not finite, or below `robot.loop_s / 100` or above 100
    /// `robot.loop_s` (a step would run too many loops, or too few to count).
    pub(crate) fn set_loop_s(&mut self, by_id: &[f64], slots: &[u32]) -> Result<(), ParamError> {
        let (lo, hi) = (self.step_s / 100.0, self.step_s * 100.0);
        if let Some(&v) = by_id.iter().find(|v| !(v.is_finite() && (lo..=hi).contains(*v))) {
            return Err(ParamError::new(
                "loop_s",
                v,
                format!("[{lo}, {hi}] s (robot.loop_s / 100 to 100 robot.loop_s)"),
            ));
        }
        for (id, &v) in by_id.iter().enumerate() {
            let k = slots[id] as usize;
            self.rates[k].loop_s = v;
            self.clocks[k].base = v * self.rates[k].inv_rate;
        }
        Ok(())
    }

    /// Follows a storage reorder: `order[k]` is the old slot of new slot `k`.
    pub(crate) fn permute(&mut self, order: &[u32]) {
        self.clocks = crate::bodies::permuted(&self.clocks, order);
        self.rates = crate::bodies::permuted(&self.rates, order);
        self.rx = crate::bodies::permuted(&self.rx, order);
        self.tables = crate::bodies::permuted(&self.tables, order);
    }

    /// Takes the broadcasts of step `step` into [`RobotModel::due`], in time
    /// order (ties by id).
    pub(crate) fn take_due(&mut self, step: u64) {
        let w = self.wheel.len();
        self.due.clear();
        std::mem::swap(&mut self.due, &mut self.wheel[(step % w as u64) as usize]);
        // Times are positive: their bits order as they do.
        self.due.sort_unstable_by_key(|&(t, id)| (t.to_bits(), id));
    }

    /// Schedules the next broadcast of due broadcast `at` (of step `step`,
    /// robot in slot `slot`): one period on the robot's clock plus
    /// `U(0, jitter)`, drawn now. One that falls in this step joins
    /// [`RobotModel::due`] in time order.
    pub(crate) fn reschedule(&mut self, at: usize, slot: usize, step: u64) {
        let (t, id) = self.due[at];
        let next = t + self.period * self.rates[slot].inv_rate + self.jitter * uniform(&mut self.rng);
        let s = self.step_of(next);
        if s == step {
            let key = (next.to_bits(), id);
            let later = self.due[at + 1..].partition_point(|d| (d.0.to_bits(), d.1) < key);
            self.due.insert(at + 1 + later, (next, id));
        } else {
            let w = self.wheel.len();
            self.wheel[(s % w as u64) as usize].push((next, id));
        }
    }

    /// Queues the deliveries of `message` sent by slot `sender` at swarm time
    /// `time`: each robot in range, in id order, receives it with
    /// probability `p_ij(d)` and, when it does, gets its signal, raw
    /// readings and estimate.
    pub(crate) fn broadcast(&mut self, world: &World, sender: usize, message: Message, time: f64) {
        let b = world.bodies();
        let (pos, ids) = (b.positions(), b.ids());
        let (x, y) = (pos[sender][0], pos[sender][1]);
        let near = &mut self.scratch;
        near.resize(pos.len(), (0, 0, 0.0));
        let r2 = self.range2;
        let mut count = 0;
        // Candidates are distinct robots other than the sender: fewer than N.
        world.for_each_ir_candidate(sender, |j| {
            let (dx, dy) = (pos[j][0] - x, pos[j][1] - y);
            let d2 = dx * dx + dy * dy;
            near[count] = (0, j as u32, d2);
            count += (d2 < r2) as usize;
        });
        let near = &mut near[..count];
        for c in near.iter_mut() {
            c.0 = ids[c.1 as usize];
        }
        near.sort_unstable_by_key(|c| c.0);
        let tx = self.rates[sender].inv_tx;
        for &(_, j, d2) in near.iter() {
            let rx = self.rx[j as usize];
            let g = tx * rx.inv_sqrt;
            let u = uniform(&mut self.rng);
            let f = &self.falloff;
            if !(u < rx.peak && f.received(u, d2 * f.inv_reach2 * g * g, rx.peak)) {
                continue;
            }
            let z: f64 = StandardNormal.sample(&mut self.rng);
            let mut log_gain = self.signal_noise * z;
            // Skipped at the inverse-square law: the old arithmetic, exactly.
            if self.bend != 0.0 {
                log_gain += self.bend * (d2 * self.inv_d0_2).ln();
            }
            let s = 10.0 * d2.sqrt() * g * log_gain.exp();
            let raw = channel::measurement(s);
            let mm = channel::estimate_distance(&self.tables[j as usize], &raw);
            let reception = Reception { distance: CM[usize::from(mm)], measurement: Some(raw) };
            self.inbox.push(Delivery { to: j, message, reception, time });
        }
    }
}

#[cfg(test)]
#[path = "robot_tests.rs"]
mod tests;
