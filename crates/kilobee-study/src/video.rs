//! Section 9: counting LEDs in camera frames. An emulated run is drawn as
//! the study's camera would film it (1920x1080, dark room, JPEG quality 75),
//! counted as `kilobee count` counts experiment footage (the same library
//! pipeline), and the counted fractions are set against the emulator's own.

use kilobee_plot::{Series, Style, lighten, state_colour};
use kilobee_run::record::{Pose, Wants};
use kilobee_run::run::run;
use kilobee_video::camera::{Arena, Camera};
use kilobee_video::count::{Config, FrameCount};
use kilobee_video::count_batch::{CountError, CountOptions, count_frames, find_region};
use kilobee_video::render::{RenderParams, Robot};
use kilobee_video::roi::RoiChoice;
use kilobee_video::source::RenderedFrames;
use kilobee_video::tally::Acceptance;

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
    let robots = per_window(&rep.trajectory, window, rep.series.len());
    let arena = Arena { radius: scenario.arena().radius(), bot_diameter: scenario.arena().bot_diameter() };
    let params = RenderParams::default();
    let camera = Camera::new(arena, params, QUALITY, scenario.seed()).map_err(frame_error)?;
    let counted = count_rendered(&camera, &robots)?;
    let acceptance = Acceptance::new(n as u32, 0).map_err(frame_error)?;
    let c = Comparison::of(&rep.series, &counted, acceptance);

    let (frames_n, accepted, exact, worst) = (counted.len(), c.accepted, c.exact, c.worst);
    let (wd, ht) = (params.width, params.height);
    out.csv(
        "9_counting",
        &format!("per window of one emulated run (N = {n}, symmetric discovery, lambda = {}): the emulator's fractions, the LEDs counted in its rendered frame ({wd}x{ht}, dark room, JPEG quality {QUALITY}), whether the frame was accepted (total = N) and the counted fractions", scenario.model().expect("the study's scenarios have a model").lambda()),
        &c.rows,
    )?;
    out.csv(
        "9_counting_error",
        &format!("counting error over the {frames_n} frames: {accepted} accepted, {exact} with every fraction exact; mean and largest absolute error of the counted fractions on accepted frames"),
        &c.error_rows(frames_n),
    )?;
    out.figure(
        "9_counting",
        &format!("fractions uncommitted (red), site 1 (green), site 2 (blue) per window: the emulator's own (lines) and counted from its rendered frames (dots, accepted frames); {exact} of {frames_n} frames exact, largest error {worst:.3}"),
        &figure("LEDs counted in rendered frames against the emulator", &format!("decision window ({window} loops)"), "fraction of robots", c.series()),
    )
}

/// The robots of each of `windows` windows, from poses recorded once a window.
fn per_window(trajectory: &[Pose], window: u64, windows: usize) -> Vec<Vec<Robot>> {
    let mut robots: Vec<Vec<Robot>> = vec![Vec::new(); windows];
    for p in trajectory {
        robots[(p.loop_index / window) as usize].push(Robot {
            id: p.robot,
            x: p.x,
            y: p.y,
            heading: p.heading,
            led: p.led,
        });
    }
    robots
}

/// Each window's frame filmed by `camera` and counted with the default
/// configuration in the arena circle found in the first frame.
fn count_rendered(camera: &Camera, robots: &[Vec<Robot>]) -> Result<Vec<FrameCount>, ReproduceError> {
    let frames = RenderedFrames::new(camera, robots);
    let roi = find_region(&frames, RoiChoice::Auto).map_err(frame_error)?;
    let no_overlay = |_, _| Ok::<(), CountError>(());
    count_frames(&frames, &Config::default(), &roi, &CountOptions::default(), &|_, _| {}, no_overlay)
        .map_err(frame_error)
}

fn frame_error(e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Shipped { file: "frame", message: e.to_string() }
}

/// The emulator's fractions against the counted ones, window by window.
struct Comparison {
    /// The rows of 9_counting.csv.
    rows: Rows,
    /// Per state: the emulator's fraction per window, and the counted one on accepted frames.
    lines: Vec<Vec<(f64, f64, f64)>>,
    dots: Vec<Vec<(f64, f64, f64)>>,
    accepted: usize,
    /// Frames with every fraction exact.
    exact: usize,
    worst: f64,
    /// Per state: the sum of absolute errors on accepted frames.
    abs_err: [f64; 3],
}

impl Comparison {
    fn of(series: &[Vec<f64>], counted: &[FrameCount], acceptance: Acceptance) -> Self {
        let mut c = Comparison {
            rows: Rows::new(&[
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
            ]),
            lines: vec![Vec::new(); 3],
            dots: vec![Vec::new(); 3],
            accepted: 0,
            exact: 0,
            worst: 0.0,
            abs_err: [0.0; 3],
        };
        let n = acceptance.n() as f64;
        for (w, (f, count)) in series.iter().zip(counted).enumerate() {
            let (k, ok) = (&count.counts, acceptance.accepts(count));
            let counted: Vec<f64> = (0..3).map(|j| k[j] as f64 / n).collect();
            let mut row = vec![w.into(), f[0].into(), f[1].into(), f[2].into()];
            row.extend(k.iter().map(|&x| (x as u64).into()));
            row.extend([(count.total() as u64).into(), (if ok { "true" } else { "false" }).into()]);
            row.extend(counted.iter().map(|&x| x.into()));
            c.rows.push(row);
            for j in 0..3 {
                c.lines[j].push((w as f64, f[j], 0.0));
                if ok {
                    c.dots[j].push((w as f64, counted[j], 0.0));
                    c.abs_err[j] += (counted[j] - f[j]).abs();
                    c.worst = c.worst.max((counted[j] - f[j]).abs());
                }
            }
            c.accepted += ok as usize;
            c.exact += (0..3).all(|j| counted[j] == f[j]) as usize;
        }
        c
    }

    /// The one row of 9_counting_error.csv.
    fn error_rows(&self, frames: usize) -> Rows {
        let mut err = Rows::new(&[
            "frames",
            "accepted",
            "exact",
            "mean_abs_error_f_0",
            "mean_abs_error_f_1",
            "mean_abs_error_f_2",
            "max_abs_error",
        ]);
        let per = |e: f64| if self.accepted > 0 { e / self.accepted as f64 } else { f64::NAN };
        err.push(vec![
            frames.into(),
            self.accepted.into(),
            self.exact.into(),
            per(self.abs_err[0]).into(),
            per(self.abs_err[1]).into(),
            per(self.abs_err[2]).into(),
            self.worst.into(),
        ]);
        err
    }

    /// The figure's lines (the emulator) and dots (counted).
    fn series(&self) -> Vec<Series> {
        let mut series = Vec::new();
        for j in 0..3 {
            series.push(
                Series::new(format!("f_{j}, emulator"), state_colour(j), self.lines[j].clone()).with_style(Style::Line),
            );
            series.push(
                Series::new(format!("f_{j}, counted"), lighten(state_colour(j), 0.3), self.dots[j].clone())
                    .with_style(Style::Points),
            );
        }
        series
    }
}
