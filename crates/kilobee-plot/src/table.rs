//! Figures from sweep tables: one line per quantity against a swept axis.

use crate::{Figure, Series, Style, state_colour};
use thiserror::Error;

/// Why a figure could not be made from a table.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{0}")]
pub struct TableError(pub String);

/// A figure of `points.csv`-style text: `x` against each column of `ys`
/// (`f_0`, `f_1`, .. or `consensus`, using `{y}_mean` and `{y}_{err}` when the
/// table has them, else `{y}` itself), for the rows matching every
/// `column=value` filter, sorted by x.
///
/// # Errors
///
/// A missing column, a non-number, or no matching rows.
pub fn figure_from_table(
    text: &str,
    x: &str,
    ys: &[String],
    err: &str,
    filters: &[(String, String)],
) -> Result<Figure, TableError> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers = reader.headers().map_err(|e| TableError(e.to_string()))?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            TableError(format!("no column `{name}`: the table has {}", headers.iter().collect::<Vec<_>>().join(", ")))
        })
    };
    let xi = need(x)?;
    let mut ycols = Vec::new();
    for y in ys {
        let mean = col(&format!("{y}_mean"))
            .or_else(|| col(y))
            .ok_or_else(|| TableError(format!("no column `{y}_mean` or `{y}`")))?;
        ycols.push((y.clone(), mean, col(&format!("{y}_{err}"))));
    }
    let filt: Vec<(usize, &str)> =
        filters.iter().map(|(c, v)| need(c).map(|i| (i, v.as_str()))).collect::<Result<_, _>>()?;
    let num = |s: &str, what: &str| {
        s.parse::<f64>().map_err(|_| TableError(format!("`{s}` in column `{what}` is not a number")))
    };
    let mut series: Vec<Series> = ycols.iter().map(|(y, _, _)| empty_series(y)).collect();
    for rec in reader.records() {
        let rec = rec.map_err(|e| TableError(e.to_string()))?;
        if filt.iter().any(|&(i, v)| rec.get(i) != Some(v)) {
            continue;
        }
        let xv = num(&rec[xi], x)?;
        for (s, (y, m, e)) in series.iter_mut().zip(&ycols) {
            let yv = num(&rec[*m], y)?;
            let ev = match e {
                Some(e) => rec[*e].parse::<f64>().unwrap_or(f64::NAN),
                None => f64::NAN,
            };
            s.points.push((xv, yv, ev));
        }
    }
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(TableError("no rows match the filters".into()));
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let err_note = match err {
        "sem" => " (bars: standard error)",
        _ => " (bars: standard deviation over replicates)",
    };
    let title = title(x, ys, filters);
    let y_label =
        if ys.iter().all(|y| y.starts_with("f_")) { "stationary fraction of agents" } else { "stationary value" };
    Ok(Figure { title, x_label: x.to_string(), y_label: format!("{y_label}{err_note}"), series })
}

/// The line of quantity `y`, with no points yet: a state `f_j` in its colour.
fn empty_series(y: &str) -> Series {
    let state = y.strip_prefix("f_").and_then(|j| j.parse::<usize>().ok());
    Series {
        label: match state {
            Some(0) => "f_0 (uncommitted)".to_string(),
            Some(j) => format!("f_{j} (site {j})"),
            None => y.to_string(),
        },
        colour: state.map_or((0, 0, 0), state_colour),
        points: Vec::new(),
        style: Style::LinePoints,
    }
}

/// `ys against x`, then the filters.
fn title(x: &str, ys: &[String], filters: &[(String, String)]) -> String {
    if filters.is_empty() {
        format!("{} against {x}", ys.join(", "))
    } else {
        format!(
            "{} against {x}, {}",
            ys.join(", "),
            filters.iter().map(|(c, v)| format!("{c} = {v}")).collect::<Vec<_>>().join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: &str = "point,model.lambda,level,replicates,f_0_mean,f_0_std,f_0_sem,f_1_mean,f_1_std,f_1_sem\n\
        0,0.5,a,2,0.1,0.01,0.007,0.4,0.02,0.014\n\
        1,0.0,a,2,0.2,0.01,0.007,0.3,0.02,0.014\n\
        2,0.0,b,2,0.9,0.01,0.007,0.05,0.02,0.014\n";

    #[test]
    fn lines_per_quantity_filtered_and_sorted() {
        let f = figure_from_table(
            TABLE,
            "model.lambda",
            &["f_0".into(), "f_1".into()],
            "sem",
            &[("level".into(), "a".into())],
        )
        .unwrap();
        assert_eq!(f.series.len(), 2);
        assert_eq!(f.series[0].points, vec![(0.0, 0.2, 0.007), (0.5, 0.1, 0.007)]);
        assert_eq!(f.series[1].colour, state_colour(1));
        assert!(f.title.contains("level = a"));
        let e = figure_from_table(TABLE, "swarm.n", &["f_0".into()], "std", &[]).unwrap_err();
        assert!(e.0.contains("no column `swarm.n`"));
        let e = figure_from_table(TABLE, "model.lambda", &["f_0".into()], "std", &[("level".into(), "c".into())])
            .unwrap_err();
        assert!(e.0.contains("no rows"));
    }
}
