//! `kilobee calibrate` end to end: a round trip (logs the emulator wrote
//! under the robot model with known parameters, not the defaults, fitted
//! back within tolerances derived from the logs' own standard errors), the
//! files it writes, and bad input refused with one line and nothing written.

#[allow(dead_code)]
mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{fresh, kilobee, s, scratch, stderr};
use kilobee_calibrate::bootstrap::standard_errors;
use kilobee_calibrate::format::LogFormat;
use kilobee_calibrate::logs::read_log;
use kilobee_calibrate::optimiser::Transform;
use kilobee_calibrate::quantities::{Observed, Quantity};
use kilobee_calibrate::simulate::Setup;
use kilobee_random::stream;

fn robots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

/// Five still robots running robots/messages.c (the 5-robot cluster of
/// scenarios/calibration-messages-5.toml), 8 replicates of 58 s, at the
/// robot model's defaults but for `ir.reach` = 8 cm: with the fitted 24.25 cm
/// every pair of the cluster receives on the plateau, where the receivers'
/// sensitivities hardly matter, and `ir.rx_spread` could not be told from
/// its rates.
fn setup(dir: &Path) -> PathBuf {
    let text = format!(
        r#"level = "kilobots"
seed = 1
replicates = 8
[time]
steps = 7
transient = 0
[arena]
radius = 20.0
[ir]
model = "robot"
reach = 8.0
[[group]]
name = "messages"
controller = "c"
program = "{}"
loop_s = 0.0003
positions = [[0.0, 0.0], [-1.7, -2.944], [1.7, -2.944], [1.7, 2.944], [-1.7, 2.944]]
"#,
        robots().join("messages.c").display()
    );
    let path = dir.join("setup.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The true parameters of the round trip: none at its default (the fit starts
/// from the defaults).
const TRUTH: [(&str, f64); 3] = [("ir.peak", 0.6), ("ir.rx_spread", 0.8), ("robot.serial_baud", 28800.0)];

/// One log file per replicate of a run of `setup` with the true parameters
/// (seed 11): each robot's serial lines, robot after robot, as a serial
/// capture of receivers in turn.
fn logs(setup: &Path, dir: &Path) -> Vec<PathBuf> {
    let run = dir.join("truth");
    let mut args: Vec<String> =
        vec!["run".into(), s(setup).into(), "--out".into(), s(&run).into(), "--seed".into(), "11".into(), "-q".into()];
    for (k, v) in TRUTH {
        args.push("--set".into());
        args.push(format!("{k}={v}"));
    }
    let o = kilobee(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    let serial = std::fs::read_to_string(run.join("serial.csv")).unwrap();
    let mut by: BTreeMap<(u64, u32), String> = BTreeMap::new();
    for line in serial.lines().skip(1) {
        let f: Vec<&str> = line.splitn(4, ',').collect();
        let text = by.entry((f[0].parse().unwrap(), f[2].parse().unwrap())).or_default();
        text.push_str(f[3]);
        text.push('\n');
    }
    let mut files: BTreeMap<u64, String> = BTreeMap::new();
    for ((r, _), text) in by {
        files.entry(r).or_default().push_str(&text);
    }
    files
        .into_iter()
        .map(|(r, text)| {
            let p = dir.join(format!("replicate-{r}.log"));
            std::fs::write(&p, text).unwrap();
            p
        })
        .collect()
}

/// The fitted values in fitted.toml at `keys`.
fn fitted(dir: &Path) -> Vec<f64> {
    let t: toml::Table = toml::from_str(&std::fs::read_to_string(dir.join("fitted.toml")).unwrap()).unwrap();
    TRUTH
        .iter()
        .map(|(k, _)| {
            let (table, key) = k.split_once('.').unwrap();
            t[table][key].as_float().unwrap()
        })
        .collect()
}

#[test]
fn logs_of_known_parameters_are_fitted_back_within_their_standard_errors() {
    let dir = scratch("round-trip");
    let setup = setup(&dir);
    let logs = logs(&setup, &dir);
    assert_eq!(logs.len(), 8);
    let out = dir.join("fit");
    let keys: Vec<&str> = TRUTH.iter().map(|t| t.0).collect();
    let keys = keys.join(",");
    let mut args = vec!["calibrate"];
    args.extend(logs.iter().map(|p| s(p)));
    args.extend(["--setup", s(&setup), "--out", s(&out), "--fit", &keys, "--seed", "1", "--evaluations", "70", "-q"]);
    let o = kilobee(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = fitted(&out);

    // The tolerance of each parameter, from the logs' own standard errors:
    // the fit is a weighted least-squares match of the quantities q (rate
    // mean and spread, the receivers' CV, the loop duration) with weights
    // 1 / SE_q^2 (the bootstrap SEs calibrate uses), so near the truth the
    // fitted coordinates u (log or logit of each parameter) have covariance
    // (J^T W J)^-1, J = dq/du. The simulation the fit compares against has
    // the same size as the logs (8 replicates of 5 robots), so its own noise
    // doubles that: C = 2 (J^T W J)^-1. J by central differences of the
    // simulation (the fit's seed, so the same robots) at the truth, +- 0.1
    // in each coordinate. Each fitted coordinate must be within 4 sqrt(C_kk)
    // of the truth's (4 sigma: a seeded test that fails by chance about once
    // in 10^4 runs).
    let format = LogFormat::built_in("messages").unwrap();
    let logged: Vec<_> = logs.iter().map(|p| read_log(p, &format).unwrap()).collect();
    let measured = Observed::from_logs(&logged, &format, &vec![vec![]; logged.len()], 5.0);
    let q = measured.quantities();
    let se = standard_errors(&measured, 200, &mut stream::rng(1, 0, stream::CALIBRATE));
    let fitted_q = [Quantity::RateMean, Quantity::RateSd, Quantity::ReceiverCv, Quantity::LoopMs];
    let mut programs = kilobee_run::program::Programs::new();
    let s_up = Setup::load(&setup, &mut programs, &[]).unwrap();
    // The start: the set-up's values, the defaults.
    let p = s_up.scenario.kilobots();
    let start = [p.ir.peak, p.ir.rx_spread, p.robot.serial_baud];
    for (k, (key, truth)) in TRUTH.iter().enumerate() {
        assert!((start[k] / truth - 1.0).abs() > 0.05, "{key}: the truth {truth} is the default");
    }
    let seconds = measured.receivers.iter().map(|r| r.seconds).fold(0.0, f64::max);
    let bytes = q.get(&Quantity::BytesPerLoop).copied();
    let transforms: Vec<Transform> = TRUTH.iter().map(|t| Transform::of_key(t.0)).collect();
    let u_true: Vec<f64> = TRUTH.iter().zip(&transforms).map(|(t, tr)| tr.to_coordinate(t.1)).collect();
    let sim_at = |u: &[f64]| {
        let edits: Vec<(String, toml::Value)> = TRUTH
            .iter()
            .zip(transforms.iter().zip(u))
            .map(|(t, (tr, &x))| (t.0.to_string(), toml::Value::Float(tr.value(x))))
            .collect();
        s_up.simulate(&edits, seconds, 1, 5.0).unwrap().quantities(bytes)
    };
    let h = 0.1;
    let mut jac = vec![vec![0.0; 3]; fitted_q.len()];
    for k in 0..3 {
        let (mut up, mut down) = (u_true.clone(), u_true.clone());
        up[k] += h;
        down[k] -= h;
        let (a, b) = (sim_at(&up), sim_at(&down));
        for (i, qq) in fitted_q.iter().enumerate() {
            jac[i][k] = (a[qq] - b[qq]) / (2.0 * h);
        }
    }
    let mut jtwj = [[0.0; 3]; 3];
    for (i, qq) in fitted_q.iter().enumerate() {
        let w = 1.0 / se.get(qq).copied().unwrap_or(0.0).max(qq.se_floor()).powi(2);
        for a in 0..3 {
            for b in 0..3 {
                jtwj[a][b] += jac[i][a] * w * jac[i][b];
            }
        }
    }
    let cov = inverse3(jtwj);
    for k in 0..3 {
        let tol = 4.0 * (2.0 * cov[k][k]).sqrt();
        eprintln!("{}: fitted {}, true {}, tolerance {tol} in its coordinate", TRUTH[k].0, got[k], TRUTH[k].1);
        let u_got = transforms[k].to_coordinate(got[k]);
        let u_start = transforms[k].to_coordinate(start[k]);
        assert!(
            (u_got - u_true[k]).abs() <= tol,
            "{}: fitted {} against the true {}: {} in its coordinate, allowed {tol}",
            TRUTH[k].0,
            got[k],
            TRUTH[k].1,
            u_got - u_true[k]
        );
        // And the fit did move: it is nearer the truth than the start was.
        assert!(
            (u_got - u_true[k]).abs() < (u_start - u_true[k]).abs(),
            "{}: {} from {}",
            TRUTH[k].0,
            got[k],
            TRUTH[k].1
        );
    }
    // Every fitted quantity agrees with the logs: |z| < 4 in report.csv.
    let report = std::fs::read_to_string(out.join("report.csv")).unwrap();
    let head: Vec<&str> = report.lines().next().unwrap().split(',').collect();
    let zcol = head.iter().position(|c| *c == "z_fitted").unwrap();
    let lcol = head.iter().position(|c| *c == "in_loss").unwrap();
    let mut fitted_rows = 0;
    for row in report.lines().skip(1) {
        let f = cells(row);
        if f[lcol] == "true" {
            let z: f64 = f[zcol].parse().unwrap();
            assert!(z.abs() < 4.0, "{row}");
            fitted_rows += 1;
        }
    }
    assert_eq!(fitted_rows, 4, "{report}");
    for name in ["fitted.toml", "report.csv", "report.md", "rates.svg", "rates.png", "loop.svg", "loop.png"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&format!("| `ir.peak` | {:.4} |", start[0])), "{md}");
}

/// The cells of a CSV row (text cells quoted when they hold a comma).
fn cells(row: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in row.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

fn inverse3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let c = |a: usize, b: usize, c: usize, d: usize| m[a][b] * m[c][d] - m[a][d] * m[c][b];
    let adj = [
        [c(1, 1, 2, 2), -c(0, 1, 2, 2), c(0, 1, 1, 2)],
        [-c(1, 0, 2, 2), c(0, 0, 2, 2), -c(0, 0, 1, 2)],
        [c(1, 0, 2, 1), -c(0, 0, 2, 1), c(0, 0, 1, 1)],
    ];
    adj.map(|row| row.map(|x| x / det))
}

#[test]
fn the_files_are_the_same_bytes_with_one_thread_or_two() {
    let dir = scratch("threads");
    let setup = setup(&dir);
    let text = std::fs::read_to_string(&setup)
        .unwrap()
        .replace("replicates = 8", "replicates = 2")
        .replace("steps = 7", "steps = 2");
    std::fs::write(&setup, text).unwrap();
    let log = dir.join("a.log");
    // One receiver hearing robot 2 every 20th loop, 1999 loops of 0.6 ticks.
    let rec = |lp: u32| {
        format!("robot: 1\nlast sender: 2\nloop: {lp}\nkilo_ticks: {}\nloops with rx: {}\n", lp * 3 / 5, lp / 20)
    };
    std::fs::write(&log, (1..2000).map(rec).collect::<String>()).unwrap();
    let files = |threads: &str| {
        let out = dir.join(format!("out-{threads}"));
        let o = kilobee(&[
            "calibrate",
            s(&log),
            "--setup",
            s(&setup),
            "--out",
            s(&out),
            "--fit",
            "ir.peak,ir.rx_spread",
            "--evaluations",
            "6",
            "--threads",
            threads,
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let mut names: Vec<String> =
            std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
        names.sort();
        names.into_iter().map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap())).collect::<Vec<_>>()
    };
    let (one, two) = (files("1"), files("2"));
    let names: Vec<&str> = one.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["fitted.toml", "loop.png", "loop.svg", "rates.png", "rates.svg", "report.csv", "report.md"]);
    for ((n, a), (_, b)) in one.iter().zip(&two) {
        assert!(a == b, "{n} differs between 1 and 2 threads");
    }
}

/// Runs `kilobee calibrate` with `args` into a fresh directory: exit code 2,
/// one line on stderr containing `want`, and nothing written.
fn refused(args: &[&str], want: &str) {
    let out = fresh("out");
    let mut all = vec!["calibrate"];
    all.extend_from_slice(args);
    all.extend(["--out", s(&out), "-q"]);
    let o = kilobee(&all);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: ") && err.contains(want), "{args:?}: {err}");
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn bad_input_is_one_line_exit_2_and_nothing_written() {
    let dir = scratch("bad");
    let setup = setup(&dir);
    let log = dir.join("a.log");
    std::fs::write(&log, "robot: 1\nlast sender: 2\nloop: 1\nkilo_ticks: 0\nloops with rx: 0\n").unwrap();
    let other = dir.join("other.log");
    std::fs::write(&other, "window 3 heard 27 robots 118 messages\n").unwrap();
    let bad_format = dir.join("bad.toml");
    std::fs::write(
        &bad_format,
        "name = \"x\"\nlayout = \"records\"\nper = \"loop\"\nstart = \"X\"\n[fields]\nloop = \"L\"\nticks = \"T\"\n",
    )
    .unwrap();
    let (l, st) = (s(&log), s(&setup));
    refused(
        &[s(&other), "--setup", st],
        &format!("{}:1: `window 3 heard 27 robots 118 messages` is not a record of format \"messages\"", s(&other)),
    );
    refused(&[l, l, l, "--setup", st, "--setup", st], "--setup given 2 times for 3 logs");
    refused(
        &[l, "--setup", st, "--format", s(&bad_format)],
        "bad.toml: start = \"X\": allowed one of the keys in [fields] (L, T)",
    );
    refused(&[l, "--setup", st, "--format", "nosuch"], "--format nosuch: no such file");
    refused(&[l, "--setup", st, "--evaluations", "0"], "--evaluations = 0");
    refused(
        &[l, "--setup", st, "--leave-out", "9@nosuch.csv"],
        "--leave-out 9@nosuch.csv: nosuch.csv is none of the LOG files",
    );
    // A log of one loop: no counted time, nothing to fit.
    refused(&[l, "--setup", st], "no rate, loop duration or distance estimate to fit");
    // A set-up without a calibration program.
    let plain = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/calibration.toml");
    refused(
        &[l, "--setup", s(&plain)],
        "0 of kilobee's calibration programs run in it: allowed one of robots/messages.c",
    );
    // A key the set-up does not have, and a value out of range at the start.
    let good = dir.join("good.log");
    let rec = |lp: u32| {
        format!("robot: 1\nlast sender: 2\nloop: {lp}\nkilo_ticks: {}\nloops with rx: {}\n", lp * 3 / 5, lp / 20)
    };
    std::fs::write(&good, (1..400).map(rec).collect::<String>()).unwrap();
    refused(&[s(&good), "--setup", st, "--fit", "ir.peek"], "--fit ir.peek: not a number in set-up");
    refused(&[s(&good), "--setup", st, "--fit", "model"], "--fit model: not a number in set-up");
}
