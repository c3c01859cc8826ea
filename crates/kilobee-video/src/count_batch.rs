//! Counting many frames: in chunks, each chunk in parallel, the results in
//! frame order whatever the threads, overlays handed over as they are made.
//!
//! ```
//! use kilobee_video::camera::{Arena, Camera};
//! use kilobee_video::colour::Class;
//! use kilobee_video::count::Config;
//! use kilobee_video::count_batch::{CountError, CountOptions, count_frames, find_region};
//! use kilobee_video::render::{RenderParams, Robot};
//! use kilobee_video::roi::RoiChoice;
//! use kilobee_video::source::RenderedFrames;
//! use kilobee_video::tally::Acceptance;
//!
//! // Two frames of three robots, filmed as JPEG in memory.
//! let robot = |id: u32, led| Robot { id, x: -6.0 + 6.0 * id as f64, y: 0.0, heading: 0.0, led: Class::led(led) };
//! let robots = vec![
//!     vec![robot(0, Class::Red), robot(1, Class::Green), robot(2, Class::Green)],
//!     vec![robot(0, Class::Blue), robot(1, Class::Green), robot(2, Class::Blue)],
//! ];
//! let params = RenderParams { width: 640, height: 360, ..Default::default() };
//! let camera = Camera::new(Arena { radius: 20.0, bot_diameter: 3.3 }, params, 75, 7)?;
//! let frames = RenderedFrames::new(&camera, &robots);
//! let roi = find_region(&frames, RoiChoice::Auto)?;
//! let no_overlay = |_, _| Ok::<(), CountError>(());
//! let counted = count_frames(&frames, &Config::default(), &roi, &CountOptions::default(), &|_, _| {}, no_overlay)?;
//! assert_eq!(counted[0].counts, [1, 2, 0, 0]);
//! assert_eq!(counted[1].counts, [0, 1, 2, 0]);
//! assert!(counted.iter().all(|c| Acceptance::new(3, 0).unwrap().accepts(c)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use thiserror::Error;

use crate::count::{Config, Counter, FrameCount};
use crate::detect::DetectParams;
use crate::frames::{self, FrameError};
use crate::options::{OptionsError, check};
use crate::overlay::overlay;
use crate::roi::{Roi, RoiChoice};
use crate::scale::{self, ESTIMATE_FRAMES, LedScale};
use crate::source::FrameSource;

/// How frames are counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CountOptions {
    overlay_every: usize,
    chunk: usize,
}

impl Default for CountOptions {
    /// No overlays, chunks of 64 frames.
    fn default() -> Self {
        CountOptions { overlay_every: 0, chunk: 64 }
    }
}

impl CountOptions {
    /// An overlay of every `overlay_every`-th frame (0: none); `chunk` frames
    /// decoded at a time, so memory holds at most one chunk's images. Neither
    /// changes the counts.
    ///
    /// # Errors
    ///
    /// `chunk` below 1.
    pub fn new(overlay_every: usize, chunk: usize) -> Result<Self, OptionsError> {
        check("chunk", chunk, chunk >= 1, "an integer >= 1")?;
        Ok(CountOptions { overlay_every, chunk })
    }

    /// An overlay of every `overlay_every`-th frame (0: none), chunks of 64.
    pub fn with_overlays(overlay_every: usize) -> Self {
        CountOptions { overlay_every, ..Default::default() }
    }

    /// Whether frame `i` gets an overlay.
    fn overlays(&self, i: usize) -> bool {
        self.overlay_every > 0 && i.is_multiple_of(self.overlay_every)
    }
}

/// Why frames could not be counted.
#[derive(Debug, Error)]
pub enum CountError {
    /// A frame that cannot be read or decoded (the first, for the region).
    #[error(transparent)]
    Read(FrameError),
    /// An overlay that could not be encoded as PNG.
    #[error(transparent)]
    Overlay(image::ImageError),
    /// The source holds no frames.
    #[error("no frames to count")]
    NoFrames,
}

