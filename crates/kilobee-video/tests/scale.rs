//! The LED scale estimated from frames rendered at the default LED size and
//! at 2, 3 and 4 times it, in the dark and with the lights on: the estimate
//! lies near the drawn size, and counting at it is exact where counting at
//! the default is not.
//!
//! The frames are a 35-robot emulated run at the study's density, 1920x1080,
//! JPEG quality 75, counted in the arena circle found in the first frame.
//! Exactness is checked on every frame (no tolerance: the renderer's noise
//! stream is fixed, so the frames are the same at every run).

use kilobee_video::camera::{self, Camera};
use kilobee_video::count::{Config, FrameCount};
use kilobee_video::count_batch::{CountError, CountOptions, count_frames, find_region};
use kilobee_video::render::{RenderParams, Robot};
use kilobee_video::roi::RoiChoice;
use kilobee_video::scale::{ESTIMATE_FRAMES, ScaleSource, estimate};
use kilobee_video::source::{FrameSource, RenderedFrames};

mod common;

/// The robots at 12 window boundaries of a 35-robot bee run.
fn robots() -> Vec<Vec<Robot>> {
    common::emulate(35, 20.0, 11, 11).0
}

fn truth(camera: &Camera, robots: &[Vec<Robot>]) -> Vec<[u32; 4]> {
    robots.iter().map(|r| camera.scene(r).counts()).collect()
}

fn exact(counted: &[FrameCount], truth: &[[u32; 4]]) -> usize {
    counted.iter().zip(truth).filter(|(c, t)| c.counts == **t).count()
}

fn count(frames: &RenderedFrames, config: &Config) -> Vec<FrameCount> {
    let roi = find_region(frames, RoiChoice::Auto).unwrap();
    count_frames(frames, config, &roi, &CountOptions::default(), &|_, _| {}, |_, _| Ok::<(), CountError>(())).unwrap()
}

#[test]
fn estimated_scale_counts_large_leds_exactly() {
    let robots = robots();
    for lights in [false, true] {
        for led in [10.0, 20.0, 30.0, 40.0] {
            let p = RenderParams { led_size: led, lights, ..Default::default() };
            let camera = Camera::new(camera::Arena { radius: 20.0, bot_diameter: 3.3 }, p, 75, 3).unwrap();
            let frames = RenderedFrames::new(&camera, &robots);
            let roi = find_region(&frames, RoiChoice::Auto).unwrap();
            let first: Vec<_> = (0..ESTIMATE_FRAMES).map(|i| frames.read(i).unwrap()).collect();
            let scale = estimate(&first, &roi, &Config::default().detect);
            let t = truth(&camera, &robots);
            let default = exact(&count(&frames, &Config::default()), &t);
            let mut config = Config::default();
            config.detect.led_size = scale.led_size;
            let estimated = exact(&count(&frames, &config), &t);
            println!("lights {lights} led {led}: {scale:?} exact default {default}/12 estimated {estimated}/12");
            assert_eq!(scale.source, ScaleSource::Estimated);
            assert!((scale.led_size - led).abs() <= 0.15 * led, "lights {lights} led {led}: {scale:?}");
            assert_eq!(estimated, 12, "lights {lights} led {led}: every frame exact at the estimated scale");
            if !lights && led == 40.0 {
                // What counting did before the estimate: every LED over max_area.
                assert_eq!(default, 0, "dark, 4x: the default scale rejects every frame");
            }
        }
    }
}
