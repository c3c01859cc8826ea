//! The sweep's result tables, `results` (one row per task) and `points`
//! (one row per point, over its replicates), each as CSV and Parquet.

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;

use kilobee_model::stats::Moments;

use super::axes::show;
use super::store::{TaskResult, read_task};
use super::{Sweep, SweepError};
use crate::output::AtomicFile;
use crate::table::{Column, Table};

fn outcome_names(k: usize) -> Vec<String> {
    kilobee_model::Outcome::all(k).iter().map(|o| o.to_string()).collect()
}

/// The swept values of `rows` (point indices) for one axis, typed: integers,
/// numbers, or text.
fn axis_column(sweep: &Sweep, axis: usize, rows: &[usize]) -> Column {
    let vals: Vec<&toml::Value> = rows.iter().map(|&p| &sweep.points[p].values[axis]).collect();
    if vals.iter().all(|v| v.is_integer()) {
        Column::Int(vals.iter().map(|v| v.as_integer().unwrap_or(0)).collect())
    } else if vals.iter().all(|v| v.is_integer() || v.is_float()) {
        Column::Float(vals.iter().map(|v| v.as_float().unwrap_or_else(|| v.as_integer().unwrap_or(0) as f64)).collect())
    } else {
        Column::Text(vals.iter().map(|v| show(v)).collect())
    }
}

fn write_table(dir: &Path, name: &str, table: &Table) -> Result<(), SweepError> {
    let (csv_path, pq_path) = (dir.join(format!("{name}.csv")), dir.join(format!("{name}.parquet")));
    let mut csv = AtomicFile::create(&csv_path).map_err(super::at(&csv_path))?;
    csv.writer().write_all(table.to_csv().as_bytes()).map_err(super::at(&csv_path))?;
    let mut pq = AtomicFile::create(&pq_path).map_err(super::at(&pq_path))?;
    table.write_parquet(pq.writer()).map_err(|e| super::at(&pq_path)(io::Error::other(e.to_string())))?;
    csv.commit().map_err(super::at(&csv_path))?;
    pq.commit().map_err(super::at(&pq_path))
}

/// Writes `results` (one row per point and replicate) and `points` (one row
/// per point: mean, std and sem over replicates), each as CSV and Parquet.
pub(super) fn write_tables(sweep: &Sweep, dir: &Path) -> Result<(), SweepError> {
    let k = sweep.k;
    let outcomes = outcome_names(k);
    let mut results: Vec<TaskResult> = Vec::new();
    for (p, r) in sweep.tasks() {
        results.push(read_task(sweep, dir, p, r)?);
    }
    // results
    let rows: Vec<usize> = results.iter().map(|t| t.point).collect();
    let mut t = Table::default();
    t.push("point", Column::Int(rows.iter().map(|&p| p as i64).collect()));
    t.push("replicate", Column::Int(results.iter().map(|r| r.replicate as i64).collect()));
    for (a, axis) in sweep.axes.iter().enumerate() {
        t.push(axis.path.clone(), axis_column(sweep, a, &rows));
    }
    let float = |f: &dyn Fn(&TaskResult) -> f64| Column::Float(results.iter().map(f).collect());
    for j in 0..=k {
        t.push(format!("f_{j}_mean"), float(&|r| r.mean[j]));
    }
    for j in 0..=k {
        t.push(format!("f_{j}_std"), float(&|r| r.std[j]));
    }
    t.push("consensus_mean", float(&|r| r.consensus_mean));
    t.push("consensus_std", float(&|r| r.consensus_std));
    for (o, name) in outcomes.iter().enumerate() {
        t.push(name.clone(), float(&|r| r.outcomes[o]));
    }
    write_table(dir, "results", &t)?;

    // points
    let mut by_point: BTreeMap<usize, Vec<&TaskResult>> = BTreeMap::new();
    for r in &results {
        by_point.entry(r.point).or_default().push(r);
    }
    let points: Vec<usize> = by_point.keys().copied().collect();
    let mut t = Table::default();
    t.push("point", Column::Int(points.iter().map(|&p| p as i64).collect()));
    for (a, axis) in sweep.axes.iter().enumerate() {
        t.push(axis.path.clone(), axis_column(sweep, a, &points));
    }
    t.push("replicates", Column::Int(by_point.values().map(|v| v.len() as i64).collect()));
    let spread = |f: &dyn Fn(&TaskResult) -> f64| -> [Vec<f64>; 3] {
        let mut cols = [Vec::new(), Vec::new(), Vec::new()];
        for rs in by_point.values() {
            let m = Moments::of(rs.iter().map(|r| f(r)));
            let sem = m.sem().unwrap_or(f64::NAN);
            cols[0].push(m.mean);
            cols[1].push(m.std());
            cols[2].push(sem);
        }
        cols
    };
    let push_spread = |t: &mut Table, name: String, f: &dyn Fn(&TaskResult) -> f64| {
        let [mean, std, sem] = spread(f);
        t.push(format!("{name}_mean"), Column::Float(mean));
        t.push(format!("{name}_std"), Column::Float(std));
        t.push(format!("{name}_sem"), Column::Float(sem));
    };
    for j in 0..=k {
        push_spread(&mut t, format!("f_{j}"), &|r| r.mean[j]);
    }
    push_spread(&mut t, "consensus".into(), &|r| r.consensus_mean);
    for (o, name) in outcomes.iter().enumerate() {
        let mean =
            by_point.values().map(|rs| rs.iter().map(|r| r.outcomes[o]).sum::<f64>() / rs.len() as f64).collect();
        t.push(name.clone(), Column::Float(mean));
    }
    write_table(dir, "points", &t)
}
