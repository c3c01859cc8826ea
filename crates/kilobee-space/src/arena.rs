use kilobee_model::ParamError;
use kilobee_random::uniform;
use rand::Rng;
use thiserror::Error;

use crate::cells::PlacementGrid;

/// A position in cm from the arena centre.
pub type Point = [f64; 2];

/// Random sequential addition of discs jams at a covered fraction of about
/// 0.547 in the plane; denser requests cannot be placed this way.
pub const RSA_JAMMING: f64 = 0.547;

/// Attempts per disc before placement gives up.
pub const ATTEMPTS_PER_DISC: u64 = 2_000;

/// Why a configuration could not be placed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlacementError {
    #[error(
        "cannot place {n} discs of diameter {d} cm in an arena of radius {radius} cm: they would cover {fraction:.3} of it, above the random-packing limit {RSA_JAMMING}"
    )]
    /// The discs would cover more than [`RSA_JAMMING`] of the arena: refused
    /// before any attempt.
    TooDense {
        /// Discs requested.
        n: u64,
        /// Arena radius, cm.
        radius: f64,
        /// Disc diameter, cm.
        d: f64,
        /// Fraction of the arena's area the discs would cover, `n (d/2)^2 / R^2`.
        fraction: f64,
    },
    #[error(
        "gave up placing {n} discs of diameter {d} cm in an arena of radius {radius} cm after {attempts} attempts ({placed} placed): lower the density"
    )]
    /// Random sequential addition ran out of its budget of
    /// [`ATTEMPTS_PER_DISC`] x n attempts before placing every disc.
    Stuck {
        /// Discs requested.
        n: u64,
        /// Arena radius, cm.
        radius: f64,
        /// Disc diameter, cm.
        d: f64,
        /// Attempts made (the whole budget).
        attempts: u64,
        /// Discs placed when it gave up.
        placed: u64,
    },
}

/// A rigid circular arena of radius `radius` holding discs of diameter `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arena {
    radius: f64,
    bot_diameter: f64,
}

impl Arena {
    /// An arena of radius `radius` cm for discs (robots) of diameter
    /// `bot_diameter` cm.
    ///
    /// # Errors
    ///
    /// When `radius` or `bot_diameter` is not a finite positive number, or the
    /// disc does not fit (`bot_diameter > radius`).
    pub fn new(radius: f64, bot_diameter: f64) -> Result<Self, ParamError> {
        const MAX_BOT_DIAMETER: f64 = 100.0;
        if !(bot_diameter.is_finite() && bot_diameter > 0.0 && bot_diameter <= MAX_BOT_DIAMETER) {
            return Err(ParamError::new(
                "arena.bot_diameter",
                bot_diameter,
                format!("a number > 0 and at most {MAX_BOT_DIAMETER} (cm; a Kilobot's is 3.3)"),
            ));
        }
        if !(radius.is_finite() && radius >= bot_diameter) {
            return Err(ParamError::new(
                "arena.radius",
                radius,
                format!("a finite number >= arena.bot_diameter = {bot_diameter} (cm)"),
            ));
        }
        Ok(Arena { radius, bot_diameter })
    }

