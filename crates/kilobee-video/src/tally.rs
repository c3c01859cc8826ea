//! What the counts of a run of frames say: which frames are believable
//! (their total is the number of robots), the rows of counts.csv, the light
//! they were filmed in, and the summary.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::count::{Config, FrameCount};
use crate::detect::Lighting;
use crate::options::{OptionsError, check};
use crate::roi::Roi;
use crate::scale::LedScale;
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

    /// Why `count` is rejected, `None` when it is accepted.
    pub fn reason(&self, count: &FrameCount) -> Option<Reason> {
        if let Some(why) = &count.unreadable {
            return Some(Reason::Unreadable(why.clone()));
        }
        let total = count.total();
        if total + self.tolerance < self.n {
            // LEDs left out as lamps explain the shortfall better than dim LEDs do.
            Some(if count.too_large > 0 { Reason::BlobsTooLarge } else { Reason::TooFew })
        } else if total > self.n + self.tolerance {
            Some(Reason::TooMany)
        } else {
            None
        }
    }
}

/// Why a frame was rejected: its `reason` in counts.csv.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reason {
    /// Fewer LEDs than `n - tolerance`.
    TooFew,
    /// More LEDs than `n + tolerance`.
    TooMany,
    /// Fewer LEDs, and bright blobs left out as larger than `max_area` LED
    /// discs: `led_size` is likely too small for the footage.
    BlobsTooLarge,
    /// The frame could not be read (the reader's message).
    Unreadable(String),
}

impl Reason {
    /// The reason's kind, as in summary.json: `too_few`, `too_many`,
    /// `blobs_too_large` or `unreadable`.
    pub fn kind(&self) -> &'static str {
        match self {
            Reason::TooFew => "too_few",
            Reason::TooMany => "too_many",
            Reason::BlobsTooLarge => "blobs_too_large",
            Reason::Unreadable(_) => "unreadable",
        }
    }

    /// What to try when many frames are rejected for this reason.
    pub fn advice(&self) -> &'static str {
        match self {
            Reason::TooFew => {
                "LEDs missed: check the overlays (--overlay-every), try --lighting dark or lit, a lower detect.contrast or detect.chroma, or --tolerance"
            }
            Reason::TooMany => {
                "more blobs than robots (reflections, glows split): try a larger --led-size, --calibrate, or check the overlays (--overlay-every)"
            }
            Reason::BlobsTooLarge => {
                "LEDs larger than detect.max_area allows: try a larger --led-size (--calibrate proposes one)"
            }
            Reason::Unreadable(_) => "truncated or corrupt frames: export them again",
        }
    }
}

impl std::fmt::Display for Reason {
    /// The kind, and for an unreadable frame the reader's message:
    /// `unreadable: f.jpg: a truncated JPEG ...`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::Unreadable(why) => write!(f, "unreadable: {why}"),
            r => f.write_str(r.kind()),
        }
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
    /// Why not, when it is not ([`Acceptance::reason`]).
    pub reason: Option<Reason>,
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
        reason: acceptance.reason(c),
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
        // Unreadable frames were filmed in no light anyone knows.
        let read = counted.iter().filter(|c| c.unreadable.is_none());
        let (lit, all) = read.fold((0, 0), |(l, a), c| (l + usize::from(c.lighting == Lighting::Lit), a + 1));
        if lit == 0 {
            LightingClass::Dark
        } else if lit == all {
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
    /// Rejected frames by reason ([`Reason::kind`]), the reasons seen only.
    pub reasons: BTreeMap<&'static str, usize>,
    /// Frames that could not be read (truncated or corrupt images).
    pub damaged: usize,
    /// Mean LEDs per accepted frame: red, green, blue, white.
    pub mean_counts: [f64; 4],
    /// The region counted in.
    pub roi: Roi,
    /// The light the frames were filmed in.
    pub lighting: LightingClass,
    /// The detection and colour settings used.
    pub config: &'a Config,
    /// Where `config.detect.led_size` came from, and the blobs of an estimate.
    pub led_size: &'a LedScale,
    /// Time the counting took, seconds, as the caller measured it.
    pub seconds: f64,
    /// `frames / seconds`.
    pub frames_per_second: f64,
}

