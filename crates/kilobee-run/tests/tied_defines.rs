//! A sweep over `model.lambda` reaches a C program through a tied define
//! (`LAMBDA = "model.lambda * 100"`): the C bee's stationary fractions move
//! with lambda as the Rust bee's do.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use kilobee_run::Overrides;
use kilobee_run::sweep::{Shard, Sweep, run};

/// Replicates per point: 12 give standard errors of about 0.01 on f_j.
const REPLICATES: u64 = 12;

fn bee_c() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/bee.c").canonicalize().unwrap()
}

/// The study's swarm (35 robots, 5 / 15 / 15), 150 windows, lambda swept
/// over 0 and 0.9; `decision` is the controller's table.
fn sweep_text(decision: &str) -> String {
    format!(
        r#"
level = "kilobots"
seed = 21
replicates = {REPLICATES}
[model]
lambda = 0.6
dance = "fixed"
sites = [ {{ quality = 7, discovery = 0.3 }}, {{ quality = 10, discovery = 0.3 }} ]
[swarm]
n = 35
initial = [5, 15, 15]
[time]
steps = 150
transient = 50
[decision]
{decision}
[sweep]
"model.lambda" = [0.0, 0.9]
"#
    )
}

/// Per point: `f_j` mean and standard error over replicates, from points.csv.
fn stationary(text: &str, dir: &Path) -> Vec<[(f64, f64); 3]> {
    let mut sweep = Sweep::from_toml(text, "sweep.toml", &Overrides::default()).unwrap();
    sweep.load_programs().unwrap();
    let progress = run(&sweep, dir, Shard::ALL, &|| {}).unwrap();
    assert!(progress.complete);
    let mut reader = csv::Reader::from_path(dir.join("points.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let mut points = Vec::new();
    for row in reader.records() {
        let row = row.unwrap();
        let by: HashMap<&str, f64> =
            headers.iter().zip(row.iter()).filter_map(|(h, v)| Some((h, v.parse().ok()?))).collect();
        let f = |j: usize| (by[format!("f_{j}_mean").as_str()], by[format!("f_{j}_sem").as_str()]);
        points.push([f(0), f(1), f(2)]);
    }
    points
}

#[test]
fn a_tied_lambda_moves_the_c_bee_as_it_moves_the_rust_bee() {
    let temp = tempfile::tempdir().unwrap();
    let tie = format!(
        "controller = \"c\"\nprogram = \"{}\"\ndefines = {{ LAMBDA = \"model.lambda * 100\" }}",
        bee_c().display()
    );
    let c = stationary(&sweep_text(&tie), &temp.path().join("c"));
    let rust = stationary(&sweep_text("controller = \"bee\""), &temp.path().join("rust"));
    // Tolerance: 4 combined standard errors of the two means compared.
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 4.0 * a.1.hypot(b.1);
    for (p, lambda) in [0.0, 0.9].into_iter().enumerate() {
        for j in 1..=2 {
            let (fc, fr) = (c[p][j], rust[p][j]);
            eprintln!("lambda {lambda} f_{j}: C {:.4} +- {:.4}, Rust {:.4} +- {:.4}", fc.0, fc.1, fr.0, fr.1);
            assert!(close(fc, fr), "lambda {lambda} f_{j}: C {fc:?} vs Rust {fr:?} (mean, sem)");
        }
    }
    // The sweep changes what the program sees: lambda 0 and 0.9 differ in
    // the best site's fraction by far more than their standard errors.
    for (name, points) in [("C", &c), ("Rust", &rust)] {
        let (low, high) = (points[0][2], points[1][2]);
        assert!(!close(low, high), "{name}: f_2 at lambda 0 {low:?} and 0.9 {high:?} do not differ");
    }
}
