//! `kilobee mean-field ...`.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand, ValueEnum};
use kilobee_meanfield::phase::{self, Family, linspace};
use kilobee_meanfield::{Dopri5, Regime, crossover, integrate, stability, stationary};
use kilobee_model::{Dance, Model, ParamError, Site};
use kilobee_run::output::{AtomicFile, Row};

use crate::bad;

#[derive(Debug, Subcommand)]
pub enum MeanFieldCommand {
    /// The physical, linearly stable stationary point.
    Stationary {
        #[command(flatten)]
        model: ModelArgs,
        /// Interdependence lambda in [0, 1].
        #[arg(long)]
        lambda: f64,
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// The consensus crossover lambda*: where the stationary Q changes sign.
    Crossover {
        #[command(flatten)]
        model: ModelArgs,
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
    },
    /// Integrate the equations in time; CSV `t,f_0,..,f_k` on a regular grid.
    Integrate {
        #[command(flatten)]
        model: ModelArgs,
        /// Interdependence lambda in [0, 1].
        #[arg(long)]
        lambda: f64,
        /// Initial fractions f_0,f_1,..,f_k (default: all uncommitted).
        #[arg(long, value_delimiter = ',')]
        initial: Option<Vec<f64>>,
        /// End time (steps).
        #[arg(long, default_value_t = 300.0)]
        t_end: f64,
        /// Output interval.
        #[arg(long, default_value_t = 1.0)]
        dt: f64,
        /// Relative tolerance of the integrator.
        #[arg(long, default_value_t = 1e-10)]
        rtol: f64,
        /// CSV file to write (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Stationary f_j and Q over a (discovery, lambda) grid; CSV.
    Phase {
        #[command(flatten)]
        family: FamilyArgs,
        #[command(flatten)]
        lambdas: LambdaGrid,
        /// CSV file to write (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// lambda* against discovery for several qualities of one site; CSV.
    CrossoverCurve {
        #[command(flatten)]
        family: FamilyArgs,
        /// Site whose quality varies (1-based).
        #[arg(long, default_value_t = 1)]
        site: usize,
        /// Qualities of that site, e.g. 5,7,9.
        #[arg(long, value_delimiter = ',', required = true)]
        qualities: Vec<f64>,
        /// CSV file to write (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Format {
    Text,
    Json,
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// Site qualities q_1,..,q_k (mean dance duration, >= 1).
    #[arg(long, value_delimiter = ',', required = true)]
    quality: Vec<f64>,
    /// Discovery probabilities pi_1,..,pi_k (each in [0, 1], sum <= 1).
    #[arg(long, value_delimiter = ',', required = true)]
    discovery: Vec<f64>,
}

#[derive(Debug, Args)]
pub struct FamilyArgs {
    /// Site qualities q_1,..,q_k.
    #[arg(long, value_delimiter = ',', required = true)]
    quality: Vec<f64>,
    /// Discovery direction: pi_j = offset_j + s * weight_j (default all 1: symmetric).
    #[arg(long, value_delimiter = ',')]
    weights: Option<Vec<f64>>,
    /// Discovery offset (default all 0).
    #[arg(long, value_delimiter = ',')]
    offset: Option<Vec<f64>>,
    /// Smallest discovery scale s.
    #[arg(long, default_value_t = 0.0)]
    s_min: f64,
    /// Largest discovery scale s (default: the largest valid one).
    #[arg(long)]
    s_max: Option<f64>,
    /// Number of s values.
    #[arg(long, default_value_t = 51)]
    s_steps: usize,
}

#[derive(Debug, Args)]
pub struct LambdaGrid {
    #[arg(long, default_value_t = 0.0)]
    lambda_min: f64,
    #[arg(long, default_value_t = 0.99)]
    lambda_max: f64,
    /// Number of lambda values.
    #[arg(long, default_value_t = 100)]
    lambda_steps: usize,
}

/// Renames a model field to the flag the user typed.
fn flag_error(e: ParamError) -> anyhow::Error {
    let field = if let Some(rest) = e.field.strip_prefix("model.sites.") {
        let (site, name) = rest.split_once('.').unwrap_or((rest, ""));
        match site.parse::<usize>() {
            Ok(i) => format!("--{name} (site {})", i + 1),
            Err(_) => format!("--{name}"),
        }
    } else {
        e.field.replace("model.", "--")
    };
    bad(e.with_field(field).to_string())
}

fn build_model(quality: &[f64], discovery: &[f64], lambda: f64) -> Result<Model> {
    if discovery.len() != quality.len() {
        return Err(bad(format!(
            "--discovery has {} values: allowed one per site ({}, as in --quality)",
            discovery.len(),
            quality.len()
        )));
    }
    let sites = quality.iter().zip(discovery).map(|(&q, &p)| Site::new(q, p)).collect();
    Model::new(sites, lambda, Dance::Geometric).map_err(flag_error)
}

impl FamilyArgs {
    fn resolve(&self) -> Result<(Model, Family, Vec<f64>)> {
        let k = self.quality.len();
        let weights = self.weights.clone().unwrap_or_else(|| vec![1.0; k]);
        let offset = self.offset.clone().unwrap_or_else(|| vec![0.0; k]);
        for (name, v) in [("--weights", &weights), ("--offset", &offset)] {
            if v.len() != k {
                return Err(bad(format!("{name} has {} values: allowed one per site ({k}, as in --quality)", v.len())));
            }
            if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(bad(format!("{name} = {v:?}: allowed finite numbers >= 0")));
            }
        }
        let base = build_model(&self.quality, &offset, 0.0)?;
        let family = Family { offset, weights };
        let s_max = match self.s_max {
            Some(s) => s,
            None => {
                // Step down past rounding until the end point validates.
                let mut s = largest_scale(&family);
                for _ in 0..16 {
                    if family.check(&base, s, s).is_ok() {
                        break;
                    }
                    s = s.next_down();
                }
                s
            }
        };
        if !(self.s_min.is_finite() && s_max.is_finite() && self.s_min <= s_max) {
            return Err(bad(format!("--s-min = {}, --s-max = {s_max}: allowed finite s-min <= s-max", self.s_min)));
        }
        if self.s_steps == 0 {
            return Err(bad("--s-steps = 0: allowed an integer >= 1"));
        }
        family.check(&base, self.s_min, s_max).map_err(|e| {
            let field = e.field.replace("model.sites.*.discovery", "discovery");
            bad(e.with_field(field).to_string())
        })?;
        Ok((base, family, linspace(self.s_min, s_max, self.s_steps)))
    }
}

/// Largest s with a valid discovery: each pi_j <= 1 and their sum <= 1.
fn largest_scale(f: &Family) -> f64 {
    let total_w: f64 = f.weights.iter().sum();
    let total_o: f64 = f.offset.iter().sum();
    let mut s = if total_w > 0.0 { (1.0 - total_o) / total_w } else { 0.0 };
    for (o, w) in f.offset.iter().zip(&f.weights) {
        if *w > 0.0 {
            s = s.min((1.0 - o) / w);
        }
    }
    s
}

/// Writes `text` to `out` atomically, or to standard output.
fn emit(out: &Option<PathBuf>, text: &str) -> Result<()> {
    match out {
        Some(path) => {
            let mut file =
                AtomicFile::create(path).map_err(|e| bad(format!("cannot write {}: {e}", path.display())))?;
            file.writer().write_all(text.as_bytes())?;
            file.commit()?;
        }
        None => std::io::stdout().lock().write_all(text.as_bytes())?,
    }
    Ok(())
}

/// `,name_from,..,name_k`
fn cols(name: &str, from: usize, k: usize) -> String {
    (from..=k).map(|j| format!(",{name}_{j}")).collect()
}

pub fn run(cmd: MeanFieldCommand) -> Result<()> {
    match cmd {
        MeanFieldCommand::Stationary { model, lambda, format } => print_stationary(&model, lambda, format),
        MeanFieldCommand::Crossover { model, format } => print_crossover(&model, format),
        MeanFieldCommand::Integrate { model, lambda, initial, t_end, dt, rtol, out } => {
            integrate_to(&model, lambda, initial, (t_end, dt, rtol), &out)
        }
        MeanFieldCommand::Phase { family, lambdas, out } => phase_to(&family, lambdas, &out),
        MeanFieldCommand::CrossoverCurve { family, site, qualities, out } => {
            crossover_curve_to(&family, site, &qualities, &out)
        }
    }
}

/// `stationary`: the stationary point and its stability.
fn print_stationary(model: &ModelArgs, lambda: f64, format: Format) -> Result<()> {
    let m = build_model(&model.quality, &model.discovery, lambda)?;
    let s = stationary(&m);
    let eig = stability::eigenvalues(&m, &s.f);
    match format {
        Format::Json => {
            let v = serde_json::json!({"f": s.f, "consensus": s.consensus, "stable": s.stable, "eigenvalues": eig});
            println!("{v}");
        }
        Format::Text => {
            for (j, f) in s.f.iter().enumerate() {
                println!("f_{j} = {f:.10}");
            }
            println!("Q   = {:.10} (best site {})", s.consensus, m.best_site());
            let eig: Vec<String> = eig.iter().map(|e| format!("{e:.6}")).collect();
            println!("stable: {} (Jacobian eigenvalues {})", if s.stable { "yes" } else { "no" }, eig.join(", "));
        }
    }
    Ok(())
}

/// `crossover`: lambda* of a model.
fn print_crossover(model: &ModelArgs, format: Format) -> Result<()> {
    let m = build_model(&model.quality, &model.discovery, 0.0)?;
    let c = crossover(&m);
    match format {
        Format::Json => {
            println!("{}", serde_json::json!({"lambda_star": c.lambda_star(), "regime": c.regime().name()}))
        }
        Format::Text => match c.lambda_star() {
            Some(l) => println!("lambda* = {l:.10}"),
            None if c.regime() == Regime::AlwaysStrong => {
                println!("no crossover: Q > 0 for every lambda in [0, 1)")
            }
            None => println!("no crossover: Q <= 0 for every lambda in [0, 1)"),
        },
    }
    Ok(())
}

/// `integrate`: the fractions over time; `(t_end, dt, rtol)`.
fn integrate_to(
    model: &ModelArgs,
    lambda: f64,
    initial: Option<Vec<f64>>,
    (t_end, dt, rtol): (f64, f64, f64),
    out: &Option<PathBuf>,
) -> Result<()> {
    let m = build_model(&model.quality, &model.discovery, lambda)?;
    if !(t_end.is_finite() && t_end >= 0.0) {
        return Err(bad(format!("--t-end = {t_end}: allowed a finite number >= 0")));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad(format!("--dt = {dt}: allowed a finite number > 0")));
    }
    if t_end / dt > 1e8 {
        return Err(bad(format!(
            "--t-end = {}: allowed at most {} (10^8 output times of --dt = {dt}), or a larger --dt",
            kilobee_model::shown(t_end),
            kilobee_model::shown(1e8 * dt)
        )));
    }
    if !(rtol > 0.0 && rtol < 1.0) {
        return Err(bad(format!("--rtol = {rtol}: allowed (0, 1)")));
    }
    let initial = initial.unwrap_or_else(|| std::iter::once(1.0).chain(std::iter::repeat_n(0.0, m.k())).collect());
    let steps = (t_end / dt + 1e-9).floor() as usize;
    let times: Vec<f64> = (0..=steps).map(|i| i as f64 * dt).collect();
    let solver = Dopri5 { rtol, atol: rtol * 1e-2, ..Dopri5::default() };
    let traj = integrate(&m, &initial, &times, &solver).map_err(|e| match e {
        kilobee_meanfield::IntegrateError::Param(p) => bad(p.with_field("--initial").to_string()),
        other => anyhow::Error::new(other),
    })?;
    let mut text = format!("t{}\n", cols("f", 0, m.k()));
    for (t, f) in times.iter().zip(&traj) {
        Row::new().float(*t).floats(f).append_to(&mut text);
    }
    emit(out, &text)?;
    Ok(())
}

/// Most lambda values of a phase diagram (each costs a stationary solve per
/// discovery vector).
const MAX_LAMBDA_STEPS: usize = 100_000;

/// `phase`: stationary fractions over a family of discovery vectors and lambda.
fn phase_to(family: &FamilyArgs, lambdas: LambdaGrid, out: &Option<PathBuf>) -> Result<()> {
    let (base, fam, s) = family.resolve()?;
    let LambdaGrid { lambda_min, lambda_max, lambda_steps } = lambdas;
    if lambda_steps > MAX_LAMBDA_STEPS {
        return Err(bad(format!("--lambda-steps = {lambda_steps}: allowed 1 to {MAX_LAMBDA_STEPS}")));
    }
    if !(0.0 <= lambda_min && lambda_min <= lambda_max && lambda_max <= 1.0) || lambda_steps == 0 {
        return Err(bad(format!(
            "--lambda-min = {lambda_min}, --lambda-max = {lambda_max}, --lambda-steps = {lambda_steps}: allowed 0 <= min <= max <= 1 and steps >= 1"
        )));
    }
    let grid = phase::grid(&base, &fam, &s, &linspace(lambda_min, lambda_max, lambda_steps)).map_err(flag_error)?;
    let k = base.k();
    let mut text = format!("s,lambda{}{},consensus,stable\n", cols("pi", 1, k), cols("f", 0, k));
    for p in grid {
        let mut row = Row::new();
        row.floats(&[p.s, p.lambda]).floats(&p.discovery).floats(&p.stationary.f);
        row.float(p.stationary.consensus).int(p.stationary.stable).append_to(&mut text);
    }
    emit(out, &text)?;
    Ok(())
}

/// `crossover-curve`: lambda* against one site's quality.
fn crossover_curve_to(family: &FamilyArgs, site: usize, qualities: &[f64], out: &Option<PathBuf>) -> Result<()> {
    let (base, fam, s) = family.resolve()?;
    let curve = phase::crossover_curve(&base, site, qualities, &fam, &s)
        .map_err(|e| if e.field == "site" { bad(e.with_field("--site").to_string()) } else { flag_error(e) })?;
    let mut text = format!("quality,s{},lambda_star,regime\n", cols("pi", 1, base.k()));
    for p in curve {
        let mut row = Row::new();
        row.floats(&[p.quality, p.s]).floats(&p.discovery);
        match p.crossover.lambda_star() {
            Some(l) => row.float(l),
            None => row.text(""),
        };
        row.text(p.crossover.regime().name()).append_to(&mut text);
    }
    emit(out, &text)?;
    Ok(())
}