impl<'a> Summary<'a> {
    /// The summary of `counted`, counted with `config` (its LED size from
    /// `led_size`) in `roi` in `seconds`.
    pub fn new(
        counted: &[FrameCount],
        acceptance: Acceptance,
        roi: Roi,
        config: &'a Config,
        led_size: &'a LedScale,
        seconds: f64,
    ) -> Self {
        let (mut accepted, mut rejected_windows, mut sums) = (0usize, Vec::new(), [0u64; 4]);
        let mut reasons = BTreeMap::new();
        for (w, c) in counted.iter().enumerate() {
            match acceptance.reason(c) {
                None => {
                    accepted += 1;
                    (0..4).for_each(|k| sums[k] += c.counts[k] as u64);
                }
                Some(r) => {
                    rejected_windows.push(w);
                    *reasons.entry(r.kind()).or_insert(0) += 1;
                }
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
            damaged: reasons.get("unreadable").copied().unwrap_or(0),
            reasons,
            mean_counts: sums.map(|s| if accepted > 0 { s as f64 / accepted as f64 } else { 0.0 }),
            roi,
            lighting: LightingClass::of(counted),
            config,
            led_size,
            seconds,
            frames_per_second: frames as f64 / seconds.max(1e-9),
        }
    }
}

impl Summary<'_> {
    /// When more than a few frames are rejected (more than 2 and more than
    /// 10%), one line per reason: how many, and what to try. Empty otherwise.
    pub fn explain(&self) -> Vec<String> {
        if self.rejected <= 2 || 10 * self.rejected <= self.frames {
            return Vec::new();
        }
        let all = [Reason::TooFew, Reason::TooMany, Reason::BlobsTooLarge, Reason::Unreadable(String::new())];
        all.iter()
            .filter_map(|r| {
                let k = self.reasons.get(r.kind())?;
                Some(format!("{k} of {} frames rejected as {}: {}", self.frames, r.kind(), r.advice()))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(counts: [u32; 4], lighting: Lighting) -> FrameCount {
        FrameCount { leds: Vec::new(), counts, lighting, too_large: 0, unreadable: None }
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
        let scale = LedScale::given(10.0, crate::scale::ScaleSource::Given);
        let s = Summary::new(&counted, acc, Roi::Full, &config, &scale, 2.0);
        assert_eq!((s.frames, s.accepted, s.rejected, s.rejected_windows.clone()), (3, 2, 1, vec![1]));
        assert_eq!(s.mean_counts, [1.5, 4.0, 4.0, 0.0]);
        assert_eq!((s.lighting, s.frames_per_second), (LightingClass::Mixed, 1.5));
        assert_eq!(LightingClass::of(&counted[2..]), LightingClass::Lit);
        assert_eq!(LightingClass::of(&[]), LightingClass::Dark);
        let none = Summary::new(&counted[1..2], acc, Roi::Full, &config, &scale, 0.0);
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
            CountRow {
                window: 1,
                frame: "f1".into(),
                counts: [1, 1, 0, 0],
                total: 2,
                accepted: false,
                reason: Some(Reason::TooFew)
            }
        );
        assert!(rows[0].accepted && rows[0].reason.is_none());
        assert_eq!(Acceptance::new(0, 0).unwrap_err().as_flag(), "--n = 0: allowed an integer >= 1");
    }

    #[test]
    fn rejections_have_their_reason_and_many_are_explained() {
        let acc = Acceptance::new(10, 1).unwrap();
        let big = FrameCount { too_large: 3, ..frame([2, 2, 2, 0], Lighting::Lit) };
        let cut = FrameCount::unreadable("f.jpg: a truncated JPEG".into());
        assert_eq!(acc.reason(&frame([3, 3, 3, 0], Lighting::Dark)), None, "9 is 10 within 1");
        assert_eq!(acc.reason(&frame([3, 3, 2, 0], Lighting::Dark)), Some(Reason::TooFew));
        assert_eq!(acc.reason(&frame([4, 4, 4, 0], Lighting::Dark)), Some(Reason::TooMany));
        assert_eq!(acc.reason(&big), Some(Reason::BlobsTooLarge));
        assert_eq!(acc.reason(&cut).unwrap().to_string(), "unreadable: f.jpg: a truncated JPEG");
        // An unreadable frame is rejected even when N robots is 0 away from its nothing.
        assert!(!FrameCount::unreadable(String::new()).accepted(0, 0));
        let config = Config::default();
        let scale = LedScale::given(10.0, crate::scale::ScaleSource::Given);
        let ok = frame([3, 3, 4, 0], Lighting::Lit);
        // 2 of 3 rejected: too few frames to explain.
        let few = [ok.clone(), big.clone(), cut.clone()];
        let s = Summary::new(&few, acc, Roi::Full, &config, &scale, 1.0);
        assert_eq!((s.damaged, s.reasons.get("blobs_too_large"), s.lighting), (1, Some(&1), LightingClass::Lit));
        assert!(s.explain().is_empty());
        let many: Vec<FrameCount> = [vec![ok; 20], vec![big; 3], vec![cut]].concat();
        let s = Summary::new(&many, acc, Roi::Full, &config, &scale, 1.0);
        assert_eq!(s.rejected, 4);
        let lines = s.explain();
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(
            lines[0].starts_with("3 of 24 frames rejected as blobs_too_large: ") && lines[0].contains("--led-size")
        );
        assert!(lines[1].starts_with("1 of 24 frames rejected as unreadable: "), "{lines:?}");
    }
}
