//! Analysis of a time series file: kilobee's own `timeseries.csv`, or the
//! counts of real robots filmed per window, so experiments and simulations go
//! through the same statistics.
//!
//! Accepted headers:
//! - `replicate,step,f_0,..,f_k` (kilobee's output);
//! - `window,f_0,..,f_k` (fractions per window, one experiment);
//! - `window,red,green,blue` (LED counts per window: uncommitted, site 1,
//!   site 2), divided by N (`n`, or the row's total when N is not given);
//! - `window,frame,red,green,blue,white,total,accepted` (`kilobee count`'s
//!   counts.csv): the same, leaving out frames with `accepted = false`.

use std::collections::BTreeMap;

use kilobee_analysis::{Histogram, jensen_shannon};
use kilobee_model::Outcome;
use kilobee_model::ParamError;
use kilobee_model::stats::StationaryStats;
use serde::Serialize;
use thiserror::Error;

/// Why a series could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalyseError {
    #[error("{file}: {message}")]
    /// The file as a whole: its columns, or no usable rows.
    Format {
        /// The file, as named by the caller.
        file: String,
        /// What is wrong, in words.
        message: String,
    },
    #[error("{file}:{line}: {message}")]
    /// One row (1-based line of the file).
    Row {
        /// The file, as named by the caller.
        file: String,
        /// The row's line, from 1 (the header is line 1).
        line: usize,
        /// What is wrong with it.
        message: String,
    },
}

/// Replicates of fractions per time point: `series[replicate][t] = [f_0..f_k]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// `replicates[r][t][j]`: the fraction in state j (0 = uncommitted) at time point t.
    pub replicates: Vec<Vec<Vec<f64>>>,
    /// Agents per replicate when known (counts, or `n` given).
    pub n: Option<u64>,
    /// Rows left out: frames `kilobee count` rejected.
    pub left_out: usize,
}

/// Reads a series; `n` is the number of robots (needed only to divide counts
/// when rows do not add up to it, and for exact histogram bins).
///
/// # Errors
///
/// An unknown header, a row with the wrong number of fields or a non-number.
pub fn read_series(text: &str, file: &str, n: Option<u64>) -> Result<Series, AnalyseError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or(AnalyseError::Format { file: file.into(), message: "empty file".into() })?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    enum Kind {
        Kilobee,
        Fractions,
        Leds,
        Counts,
    }
    let kind = if cols.len() >= 3 && cols[0] == "replicate" && cols[1] == "step" && cols[2] == "f_0" {
        Kind::Kilobee
    } else if cols.len() >= 2 && cols[0] == "window" && cols[1] == "f_0" {
        Kind::Fractions
    } else if cols == ["window", "red", "green", "blue"] {
        Kind::Leds
    } else if cols == COUNTS_COLUMNS || cols == COUNTS_COLUMNS[..8] {
        Kind::Counts
    } else {
        return Err(AnalyseError::Format {
            file: file.into(),
            message: format!(
                "header `{header}`: allowed replicate,step,f_0,.. or window,f_0,.. or window,red,green,blue or {}",
                COUNTS_COLUMNS.join(",")
            ),
        });
    };
    let states = match kind {
        Kind::Kilobee => cols.len() - 2,
        Kind::Fractions => cols.len() - 1,
        Kind::Leds | Kind::Counts => 3,
    };
    if let Kind::Counts = kind {
        return read_counts(text, file, n);
    }
    if states < 2 {
        return Err(AnalyseError::Format {
            file: file.into(),
            message: format!("header `{header}`: allowed f_0 and at least one site column (f_1, ..)"),
        });
    }
    let mut by_rep: BTreeMap<u64, Vec<Vec<f64>>> = BTreeMap::new();
    for (i, line) in lines {
        let row = |message: String| AnalyseError::Row { file: file.into(), line: i + 1, message };
        let fields: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>().map_err(|_| row(format!("`{x}` is not a number"))))
            .collect::<Result<_, _>>()?;
        if fields.len() != cols.len() {
            return Err(row(format!("{} fields: allowed {} as in the header", fields.len(), cols.len())));
        }
        let whole = |x: f64, what: &str| {
            if x >= 0.0 && x.fract() == 0.0 && x < 2f64.powi(53) {
                Ok(x)
            } else {
                Err(row(format!("{what} {x}: allowed a whole number >= 0")))
            }
        };
        let (rep, f) = match kind {
            Kind::Kilobee | Kind::Counts => {
                whole(fields[1], "step")?;
                (whole(fields[0], "replicate")? as u64, fields[2..].to_vec())
            }
            Kind::Fractions => (0, fields[1..].to_vec()),
            Kind::Leds => {
                let counts = [whole(fields[1], "red")?, whole(fields[2], "green")?, whole(fields[3], "blue")?];
                let sum: f64 = counts.iter().sum();
                if let Some(n) = n
                    && sum > n as f64
                {
                    return Err(row(format!("counts {counts:?} sum to {sum}: allowed at most N = {n} robots")));
                }
                let total = n.map_or(sum, |n| n as f64);
                if total <= 0.0 {
                    return Err(row("no robots counted and no N given".into()));
                }
                (0, counts.iter().map(|c| c / total).collect())
            }
        };
        if f.iter().any(|x| !(0.0..=1.0 + 1e-9).contains(x)) {
            return Err(row(format!("fractions {f:?}: allowed values in [0, 1]")));
        }
        let sum: f64 = f.iter().sum();
        if !matches!(kind, Kind::Leds) && (sum - 1.0).abs() > FRACTION_SUM_TOLERANCE {
            return Err(row(format!(
                "fractions sum to {sum}: allowed 1 (within {FRACTION_SUM_TOLERANCE}, for rounding)"
            )));
        }
        by_rep.entry(rep).or_default().push(f);
    }
    if by_rep.is_empty() {
        return Err(AnalyseError::Format { file: file.into(), message: "no data rows".into() });
    }
    Ok(Series { replicates: by_rep.into_values().collect(), n, left_out: 0 })
}

