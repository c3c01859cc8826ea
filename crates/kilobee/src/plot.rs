//! `kilobee plot`.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use kilobee_plot::figure_from_table;

use crate::bad;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ErrorBars {
    /// Standard deviation over replicates.
    Std,
    /// Standard error of the mean.
    Sem,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A sweep's points.csv (or any table with these columns).
    table: PathBuf,
    /// Column on the x axis, e.g. model.lambda.
    #[arg(long)]
    x: String,
    /// Quantities to draw: f_0,f_1,.. and/or consensus.
    #[arg(long, value_delimiter = ',', default_value = "f_0,f_1,f_2")]
    y: Vec<String>,
    /// Error bars.
    #[arg(long, value_enum, default_value_t = ErrorBars::Std)]
    err: ErrorBars,
    /// Keep rows where COLUMN equals VALUE (repeatable), e.g. --where level=quenched.
    #[arg(long = "where")]
    filters: Vec<String>,
    /// Output file stem: writes STEM.svg and STEM.png.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: PlotArgs) -> Result<()> {
    let file = args.table.display().to_string();
    let text =
        kilobee_format::input::read_to_string(&args.table).map_err(|e| bad(format!("cannot read {file}: {e}")))?;
    let filters = args
        .filters
        .iter()
        .map(|f| {
            f.split_once('=')
                .map(|(c, v)| (c.to_string(), v.to_string()))
                .ok_or_else(|| bad(format!("--where {f}: allowed COLUMN=VALUE")))
        })
        .collect::<Result<Vec<_>>>()?;
    let err = match args.err {
        ErrorBars::Std => "std",
        ErrorBars::Sem => "sem",
    };
    let fig = figure_from_table(&text, &args.x, &args.y, err, &filters).map_err(|e| bad(format!("{file}: {e}")))?;
    let (svg, png) = fig.save(&args.out)?;
    println!("wrote {} and {}", svg.display(), png.display());
    Ok(())
}
