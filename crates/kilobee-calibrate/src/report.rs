//! The calibration's files: `fitted.toml` (the `[ir]` and `[robot]`
//! tables), `report.csv` (every quantity of every data set: measured with
//! its standard error, the ideal channel, the robot model at the start and
//! fitted, the fitted z-score) and `report.md` (the same as tables, with the
//! fitted parameters, the loss and what was left out of the logs), written
//! with the figures into one output directory. Nothing in them depends on
//! the run's wall time or thread count: the same logs, set-ups and seed give
//! the same bytes.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::io::Write as _;

use kilobee_format::output::OutputDir;
use kilobee_format::row::Row;

use crate::CalibrateError;
use crate::calibration::Calibration;
use crate::figures::write_figures;
use crate::quantities::Quantity;

/// `report.csv`'s header.
pub const REPORT_COLUMNS: &str =
    "setup,logs,quantity,label,unit,measured,se,ideal,robot_start,robot_fitted,z_fitted,in_loss";

/// The quantities of a data set: those measured, in order.
fn listed(d: &crate::calibration::DataResult) -> BTreeSet<Quantity> {
    d.measured.quantities.keys().copied().collect()
}

fn z(d: &crate::calibration::DataResult, q: Quantity) -> f64 {
    let (Some(&m), Some(&f)) = (d.measured.quantities.get(&q), d.fitted.quantities.get(&q)) else { return f64::NAN };
    let se = d.se.get(&q).copied().unwrap_or(0.0).max(q.se_floor());
    (f - m) / se
}

/// `report.csv`.
pub fn report_csv(c: &Calibration) -> String {
    let mut out = String::from(REPORT_COLUMNS);
    out.push('\n');
    let get = |m: &std::collections::BTreeMap<Quantity, f64>, q: Quantity| m.get(&q).copied().unwrap_or(f64::NAN);
    for d in &c.data {
        for q in listed(d) {
            Row::new()
                .text(&d.setup)
                .text(&d.logs.join(" "))
                .text(&q.key())
                .text(&q.label())
                .text(q.unit())
                .float(get(&d.measured.quantities, q))
                .float(d.se.get(&q).copied().unwrap_or(f64::NAN))
                .float(get(&d.ideal.quantities, q))
                .float(get(&d.start.quantities, q))
                .float(get(&d.fitted.quantities, q))
                .float(z(d, q))
                .text(if q.in_loss() { "true" } else { "false" })
                .append_to(&mut out);
        }
    }
    out
}

/// A value in the report's tables: 4 significant digits, `-` when absent.
fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => {
            if v == 0.0 {
                "0".into()
            } else {
                let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
                format!("{v:.digits$}")
            }
        }
        _ => "-".into(),
    }
}

/// `report.md`; `figures` names the figures written beside it.
pub fn report_md(c: &Calibration, figures: &[String]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# kilobee calibrate\n");
    let terms: usize = c.data.iter().map(|d| listed(d).iter().filter(|q| q.in_loss()).count()).sum();
    let _ = writeln!(
        s,
        "Seed {}; {} evaluations of every data set ({}).\n",
        c.seed,
        c.evaluations,
        if c.converged { "converged" } else { "stopped at the evaluation limit" },
    );
    let _ = writeln!(
        s,
        "Loss (the sum of squared z-scores of {terms} quantities, each (simulated - measured) / SE): {} at the start, {} fitted.\n",
        num(Some(c.loss_start)),
        num(Some(c.loss))
    );
    let _ = writeln!(s, "## Fitted parameters\n\n| key | start | fitted |\n|---|---|---|");
    for p in &c.parameters {
        let _ = writeln!(s, "| `{}` | {} | {} |", p.key, num(Some(p.start)), num(Some(p.value)));
    }
    let _ = writeln!(s, "\nThe complete `[ir]` and `[robot]` tables: `fitted.toml`.\n");
    for (i, d) in c.data.iter().enumerate() {
        let _ = writeln!(s, "## Data set {}: `{}`\n", i + 1, d.setup);
        let _ = writeln!(
            s,
            "Logs: {} (format `{}`); {:.0} s simulated.\n",
            d.logs.iter().map(|l| format!("`{l}`")).collect::<Vec<_>>().join(", "),
            d.format,
            d.seconds
        );
        let _ = writeln!(
            s,
            "| quantity | unit | measured ± SE | ideal | robot, start | robot, fitted | z, fitted |\n|---|---|---|---|---|---|---|"
        );
        for q in listed(d) {
            let g = |m: &std::collections::BTreeMap<Quantity, f64>| m.get(&q).copied();
            let mark = if q.in_loss() { "" } else { " (not fitted)" };
            let _ = writeln!(
                s,
                "| {}{mark} | {} | {} ± {} | {} | {} | {} | {} |",
                q.label(),
                q.unit(),
                num(g(&d.measured.quantities)),
                num(d.se.get(&q).copied()),
                num(g(&d.ideal.quantities)),
                num(g(&d.start.quantities)),
                num(g(&d.fitted.quantities)),
                if q.in_loss() { num(Some(z(d, q))) } else { "-".into() }
            );
        }
        if !d.notes.is_empty() {
            let _ = writeln!(s, "\nLeft out of the logs:\n");
            for n in &d.notes {
                let _ = writeln!(s, "- {n}");
            }
        }
        let _ = writeln!(s);
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "## Figures\n");
        for f in figures {
            let _ = writeln!(s, "![{f}]({f}.svg)\n");
        }
    }
    s
}

/// Writes `fitted.toml`, `report.csv`, `report.md` and the figures into
/// `out` (the caller commits it: all files or none).
///
/// # Errors
///
/// [`CalibrateError::Io`] or `Plot` when a file cannot be written or drawn.
pub fn write(c: &Calibration, out: &mut OutputDir) -> Result<(), CalibrateError> {
    put(out, "fitted.toml", c.tables.as_bytes())?;
    put(out, "report.csv", report_csv(c).as_bytes())?;
    let figures = write_figures(c, out)?;
    put(out, "report.md", report_md(c, &figures).as_bytes())
}

/// Writes `bytes` as `name` in `out`.
pub(crate) fn put(out: &mut OutputDir, name: &str, bytes: &[u8]) -> Result<(), CalibrateError> {
    let mut f = out.file(name)?;
    f.write_all(bytes)?;
    f.flush()?;
    Ok(())
}
