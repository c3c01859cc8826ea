//! Frames of a recorded run: every chosen loop of its `trajectory.csv`
//! drawn by a [`Camera`], in batches drawn in parallel and handed over in
//! order with what a perfect counter sees (the rows of truth.csv).

use std::io::BufRead;
use std::path::Path;

use rayon::prelude::*;
use thiserror::Error;

use crate::camera::Camera;
use crate::frames::{self, FrameError};
use crate::options::{OptionsError, check};
use crate::trajectory::{Frame, TrajectoryError, for_each_frame};

/// The header of truth.csv: what a perfect counter sees.
pub use kilobee_format::columns::TRUTH_HEADER;

/// Frames per second of the video the frames are assembled into.
pub const VIDEO_FPS: f64 = 25.0;

/// Frames drawn at a time: memory holds at most one batch's frames.
const BATCH: usize = 64;

/// Which recorded loops are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderOptions {
    every: u64,
    recorded_every: u64,
    replicate: u64,
    replicates: Option<u64>,
}

impl RenderOptions {
    /// A frame every `every` loops of `replicate`, from a trajectory recorded
    /// every `recorded_every` loops.
    ///
    /// # Errors
    ///
    /// `every` zero or not a multiple of `recorded_every`.
    pub fn new(every: u64, recorded_every: u64, replicate: u64) -> Result<Self, OptionsError> {
        check(
            "every",
            every,
            every != 0 && every.is_multiple_of(recorded_every),
            format!("a multiple of the run's record.trajectory_every = {recorded_every}"),
        )?;
        Ok(RenderOptions { every, recorded_every, replicate, replicates: None })
    }

    /// The same, for a run of `replicates` replicates: the one drawn must be
    /// one of them, and a trajectory row of any other is refused as stray.
    ///
    /// # Errors
    ///
    /// The replicate drawn not below `replicates`.
    pub fn with_replicates(self, replicates: u64) -> Result<Self, OptionsError> {
        let allowed = format!("[0, {}] (the run's replicates = {replicates})", replicates.saturating_sub(1));
        check("replicate", self.replicate, self.replicate < replicates, allowed)?;
        Ok(RenderOptions { replicates: Some(replicates), ..self })
    }

    /// Refuses frame `f` when it cannot belong to the run: a replicate the
    /// run does not have, or a loop of the drawn replicate off the recorded
    /// grid (`recorded_every` apart, following `last`).
    fn check(&self, f: &Frame, last: Option<u64>, file: &str) -> Result<(), TrajectoryError> {
        let row = |message: String| TrajectoryError::Row { file: file.into(), line: f.line, message };
        if let Some(n) = self.replicates
            && f.replicate >= n
        {
            return Err(row(format!(
                "replicate {}: allowed [0, {}], the run's replicates = {n}",
                f.replicate,
                n.saturating_sub(1)
            )));
        }
        if f.replicate != self.replicate {
            return Ok(());
        }
        let grid = self.recorded_every;
        if !f.loop_index.is_multiple_of(grid) {
            return Err(row(format!(
                "loop {} of replicate {}: allowed a multiple of record.trajectory_every = {grid}",
                f.loop_index, f.replicate
            )));
        }
        match last {
            Some(l) if f.loop_index != l + grid => Err(row(format!(
                "loop {} after loop {l} of replicate {}: allowed {}, one frame every record.trajectory_every = {grid} loops",
                f.loop_index,
                f.replicate,
                l + grid
            ))),
            _ => Ok(()),
        }
    }
}

/// One frame drawn: its file's name and bytes, and its truth.csv row.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFrame {
    /// The frame's number (the window in truth.csv), from 0.
    pub index: u64,
    /// `frame_NNNNNN.EXT`.
    pub name: String,
    /// The recorded loop it shows.
    pub loop_index: u64,
    /// LEDs drawn: red, green, blue, white.
    pub counts: [u32; 4],
    /// The encoded frame (PNG or JPEG, as the camera stores it).
    pub bytes: Vec<u8>,
}

impl RenderedFrame {
    /// LEDs drawn, of every class (the robots whose LED is on).
    pub fn total(&self) -> u32 {
        self.counts.iter().sum()
    }
}

/// Why a run's frames could not be drawn.
#[derive(Debug, Error)]
pub enum RenderError {
    /// The trajectory could not be read (header, row or I/O).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// A frame could not be encoded.
    #[error(transparent)]
    Encode(image::ImageError),
    /// The trajectory has no row of the chosen replicate.
    #[error("replicate {replicate}: not in {file}")]
    NoReplicate {
        /// The replicate asked for.
        replicate: u64,
        /// The trajectory, as named by the caller.
        file: String,
    },
}

