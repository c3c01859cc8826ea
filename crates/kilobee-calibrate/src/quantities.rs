//! The quantities of a data set (one set-up's logs), computed the same way
//! from real and simulated logs.
//!
//! From the runs of each log:
//!
//! - **Receivers**: a robot that logged, per log and set distance, over all
//!   its runs. In a per-loop log its *counted time* is the sum of the
//!   `kilo_ticks` steps between records one loop apart (a gap where lines
//!   were lost counts neither its time nor its messages), over
//!   [`TICKS_PER_SECOND`]; in a per-message log, the span of each run.
//!   Receivers logged for less than `min_seconds` are left out (a capture's
//!   fragment).
//! - **Pairs**: each receiver with every other robot of its log (the
//!   receivers and the senders heard, but for those left out): the messages
//!   it heard from that sender, so a sender never heard is a pair with rate
//!   0. A per-loop log counts each rise of the received count in a loop one
//!   loop after the last (`loops with a message`), attributed to the sender
//!   the record names; a per-message log counts its records.
//! - **Distance samples** of a pair: per message, every record's estimate;
//!   per loop (the last estimate printed every loop), the records whose
//!   sender or estimate differs from the record before, so that a held
//!   value counts once. The format's `no_distance` value is left out.

use std::collections::{BTreeMap, BTreeSet};

use crate::format::{Layout, LogFormat, Per, Role};
use crate::logs::Log;

/// `kilo_ticks` a second: 8 MHz / 1024 / 256.
pub const TICKS_PER_SECOND: f64 = 30.52;

/// A robot that logged, in one log at one set distance.
#[derive(Debug, Clone, PartialEq)]
pub struct Receiver {
    /// Index of its log in the data set.
    pub log: usize,
    /// Its id.
    pub id: i64,
    /// The set distance of its records, mm (a set distance of 0 is none).
    pub set_mm: Option<i64>,
    /// Counted time, s.
    pub seconds: f64,
    /// Counted loops (steps of one loop) and their ticks and printed bytes.
    pub loops: u64,
    /// `kilo_ticks` over the counted loops.
    pub ticks: i64,
    /// Bytes printed in the counted loops.
    pub bytes: u64,
}

/// A receiver and one sender.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// Index of the receiver in [`Observed::receivers`].
    pub receiver: usize,
    /// The sender's id (-1 when the log does not say).
    pub sender: i64,
    /// Messages heard from it.
    pub messages: u64,
    /// Its distance estimates, mm.
    pub samples: Vec<i64>,
}

/// What a data set's logs hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Every receiver kept.
    pub receivers: Vec<Receiver>,
    /// Every pair.
    pub pairs: Vec<Pair>,
    /// Whether the logs give message rates.
    pub has_rates: bool,
    /// Whether they give the bytes a loop printed (`records` layout, per loop).
    pub has_bytes: bool,
    /// What was left out, one line each.
    pub notes: Vec<String>,
}

