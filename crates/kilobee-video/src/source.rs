//! Where the frames to count come from: image files, a video through ffmpeg
//! (its frames extracted to a folder removed afterwards), or a camera
//! drawing robots in memory.

use std::path::{Path, PathBuf};

use image::RgbImage;
use thiserror::Error;

use crate::camera::Camera;
use crate::frames::{self, FrameError};
use crate::options::{OptionsError, check};
use crate::render::Robot;

/// Frames in window order, read one at a time (from any thread).
pub trait FrameSource: Sync {
    /// Number of frames (windows).
    fn len(&self) -> usize;

    /// Whether there are no frames.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `i`'s name in counts.csv.
    fn name(&self, i: usize) -> String;

    /// Frame `i` (`i < len()`).
    ///
    /// # Errors
    ///
    /// When the frame cannot be read or decoded.
    fn read(&self, i: usize) -> Result<RgbImage, FrameError>;
}

/// PNG or JPEG files, each named by its file name.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFiles {
    paths: Vec<PathBuf>,
}

impl FrameFiles {
    /// The files `paths`, counted in the order given (one window each).
    pub fn new(paths: Vec<PathBuf>) -> Self {
        FrameFiles { paths }
    }
}

impl FrameSource for FrameFiles {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn name(&self, i: usize) -> String {
        let p = &self.paths[i];
        p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned())
    }

    fn read(&self, i: usize) -> Result<RgbImage, FrameError> {
        frames::read(&self.paths[i])
    }
}

/// Which frames of a video are counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoOptions {
    every: u64,
    start: f64,
}

impl VideoOptions {
    /// One frame every `every` from `start` seconds on.
    ///
    /// # Errors
    ///
    /// `every` below 1, or `start` negative or not finite.
    pub fn new(every: u64, start: f64) -> Result<Self, OptionsError> {
        check("every", every, every >= 1, "an integer >= 1")?;
        check("start", start, start.is_finite() && start >= 0.0, "seconds >= 0")?;
        Ok(VideoOptions { every, start })
    }
}

/// Why frames could not be taken from a video.
#[derive(Debug, Error)]
pub enum VideoError {
    /// The video file (the value) does not exist.
    #[error("{}: no such file", .0.display())]
    NoSuchFile(PathBuf),
    /// ffmpeg is not installed ([`FrameError::NoFfmpeg`]).
    #[error(transparent)]
    Unavailable(FrameError),
    /// The hidden folder for the extracted frames could not be created.
    #[error("creating {}", dir.display())]
    TempDir {
        /// The folder.
        dir: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// ffmpeg's own failure, or the folder of its frames unreadable.
    #[error(transparent)]
    Extract(FrameError),
    /// ffmpeg extracted no frame: the video has none after `start`.
    #[error("{}: no frames after {start} s", video.display())]
    NoFrames {
        /// The video.
        video: PathBuf,
        /// The start time asked for, seconds.
        start: f64,
    },
}

/// Frames extracted from a video by ffmpeg into a hidden folder, removed
/// when this is dropped. Frame `i` is named by its number in the video
/// after the start, `i * every`.
#[derive(Debug)]
pub struct VideoFrames {
    files: Vec<PathBuf>,
    every: u64,
    _dir: TempDir,
}

impl VideoFrames {
    /// Extracts the frames of `video` into `.kilobee-frames-PID` inside
    /// `beside` (or beside it, when it does not exist yet).
    ///
    /// # Errors
    ///
    /// In this order: no such video, no ffmpeg, the folder, ffmpeg's failure,
    /// no frames after the start.
    pub fn extract(video: &Path, options: &VideoOptions, beside: &Path) -> Result<Self, VideoError> {
        if !video.exists() {
            return Err(VideoError::NoSuchFile(video.to_path_buf()));
        }
        frames::ffmpeg_available().map_err(VideoError::Unavailable)?;
        let dir = TempDir::new(beside)?;
        let files = frames::extract(video, options.every, options.start, &dir.0).map_err(VideoError::Extract)?;
        if files.is_empty() {
            return Err(VideoError::NoFrames { video: video.to_path_buf(), start: options.start });
        }
        Ok(VideoFrames { files, every: options.every, _dir: dir })
    }
}

impl FrameSource for VideoFrames {
    fn len(&self) -> usize {
        self.files.len()
    }

    fn name(&self, i: usize) -> String {
        (i as u64 * self.every).to_string()
    }

    fn read(&self, i: usize) -> Result<RgbImage, FrameError> {
        frames::read(&self.files[i])
    }
}

/// A folder removed when dropped.
#[derive(Debug)]
struct TempDir(PathBuf);

impl TempDir {
    fn new(beside: &Path) -> Result<TempDir, VideoError> {
        let parent = if beside.exists() {
            beside.to_path_buf()
        } else {
            beside.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        };
        let parent = if parent.as_os_str().is_empty() { PathBuf::from(".") } else { parent };
        let dir = parent.join(format!(".kilobee-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|source| VideoError::TempDir { dir: dir.clone(), source })?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Robots filmed by a camera in memory, frame `i` drawn as frame number `i`
/// and read back through its encoding: footage of an emulated run without
/// files. Frames are named by their number.
#[derive(Debug, Clone, Copy)]
pub struct RenderedFrames<'a> {
    camera: &'a Camera,
    robots: &'a [Vec<Robot>],
}

impl<'a> RenderedFrames<'a> {
    /// `robots[i]`: the robots of frame `i`.
    pub fn new(camera: &'a Camera, robots: &'a [Vec<Robot>]) -> Self {
        RenderedFrames { camera, robots }
    }
}

impl FrameSource for RenderedFrames<'_> {
    fn len(&self) -> usize {
        self.robots.len()
    }

    fn name(&self, i: usize) -> String {
        i.to_string()
    }

    fn read(&self, i: usize) -> Result<RgbImage, FrameError> {
        self.camera
            .film(&self.robots[i], i as u64)
            .map_err(|source| FrameError::Image { path: format!("frame {i}"), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn video_options_name_the_bad_field() {
        assert!(VideoOptions::new(206, 0.0).is_ok());
        assert_eq!(VideoOptions::new(0, 0.0).unwrap_err().as_flag(), "--every = 0: allowed an integer >= 1");
        assert_eq!(VideoOptions::new(5, -1.0).unwrap_err().to_string(), "start = -1: allowed seconds >= 0");
        assert_eq!(VideoOptions::new(5, f64::NAN).unwrap_err().field, "start");
    }

    #[test]
    fn files_are_named_by_file_name() {
        let files = FrameFiles::new(vec![PathBuf::from("a/b/frame_000001.png"), PathBuf::from("c.jpg")]);
        assert_eq!((files.len(), files.name(0), files.name(1)), (2, "frame_000001.png".into(), "c.jpg".into()));
        let e = files.read(1).unwrap_err();
        assert!(e.to_string().starts_with("c.jpg: "), "{e}");
    }

    #[test]
    fn a_missing_video_is_named_before_ffmpeg_is_looked_for() {
        let e = VideoFrames::extract(Path::new("no/such.mp4"), &VideoOptions::new(5, 0.0).unwrap(), Path::new("."))
            .unwrap_err();
        assert_eq!(e.to_string(), "no/such.mp4: no such file");
    }
}
