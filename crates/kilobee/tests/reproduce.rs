//! `kilobee reproduce --quick`: every analysis of docs/study.md writes its
//! data and figures, the index lists them all, and the data do not depend on
//! the thread count.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::Command;

use kilobee_meanfield::stationary;
use kilobee_model::stats::Moments;
use kilobee_model::{Dance, Model, Site};

// Each test binary uses a part of the shared helpers.
#[allow(dead_code)]
mod common;
use common::fresh as scratch;

fn reproduce(dir: &Path, threads: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_kilobee"))
        .args(["reproduce", "--quick", "--quiet", "--threads", threads, "--out"])
        .arg(dir)
        .output()
        .expect("kilobee runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Every `href="..."` and `src="..."` of the index.
fn linked(index: &str) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["href=\"", "src=\""] {
        let mut rest = index;
        while let Some(i) = rest.find(key) {
            rest = &rest[i + key.len()..];
            let end = rest.find('"').expect("closed attribute");
            out.push(rest[..end].to_string());
            rest = &rest[end..];
        }
    }
    out
}

/// The data files (CSV) of a directory, by name.
fn data(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv") && !p.ends_with("timings.csv"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), fs::read(&p).unwrap()))
        .collect()
}

#[test]
fn quick_reproduction_writes_every_listed_file_for_every_section() {
    let one = scratch("one");
    reproduce(&one, "1");
    let index = fs::read_to_string(one.join("index.html")).unwrap();
    let files = linked(&index);
    // Every linked file exists and is not empty; no temporary file is left.
    for f in &files {
        let len = fs::metadata(one.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 0, "{f} is listed but missing or empty");
    }
    for e in fs::read_dir(&one).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp") && !name.starts_with('.'), "left behind: {name}");
        if name != "index.html" && name != "timings.csv" {
            assert!(files.contains(&name), "{name} is written but not in the index");
        }
    }
    // Each analysis has at least one figure (SVG + PNG) and one CSV.
    for section in 1..=11 {
        let prefix = format!("{section}_");
        let of = |ext: &str| files.iter().filter(|f| f.starts_with(&prefix) && f.ends_with(ext)).count();
        assert!(of(".csv") >= 1 && of(".png") >= 1 && of(".svg") == of(".png"), "section {section}: {files:?}");
        assert!(index.contains(&format!("<h2>{section}. ")), "section {section} heading");
    }
    // The figures named in docs/study.md are there.
    for name in [
        "1_timeseries_asymmetric_lambda0.9.png",
        "1_distribution_symmetric.png",
        "2_well_mixed_vs_ode_symmetric.png",
        "2_phase_q_asymmetric.png",
        "2_crossover_curves.png",
        "3_q_vs_lambda_asymmetric.png",
        "4_mean_size_n492.png",
        "4_cluster_sizes_n35.png",
        "5_f2_vs_lambda.png",
        "6_q_vs_eta.png",
        "7_detected_fraction_vs_n.png",
        "8_scaling.png",
        "8_degrees.png",
        "8_jsd_vs_lambda_symmetric.png",
        "8_outcomes_vs_lambda_symmetric.png",
        "8_initial_conditions.png",
        "11_channel.png",
        "11_heard_mean_size.png",
        "11_heard_largest.png",
    ] {
        assert!(files.iter().any(|f| f == name), "{name} missing from the index");
    }
    // Tables are rectangular, with a header.
    let tables = data(&one);
    assert!(tables.len() >= 20, "{} tables", tables.len());
    for (name, bytes) in &tables {
        let text = String::from_utf8(bytes.clone()).unwrap();
        let mut lines = text.lines();
        let width = lines.next().unwrap().split(',').count();
        let mut rows = 0;
        for l in lines {
            // Text fields hold no commas.
            assert_eq!(l.split(',').count(), width, "{name}: {l}");
            rows += 1;
        }
        assert!(rows > 0, "{name} has no rows");
    }
    numbers_agree_with_the_mean_field(&tables);
    let timings = fs::read_to_string(one.join("timings.csv")).unwrap();
    assert_eq!(timings.lines().count(), 12, "{timings}");
    // Section 9: every rendered frame counted exactly (frames,accepted,exact,...).
    let counting = fs::read_to_string(one.join("9_counting_error.csv")).unwrap();
    let row: Vec<&str> = counting.lines().nth(1).unwrap().split(',').collect();
    assert!(row[0] == row[1] && row[1] == row[2], "{counting}");
    // Same data with two threads.
    let two = scratch("two");
    reproduce(&two, "2");
    assert_eq!(tables, data(&two), "data differ between 1 and 2 threads");
    fs::remove_dir_all(&one).unwrap();
    fs::remove_dir_all(&two).unwrap();
}