/// How far a row's fractions may sum from 1: files written with three
/// decimals round each of a few fractions by up to 0.0005.
const FRACTION_SUM_TOLERANCE: f64 = 0.01;

/// The columns of `kilobee count`'s counts.csv.
pub use kilobee_format::columns::COUNTS_COLUMNS;

/// counts.csv: red, green and blue per accepted frame, divided by N (or
/// their sum); the frame name may be quoted.
fn read_counts(text: &str, file: &str, n: Option<u64>) -> Result<Series, AnalyseError> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_reader(text.as_bytes());
    let (mut rows, mut left_out) = (Vec::new(), 0usize);
    // Files written before the reason column have 8 fields.
    let want = reader.headers().map_or(COUNTS_COLUMNS.len(), |h| h.len());
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let row = |message: String| AnalyseError::Row { file: file.into(), line, message };
        let r = record.map_err(|e| row(e.to_string()))?;
        if r.len() != want {
            return Err(row(format!("{} fields: allowed {want} as in the header", r.len())));
        }
        let count = |k: usize| {
            r[k].trim()
                .parse::<u64>()
                .map_err(|_| row(format!("{} `{}` is not a whole number", COUNTS_COLUMNS[k], &r[k])))
        };
        match r[7].trim() {
            "true" => {}
            "false" => {
                left_out += 1;
                continue;
            }
            other => return Err(row(format!("accepted `{other}`: allowed true or false"))),
        }
        let c = [count(2)?, count(3)?, count(4)?];
        let (white, listed) = (count(5)?, count(6)?);
        let counted = c.iter().sum::<u64>() + white;
        if listed != counted {
            return Err(row(format!("total {listed}: allowed {counted}, the sum of red, green, blue and white")));
        }
        if let Some(n) = n
            && counted > n
        {
            return Err(row(format!("{counted} robots counted: allowed at most N = {n}")));
        }
        let total = n.unwrap_or(c.iter().sum());
        if total == 0 {
            return Err(row("no robots counted and no N given".into()));
        }
        let f: Vec<f64> = c.iter().map(|&x| x as f64 / total as f64).collect();
        if f.iter().any(|x| *x > 1.0) {
            return Err(row(format!("counts {c:?}: allowed at most N = {total} robots")));
        }
        rows.push(f);
    }
    if rows.is_empty() {
        let why =
            if left_out > 0 { format!("no accepted frames ({left_out} rejected)") } else { "no data rows".into() };
        return Err(AnalyseError::Format { file: file.into(), message: why });
    }
    Ok(Series { replicates: vec![rows], n, left_out })
}

/// The analysis of a series.
#[derive(Debug, Clone, Serialize)]
pub struct Analysis {
    /// Replicates in the series.
    pub replicates: usize,
    /// Time points analysed (from the transient on, over all replicates).
    pub samples: u64,
    /// Time points left out at the start of each replicate.
    pub transient: usize,
    /// Frames left out because `kilobee count` rejected them.
    pub left_out: usize,
    /// Stationary f_0..f_k: mean, standard deviation and standard error.
    pub stationary: crate::run::Spread<Vec<f64>>,
    /// Stationary consensus Q = f_b - 2 max_{j != b} f_j.
    pub consensus: crate::run::Spread<f64>,
    /// How often each outcome (strong_j, simple_j, draw) occurs, by name.
    pub outcomes: BTreeMap<String, f64>,
    /// Jensen–Shannon divergence between P(f_1) and P(f_2) (two sites), nats.
    pub jsd_f1_f2: Option<f64>,
    /// Histogram bin centres and `P(f_j)` per state, from the transient on.
    #[serde(skip)]
    pub histograms: (Vec<f64>, Vec<Vec<f64>>),
}