impl Observed {
    /// The data of `logs` read in `format`: `leave_out[i]` are the senders
    /// left out of log `i` (a robot with a shared id), `min_seconds` the
    /// shortest receiver kept.
    pub fn from_logs(logs: &[Log], format: &LogFormat, leave_out: &[Vec<i64>], min_seconds: f64) -> Observed {
        let per_loop = format.per == Per::Loop;
        let has_rates = match format.per {
            Per::Loop => format.key(Role::Received).is_some(),
            Per::Message => format.key(Role::Ticks).is_some(),
        };
        let timed = has_rates || (per_loop && format.key(Role::Loop).is_some() && format.key(Role::Ticks).is_some());
        let has_bytes = per_loop && format.layout == Layout::Records && format.key(Role::Loop).is_some();
        let none = format.no_distance;
        let mut notes: Vec<String> = logs.iter().filter_map(Log::note).collect();
        let mut receivers = Vec::new();
        // (receiver, sender) -> (messages, samples), in receiver order.
        let mut heard: Vec<BTreeMap<i64, (u64, Vec<i64>)>> = Vec::new();
        for (li, log) in logs.iter().enumerate() {
            let empty = Vec::new();
            let left = leave_out.get(li).unwrap_or(&empty);
            // This log's receivers by (id, set distance).
            let mut here: BTreeMap<(i64, Option<i64>), usize> = BTreeMap::new();
            for run in &log.runs {
                let set_mm = run.records[0].get(Role::SetMm).filter(|&s| s > 0);
                let r = *here.entry((run.receiver, set_mm)).or_insert_with(|| {
                    receivers.push(Receiver {
                        log: li,
                        id: run.receiver,
                        set_mm,
                        seconds: 0.0,
                        loops: 0,
                        ticks: 0,
                        bytes: 0,
                    });
                    heard.push(BTreeMap::new());
                    receivers.len() - 1
                });
                let (rec, counts) = (&mut receivers[r], &mut heard[r]);
                let sender = |x: &crate::logs::Record| x.get(Role::Sender).unwrap_or(-1);
                if per_loop {
                    for w in run.records.windows(2) {
                        let (a, b) = (&w[0], &w[1]);
                        let (Some(la), Some(lb), Some(ta), Some(tb)) =
                            (a.get(Role::Loop), b.get(Role::Loop), a.get(Role::Ticks), b.get(Role::Ticks))
                        else {
                            continue;
                        };
                        if lb - la != 1 {
                            continue;
                        }
                        rec.loops += 1;
                        rec.ticks += tb - ta;
                        rec.bytes += u64::from(b.bytes);
                        if let (Some(ma), Some(mb)) = (a.get(Role::Received), b.get(Role::Received))
                            && mb > ma
                        {
                            counts.entry(sender(b)).or_default().0 += (mb - ma) as u64;
                        }
                    }
                    let mut prev: Option<(i64, i64)> = None;
                    for x in &run.records {
                        let Some(d) = x.get(Role::Distance) else { continue };
                        let key = (sender(x), d);
                        if Some(d) != none && prev != Some(key) {
                            counts.entry(key.0).or_default().1.push(d);
                        }
                        prev = Some(key);
                    }
                } else {
                    if let (Some(t0), Some(t1)) =
                        (run.records[0].get(Role::Ticks), run.records.last().and_then(|x| x.get(Role::Ticks)))
                    {
                        rec.ticks += t1 - t0;
                    }
                    for x in &run.records {
                        let e = counts.entry(sender(x)).or_default();
                        e.0 += 1;
                        if let Some(d) = x.get(Role::Distance).filter(|&d| Some(d) != none) {
                            e.1.push(d);
                        }
                    }
                }
            }
            for &r in here.values() {
                let rec = &mut receivers[r];
                rec.seconds = rec.ticks as f64 / TICKS_PER_SECOND;
                for id in left {
                    heard[r].remove(id);
                }
            }
        }
        // Fragments out, then every pair of each group (log, set distance).
        let keep: Vec<bool> = receivers.iter().map(|r| !timed || r.seconds >= min_seconds).collect();
        for (r, rec) in receivers.iter().enumerate() {
            if !keep[r] {
                notes.push(format!(
                    "{}: receiver {} logged {:.1} s, under {min_seconds} s: left out",
                    logs[rec.log].name, rec.id, rec.seconds
                ));
            }
        }
        let mut index = vec![usize::MAX; receivers.len()];
        let mut kept = Vec::new();
        for (r, rec) in receivers.iter().enumerate() {
            if keep[r] {
                index[r] = kept.len();
                kept.push(rec.clone());
            }
        }
        let mut pairs = Vec::new();
        let groups: BTreeSet<(usize, Option<i64>)> = kept.iter().map(|r| (r.log, r.set_mm)).collect();
        for (log, set_mm) in groups {
            let members: Vec<usize> = (0..receivers.len())
                .filter(|&r| keep[r] && receivers[r].log == log && receivers[r].set_mm == set_mm)
                .collect();
            let empty = Vec::new();
            let left = leave_out.get(log).unwrap_or(&empty);
            let mut robots: BTreeSet<i64> = BTreeSet::new();
            if has_rates {
                robots.extend(members.iter().map(|&r| receivers[r].id).filter(|id| !left.contains(id)));
            }
            for &r in &members {
                robots.extend(heard[r].iter().filter(|(_, (m, s))| *m > 0 || !s.is_empty()).map(|(&id, _)| id));
            }
            for &r in &members {
                for &s in &robots {
                    if s == receivers[r].id {
                        continue;
                    }
                    let (messages, samples) = heard[r].remove(&s).unwrap_or_default();
                    if !has_rates && samples.is_empty() {
                        continue;
                    }
                    pairs.push(Pair { receiver: index[r], sender: s, messages, samples });
                }
            }
        }
        Observed { receivers: kept, pairs, has_rates, has_bytes, notes }
    }

