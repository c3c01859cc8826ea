//! The mean-field parts of section 2: phase diagrams over the symmetric and
//! asymmetric discovery planes, and the crossover lambda* against pi.

use kilobee_meanfield::Stationary;
use kilobee_meanfield::phase::{CurvePoint, Family, PhasePoint, crossover_curve, grid, linspace};
use kilobee_model::Dance;
use kilobee_plot::{Heatmap, Scale, Series, Style};

use super::{DISCOVERY, Drawn, Out, ReproduceError, Rows, Study, figure, study_model};

/// The mean-field stationary state over one discovery plane, with its
/// crossover curve.
struct Plane {
    discovery: &'static str,
    x_label: &'static str,
    s: Vec<f64>,
    lambdas: Vec<f64>,
    /// s-major: point (ix, iy) is `ix * lambdas.len() + iy`.
    points: Vec<PhasePoint>,
    /// `(s, lambda*, 0)` where there is a crossover.
    star: Vec<(f64, f64, f64)>,
}

/// Phase diagrams over the symmetric plane (pi_1 = pi_2 = s) and the
/// asymmetric one (pi_1 = 2 s, pi_2 = s).
pub(crate) fn phase_diagrams(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    for discovery in DISCOVERY {
        let plane = plane(study, discovery)?;
        out.csv(
            &format!("2_phase_{discovery}"),
            &format!("mean-field stationary state over the {discovery} plane (q_1 = 7, q_2 = 10)"),
            &plane_rows(&plane),
        )?;
        out.figures(&plane_maps(&plane))?;
    }
    Ok(())
}

fn plane(study: Study, discovery: &'static str) -> Result<Plane, ReproduceError> {
    let lambdas = linspace(0.0, 0.98, study.pick(50, 20));
    let (family, s_max, x_label) = if discovery == "asymmetric" {
        (Family { offset: vec![0.0, 0.0], weights: vec![2.0, 1.0] }, 1.0 / 3.0, "pi_2 (with pi_1 = 2 pi_2)")
    } else {
        (Family::symmetric(2), 0.5, "pi_1 = pi_2")
    };
    let s = linspace(0.0, s_max, study.pick(51, 21));
    let model = study_model(discovery, 0.6, Dance::Geometric);
    let points = grid(&model, &family, &s, &lambdas)?;
    let curve = crossover_curve(&model, 1, &[7.0], &family, &s)?;
    let star = curve.iter().filter_map(|c| c.crossover.lambda_star().map(|l| (c.s, l, 0.0))).collect();
    Ok(Plane { discovery, x_label, s, lambdas, points, star })
}

fn plane_rows(plane: &Plane) -> Rows {
    let mut rows = Rows::new(&["s", "pi_1", "pi_2", "lambda", "f_0", "f_1", "f_2", "q", "stable"]);
    for p in &plane.points {
        let st = &p.stationary;
        let mut row = vec![p.s.into(), p.discovery[0].into(), p.discovery[1].into(), p.lambda.into()];
        row.extend(st.f.iter().map(|&f| f.into()));
        row.extend([st.consensus.into(), (st.stable as u64).into()]);
        rows.push(row);
    }
    rows
}

/// Heat maps of the stationary f_2 and Q over the plane, lambda* on top.
fn plane_maps(plane: &Plane) -> Vec<Drawn<Heatmap>> {
    let discovery = plane.discovery;
    let at = |ix: usize, iy: usize| &plane.points[ix * plane.lambdas.len() + iy].stationary;
    let mut drawn = Vec::new();
    for (what, label, scale) in [("f2", "stationary f_2", Scale::Sequential), ("q", "stationary Q", Scale::Diverging)] {
        let v = |st: &Stationary| if what == "q" { st.consensus } else { st.f[2] };
        let values = (0..plane.lambdas.len()).map(|iy| (0..plane.s.len()).map(|ix| v(at(ix, iy))).collect()).collect();
        let map = Heatmap {
            title: format!("Mean field: {label}, {discovery} plane"),
            x_label: plane.x_label.into(),
            y_label: "interdependence lambda".into(),
            value_label: label.into(),
            x: plane.s.clone(),
            y: plane.lambdas.clone(),
            values,
            scale,
            overlay: vec![Series::new("lambda* (Q = 0)", (0, 0, 0), plane.star.clone()).with_style(Style::Line)],
        };
        drawn.push(Drawn::new(
            format!("2_phase_{what}_{discovery}"),
            format!("mean field over the {discovery} plane (q_1 = 7, q_2 = 10): {label}; black line the crossover lambda* above which Q > 0"),
            map,
        ));
    }
    drawn
}

/// Qualities q_1 of the crossover curves (q_2 = 10).
const QUALITIES: [f64; 6] = [2.0, 4.0, 6.0, 7.0, 8.0, 9.0];

/// lambda* against pi for several q_1 (q_2 = 10), symmetric discovery.
pub(crate) fn crossover_curves(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let s = linspace(0.0, 0.5, study.pick(101, 26));
    let model = study_model("symmetric", 0.6, Dance::Geometric);
    let curve = crossover_curve(&model, 1, &QUALITIES, &Family::symmetric(2), &s)?;
    out.csv(
        "2_crossover_curves",
        "mean-field lambda* against pi_1 = pi_2 for several q_1 with q_2 = 10 (NaN: no crossover, see regime)",
        &crossover_rows(&curve),
    )?;
    out.figure(
        "2_crossover_curves",
        "mean field: the crossover lambda* against pi_1 = pi_2 for q_1 = 2..9 and q_2 = 10; above a curve the swarm reaches strong consensus; for q_1 = 2 and 4 it is strong at every lambda once pi > 0 (regime always-strong in the CSV), so only their pi = 0 point lambda* = r_2 = 0.1 is drawn",
        &crossover_figure(&curve),
    )
}

/// The points of the curve of quality `q`, in order.
fn of_quality(curve: &[CurvePoint], q: f64) -> impl Iterator<Item = &CurvePoint> {
    curve.iter().filter(move |c| c.quality == q)
}

fn lambda_star(c: &CurvePoint) -> f64 {
    c.crossover.lambda_star().unwrap_or(f64::NAN)
}

fn crossover_rows(curve: &[CurvePoint]) -> Rows {
    let mut rows = Rows::new(&["q_1", "pi", "lambda_star", "regime"]);
    for q in QUALITIES {
        for c in of_quality(curve, q) {
            rows.push(vec![q.into(), c.s.into(), lambda_star(c).into(), c.crossover.regime().name().into()]);
        }
    }
    rows
}

fn crossover_figure(curve: &[CurvePoint]) -> kilobee_plot::Figure {
    let series = QUALITIES
        .iter()
        .enumerate()
        .map(|(i, &q)| {
            let pts = of_quality(curve, q).map(|c| (c.s, lambda_star(c), 0.0)).collect();
            let colour = Scale::Sequential.colour(i as f64, 0.0, (QUALITIES.len() - 1) as f64);
            Series::new(format!("q_1 = {q}"), colour, pts).with_style(Style::Line)
        })
        .collect();
    figure("Crossover lambda* against discovery", "pi_1 = pi_2", "lambda*", series)
}
