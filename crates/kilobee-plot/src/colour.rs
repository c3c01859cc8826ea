//! Colours shared by every figure: the study's state colours, lighter shades
//! of them, and the scales that map values to colours.

/// An RGB colour.
pub type Colour = (u8, u8, u8);

/// The study's colours: state 0 (uncommitted) red, site 1 green, site 2 blue;
/// further sites and the consensus in other distinct colours.
pub fn state_colour(state: usize) -> Colour {
    match state {
        0 => (214, 39, 40),
        1 => (44, 160, 44),
        2 => (31, 119, 180),
        3 => (255, 127, 14),
        4 => (148, 103, 189),
        _ => (60, 60, 60),
    }
}

/// `colour` mixed with white: `amount` 0 keeps it, 1 gives white (shades of
/// one state for several parameter values).
pub fn lighten(colour: Colour, amount: f64) -> Colour {
    let a = amount.clamp(0.0, 1.0);
    let mix = |c: u8| (c as f64 + (255.0 - c as f64) * a).round() as u8;
    (mix(colour.0), mix(colour.1), mix(colour.2))
}

/// How values map to colours in a [`Heatmap`](crate::Heatmap).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Dark blue (low) to yellow (high), viridis-like.
    Sequential,
    /// Blue (negative), white (0), red (positive): for signed quantities
    /// such as the consensus Q, whose sign is the question.
    Diverging,
}

fn interpolate(stops: &[(f64, Colour)], t: f64) -> Colour {
    let t = t.clamp(0.0, 1.0);
    let k = stops.iter().position(|s| s.0 >= t).unwrap_or(stops.len() - 1).max(1);
    let ((t0, a), (t1, b)) = (stops[k - 1], stops[k]);
    let u = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * u).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Scale {
    /// The colour of `v` for values spanning `lo..hi`.
    pub fn colour(self, v: f64, lo: f64, hi: f64) -> Colour {
        match self {
            Scale::Sequential => {
                const VIRIDIS: [(f64, Colour); 5] = [
                    (0.0, (68, 1, 84)),
                    (0.25, (59, 82, 139)),
                    (0.5, (33, 145, 140)),
                    (0.75, (94, 201, 98)),
                    (1.0, (253, 231, 37)),
                ];
                interpolate(&VIRIDIS, if hi > lo { (v - lo) / (hi - lo) } else { 0.5 })
            }
            Scale::Diverging => {
                const SPLIT: [(f64, Colour); 3] = [(0.0, (33, 102, 172)), (0.5, (247, 247, 247)), (1.0, (178, 24, 43))];
                let m = lo.abs().max(hi.abs());
                interpolate(&SPLIT, if m > 0.0 { 0.5 + 0.5 * v / m } else { 0.5 })
            }
        }
    }

    /// The range a colour bar spans for values in `lo..=hi`: a diverging
    /// scale is symmetric about 0.
    pub(crate) fn range(self, lo: f64, hi: f64) -> (f64, f64) {
        match self {
            Scale::Sequential if hi > lo => (lo, hi),
            Scale::Sequential => (lo - 0.5, hi + 0.5),
            Scale::Diverging => {
                let m = lo.abs().max(hi.abs()).max(1e-12);
                (-m, m)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scales_reach_their_end_colours_and_shades_reach_white() {
        assert_eq!(Scale::Diverging.colour(0.0, -1.0, 1.0), (247, 247, 247));
        assert_eq!(Scale::Sequential.colour(1.0, 0.0, 1.0), (253, 231, 37));
        assert_eq!(Scale::Sequential.colour(0.0, 0.0, 1.0), (68, 1, 84));
        assert_eq!(Scale::Diverging.range(-0.2, 0.5), (-0.5, 0.5));
        assert_eq!(lighten(state_colour(2), 0.0), state_colour(2));
        assert_eq!(lighten(state_colour(2), 1.0), (255, 255, 255));
    }
}