    /// Pair `p`'s rate, messages a second.
    pub fn rate(&self, p: usize) -> f64 {
        let pair = &self.pairs[p];
        pair.messages as f64 / self.receivers[pair.receiver].seconds
    }

    /// The quantities of the whole data set.
    pub fn quantities(&self) -> BTreeMap<Quantity, f64> {
        let pairs: Vec<(usize, usize)> = self.pairs.iter().enumerate().map(|(i, p)| (i, p.receiver)).collect();
        let receivers: Vec<usize> = (0..self.receivers.len()).collect();
        self.measure(&pairs, &receivers)
    }

    /// The quantities of the pairs `pairs`, each `(pair, draw)` with `draw`
    /// the draw of its receiver (a receiver drawn twice by a bootstrap
    /// resample counts as two), and of the receivers `receivers` (indices,
    /// repeated as a resample draws them).
    pub fn measure(&self, pairs: &[(usize, usize)], receivers: &[usize]) -> BTreeMap<Quantity, f64> {
        let mut q = BTreeMap::new();
        let set = |p: usize| self.receivers[self.pairs[p].receiver].set_mm;
        if self.has_rates {
            let free: Vec<(usize, usize)> = pairs.iter().copied().filter(|&(p, _)| set(p).is_none()).collect();
            let rates: Vec<f64> = free.iter().map(|&(p, _)| self.rate(p)).collect();
            if !rates.is_empty() {
                q.insert(Quantity::RateMean, mean(&rates));
                q.insert(Quantity::RateMin, rates.iter().copied().fold(f64::INFINITY, f64::min));
                q.insert(Quantity::RateMax, rates.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            }
            if rates.len() >= 2 {
                q.insert(Quantity::RateSd, sd(&rates));
            }
            let mut by: BTreeMap<usize, Vec<f64>> = BTreeMap::new();
            for (&(_, draw), &r) in free.iter().zip(&rates) {
                by.entry(draw).or_default().push(r);
            }
            let means: Vec<f64> = by.values().map(|v| mean(v)).collect();
            if means.len() >= 2 && mean(&means) > 0.0 {
                q.insert(Quantity::ReceiverCv, sd(&means) / mean(&means));
            }
            let mut at: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
            for &(p, _) in pairs {
                if let Some(s) = set(p) {
                    at.entry(s).or_default().push(self.rate(p));
                }
            }
            for (s, v) in at {
                q.insert(Quantity::RateAt(s), mean(&v));
            }
        }
        let (mut loops, mut ticks, mut bytes) = (0u64, 0i64, 0u64);
        for &r in receivers {
            let rec = &self.receivers[r];
            loops += rec.loops;
            ticks += rec.ticks;
            bytes += rec.bytes;
        }
        if loops > 0 {
            q.insert(Quantity::LoopMs, ticks as f64 / loops as f64 / TICKS_PER_SECOND * 1000.0);
            if self.has_bytes {
                q.insert(Quantity::BytesPerLoop, bytes as f64 / loops as f64);
            }
        }
        let mut free: Vec<f64> = Vec::new();
        let mut at: BTreeMap<i64, Vec<f64>> = BTreeMap::new();
        for &(p, _) in pairs {
            let samples = self.pairs[p].samples.iter().map(|&d| d as f64);
            match set(p) {
                None => free.extend(samples),
                Some(s) => at.entry(s).or_default().extend(samples),
            }
        }
        if !free.is_empty() {
            free.sort_by(f64::total_cmp);
            q.insert(Quantity::DistanceP10, whole_mm_quantile(&free, 0.1));
            q.insert(Quantity::DistanceMedian, whole_mm_quantile(&free, 0.5));
            q.insert(Quantity::DistanceP90, whole_mm_quantile(&free, 0.9));
            q.insert(Quantity::DistanceLe70, free.iter().filter(|&&d| d <= 70.0).count() as f64 / free.len() as f64);
            q.insert(Quantity::DistanceMin, free[0]);
        }
        for (s, mut v) in at {
            if !v.is_empty() {
                v.sort_by(f64::total_cmp);
                q.insert(Quantity::MedianAt(s), whole_mm_quantile(&v, 0.5));
            }
        }
        q
    }

    /// The per-pair rates of pairs without a set distance, sorted (for figures).
    pub fn sorted_rates(&self) -> Vec<f64> {
        let mut v: Vec<f64> = (0..self.pairs.len())
            .filter(|&p| self.receivers[self.pairs[p].receiver].set_mm.is_none())
            .map(|p| self.rate(p))
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }

    /// Every distance sample of pairs without a set distance, sorted.
    pub fn sorted_distances(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .pairs
            .iter()
            .filter(|p| self.receivers[p.receiver].set_mm.is_none())
            .flat_map(|p| p.samples.iter().map(|&d| d as f64))
            .collect();
        v.sort_by(f64::total_cmp);
        v
    }
}

/// The quantile `p` of sorted whole-mm estimates, each read as spread
/// evenly over its millimetre (`v - 0.5` to `v + 0.5`): the value where
/// this grouped distribution function reaches `p`, interpolated within the
/// millimetre it falls in. For data with many ties (thousands of estimates
/// over some 60 values) it moves smoothly with the counts, where the nearest
/// rank would jump from one whole mm to the next (a loss the optimiser could
/// only see in steps). Within half a millimetre of the nearest-rank value.
pub fn whole_mm_quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let target = p.clamp(0.0, 1.0) * n as f64;
    let mut below = 0usize;
    let mut i = 0;
    while i < n {
        let v = sorted[i];
        let mut j = i;
        while j < n && sorted[j] == v {
            j += 1;
        }
        let here = j - i;
        if (below + here) as f64 >= target {
            return v - 0.5 + (target - below as f64) / here as f64;
        }
        below += here;
        i = j;
    }
    sorted[n - 1] + 0.5
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation (n - 1).
fn sd(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// A quantity of a data set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Quantity {
    /// Mean per-pair message rate, msgs/s.
    RateMean,
    /// Standard deviation of the per-pair rates (n - 1).
    RateSd,
    /// Coefficient of variation of the receivers' mean rates.
    ReceiverCv,
    /// Lowest per-pair rate.
    RateMin,
    /// Highest per-pair rate.
    RateMax,
    /// Loop duration, ms: `kilo_ticks` per counted loop over 30.52 Hz.
    LoopMs,
    /// Bytes printed per counted loop.
    BytesPerLoop,
    /// 10th percentile of the distance estimates, mm ([`whole_mm_quantile`]).
    DistanceP10,
    /// Their median.
    DistanceMedian,
    /// Their 90th percentile.
    DistanceP90,
    /// The fraction of them at most 70 mm (the study's filter).
    DistanceLe70,
    /// Their smallest.
    DistanceMin,
    /// Mean rate of the pairs at a set distance (mm).
    RateAt(i64),
    /// Median estimate of the pairs at a set distance (mm).
    MedianAt(i64),
}

impl Quantity {
    /// Its key in `report.csv`.
    pub fn key(self) -> String {
        match self {
            Quantity::RateMean => "rate_mean".into(),
            Quantity::RateSd => "rate_sd".into(),
            Quantity::ReceiverCv => "receiver_cv".into(),
            Quantity::RateMin => "rate_min".into(),
            Quantity::RateMax => "rate_max".into(),
            Quantity::LoopMs => "loop_ms".into(),
            Quantity::BytesPerLoop => "bytes_per_loop".into(),
            Quantity::DistanceP10 => "distance_p10".into(),
            Quantity::DistanceMedian => "distance_median".into(),
            Quantity::DistanceP90 => "distance_p90".into(),
            Quantity::DistanceLe70 => "distance_le70".into(),
            Quantity::DistanceMin => "distance_min".into(),
            Quantity::RateAt(s) => format!("rate_at_{s}mm"),
            Quantity::MedianAt(s) => format!("distance_median_at_{s}mm"),
        }
    }

