//! `kilobee reproduce --quick`: every analysis of SPEC section 7 writes its
//! data and figures, the index lists them all, and the data do not depend on
//! the thread count.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("kilobee-reproduce-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&p);
    p
}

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
            assert!(files.iter().any(|f| *f == name), "{name} is written but not in the index");
        }
    }
    // Each of the eight analyses has at least one figure (SVG + PNG) and one CSV.
    for section in 1..=8 {
        let prefix = format!("{section}_");
        let of = |ext: &str| files.iter().filter(|f| f.starts_with(&prefix) && f.ends_with(ext)).count();
        assert!(of(".csv") >= 1 && of(".png") >= 1 && of(".svg") == of(".png"), "section {section}: {files:?}");
        assert!(index.contains(&format!("<h2>{section}. ")), "section {section} heading");
    }
    // The figures named in SPEC 7 are there.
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
    let timings = fs::read_to_string(one.join("timings.csv")).unwrap();
    assert_eq!(timings.lines().count(), 9, "{timings}");
    // Same data with two threads.
    let two = scratch("two");
    reproduce(&two, "2");
    assert_eq!(tables, data(&two), "data differ between 1 and 2 threads");
    fs::remove_dir_all(&one).unwrap();
    fs::remove_dir_all(&two).unwrap();
}