/// The file name of frame `index`.
pub fn frame_name(index: u64, ext: &str) -> String {
    format!("frame_{index:06}.{ext}")
}

/// Draws the chosen frames of `reader` (a trajectory.csv, named `file` in
/// errors) and hands each to `on_frame` in order; `progress` hears the
/// frames done so far. Returns how many were drawn.
///
/// # Errors
///
/// A [`RenderError`] (a bad trajectory, an encoder failure, the replicate
/// absent), or what `on_frame` returns. Besides what the trajectory reader
/// checks (rows grouped by replicate, loops in order, one row per robot and
/// frame), a row of a replicate the run does not have
/// ([`RenderOptions::with_replicates`]) and a loop of the drawn replicate
/// off the recorded grid are refused with their line.
///
/// # Complexity
///
/// That of [`Camera::encode`] per frame, spread over rayon's threads.
pub fn render_trajectory<R: BufRead, E: From<RenderError>>(
    reader: R,
    file: &str,
    options: &RenderOptions,
    camera: &Camera,
    progress: &dyn Fn(u64),
    on_frame: impl FnMut(RenderedFrame) -> Result<(), E>,
) -> Result<u64, E> {
    let mut batch = Batch { camera, frames: Vec::new(), written: 0, progress, on_frame };
    let mut last = None;
    // Every replicate is read, so that rows out of place anywhere are refused.
    let read = for_each_frame::<_, Failure<E>>(reader, file, None, |f| {
        options.check(&f, last, file)?;
        if f.replicate != options.replicate {
            return Ok(());
        }
        last = Some(f.loop_index);
        if f.loop_index.is_multiple_of(options.every) {
            batch.frames.push(f);
            if batch.frames.len() == BATCH {
                batch.flush()?;
            }
        }
        Ok(())
    })
    .and_then(|()| batch.flush());
    match read {
        Ok(()) if last.is_none() => {
            Err(RenderError::NoReplicate { replicate: options.replicate, file: file.into() }.into())
        }
        Ok(()) => Ok(batch.written),
        Err(Failure::Render(e)) => Err(e.into()),
        Err(Failure::Sink(e)) => Err(e),
    }
}

/// Assembles the frames `camera` wrote into `dir` into an H.264 video at
/// [`VIDEO_FPS`].
///
/// # Errors
///
/// [`FrameError::NoFfmpeg`] or ffmpeg's own error.
pub fn assemble_video(dir: &Path, camera: &Camera, video: &Path) -> Result<(), FrameError> {
    frames::assemble(dir, camera.ext(), VIDEO_FPS, video)
}

/// The renderer's own failure, or the sink's.
enum Failure<E> {
    Render(RenderError),
    Sink(E),
}

impl<E> From<TrajectoryError> for Failure<E> {
    fn from(e: TrajectoryError) -> Self {
        Failure::Render(e.into())
    }
}

/// Frames waiting to be drawn, and where they go.
struct Batch<'a, F> {
    camera: &'a Camera,
    frames: Vec<Frame>,
    written: u64,
    progress: &'a dyn Fn(u64),
    on_frame: F,
}

