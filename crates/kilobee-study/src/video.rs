//! Section 9: counting LEDs in camera frames. An emulated run is drawn as
//! the study's camera would film it (1920x1080, dark room, JPEG quality 75),
//! counted as `kilobee count` counts experiment footage, and the counted
//! fractions are set against the emulator's own.

use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_run::record::Wants;
use kilobee_run::run::run;
use kilobee_video::colour::Class;
use kilobee_video::count::{Config, Counter};
use kilobee_video::frames;
use kilobee_video::render::{RenderParams, Robot, Scene, render};
use kilobee_video::roi::Roi;
use rayon::prelude::*;

use super::{Out, ReproduceError, Rows, Study, figure, int};

/// JPEG quality of the rendered frames (the study's footage is heavily compressed).
const QUALITY: u8 = 75;

pub(crate) fn counting(out: &mut Out, study: Study) -> Result<(), ReproduceError> {
    let scenario = study.scenario("scenarios/kilobots-symmetric.toml", &[("replicates", int(1))], 9_000)?;
    let window = scenario.kilobots().decision.window;
    let scenario = scenario.edit([("record.trajectory_every", int(window))])?;
    let result = run(&scenario, Wants { trajectory: true, ..Wants::default() }, &|| {})?;
    let rep = &result.replicates[0];
    let n = scenario.swarm().n();
    let mut robots: Vec<Vec<Robot>> = vec![Vec::new(); rep.series.len()];
    for p in &rep.trajectory {
        robots[(p.loop_index / window) as usize].push(Robot {
            id: p.robot,
            x: p.x,
            y: p.y,
            heading: p.heading,
            led: Class::of_led(p.led),
        });
    }
    let (radius, d) = (scenario.arena().radius(), scenario.arena().bot_diameter());
    let params = RenderParams::default();
    let config = Config::default();
    let encode = |k: usize| -> Result<kilobee_video::frames::RgbImage, ReproduceError> {
        let img = render(
            &Scene { arena_radius: radius, bot_diameter: d, robots: &robots[k] },
            &params,
            scenario.seed(),
            k as u64,
        );
        let jpeg = frames::jpeg(&img, QUALITY)
            .map_err(|e| ReproduceError::Shipped { file: "frame", message: e.to_string() })?;
        frames::decode(&jpeg).map_err(|e| ReproduceError::Shipped { file: "frame", message: e.to_string() })
    };
    let roi = Roi::detect(&encode(0)?);
    let counts: Vec<[u32; 4]> = (0..robots.len())
        .into_par_iter()
        .map_init(|| Counter::new(&config), |c, k| Ok(c.count(&encode(k)?, &roi).counts))
        .collect::<Result<_, ReproduceError>>()?;

    let mut rows = Rows::new(&[
        "window",
        "f_0_emulated",
        "f_1_emulated",
        "f_2_emulated",
        "red",
        "green",
        "blue",
        "white",
        "total",
        "accepted",
        "f_0_counted",
        "f_1_counted",
        "f_2_counted",
    ]);
    let mut lines = vec![Vec::new(); 3];
    let mut dots = vec![Vec::new(); 3];
    let (mut accepted, mut exact, mut worst) = (0usize, 0usize, 0.0f64);
    let mut abs_err = [0.0f64; 3];
    for (w, (f, c)) in rep.series.iter().zip(&counts).enumerate() {
        let total: u32 = c.iter().sum();
        let ok = total as u64 == n;
        let counted: Vec<f64> = (0..3).map(|j| c[j] as f64 / n as f64).collect();
        let mut row = vec![w.into(), f[0].into(), f[1].into(), f[2].into()];
        row.extend(c.iter().map(|&x| (x as u64).into()));
        row.extend([(total as u64).into(), (if ok { "true" } else { "false" }).into()]);
        row.extend(counted.iter().map(|&x| x.into()));
        rows.push(row);
        for j in 0..3 {
            lines[j].push((w as f64, f[j], 0.0));
            if ok {
                dots[j].push((w as f64, counted[j], 0.0));
                abs_err[j] += (counted[j] - f[j]).abs();
                worst = worst.max((counted[j] - f[j]).abs());
            }
        }
        accepted += ok as usize;
        exact += (0..3).all(|j| counted[j] == f[j]) as usize;
    }
    let frames_n = counts.len();
    let (wd, ht) = (params.width, params.height);
    out.csv(
        "9_counting",
        &format!("per window of one emulated run (N = {n}, symmetric discovery, lambda = {}): the emulator's fractions, the LEDs counted in its rendered frame ({wd}x{ht}, dark room, JPEG quality {QUALITY}), whether the frame was accepted (total = N) and the counted fractions", scenario.model().lambda()),
        &rows,
    )?;
    let mut err = Rows::new(&[
        "frames",
        "accepted",
        "exact",
        "mean_abs_error_f_0",
        "mean_abs_error_f_1",
        "mean_abs_error_f_2",
        "max_abs_error",
    ]);
    let per = |e: f64| if accepted > 0 { e / accepted as f64 } else { f64::NAN };
    err.push(vec![
        frames_n.into(),
        accepted.into(),
        exact.into(),
        per(abs_err[0]).into(),
        per(abs_err[1]).into(),
        per(abs_err[2]).into(),
        worst.into(),
    ]);
    out.csv(
        "9_counting_error",
        &format!("counting error over the {frames_n} frames: {accepted} accepted, {exact} with every fraction exact; mean and largest absolute error of the counted fractions on accepted frames"),
        &err,
    )?;
    let mut series = Vec::new();
    for j in 0..3 {
        series.push(Series::new(format!("f_{j}, emulator"), state_colour(j), lines[j].clone()).with_style(Style::Line));
        series.push(
            Series::new(format!("f_{j}, counted"), lighten(state_colour(j), 0.3), dots[j].clone())
                .with_style(Style::Points),
        );
    }
    out.figure(
        "9_counting",
        &format!("fractions uncommitted (red), site 1 (green), site 2 (blue) per window: the emulator's own (lines) and counted from its rendered frames (dots, accepted frames); {exact} of {frames_n} frames exact, largest error {worst:.3}"),
        &figure("LEDs counted in rendered frames against the emulator", &format!("decision window ({window} loops)"), "fraction of robots", series),
    )
}
