//! What the counts of a run of frames say: which frames are believable
//! (their total is the number of robots), the rows of counts.csv, the light
//! they were filmed in, and the summary.

use serde::Serialize;

use crate::count::{Config, FrameCount};
use crate::detect::Lighting;
use crate::options::{OptionsError, check};
use crate::roi::Roi;
use crate::source::FrameSource;

/// The header of counts.csv.
pub use kilobee_format::columns::COUNTS_HEADER;

/// When a frame's count is believed: its total is `n` within `tolerance`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Acceptance {
    n: u32,
    tolerance: u32,
}

impl Acceptance {
    /// Believe a frame whose total is `n` robots within `tolerance`.
    ///
    /// # Errors
    ///
    /// `n` below 1.
    pub fn new(n: u32, tolerance: u32) -> Result<Self, OptionsError> {
        check("n", n, n >= 1, "an integer >= 1")?;
        Ok(Acceptance { n, tolerance })
    }

    /// Number of robots `n` (at least 1).
    pub fn n(&self) -> u32 {
        self.n
    }

    /// LEDs more or fewer than `n` a believed frame may show.
    pub fn tolerance(&self) -> u32 {
        self.tolerance
    }

    /// Whether `count`'s total is `n` within the tolerance.
    pub fn accepts(&self, count: &FrameCount) -> bool {
        count.accepted(self.n, self.tolerance)
    }
}

/// One row of counts.csv.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CountRow {
    /// The decision window: the frame's position in its source, from 0.
    pub window: usize,
    /// The frame's name in its source.
    pub frame: String,
    /// Red, green, blue, white.
    pub counts: [u32; 4],
    /// LEDs of every class.
    pub total: u32,
    /// Whether the total is believed ([`Acceptance::accepts`]).
    pub accepted: bool,
}

/// The rows of counts.csv: frame `i` of `source` counted as `counted[i]`.
pub fn count_rows<'a, S: FrameSource + ?Sized>(
    source: &'a S,
    counted: &'a [FrameCount],
    acceptance: Acceptance,
) -> impl Iterator<Item = CountRow> + 'a {
    counted.iter().enumerate().map(move |(window, c)| CountRow {
        window,
        frame: source.name(window),
        counts: c.counts,
        total: c.total(),
        accepted: acceptance.accepts(c),
    })
}

/// The light of a run of frames: every frame dark, every frame lit, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LightingClass {
    /// No frame lit (also when there are no frames).
    Dark,
    /// Every frame lit.
    Lit,
    /// Some frames dark, some lit.
    Mixed,
}

impl LightingClass {
    /// Dark when no frame is lit (also when there are none).
    pub fn of(counted: &[FrameCount]) -> Self {
        let lit = counted.iter().filter(|c| c.lighting == Lighting::Lit).count();
        if lit == 0 {
            LightingClass::Dark
        } else if lit == counted.len() {
            LightingClass::Lit
        } else {
            LightingClass::Mixed
        }
    }
}

/// summary.json: what was counted, with what, and how fast.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary<'a> {
    /// Robots a believed frame shows ([`Acceptance::n`]).
    pub n: u32,
    /// The tolerance on the total ([`Acceptance::tolerance`]).
    pub tolerance: u32,
    /// Frames counted.
    pub frames: usize,
    /// Frames whose total was believed.
    pub accepted: usize,
    /// Frames whose total was not, `frames - accepted`.
    pub rejected: usize,
    /// Windows of the rejected frames.
    pub rejected_windows: Vec<usize>,
    /// Mean LEDs per accepted frame: red, green, blue, white.
    pub mean_counts: [f64; 4],
    /// The region counted in.
    pub roi: Roi,
    /// The light the frames were filmed in.
    pub lighting: LightingClass,
    /// The detection and colour settings used.
    pub config: &'a Config,
    /// Time the counting took, seconds, as the caller measured it.
    pub seconds: f64,
    /// `frames / seconds`.
    pub frames_per_second: f64,
}

impl<'a> Summary<'a> {
    /// The summary of `counted`, counted with `config` in `roi` in `seconds`.
    pub fn new(counted: &[FrameCount], acceptance: Acceptance, roi: Roi, config: &'a Config, seconds: f64) -> Self {
        let (mut accepted, mut rejected_windows, mut sums) = (0usize, Vec::new(), [0u64; 4]);
        for (w, c) in counted.iter().enumerate() {
            if acceptance.accepts(c) {
                accepted += 1;
                (0..4).for_each(|k| sums[k] += c.counts[k] as u64);
            } else {
                rejected_windows.push(w);
            }
        }
        let frames = counted.len();
        Summary {
            n: acceptance.n,
            tolerance: acceptance.tolerance,
            frames,
            accepted,
            rejected: frames - accepted,
            rejected_windows,
            mean_counts: sums.map(|s| if accepted > 0 { s as f64 / accepted as f64 } else { 0.0 }),
            roi,
            lighting: LightingClass::of(counted),
            config,
            seconds,
            frames_per_second: frames as f64 / seconds.max(1e-9),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(counts: [u32; 4], lighting: Lighting) -> FrameCount {
        FrameCount { leds: Vec::new(), counts, lighting }
    }

    #[test]
    fn accepted_frames_make_the_means() {
        let acc = Acceptance::new(10, 1).unwrap();
        let counted = [
            frame([2, 4, 4, 0], Lighting::Dark),
            frame([0, 0, 0, 0], Lighting::Dark),
            frame([1, 4, 4, 0], Lighting::Lit),
        ];
        let config = Config::default();
        let s = Summary::new(&counted, acc, Roi::Full, &config, 2.0);
        assert_eq!((s.frames, s.accepted, s.rejected, s.rejected_windows.clone()), (3, 2, 1, vec![1]));
        assert_eq!(s.mean_counts, [1.5, 4.0, 4.0, 0.0]);
        assert_eq!((s.lighting, s.frames_per_second), (LightingClass::Mixed, 1.5));
        assert_eq!(LightingClass::of(&counted[2..]), LightingClass::Lit);
        assert_eq!(LightingClass::of(&[]), LightingClass::Dark);
        let none = Summary::new(&counted[1..2], acc, Roi::Full, &config, 0.0);
        assert_eq!((none.mean_counts, none.frames_per_second), ([0.0; 4], 1.0 / 1e-9));
    }

    #[test]
    fn rows_name_their_frames() {
        struct Named;
        impl FrameSource for Named {
            fn len(&self) -> usize {
                2
            }
            fn name(&self, i: usize) -> String {
                format!("f{i}")
            }
            fn read(&self, _: usize) -> Result<image::RgbImage, crate::frames::FrameError> {
                Ok(image::RgbImage::new(1, 1))
            }
        }
        let counted = [frame([1, 2, 0, 0], Lighting::Dark), frame([1, 1, 0, 0], Lighting::Dark)];
        let rows: Vec<CountRow> = count_rows(&Named, &counted, Acceptance::new(3, 0).unwrap()).collect();
        assert_eq!(
            rows[1],
            CountRow { window: 1, frame: "f1".into(), counts: [1, 1, 0, 0], total: 2, accepted: false }
        );
        assert!(rows[0].accepted);
        assert_eq!(Acceptance::new(0, 0).unwrap_err().as_flag(), "--n = 0: allowed an integer >= 1");
    }
}