/// What an analysis takes besides the series, checked: what `kilobee
/// analyse` and the Python package take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Time points left out at the start of each replicate.
    pub transient: usize,
    /// The best site (1-based) for the consensus Q.
    pub best: usize,
    /// Equal histogram bins on [0, 1] when N is unknown.
    pub bins: usize,
}

impl Options {
    /// # Errors
    ///
    /// A [`ParamError`] on `bins` when it is 0.
    pub fn new(transient: usize, best: usize, bins: usize) -> Result<Self, ParamError> {
        if bins == 0 {
            return Err(ParamError::new("bins", 0, "an integer >= 1"));
        }
        Ok(Options { transient, best, bins })
    }
}

/// The robots per experiment given for a series, checked.
///
/// # Errors
///
/// A [`ParamError`] on `n` when it is 0.
pub fn check_n(n: Option<u64>) -> Result<Option<u64>, ParamError> {
    if n == Some(0) { Err(ParamError::new("n", 0, "an integer >= 1")) } else { Ok(n) }
}

/// [`analyse`] with its options checked against the series.
///
/// # Errors
///
/// A [`ParamError`] on `best` when it is no site of the series, or on
/// `transient` when it leaves no time point.
pub fn analyse_checked(series: &Series, o: &Options) -> Result<Analysis, ParamError> {
    let k = series.replicates[0][0].len() - 1;
    if !(1..=k.max(1)).contains(&o.best) {
        return Err(ParamError::new("best", o.best, format!("a site in [1, {k}]")));
    }
    let a = analyse(series, o.transient, o.best, o.bins);
    if a.samples == 0 {
        return Err(ParamError::new("transient", o.transient, "fewer than the time points of the series"));
    }
    Ok(a)
}

/// Stationary statistics from time point `transient` on, with `best` the best
/// site (1-based) and histograms on `N + 1` exact bins when N is known, else
/// `bins` equal bins.
pub fn analyse(series: &Series, transient: usize, best: usize, bins: usize) -> Analysis {
    let k = series.replicates[0][0].len() - 1;
    let mut stats = StationaryStats::new(k, best.clamp(1, k.max(1)));
    let new_hist = || match series.n {
        Some(n) if n > 0 => Histogram::swarm(n),
        _ => Histogram::uniform(bins.max(1)),
    };
    let mut hists: Vec<Histogram> = (0..=k).map(|_| new_hist()).collect();
    for rep in &series.replicates {
        let mut one = StationaryStats::new(k, best.clamp(1, k.max(1)));
        for f in rep.iter().skip(transient) {
            one.push(f, Outcome::classify(&f[1..]));
            for (h, &x) in hists.iter_mut().zip(f) {
                h.add(x);
            }
        }
        if one.samples() > 0 {
            one.end_replicate();
            stats.merge(&one);
        }
    }
    let jsd = (k == 2).then(|| jensen_shannon(&hists[1], &hists[2]));
    Analysis {
        replicates: series.replicates.len(),
        samples: stats.samples(),
        transient,
        left_out: series.left_out,
        stationary: crate::run::Spread { mean: stats.mean(), std: stats.std(), sem: stats.sem() },
        consensus: crate::run::Spread {
            mean: stats.consensus.mean,
            std: stats.consensus.std(),
            sem: stats.consensus_sem(),
        },
        outcomes: stats.outcome_frequencies().into_iter().map(|(o, f)| (o.to_string(), f)).collect(),
        jsd_f1_f2: jsd,
        histograms: (hists[0].centres(), hists.iter().map(Histogram::probabilities).collect()),
    }
}

