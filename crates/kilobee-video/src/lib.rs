#![warn(missing_docs)]
//! LED colours of Kilobots in camera frames.
//!
//! With real robots the swarm's state is read from video: one frame per
//! decision window, each robot's LED counted by colour (red uncommitted,
//! green site 1, blue site 2). This crate counts them and draws synthetic
//! frames of emulated runs to test the counting against.
//!
//! - [`detect`]: LED blobs in a frame, dark room or lights on, touching
//!   robots split at their peaks.
//! - [`colour`]: classes and hue thresholds; [`calibrate`] proposes
//!   thresholds from the blobs of a few frames.
//! - [`count`]: blobs classified and counted, with the [`count::Config`] a
//!   TOML file gives.
//! - [`roi`]: the arena circle, found or given.
//! - [`overlay`]: copies of frames with every detection circled, to check by eye.
//! - [`render`] and [`trajectory`]: synthetic frames from a recorded run.
//! - [`frames`]: PNG and JPEG files, and video through ffmpeg.
//!
//! The pipelines `kilobee count`, `kilobee render` and the study run:
//!
//! - [`source`]: frames to count ([`source::FrameSource`]): files, a video's
//!   frames extracted by ffmpeg, or robots filmed in memory.
//! - [`count_batch`]: the region from the first frame, then every frame
//!   counted in chunks in parallel, in frame order, overlays handed over.
//! - [`tally`]: accepted frames, counts.csv rows, the lighting class, summary.json.
//! - [`camera`]: a [`camera::Camera`] draws and encodes frames of an arena.
//! - [`render_batch`]: a trajectory's chosen loops drawn in batches, with
//!   their truth.csv rows.
//! - [`options`]: the [`options::OptionsError`] of every validated
//!   constructor (field, value, what is allowed).
//!
//! They report progress through callbacks and return typed errors; the
//! caller writes the files and prints.
//!
//! # Example
//!
//! ```
//! use kilobee_video::colour::Class;
//! use kilobee_video::count::{Config, Counter};
//! use kilobee_video::render::{RenderParams, Robot, Scene, render};
//! use kilobee_video::roi::Roi;
//!
//! let robots: Vec<Robot> = (0..6)
//!     .map(|i| Robot {
//!         id: i,
//!         x: -10.0 + 4.0 * i as f64,
//!         y: 0.0,
//!         heading: 0.0,
//!         led: [Class::Red, Class::Green, Class::Blue][i as usize % 3].led(),
//!     })
//!     .collect();
//! let scene = Scene { arena_radius: 20.0, bot_diameter: 3.3, robots: &robots };
//! let frame = render(&scene, &RenderParams { width: 640, height: 360, ..Default::default() }, 7, 0);
//! let count = Counter::new(&Config::default()).count(&frame, &Roi::Full);
//! assert_eq!(count.counts, [2, 2, 2, 0]);
//! ```

pub mod calibrate;
pub mod camera;
pub mod colour;
pub mod count;
pub mod count_batch;
pub mod detect;
pub mod frames;
pub mod options;
pub mod overlay;
pub mod render;
pub mod render_batch;
pub mod roi;
pub mod source;
pub mod tally;
/// `trajectory.csv` read frame by frame (the file and its reader live in kilobee-format).
pub use kilobee_format::trajectory;