/// Rows of a CSV table as maps from column name to text.
fn rows(tables: &BTreeMap<String, Vec<u8>>, name: &str) -> Vec<BTreeMap<String, String>> {
    let text = std::str::from_utf8(&tables[name]).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines.map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(String::from)).collect()).collect()
}

fn num(row: &BTreeMap<String, String>, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("{col} = {}", row[col]))
}

/// The study's model (q_1 = 7, q_2 = 10) for a discovery scenario.
fn study_model(discovery: &str, lambda: f64, dance: Dance) -> Model {
    let (a, b) = if discovery == "asymmetric" { (0.4, 0.2) } else { (0.3, 0.3) };
    Model::new(vec![Site::new(7.0, a), Site::new(10.0, b)], lambda, dance).unwrap()
}

fn numbers_agree_with_the_mean_field(tables: &BTreeMap<String, Vec<u8>>) {
    // Section 3's mean-field columns are the stationary point itself, to the bit.
    let levels = rows(tables, "3_levels_vs_lambda.csv");
    assert_eq!(levels.len(), 2 * 3 * 4, "two scenarios x three levels x four lambdas in quick mode");
    for r in &levels {
        let s = stationary(&study_model(&r["discovery"], num(r, "lambda"), Dance::Fixed));
        assert_eq!(num(r, "mean_field_f_1"), s.f[1], "{r:?}");
        assert_eq!(num(r, "mean_field_f_2"), s.f[2], "{r:?}");
        assert_eq!(num(r, "mean_field_q"), s.consensus, "{r:?}");
    }
    // Section 2: the well-mixed mean over replicates follows the ODE. From
    // step 50 on, the difference mean - ODE averaged over time lies within 4
    // standard errors of that average, estimated by batch means (blocks of 25
    // steps, longer than the correlation time), plus 0.01 for the O(1/N)
    // finite-size bias at N = 35 (about +0.005 in f_0 here).
    let ode = rows(tables, "2_well_mixed_vs_ode.csv");
    for discovery in ["symmetric", "asymmetric"] {
        let steps: Vec<&BTreeMap<String, String>> =
            ode.iter().filter(|r| r["discovery"] == discovery && num(r, "step") >= 50.0).collect();
        assert!(steps.len() >= 250, "{discovery}: {} steps", steps.len());
        for j in 0..3 {
            let diff: Vec<f64> =
                steps.iter().map(|r| num(r, &format!("f_{j}_mean")) - num(r, &format!("ode_f_{j}"))).collect();
            let blocks: Vec<f64> = diff.chunks_exact(25).map(|b| b.iter().sum::<f64>() / 25.0).collect();
            let m = Moments::of(blocks.iter().copied());
            let se = m.sem().unwrap();
            assert!(m.mean.abs() < 4.0 * se + 0.01, "{discovery} f_{j}: mean - ODE = {}, se {se}", m.mean);
        }
        // The ODE starts at the initial fractions and conserves them.
        let first = ode.iter().find(|r| r["discovery"] == discovery).unwrap();
        assert_eq!((num(first, "ode_f_1"), num(first, "f_1_mean")), (15.0 / 35.0, 15.0 / 35.0));
        for r in ode.iter().filter(|r| r["discovery"] == discovery) {
            let total: f64 = (0..3).map(|j| num(r, &format!("ode_f_{j}"))).sum();
            assert!((total - 1.0).abs() < 1e-12, "{r:?}");
        }
    }
}
