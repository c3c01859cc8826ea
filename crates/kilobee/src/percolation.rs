//! `kilobee percolation`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use kilobee_run::output::OutputDir;
use kilobee_run::percolation::{QuenchedSource, ThresholdJson, kilobot_sources, run, write_analysis, write_scaling};
use kilobee_run::{Level, Overrides, Scenario};
use kilobee_space::Arena;

use crate::mean_field::Format;
use crate::{bad, bad_param};

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SourceArg {
    /// Random non-overlapping positions, fixed during the analysis.
    Quenched,
    /// Time-integrated contact networks of emulated robots (give a scenario file).
    Kilobots,
}

#[derive(Debug, Args)]
pub struct PercolationArgs {
    /// Where configurations come from.
    #[arg(long, value_enum, default_value_t = SourceArg::Quenched)]
    source: SourceArg,
    /// Kilobots scenario file (with --source kilobots): its replicates are run
    /// and every window from the transient on is a configuration.
    scenario: Option<PathBuf>,
    /// Integration windows of the contact networks, loops (with --source kilobots).
    #[arg(long, value_delimiter = ',', default_value = "0,400,800")]
    delta_t: Vec<u64>,
    /// Replicates of the scenario, overriding the file (with --source kilobots).
    #[arg(long)]
    replicates: Option<u64>,
    /// Agents per configuration.
    #[arg(long, default_value_t = 35, conflicts_with = "scaling")]
    n: u64,
    /// Finite-size scaling over these N (e.g. 35,70,140,280,492) at fixed density or radius.
    #[arg(long, value_delimiter = ',')]
    scaling: Option<Vec<u64>>,
    /// Number density per cm^2 (R follows from N); default 0.028 unless --radius is given.
    #[arg(long, conflicts_with = "radius")]
    density: Option<f64>,
    /// Arena radius in cm (fixed for every N).
    #[arg(long)]
    radius: Option<f64>,
    /// Disc diameter in cm.
    #[arg(long, default_value_t = 3.3)]
    bot_diameter: f64,
    /// Configurations per N.
    #[arg(long, default_value_t = 1000)]
    configs: u64,
    #[arg(long, default_value_t = 2.0)]
    r_min: f64,
    #[arg(long, default_value_t = 12.0)]
    r_max: f64,
    #[arg(long, default_value_t = 0.05)]
    r_step: f64,
    /// Bootstrap resamples of configurations for the uncertainty of r*.
    #[arg(long, default_value_t = 200)]
    bootstrap: usize,
    /// Seed of the configurations and the bootstrap.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    format: Format,
    /// Worker threads (default: all cores). Output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Seconds one call into a C program may take before the analysis stops
    /// with "hung" (with --source kilobots; default 10, or $KILOBEE_CALL_TIMEOUT).
    #[arg(long, value_name = "SECONDS")]
    call_timeout: Option<String>,
    /// Scenario keys changed on the command line (with --source kilobots).
    #[command(flatten)]
    set: crate::set::SetArgs,
}

/// The radii, checked, with `--threads` applied.
/// Most bootstrap resamples (each keeps a threshold per configuration set).
const MAX_BOOTSTRAP: usize = 1_000_000;

fn check_common(args: &PercolationArgs) -> Result<Vec<f64>> {
    if args.bootstrap > MAX_BOOTSTRAP {
        return Err(bad(format!("--bootstrap = {}: allowed 0 to {MAX_BOOTSTRAP}", args.bootstrap)));
    }
    let radii = kilobee_run::percolation::radii(args.r_min, args.r_max, args.r_step)
        .map_err(|e| bad_param(e, &["r_min", "r_max", "r_step"]))?;
    crate::set_threads(args.threads)?;
    crate::set_call_timeout(args.call_timeout.as_deref())?;
    Ok(radii)
}