/// The region to count in: `choice`, or the arena circle found in the first
/// frame. The first frame is read either way, so an unreadable one is
/// reported before any counting.
///
/// # Errors
///
/// No frames, or the first one unreadable.
pub fn find_region<S: FrameSource + ?Sized>(source: &S, choice: RoiChoice) -> Result<Roi, CountError> {
    if source.is_empty() {
        return Err(CountError::NoFrames);
    }
    let first = source.read(0).map_err(CountError::Read)?;
    Ok(match choice {
        RoiChoice::Auto => Roi::detect(&first),
        RoiChoice::Fixed(r) => r,
    })
}

/// The LED scale of `source`, estimated from its first
/// [`ESTIMATE_FRAMES`] readable frames with the other settings of `params`
/// ([`scale::estimate`]); unreadable frames are passed over.
///
/// # Complexity
///
/// Reading and detecting twice in at most [`ESTIMATE_FRAMES`] frames.
pub fn estimate_scale<S: FrameSource + ?Sized>(source: &S, roi: &Roi, params: &DetectParams) -> LedScale {
    let frames: Vec<_> = (0..source.len().min(ESTIMATE_FRAMES)).filter_map(|i| source.read(i).ok()).collect();
    scale::estimate(&frames, roi, params)
}

/// Counts every frame of `source` in `roi`, results in frame order. A frame
/// that cannot be read (a truncated or corrupt file) is counted as
/// [`FrameCount::unreadable`] with the reason, and counting goes on. The
/// PNG overlay of every `overlay_every`-th frame goes to `on_overlay` (frame
/// number, bytes) as its chunk is done; `progress` hears (frames done, of
/// all) after each frame, from the worker threads.
///
/// # Errors
///
/// An overlay not encoded, or what `on_overlay` returns.
///
/// # Complexity
///
/// That of [`Counter::count`] per frame, spread over rayon's threads.
pub fn count_frames<S, E>(
    source: &S,
    config: &Config,
    roi: &Roi,
    options: &CountOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    mut on_overlay: impl FnMut(usize, Vec<u8>) -> Result<(), E>,
) -> Result<Vec<FrameCount>, E>
where
    S: FrameSource + ?Sized,
    E: From<CountError>,
{
    let total = source.len();
    let done = AtomicUsize::new(0);
    let mut counted = Vec::with_capacity(total);
    for start in (0..total).step_by(options.chunk) {
        let chunk: Vec<(FrameCount, Option<Vec<u8>>)> = (start..(start + options.chunk).min(total))
            .into_par_iter()
            .map_init(
                || Counter::new(config),
                |counter, i| {
                    // A damaged frame is that frame's rejection, not the run's end.
                    let img = match source.read(i) {
                        Ok(img) => img,
                        Err(e) => {
                            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                            return Ok((FrameCount::unreadable(e.to_string()), None));
                        }
                    };
                    let count = counter.count(&img, roi);
                    let o = if options.overlays(i) {
                        let drawn = overlay(&img, &count, roi, config.detect.led_size, &format!("window {i}"));
                        Some(frames::png(&drawn).map_err(CountError::Overlay)?)
                    } else {
                        None
                    };
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    Ok((count, o))
                },
            )
            .collect::<Result<_, CountError>>()?;
        for (i, (count, o)) in (start..).zip(chunk) {
            if let Some(bytes) = o {
                on_overlay(i, bytes)?;
            }
            counted.push(count);
        }
    }
    Ok(counted)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_of_at_least_one() {
        assert_eq!(CountOptions::new(0, 0).unwrap_err().to_string(), "chunk = 0: allowed an integer >= 1");
        assert!(CountOptions::new(10, 1).is_ok());
        assert!(!CountOptions::default().overlays(0));
        assert_eq!(CountOptions::with_overlays(5), CountOptions::new(5, 64).unwrap());
        let every_third = CountOptions::new(3, 8).unwrap();
        assert!(every_third.overlays(0) && every_third.overlays(6) && !every_third.overlays(7));
    }
}