/// `histograms.csv`: `f,p_0,..,p_k`.
pub fn histograms_csv(a: &Analysis) -> String {
    let (centres, p) = &a.histograms;
    let mut s = String::from("f");
    for j in 0..p.len() {
        s.push_str(&format!(",p_{j}"));
    }
    s.push('\n');
    let mut row = crate::output::Row::new();
    for (b, c) in centres.iter().enumerate() {
        row.float(*c);
        for pj in p {
            row.float(pj[b]);
        }
        row.append_to(&mut s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn led_counts_become_fractions() {
        let s = read_series("window,red,green,blue\n0,5,15,15\n1,7,10,18\n", "robots.csv", Some(35)).unwrap();
        assert_eq!(s.replicates[0][1], vec![0.2, 10.0 / 35.0, 18.0 / 35.0]);
        let a = analyse(&s, 0, 2, 20);
        assert_eq!(a.samples, 2);
        assert!(a.jsd_f1_f2.unwrap() > 0.0);
        // Without N the row total is used.
        let s = read_series("window,red,green,blue\n0,5,15,10\n", "r.csv", None).unwrap();
        assert_eq!(s.replicates[0][0][0], 5.0 / 30.0);
    }

    #[test]
    fn rows_that_cannot_be_a_swarm_are_refused_naming_the_line_and_the_rule() {
        let err = |text: &str, n: Option<u64>| read_series(text, "s.csv", n).unwrap_err().to_string();
        let e = err("window,f_0,f_1,f_2\n0,0.2,0.4,0.4\n1,0.9,0.9,0.9\n", None);
        assert_eq!(e, "s.csv:3: fractions sum to 2.7: allowed 1 (within 0.01, for rounding)");
        // Three decimals' rounding passes.
        read_series("window,f_0,f_1,f_2\n0,0.333,0.333,0.333\n", "s.csv", None).unwrap();
        let e = err("window,red,green,blue\n0,10,15,15\n", Some(35));
        assert_eq!(e, "s.csv:2: counts [10.0, 15.0, 15.0] sum to 40: allowed at most N = 35 robots");
        assert!(err("window,red,green,blue\n0,5.5,15,14\n", Some(35)).contains("red 5.5: allowed a whole number"));
        assert!(err("replicate,step,f_0,f_1\n0.5,0,0.5,0.5\n", None).contains("replicate 0.5: allowed a whole"));
        let counts = "window,frame,red,green,blue,white,total,accepted\n0,a.jpg,5,15,15,0,36,true\n";
        assert_eq!(err(counts, Some(35)), "s.csv:2: total 36: allowed 35, the sum of red, green, blue and white");
        let counts = "window,frame,red,green,blue,white,total,accepted\n0,a.jpg,5,15,15,5,40,true\n";
        assert_eq!(err(counts, Some(35)), "s.csv:2: 40 robots counted: allowed at most N = 35");
    }

    #[test]
    fn counted_frames_leave_out_the_rejected() {
        let text = "window,frame,red,green,blue,white,total,accepted\n0,a.jpg,5,15,15,0,35,true\n1,\"b,1.jpg\",5,15,14,0,34,false\n2,c.jpg,7,10,18,0,35,true\n";
        let s = read_series(text, "counts.csv", Some(35)).unwrap();
        assert_eq!(
            s.replicates,
            vec![vec![vec![5.0 / 35.0, 15.0 / 35.0, 15.0 / 35.0], vec![0.2, 10.0 / 35.0, 18.0 / 35.0]]]
        );
        assert_eq!(s.left_out, 1);
        assert_eq!(analyse(&s, 0, 2, 10).left_out, 1);
        // counts.csv with its reason column reads the same.
        let with_reason = "window,frame,red,green,blue,white,total,accepted,reason\n0,a.jpg,5,15,15,0,35,true,\n1,\"b,1.jpg\",5,15,14,0,34,false,too_few\n2,c.jpg,7,10,18,0,35,true,\n";
        assert_eq!(read_series(with_reason, "counts.csv", Some(35)).unwrap(), s);
        let none = "window,frame,red,green,blue,white,total,accepted\n0,a.jpg,5,15,14,0,34,false\n";
        assert_eq!(
            read_series(none, "c.csv", Some(35)).unwrap_err().to_string(),
            "c.csv: no accepted frames (1 rejected)"
        );
        let bad = "window,frame,red,green,blue,white,total,accepted\n0,a.jpg,5,15,15,0,35,yes\n";
        assert_eq!(
            read_series(bad, "c.csv", Some(35)).unwrap_err().to_string(),
            "c.csv:2: accepted `yes`: allowed true or false"
        );
    }

    #[test]
    fn kilobee_time_series_and_errors() {
        let s = read_series(
            "replicate,step,f_0,f_1,f_2\n0,0,1,0,0\n0,1,0.5,0.25,0.25\n1,0,1,0,0\n1,1,0.5,0,0.5\n",
            "t.csv",
            None,
        )
        .unwrap();
        assert_eq!(s.replicates.len(), 2);
        let a = analyse(&s, 1, 2, 10);
        assert_eq!(a.samples, 2);
        assert!((a.stationary.mean[2] - 0.375).abs() < 1e-15);
        let e = read_series("time,a\n1,2\n", "x.csv", None).unwrap_err();
        assert!(e.to_string().contains("allowed replicate,step"), "{e}");
        let e = read_series("window,f_0,f_1\n0,0.5,x\n", "x.csv", None).unwrap_err();
        assert_eq!(e.to_string(), "x.csv:2: `x` is not a number");
        // No site column: an error, not an index panic.
        for text in ["window,f_0\n0,1\n", "replicate,step,f_0\n0,0,1\n"] {
            let e = read_series(text, "x.csv", None).unwrap_err();
            assert!(e.to_string().contains("at least one site column"), "{e}");
        }
    }
}