    /// The arena whose radius gives `n` discs a number density `density` per cm^2.
    ///
    /// # Errors
    ///
    /// As [`Arena::new`], and when `density` is not a finite positive number.
    pub fn with_density(n: u64, density: f64, bot_diameter: f64) -> Result<Self, ParamError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(ParamError::new("arena.density", density, "a finite number > 0 (per cm^2)"));
        }
        Arena::new((n as f64 / (std::f64::consts::PI * density)).sqrt(), bot_diameter)
    }

    /// Arena radius `R`, cm.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Disc (robot) diameter `d`, cm.
    pub fn bot_diameter(&self) -> f64 {
        self.bot_diameter
    }

    /// Centres may lie at most this far from the arena centre.
    pub fn centre_radius(&self) -> f64 {
        self.radius - 0.5 * self.bot_diameter
    }

    /// `n` disc centres, uniform in the arena, no two closer than the diameter,
    /// none closer to the wall than half the diameter.
    ///
    /// # Errors
    ///
    /// [`PlacementError::TooDense`] at once when the discs would cover more than
    /// [`RSA_JAMMING`] of the arena; [`PlacementError::Stuck`] after
    /// [`ATTEMPTS_PER_DISC`] x n attempts.
    ///
    /// # Complexity
    ///
    /// O(1) expected per attempt (a grid of cells of side d); O(n) memory.
    pub fn place<R: Rng + ?Sized>(&self, n: u64, rng: &mut R) -> Result<Vec<Point>, PlacementError> {
        self.place_among(n, &[], rng)
    }

    /// `m` disc centres placed as [`Arena::place`] places them, that also keep
    /// clear of the discs already at `fixed` (a beacon at the centre, robots
    /// at set places): the same draws and rejection rule, with the fixed
    /// discs counted in the density check and the errors (`n` is then
    /// `m + fixed.len()`, `placed` includes the fixed). With no fixed disc it
    /// is exactly [`Arena::place`]. Returns the `m` new centres only.
    ///
    /// `fixed` must be positions [`Arena::validate`] accepts (inside the
    /// wall, no two closer than the diameter).
    ///
    /// # Errors
    ///
    /// As [`Arena::place`]: [`PlacementError::TooDense`] at once,
    /// [`PlacementError::Stuck`] after [`ATTEMPTS_PER_DISC`] x m attempts.
    ///
    /// # Complexity
    ///
    /// O(1) expected per attempt; O(m + fixed) memory.
    pub fn place_among<R: Rng + ?Sized>(
        &self,
        m: u64,
        fixed: &[Point],
        rng: &mut R,
    ) -> Result<Vec<Point>, PlacementError> {
        let d = self.bot_diameter;
        let n = m + fixed.len() as u64;
        let fraction = n as f64 * (0.5 * d).powi(2) / self.radius.powi(2);
        if fraction > RSA_JAMMING {
            return Err(PlacementError::TooDense { n, radius: self.radius, d, fraction });
        }
        let rc = self.centre_radius();
        let mut grid = PlacementGrid::new(rc, d, n);
        // The fixed discs first, then the new ones: the grid indexes both.
        let mut points: Vec<Point> = Vec::with_capacity(n as usize);
        for &p in fixed {
            grid.insert(points.len(), p);
            points.push(p);
        }
        let budget = ATTEMPTS_PER_DISC.saturating_mul(m.max(1));
        let mut attempts = 0;
        let d2 = d * d;
        while (points.len() as u64) < n {
            if attempts >= budget {
                return Err(PlacementError::Stuck { n, radius: self.radius, d, attempts, placed: points.len() as u64 });
            }
            attempts += 1;
            let r = rc * uniform(rng).sqrt();
            let theta = std::f64::consts::TAU * uniform(rng);
            let p = [r * theta.cos(), r * theta.sin()];
            if !grid.overlaps(&points, p, d2) {
                grid.insert(points.len(), p);
                points.push(p);
            }
        }
        Ok(points.split_off(fixed.len()))
    }
}

