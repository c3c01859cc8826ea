//! Frames in and out: PNG and JPEG files, and video through ffmpeg when it
//! is installed (kilobee does not decode video itself).

use std::path::{Path, PathBuf};
use std::process::Command;

pub use image::{Rgb, RgbImage};
use thiserror::Error;

/// Why frames could not be read or written.
#[derive(Debug, Error)]
pub enum FrameError {
    /// A frame file that could not be decoded as an image.
    #[error("{path}: {source}")]
    Image {
        /// The frame file.
        path: String,
        /// The decoder's error.
        source: image::ImageError,
    },
    /// A JPEG frame whose end is missing (no end-of-image marker near its
    /// end): its decoder would fill the missing part with grey.
    #[error("{path}: a truncated JPEG (no end-of-image marker): the file is cut short")]
    Truncated {
        /// The frame file.
        path: String,
    },
    /// `ffmpeg` is not on the PATH (needed for video only).
    #[error(
        "ffmpeg not found: install it (Debian: apt-get install ffmpeg), or extract the frames yourself and pass them as FRAME..."
    )]
    NoFfmpeg,
    /// `ffmpeg` ran and failed.
    #[error("ffmpeg failed on {path}: {message}")]
    Ffmpeg {
        /// The video read or written.
        path: String,
        /// The last line ffmpeg wrote to stderr.
        message: String,
    },
    /// A file or directory could not be opened, read or listed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory (`ffmpeg` when it could not be started).
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Reads a PNG or JPEG frame as 8-bit RGB.
///
/// # Errors
///
/// When the file cannot be read or decoded.
pub fn read(path: &Path) -> Result<RgbImage, FrameError> {
    let shown = || path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| FrameError::Io { path: shown(), source: e })?;
    if is_truncated_jpeg(&bytes) {
        return Err(FrameError::Truncated { path: shown() });
    }
    decode(&bytes).map_err(|source| FrameError::Image { path: shown(), source })
}

/// Whether `bytes` start as a JPEG and lack its end-of-image marker
/// (`FF D9`) in their last KiB. The marker cannot occur in the compressed
/// data (a data byte `FF` is followed by `00`), so a file cut short ends
/// without it; an embedded thumbnail's marker lies near the start.
fn is_truncated_jpeg(bytes: &[u8]) -> bool {
    if !bytes.starts_with(&[0xFF, 0xD8]) {
        return false;
    }
    let tail = &bytes[bytes.len().saturating_sub(1024)..];
    !tail.windows(2).any(|w| w == [0xFF, 0xD9])
}

/// Decodes a PNG or JPEG frame held in memory.
///
/// # Errors
///
/// When the bytes are not an image.
pub fn decode(bytes: &[u8]) -> Result<RgbImage, image::ImageError> {
    Ok(image::load_from_memory(bytes)?.into_rgb8())
}

/// `img` as PNG bytes.
///
/// # Errors
///
/// The encoder's error (it fails only on an invalid image).
pub fn png(img: &RgbImage) -> Result<Vec<u8>, image::ImageError> {
    let mut bytes = Vec::new();
    img.write_with_encoder(image::codecs::png::PngEncoder::new(&mut bytes))?;
    Ok(bytes)
}

/// `img` as a JPEG of the given quality (1-100).
///
/// # Errors
///
/// The encoder's error (it fails only on an invalid image).
pub fn jpeg(img: &RgbImage, quality: u8) -> Result<Vec<u8>, image::ImageError> {
    let mut bytes = Vec::new();
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality.clamp(1, 100));
    img.write_with_encoder(enc)?;
    Ok(bytes)
}

/// Whether `ffmpeg` runs.
///
/// # Errors
///
/// [`FrameError::NoFfmpeg`] when it is not on the PATH.
pub fn ffmpeg_available() -> Result<(), FrameError> {
    match Command::new("ffmpeg").arg("-version").output() {
        Ok(o) if o.status.success() => Ok(()),
        _ => Err(FrameError::NoFfmpeg),
    }
}

fn run_ffmpeg(args: &[&str], path: &Path) -> Result<(), FrameError> {
    let out =
        Command::new("ffmpeg").args(["-nostdin", "-loglevel", "error", "-y"]).args(args).output().map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                FrameError::NoFfmpeg
            } else {
                FrameError::Io { path: "ffmpeg".into(), source: e }
            }
        })?;
    if out.status.success() {
        Ok(())
    } else {
        let message = String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("no message").to_string();
        Err(FrameError::Ffmpeg { path: path.display().to_string(), message })
    }
}

/// Extracts every `every`-th frame of `video` from `start` seconds on into
/// `dir` as PNG files `000000.png`, `000001.png`, ... and returns their paths
/// in order. Frame `i` of the output is frame `i * every` after `start`.
///
/// # Errors
///
/// [`FrameError::NoFfmpeg`], ffmpeg's own error, or a directory error.
pub fn extract(video: &Path, every: u64, start: f64, dir: &Path) -> Result<Vec<PathBuf>, FrameError> {
    let v = video.display().to_string();
    let filter = format!("select=not(mod(n\\,{every}))");
    let pattern = dir.join("%06d.png").display().to_string();
    let start = format!("{start}");
    run_ffmpeg(&["-ss", &start, "-i", &v, "-vf", &filter, "-fps_mode", "vfr", "-start_number", "0", &pattern], video)?;
    let io = |source| FrameError::Io { path: dir.display().to_string(), source };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    files.sort();
    Ok(files)
}

/// Assembles `dir/frame_%06d.EXT` into an H.264 video at `fps` frames per second.
///
/// # Errors
///
/// [`FrameError::NoFfmpeg`] or ffmpeg's own error.
pub fn assemble(dir: &Path, ext: &str, fps: f64, video: &Path) -> Result<(), FrameError> {
    let pattern = dir.join(format!("frame_%06d.{ext}")).display().to_string();
    let v = video.display().to_string();
    let fps = format!("{fps}");
    run_ffmpeg(&["-framerate", &fps, "-i", &pattern, "-c:v", "libx264", "-pix_fmt", "yuv420p", &v], video)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_is_lossless_and_jpeg_close() {
        let mut img = RgbImage::new(64, 48);
        for (x, y, p) in img.enumerate_pixels_mut() {
            *p = image::Rgb([(x * 4) as u8, (y * 5) as u8, 128]);
        }
        assert_eq!(decode(&png(&img).unwrap()).unwrap(), img);
        let whole = jpeg(&img, 90).unwrap();
        assert!(!is_truncated_jpeg(&whole));
        assert!(is_truncated_jpeg(&whole[..whole.len() * 6 / 10]));
        assert!(!is_truncated_jpeg(&png(&img).unwrap()));
        let j = decode(&jpeg(&img, 90).unwrap()).unwrap();
        let worst = img.as_raw().iter().zip(j.as_raw()).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        assert!(worst < 16, "{worst}");
    }
}