    /// What it is, in words.
    pub fn label(self) -> String {
        match self {
            Quantity::RateMean => "per-pair message rate, mean".into(),
            Quantity::RateSd => "per-pair message rate, standard deviation".into(),
            Quantity::ReceiverCv => "receivers' mean rates, coefficient of variation".into(),
            Quantity::RateMin => "per-pair message rate, lowest".into(),
            Quantity::RateMax => "per-pair message rate, highest".into(),
            Quantity::LoopMs => "loop duration".into(),
            Quantity::BytesPerLoop => "bytes printed per loop".into(),
            Quantity::DistanceP10 => "distance estimate, 10th percentile".into(),
            Quantity::DistanceMedian => "distance estimate, median".into(),
            Quantity::DistanceP90 => "distance estimate, 90th percentile".into(),
            Quantity::DistanceLe70 => "distance estimates at most 70 mm, fraction".into(),
            Quantity::DistanceMin => "distance estimate, smallest".into(),
            Quantity::RateAt(s) => format!("message rate of pairs at {s} mm"),
            Quantity::MedianAt(s) => format!("distance estimate of pairs at {s} mm, median"),
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::RateMean | Quantity::RateSd | Quantity::RateMin | Quantity::RateMax | Quantity::RateAt(_) => {
                "msgs/s"
            }
            Quantity::ReceiverCv | Quantity::DistanceLe70 => "",
            Quantity::LoopMs => "ms",
            Quantity::BytesPerLoop => "bytes",
            _ => "mm",
        }
    }