impl Arena {
    /// Checks user-given positions: `n` of them, finite, every centre at most
    /// `R - d/2` from the centre, no two closer than `d`.
    ///
    /// # Errors
    ///
    /// A [`ParamError`] on `field` naming the first offending row (1-based).
    ///
    /// # Complexity
    ///
    /// O(N) with a cell list.
    pub fn validate(&self, points: &[Point], n: u64, field: &str) -> Result<(), ParamError> {
        if points.len() as u64 != n {
            return Err(ParamError::new(
                field,
                format!("{} positions", points.len()),
                format!("exactly swarm.n = {n} rows"),
            ));
        }
        let rc = self.centre_radius();
        for (i, p) in points.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0].hypot(p[1]) <= rc + 1e-9) {
                return Err(ParamError::new(
                    format!("{field} row {}", i + 1),
                    format!("({}, {})", p[0], p[1]),
                    format!("a centre at most R - d/2 = {rc} cm from the arena centre"),
                ));
            }
        }
        let mut overlap = None;
        crate::CellList::pairs_within(points, self.bot_diameter - 1e-9, |i, j, _| {
            overlap.get_or_insert((i, j));
        });
        if let Some((i, j)) = overlap {
            return Err(ParamError::new(
                format!("{field} rows {} and {}", i + 1, j + 1),
                format!("({}, {}) and ({}, {})", points[i][0], points[i][1], points[j][0], points[j][1]),
                format!("centres at least bot_diameter = {} cm apart", self.bot_diameter),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn rng(a: u64, b: u64, c: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(a ^ (b << 20) ^ (c << 40))
    }

    #[test]
    fn configurations_respect_wall_and_overlap() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        for rep in 0..50 {
            let pts = arena.place(35, &mut rng(1, rep, 1)).unwrap();
            assert_eq!(pts.len(), 35);
            for (i, a) in pts.iter().enumerate() {
                assert!(a[0].hypot(a[1]) <= 20.0 - 1.65 + 1e-12);
                for b in &pts[..i] {
                    assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= 3.3);
                }
            }
        }
    }

    #[test]
    fn placing_among_fixed_discs_avoids_them() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        // No fixed disc: exactly `place`, draw for draw.
        assert_eq!(arena.place_among(35, &[], &mut rng(4, 0, 1)).unwrap(), arena.place(35, &mut rng(4, 0, 1)).unwrap());
        let fixed = [[0.0, 0.0], [5.0, 0.0], [-8.0, 3.0]];
        for rep in 0..50 {
            let new = arena.place_among(40, &fixed, &mut rng(2, rep, 1)).unwrap();
            assert_eq!(new.len(), 40);
            let all: Vec<Point> = fixed.iter().copied().chain(new).collect();
            assert!(arena.validate(&all, 43, "placed").is_ok(), "replicate {rep}");
        }
        // The fixed discs count towards the density and the errors.
        let e = arena.place_among(60, &[[0.0, 0.0]; 30], &mut rng(1, 0, 1)).unwrap_err();
        assert!(matches!(e, PlacementError::TooDense { n: 90, .. }), "{e}");
        let small = Arena::new(3.3, 3.3).unwrap();
        let e = small.place_among(1, &[[0.0, 0.0]], &mut rng(1, 0, 1)).unwrap_err();
        assert!(matches!(e, PlacementError::Stuck { n: 2, placed: 1, attempts: ATTEMPTS_PER_DISC, .. }), "{e}");
        // Nothing to place: no draw and no error.
        assert_eq!(small.place_among(0, &[[0.0, 0.0]], &mut rng(1, 0, 1)).unwrap(), Vec::<Point>::new());
    }

    #[test]
    fn dense_requests_fail_fast() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        let t = std::time::Instant::now();
        let e = arena.place(1000, &mut rng(1, 0, 1)).unwrap_err();
        assert!(matches!(e, PlacementError::TooDense { .. }), "{e}");
        assert!(e.to_string().contains("1000 discs") && e.to_string().contains("radius 20"));
        // Just below the jamming limit RSA may still get stuck: bounded, not a hang.
        let e = arena.place(78, &mut rng(1, 0, 1));
        if let Err(e) = e {
            assert!(matches!(e, PlacementError::Stuck { .. }));
        }
        assert!(t.elapsed().as_secs_f64() < 1.0);
    }

    proptest::proptest! {
        /// Any placed configuration: inside the wall, no overlaps, or a clean error.
        #[test]
        fn placement_is_valid_or_an_error(n in 1u64..400, radius in 3.3f64..60.0, seed in 0u64..1000) {
            let arena = Arena::new(radius, 3.3).unwrap();
            match arena.place(n, &mut rng(seed, n, 1)) {
                Ok(pts) => {
                    proptest::prop_assert_eq!(pts.len() as u64, n);
                    proptest::prop_assert!(arena.validate(&pts, n, "placed").is_ok());
                }
                Err(PlacementError::TooDense { .. }) | Err(PlacementError::Stuck { .. }) => {
                    proptest::prop_assert!(n as f64 * 1.65f64.powi(2) / radius.powi(2) > 0.2);
                }
            }
        }
    }

    #[test]
    fn given_positions_are_checked() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        assert!(arena.validate(&[[0.0, 0.0], [3.3, 0.0]], 2, "p").is_ok());
        assert_eq!(arena.validate(&[[0.0, 0.0], [3.0, 0.0]], 2, "p").unwrap_err().field, "p rows 1 and 2");
        assert_eq!(arena.validate(&[[0.0, 0.0], [19.0, 0.0]], 2, "p").unwrap_err().field, "p row 2");
        assert!(arena.validate(&[[0.0, 0.0]], 2, "p").is_err());
    }

    #[test]
    fn density_sets_the_radius() {
        let a = Arena::with_density(35, 0.028, 3.3).unwrap();
        assert!((a.radius() - 19.947).abs() < 1e-3);
        assert_eq!(Arena::new(1.0, 3.3).unwrap_err().field, "arena.radius");
        assert_eq!(Arena::with_density(35, -1.0, 3.3).unwrap_err().field, "arena.density");
    }
}