/// `--source kilobots`: emulated robots' contact networks for each Delta_t.
fn run_kilobots(args: PercolationArgs) -> Result<()> {
    let Some(path) = &args.scenario else {
        return Err(bad(
            "--source kilobots needs a scenario file (kilobee percolation --source kilobots SCENARIO.toml ...)",
        ));
    };
    let radii = check_common(&args)?;
    let file = path.display().to_string();
    let text =
        kilobee_format::input::read_to_string(path).map_err(|e| bad(format!("cannot read scenario {file}: {e}")))?;
    let overrides = Overrides { level: Some(Level::Kilobots), seed: None, replicates: args.replicates };
    let edits = args.set.edits()?;
    let scenario = Scenario::from_toml_edited(&text, &file, &overrides, &edits)?;
    crate::set::note_unread(&scenario, &edits);
    let r_max = scenario.record().contacts_r_max.max(args.r_max);
    let scenario = kilobee_run::program::load(scenario.edit([("record.contacts_r_max", r_max.into())])?)?;
    if let Some(&dt) = args.delta_t.iter().find(|&&d| d > scenario.kilobots().decision.window) {
        return Err(bad(format!(
            "--delta-t = {dt}: allowed [0, decision.window = {}] loops",
            scenario.kilobots().decision.window
        )));
    }
    if scenario.transient() >= scenario.steps() {
        return Err(bad(format!(
            "time.transient = {}: allowed below time.steps = {} so that some windows are analysed",
            scenario.transient(),
            scenario.steps()
        )));
    }
    let sources = kilobot_sources(&scenario, &args.delta_t)?;
    let mut out = OutputDir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut rows = Vec::new();
    for (source, &dt) in sources.iter().zip(&args.delta_t) {
        let configs = source.networks.len() as u64;
        let p = match run(source, configs, &radii, args.bootstrap, args.seed) {
            Ok(p) => p,
            Err(never) => match never {},
        };
        write_analysis(&mut out, &p, &format!("_dt{dt}"))?;
        let mut json = serde_json::to_value(ThresholdJson::from(&p))?;
        json["delta_t"] = dt.into();
        rows.push((json, p));
    }
    out.commit().with_context(|| format!("writing {}", args.out.display()))?;
    match args.format {
        Format::Json => {
            let list: Vec<&serde_json::Value> = rows.iter().map(|r| &r.0).collect();
            println!("{}", serde_json::to_string(&list)?);
        }
        Format::Text => {
            for (_, p) in &rows {
                let t = &p.threshold;
                println!(
                    "{} windows of {} robots: r* = {:.3} +- {:.3} cm, eta* = {:.3}",
                    p.configs, p.n, t.r_star, t.r_star_err, t.eta_star
                );
            }
            println!("wrote {}", args.out.display());
        }
    }
    Ok(())
}

fn arena(args: &PercolationArgs, n: u64) -> Result<Arena> {
    let rename = |e: kilobee_model::ParamError| {
        let field = e.field.replace("arena.", "--").replace('_', "-");
        bad(e.with_field(field).to_string())
    };
    match args.radius {
        Some(r) => Arena::new(r, args.bot_diameter).map_err(rename),
        None => Arena::with_density(n, args.density.unwrap_or(0.028), args.bot_diameter).map_err(rename),
    }
}

pub fn run_percolation(args: PercolationArgs) -> Result<()> {
    if let SourceArg::Kilobots = args.source {
        return run_kilobots(args);
    }
    if args.scenario.is_some() {
        return Err(bad("a scenario file is read only with --source kilobots"));
    }
    kilobee_run::percolation::check_configs(args.configs).map_err(|e| bad_param(e, &["configs"]))?;
    let radii = check_common(&args)?;
    let sizes = match &args.scaling {
        Some(s) if s.len() < 2 => return Err(bad(format!("--scaling = {s:?}: allowed at least two sizes"))),
        Some(s) => s.clone(),
        None => vec![args.n],
    };
    if let Some(&n) = sizes.iter().find(|&&n| n == 0 || n > u32::MAX as u64 / 2) {
        return Err(bad(format!("--n = {n}: allowed [1, 2^31]")));
    }
    // Validate every arena before any work.
    let arenas: Vec<Arena> = sizes.iter().map(|&n| arena(&args, n)).collect::<Result<_>>()?;

    let mut out = OutputDir::create(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut analyses = Vec::new();
    for (&n, &arena) in sizes.iter().zip(&arenas) {
        let source = QuenchedSource { arena, n, seed: args.seed };
        let p = run(&source, args.configs, &radii, args.bootstrap, args.seed).map_err(|e| bad(e.to_string()))?;
        let suffix = if args.scaling.is_some() { format!("_n{n}") } else { String::new() };
        write_analysis(&mut out, &p, &suffix)?;
        analyses.push(p);
    }
    let scaling = if args.scaling.is_some() { Some(write_scaling(&mut out, &analyses)?) } else { None };
    out.commit().with_context(|| format!("writing {}", args.out.display()))?;

    match (&scaling, args.format) {
        (Some(s), Format::Json) => println!("{}", serde_json::to_string(s)?),
        (None, Format::Json) => println!("{}", serde_json::to_string(&ThresholdJson::from(&analyses[0]))?),
        (_, Format::Text) => {
            for p in &analyses {
                let t = &p.threshold;
                println!(
                    "N = {}, R = {:.3} cm: r* = {:.3} +- {:.3} cm, eta* = {:.3} ({} configurations)",
                    p.n, p.radius, t.r_star, t.r_star_err, t.eta_star, p.configs
                );
            }
            if let Some(s) = &scaling {
                let err = s.exponent_err.map_or("n/a".to_string(), |e| format!("{e:.4}"));
                println!("r*^2 = {:.4} N^({:.4} +- {err})", s.prefactor, s.exponent);
            }
            println!("wrote {}", args.out.display());
        }
    }
    Ok(())
}