    /// Whether it enters the loss: the extremes (lowest and highest rate,
    /// smallest estimate) and the bytes printed (a check that the simulated
    /// program prints as the logged one did) are reported only.
    pub fn in_loss(self) -> bool {
        !matches!(self, Quantity::RateMin | Quantity::RateMax | Quantity::DistanceMin | Quantity::BytesPerLoop)
    }

    /// The smallest standard error the loss divides by, so that a quantity
    /// measured without spread (a bootstrap of identical values) does not
    /// outweigh the others: 0.01 msgs/s, 0.01 of a ratio, 0.01 ms, 0.5 mm
    /// (the estimates are whole mm), 0.005 of a fraction, 0.1 byte.
    pub fn se_floor(self) -> f64 {
        match self.unit() {
            "msgs/s" | "" if self != Quantity::DistanceLe70 => 0.01,
            "ms" => 0.01,
            "bytes" => 0.1,
            "mm" => 0.5,
            _ => 0.005,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::parse_text;

    fn lines(id: i64, rows: &[(i64, i64, i64, i64)]) -> String {
        rows.iter()
            .map(|&(from, lp, t, m)| {
                format!("robot: {id}\nlast sender: {from}\nloop: {lp}\nkilo_ticks: {t}\nloops with rx: {m}\n")
            })
            .collect()
    }

    #[test]
    fn rates_loop_and_spread_of_a_hand_computed_log() {
        let f = LogFormat::built_in("messages").unwrap();
        // Receiver 1: loops 1..=5 with ticks 0, 2, 3, 5, 6, then lines lost
        // (loop 9, not counted), then loop 10. Messages: +1 from 2 at loop
        // 2, +1 from 3 at loop 4, +1 from 2 at loop 5, +3 over the gap
        // (unattributed), +1 from 3 at loop 10.
        let a = lines(
            1,
            &[(65535, 1, 0, 0), (2, 2, 2, 1), (2, 3, 3, 1), (3, 4, 5, 2), (2, 5, 6, 3), (3, 9, 20, 6), (3, 10, 21, 7)],
        );
        // Receiver 2 in the same file: loops 1..=3, ticks 100, 101, 103:
        // +1 from 1 at loop 2, +1 from 3 at loop 3.
        let b = lines(2, &[(65535, 1, 100, 0), (1, 2, 101, 1), (3, 3, 103, 2)]);
        let log = parse_text("h.log", &format!("{a}{b}"), &f, 0).unwrap();
        let obs = Observed::from_logs(&[log], &f, &[vec![]], 0.0);
        // Receiver 1 counted loops: 1->2, 2->3, 3->4, 4->5 and 9->10: ticks
        // 2 + 1 + 2 + 1 + 1 = 7; receiver 2: 1 + 2 = 3.
        let secs: Vec<f64> = obs.receivers.iter().map(|r| r.seconds).collect();
        assert_eq!(secs, [7.0 / TICKS_PER_SECOND, 3.0 / TICKS_PER_SECOND]);
        // The robots of the file: 1, 2 (receivers) and 3 (heard): pairs
        // 1<-2 (2 msgs), 1<-3 (2), 2<-1 (1), 2<-3 (1). 65535 was never heard.
        let got: Vec<(usize, i64, u64)> = obs.pairs.iter().map(|p| (p.receiver, p.sender, p.messages)).collect();
        assert_eq!(got, [(0, 2, 2), (0, 3, 2), (1, 1, 1), (1, 3, 1)]);
        let q = obs.quantities();
        let rates = [2.0 / 7.0, 2.0 / 7.0, 1.0 / 3.0, 1.0 / 3.0].map(|x| x * TICKS_PER_SECOND);
        let m = rates.iter().sum::<f64>() / 4.0;
        assert!((q[&Quantity::RateMean] - m).abs() < 1e-12);
        let sd = (rates.iter().map(|r| (r - m).powi(2)).sum::<f64>() / 3.0).sqrt();
        assert!((q[&Quantity::RateSd] - sd).abs() < 1e-12);
        // Receiver means 2/7 and 1/3 (x 30.52): their CV with n - 1.
        let (r1, r2) = (rates[0], rates[2]);
        let cv = ((r1 - (r1 + r2) / 2.0).powi(2) * 2.0).sqrt() / ((r1 + r2) / 2.0);
        assert!((q[&Quantity::ReceiverCv] - cv).abs() < 1e-12);
        // 10 ticks over 7 counted loops.
        assert!((q[&Quantity::LoopMs] - 10.0 / 7.0 / TICKS_PER_SECOND * 1000.0).abs() < 1e-12);
        // Bytes of the counted loops' records: "robot: 1\n" 9 + "last sender: 2\n" 15
        // + "loop: 2\n" 8 + "kilo_ticks: 2\n" 14 + "loops with rx: 1\n" 17 = 63 for
        // single digits; "loop: 10\n" and "kilo_ticks: 20/21\n" / "103\n" add.
        let per = |s: &str| s.len() as f64;
        let rec = |id: i64, from: i64, lp: i64, t: i64, m: i64| per(&lines(id, &[(from, lp, t, m)]));
        let total = rec(1, 2, 2, 2, 1)
            + rec(1, 2, 3, 3, 1)
            + rec(1, 3, 4, 5, 2)
            + rec(1, 2, 5, 6, 3)
            + rec(1, 3, 10, 21, 7)
            + rec(2, 1, 2, 101, 1)
            + rec(2, 3, 3, 103, 2);
        assert!((q[&Quantity::BytesPerLoop] - total / 7.0).abs() < 1e-12);
        assert!(!q.contains_key(&Quantity::DistanceMedian));
    }

    #[test]
    fn quantiles_of_whole_mm_with_ties() {
        // 10 estimates: 80 x 4, 81 x 4, 90 x 2. Median: 5 of 10, one of 81's
        // four into its mm: 80.5 + 1/4. p10: 1 of 80's 4: 79.5 + 1/4.
        let v: Vec<f64> = [80.0; 4].into_iter().chain([81.0; 4]).chain([90.0; 2]).collect();
        assert_eq!(whole_mm_quantile(&v, 0.5), 80.75);
        assert_eq!(whole_mm_quantile(&v, 0.1), 79.75);
        assert_eq!(whole_mm_quantile(&v, 1.0), 90.5);
        assert_eq!(whole_mm_quantile(&v, 0.0), 79.5);
        // Never more than half a mm from the nearest rank.
        for p in [0.05, 0.3, 0.55, 0.8, 0.95] {
            assert!((whole_mm_quantile(&v, p) - kilobee_analysis::percentile(&v, p)).abs() <= 0.5, "{p}");
        }
        assert!(whole_mm_quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn a_left_out_sender_and_a_fragment_are_not_pairs() {
        let f = LogFormat::built_in("messages").unwrap();
        let a = lines(1, &[(0, 1, 0, 0), (2, 2, 31, 1), (9, 3, 62, 2)]);
        let frag = lines(5, &[(0, 1, 0, 0), (2, 2, 1, 1)]);
        let log = parse_text("h.log", &format!("{a}{frag}"), &f, 0).unwrap();
        let obs = Observed::from_logs(&[log], &f, &[vec![9]], 1.0);
        let got: Vec<(i64, u64)> = obs.pairs.iter().map(|p| (p.sender, p.messages)).collect();
        // Robot 5 logged 1/30.52 s: left out, and so not a robot of the file.
        assert_eq!(got, [(2, 1)]);
        assert!(obs.notes.iter().any(|n| n.contains("receiver 5 logged 0.0 s")), "{:?}", obs.notes);
    }

    #[test]
    fn distances_per_message_and_per_loop() {
        let f = LogFormat::built_in("distance").unwrap();
        let text = "robot,set_mm,sender,kilo_ticks,distance_mm,high_gain,low_gain\n\
                    0,0,1,0,60,0,0\n0,0,2,10,70,0,0\n0,0,1,20,80,0,0\n0,0,2,30,90,0,0\n0,0,1,40,100,0,0\n\
                    0,0,1,61,65,0,0\n";
        let log = parse_text("d.csv", text, &f, 0).unwrap();
        let obs = Observed::from_logs(&[log], &f, &[vec![]], 0.0);
        let q = obs.quantities();
        // Sorted 60 65 70 80 90 100, each spread over its mm: p10 at 0.6 of
        // 6 falls in 60's mm at 0.6 of it: 59.5 + 0.6 = 60.1; the median (3
        // of 6) at the top of 70's: 70.5; p90 (5.4) at 0.4 into 100's: 99.9.
        let got = [
            q[&Quantity::DistanceP10],
            q[&Quantity::DistanceMedian],
            q[&Quantity::DistanceP90],
            q[&Quantity::DistanceMin],
        ];
        for (g, w) in got.iter().zip([60.1, 70.5, 99.9, 60.0]) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(q[&Quantity::DistanceLe70], 0.5);
        // Robot 0 heard 4 messages of 1 and 2 of 2 in 61 ticks.
        assert!((q[&Quantity::RateMean] - 3.0 / (61.0 / TICKS_PER_SECOND)).abs() < 1e-12);
        // Per loop, a held estimate counts once; 200 is "none".
        let f = LogFormat::from_toml(
            "name = \"b\"\nlayout = \"records\"\nper = \"loop\"\nstart = \"ID\"\nno_distance = 200\n[fields]\nreceiver = \"ID\"\nsender = \"bot_id\"\ndistance = \"BotDistance\"\n",
            "b",
        )
        .unwrap();
        let rec = |s: i64, d: i64| format!("ID: 0\nbot_id:{s}\nBotDistance: {d}\n");
        let text = [rec(0, 200), rec(4, 80), rec(4, 80), rec(5, 80), rec(5, 90), rec(5, 90), rec(4, 80)].concat();
        let log = parse_text("b.log", &text, &f, 0).unwrap();
        let obs = Observed::from_logs(&[log], &f, &[vec![]], 0.0);
        let got: Vec<(i64, Vec<i64>)> = obs.pairs.iter().map(|p| (p.sender, p.samples.clone())).collect();
        assert_eq!(got, [(4, vec![80, 80]), (5, vec![80, 90])]);
        assert!(!obs.has_rates);
    }
}