impl<F> Batch<'_, F> {
    fn flush<E>(&mut self) -> Result<(), Failure<E>>
    where
        F: FnMut(RenderedFrame) -> Result<(), E>,
    {
        let first = self.written;
        let encoded: Vec<_> =
            self.frames.par_iter().enumerate().map(|(i, f)| self.camera.encode(&f.robots, first + i as u64)).collect();
        for (f, bytes) in self.frames.drain(..).zip(encoded) {
            let bytes = bytes.map_err(|e| Failure::Render(RenderError::Encode(e)))?;
            let frame = RenderedFrame {
                index: self.written,
                name: frame_name(self.written, self.camera.ext()),
                loop_index: f.loop_index,
                counts: self.camera.scene(&f.robots).counts(),
                bytes,
            };
            (self.on_frame)(frame).map_err(Failure::Sink)?;
            self.written += 1;
            (self.progress)(self.written);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Arena;
    use crate::render::RenderParams;

    const TRAJECTORY: &str = "replicate,loop,robot,x,y,heading,led\n\
        0,0,0,0.0,0.0,0.0,red\n0,0,1,5.0,0.0,0.0,off\n\
        0,400,0,0.0,1.0,0.0,red\n0,400,1,5.0,1.0,0.0,green\n\
        0,800,0,0.0,2.0,0.0,blue\n0,800,1,5.0,2.0,0.0,green\n";

    fn camera() -> Camera {
        let p = RenderParams { width: 64, height: 48, ..Default::default() };
        Camera::new(Arena { radius: 20.0, bot_diameter: 3.3 }, p, 0, 1).unwrap()
    }

    #[test]
    fn every_must_be_a_multiple_of_the_recording() {
        assert!(RenderOptions::new(800, 400, 0).is_ok());
        let e = RenderOptions::new(600, 400, 0).unwrap_err();
        assert_eq!(e.as_flag(), "--every = 600: allowed a multiple of the run's record.trajectory_every = 400");
        assert_eq!(RenderOptions::new(0, 400, 0).unwrap_err().field, "every");
    }

    #[test]
    fn chosen_loops_in_order_with_their_truth() {
        let mut got = Vec::new();
        let done = std::cell::Cell::new(0);
        let n = render_trajectory::<_, RenderError>(
            TRAJECTORY.as_bytes(),
            "t.csv",
            &RenderOptions::new(800, 400, 0).unwrap(),
            &camera(),
            &|k| done.set(k),
            |f| {
                got.push((f.index, f.name.clone(), f.loop_index, f.counts, f.total()));
                Ok(())
            },
        )
        .unwrap();
        assert_eq!((n, done.get()), (2, 2));
        assert_eq!(
            got,
            vec![
                (0, "frame_000000.png".into(), 0, [1, 0, 0, 0], 1),
                (1, "frame_000001.png".into(), 800, [0, 1, 1, 0], 2)
            ]
        );
    }

    #[test]
    fn stray_replicates_and_loops_off_the_grid_are_refused() {
        let cam = camera();
        let opts = RenderOptions::new(400, 400, 0).unwrap().with_replicates(1).unwrap();
        let draw = |text: String| {
            render_trajectory::<_, RenderError>(text.as_bytes(), "t.csv", &opts, &cam, &|_| {}, |_| Ok(()))
                .map_err(|e| e.to_string())
        };
        assert_eq!(draw(TRAJECTORY.to_string()), Ok(3));
        let stray = format!("{TRAJECTORY}1,0,0,0.0,0.0,0.0,red\n");
        assert_eq!(draw(stray), Err("t.csv:8: replicate 1: allowed [0, 0], the run's replicates = 1".into()));
        let inside = TRAJECTORY.replace("0,400,1,", "1,400,1,");
        assert!(draw(inside).unwrap_err().starts_with("t.csv:5: replicate 1: allowed [0, 0]"));
        let odd = format!("{TRAJECTORY}0,1000,0,0.0,2.0,0.0,blue\n");
        assert_eq!(
            draw(odd),
            Err("t.csv:8: loop 1000 of replicate 0: allowed a multiple of record.trajectory_every = 400".into())
        );
        let gap = format!("{TRAJECTORY}0,2000,0,0.0,2.0,0.0,blue\n");
        assert!(draw(gap).unwrap_err().starts_with("t.csv:8: loop 2000 after loop 800 of replicate 0: allowed 1200"));
        assert_eq!(
            RenderOptions::new(400, 400, 2).unwrap().with_replicates(2).unwrap_err().as_flag(),
            "--replicate = 2: allowed [0, 1] (the run's replicates = 2)"
        );
    }

    #[test]
    fn an_absent_replicate_and_a_sink_error_are_told_apart() {
        let cam = camera();
        let e = render_trajectory::<_, RenderError>(
            TRAJECTORY.as_bytes(),
            "t.csv",
            &RenderOptions::new(400, 400, 3).unwrap(),
            &cam,
            &|_| {},
            |_| Ok(()),
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "replicate 3: not in t.csv");
        #[derive(Debug)]
        enum Sink {
            Full,
            Render(RenderError),
        }
        impl From<RenderError> for Sink {
            fn from(e: RenderError) -> Self {
                Sink::Render(e)
            }
        }
        let opts = RenderOptions::new(400, 400, 0).unwrap();
        let e = render_trajectory(TRAJECTORY.as_bytes(), "t.csv", &opts, &cam, &|_| {}, |_| Err(Sink::Full));
        assert!(matches!(e, Err(Sink::Full)), "{e:?}");
        let bad = "replicate,loop,robot,x,y,heading,led\n0,0,0,1.0,2.0,0.5,purple\n";
        let e = render_trajectory(bad.as_bytes(), "t.csv", &opts, &cam, &|_| {}, |_| Ok::<(), Sink>(()));
        assert!(matches!(e, Err(Sink::Render(RenderError::Trajectory(_)))), "{e:?}");
    }
}
