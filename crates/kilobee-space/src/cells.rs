use crate::Point;

/// A cell list over a fixed set of points: a square grid of cells of side at
/// least the search radius, with the points of each cell stored contiguously
/// (counting sort). A fixed-radius query looks at the 3 x 3 cells around a
/// point, a longer reach at the cells within it.
///
/// At most ~4N cells are used (the side grows when the radius is tiny against
/// the extent), so memory is O(N).
#[derive(Debug, Clone)]
pub struct CellList {
    side: f64,
    per_row: usize,
    origin: [f64; 2],
    /// Points of cell `c` are `order[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    order: Vec<u32>,
    /// The cell of each point.
    cell: Vec<u32>,
    /// Scratch of the counting sort.
    fill: Vec<u32>,
}

impl CellList {
    /// Bins `points` into cells of side >= `radius`.
    pub fn new(points: &[Point], radius: f64) -> Self {
        let mut list = CellList {
            side: 1.0,
            per_row: 1,
            origin: [0.0; 2],
            start: Vec::new(),
            order: Vec::new(),
            cell: Vec::new(),
            fill: Vec::new(),
        };
        list.rebuild(points, radius);
        list
    }

    /// Bins `points` anew, reusing this list's memory (the same list as [`CellList::new`]).
    pub fn rebuild(&mut self, points: &[Point], radius: f64) {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in points {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if points.is_empty() {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(f64::MIN_POSITIVE);
        let max_per_row = ((4 * points.len().max(1)) as f64).sqrt().ceil().max(1.0);
        let per_row = (extent / radius).floor().clamp(1.0, max_per_row) as usize;
        self.side = (extent / per_row as f64).max(radius);
        self.per_row = per_row;
        self.origin = lo;
        self.start.clear();
        self.start.resize(per_row * per_row + 1, 0);
        self.cell.clear();
        for &p in points {
            let c = self.cell_index(p) as u32;
            self.cell.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..per_row * per_row {
            self.start[c + 1] += self.start[c];
        }
        self.fill.clone_from(&self.start);
        self.order.clear();
        self.order.resize(points.len(), 0);
        for (i, &c) in self.cell.iter().enumerate() {
            self.order[self.fill[c as usize] as usize] = i as u32;
            self.fill[c as usize] += 1;
        }
    }

    /// Calls `f(j)` for every point `j != i` in the cells within `reach` of
    /// the cell of point `i` (a square of `2 ceil(reach / side) + 1` cells a
    /// side): a superset of the points that were within `reach` of point `i`.
    /// Points come row by row, in the list's order.
    #[inline]
    pub fn for_each_candidate_within(&self, i: usize, reach: f64, mut f: impl FnMut(usize)) {
        let rings = ((reach / self.side).ceil() as usize).max(1);
        for row in self.rows_within(self.cell[i] as usize, rings) {
            for &j in &self.order[row] {
                if j as usize != i {
                    f(j as usize);
                }
            }
        }
    }

    /// The points of the 3 x 3 cells around cell `c` as (at most) three
    /// ranges of `order`, one per row: the cells of a row are contiguous.
    #[inline]
    fn rows_around(&self, c: usize) -> impl Iterator<Item = std::ops::Range<usize>> + Clone + '_ {
        self.rows_within(c, 1)
    }

    /// The same for the cells up to `rings` away from `c`.
    #[inline]
    fn rows_within(&self, c: usize, rings: usize) -> impl Iterator<Item = std::ops::Range<usize>> + Clone + '_ {
        let n = self.per_row;
        let (cx, cy) = (c % n, c / n);
        let (x0, x1) = (cx.saturating_sub(rings), (cx + rings).min(n - 1));
        (cy.saturating_sub(rings)..=(cy + rings).min(n - 1))
            .map(move |y| self.start[y * n + x0] as usize..self.start[y * n + x1 + 1] as usize)
    }

    fn cell_xy(&self, p: Point) -> (usize, usize) {
        // Truncation is floor for the non-negative values kept (and maps NaN to 0).
        let at = |a: usize| (((p[a] - self.origin[a]) / self.side).max(0.0) as usize).min(self.per_row - 1);
        (at(0), at(1))
    }

    fn cell_index(&self, p: Point) -> usize {
        let (x, y) = self.cell_xy(p);
        y * self.per_row + x
    }

    /// Every pair `(i, j)`, `i < j`, closer than `radius`, via `f(i, j, distance)`.
    ///
    /// # Complexity
    ///
    /// O(N + pairs examined); the pairs examined lie within 3 x 3 cells.
    pub fn pairs_within(points: &[Point], radius: f64, f: impl FnMut(usize, usize, f64)) {
        if points.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        CellList::new(points, radius).pairs(points, radius, f);
    }

    /// Every pair `(i, j)`, `i < j`, of `points` (the points this list was
    /// built from, with a cell side of at least `radius`) closer than
    /// `radius`, via `f(i, j, distance)`, in the order of
    /// [`CellList::pairs_within`].
    ///
    /// # Complexity
    ///
    /// O(N + pairs examined).
    pub fn pairs(&self, points: &[Point], radius: f64, mut f: impl FnMut(usize, usize, f64)) {
        if points.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let r2 = radius * radius;
        for (i, &p) in points.iter().enumerate() {
            for row in self.rows_around(self.cell[i] as usize) {
                for &j in &self.order[row] {
                    let j = j as usize;
                    if j > i {
                        let d2 = dist2(points[j], p);
                        if d2 < r2 {
                            f(i, j, d2.sqrt());
                        }
                    }
                }
            }
        }
    }

    /// The pairs of [`CellList::pairs`], without their distances, appended
    /// to `out` in the same order.
    ///
    /// Each candidate is written and kept by a count rather than a branch:
    /// whether a neighbour is a pair is close to a coin toss, so a branch
    /// would mispredict about every other candidate.
    ///
    /// # Complexity
    ///
    /// O(N + pairs examined).
    pub fn pairs_into(&self, points: &[Point], radius: f64, out: &mut Vec<(u32, u32)>) {
        if points.is_empty() || radius.is_nan() || radius <= 0.0 {
            return;
        }
        let r2 = radius * radius;
        let mut len = out.len();
        for (i, &p) in points.iter().enumerate() {
            let rows = self.rows_around(self.cell[i] as usize);
            let candidates: usize = rows.clone().map(|row| row.len()).sum();
            out.resize(len + candidates, (0, 0));
            for row in rows {
                for &j in &self.order[row] {
                    let d2 = dist2(points[j as usize], p);
                    out[len] = (i as u32, j);
                    len += ((j as usize > i) & (d2 < r2)) as usize;
                }
            }
            out.truncate(len);
        }
    }
}

/// A grid for placing discs of diameter `d`: cells of side `d / sqrt(2)` hold at
/// most one centre each, so it is a flat array, and an overlap check looks at
/// the 5 x 5 cells around a candidate.
#[derive(Debug, Clone)]
pub(crate) struct PlacementGrid {
    side: f64,
    per_row: usize,
    extent: f64,
    cells: Cells,
}

/// The grid's cells: a flat array while it is small against the discs it
/// will hold, otherwise only the occupied cells, by index (an arena far
/// larger than its swarm would need memory for its whole area).
#[derive(Debug, Clone)]
enum Cells {
    Dense(Vec<u32>),
    Sparse(std::collections::HashMap<usize, u32>),
}

impl PlacementGrid {
    const EMPTY: u32 = u32::MAX;

    /// A grid over `[-extent, extent]^2` for up to `n` discs of diameter `d`.
    ///
    /// # Complexity
    ///
    /// O(min(cells, 16 n + 65 536)) memory.
    pub(crate) fn new(extent: f64, d: f64, n: u64) -> Self {
        let side = d / std::f64::consts::SQRT_2;
        let per_row = ((2.0 * extent / side).ceil().min(1e12) as usize).max(1);
        let dense_limit = 16 * n.min(1 << 40) as usize + (1 << 16);
        let cells = match per_row.checked_mul(per_row) {
            Some(c) if c <= dense_limit => Cells::Dense(vec![Self::EMPTY; c]),
            _ => Cells::Sparse(std::collections::HashMap::new()),
        };
        PlacementGrid { side, per_row, extent, cells }
    }

    fn cell_xy(&self, p: Point) -> (usize, usize) {
        let at = |x: f64| (((x + self.extent) / self.side).floor().max(0.0) as usize).min(self.per_row - 1);
        (at(p[0]), at(p[1]))
    }

    fn get(&self, c: usize) -> u32 {
        match &self.cells {
            Cells::Dense(v) => v[c],
            Cells::Sparse(m) => m.get(&c).copied().unwrap_or(Self::EMPTY),
        }
    }

    /// Whether a placed centre lies closer than `sqrt(d2)` to `p`.
    pub(crate) fn overlaps(&self, points: &[Point], p: Point, d2: f64) -> bool {
        let (cx, cy) = self.cell_xy(p);
        let n = self.per_row;
        for y in cy.saturating_sub(2)..=(cy + 2).min(n - 1) {
            for x in cx.saturating_sub(2)..=(cx + 2).min(n - 1) {
                let j = self.get(y * n + x);
                if j != Self::EMPTY && dist2(points[j as usize], p) < d2 {
                    return true;
                }
            }
        }
        false
    }

    pub(crate) fn insert(&mut self, index: usize, p: Point) {
        let (x, y) = self.cell_xy(p);
        let c = y * self.per_row + x;
        debug_assert_eq!(self.get(c), Self::EMPTY, "two centres closer than d");
        match &mut self.cells {
            Cells::Dense(v) => v[c] = index as u32,
            Cells::Sparse(m) => {
                m.insert(c, index as u32);
            }
        }
    }
}

fn dist2(a: Point, b: Point) -> f64 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {

    #[test]
    fn sparse_and_dense_placement_grids_agree_and_huge_arenas_stay_small() {
        let dense = PlacementGrid::new(20.0, 3.3, 35);
        assert!(matches!(dense.cells, Cells::Dense(_)));
        assert!(matches!(PlacementGrid::new(1e5, 3.3, 35).cells, Cells::Sparse(_)));
        assert!(matches!(PlacementGrid::new(1e300, 3.3, 35).cells, Cells::Sparse(_)));
        let mut grids = [dense.clone(), PlacementGrid { cells: Cells::Sparse(Default::default()), ..dense }];
        let (mut points, mut state) = (Vec::new(), 12345u64);
        for _ in 0..2000 {
            let mut u = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0
            };
            let p = [u(), u()];
            let [a, b] = grids.each_ref().map(|g| g.overlaps(&points, p, 3.3 * 3.3));
            assert_eq!(a, b);
            if !a {
                grids.iter_mut().for_each(|g| g.insert(points.len(), p));
                points.push(p);
            }
        }
        assert!(points.len() > 30, "{}", points.len());
    }
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The cell list finds exactly the pairs a brute-force double loop finds.
        #[test]
        fn pairs_match_brute_force(pts in prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0), 0..120), r in 0.01f64..25.0) {
            let points: Vec<Point> = pts.iter().map(|&(x, y)| [x, y]).collect();
            let mut fast = Vec::new();
            CellList::pairs_within(&points, r, |i, j, _| fast.push((i, j)));
            // pairs_into lists the same pairs in the same order, after what `out` held.
            let mut listed = vec![(7, 7)];
            CellList::new(&points, r).pairs_into(&points, r, &mut listed);
            let unlisted: Vec<(u32, u32)> = fast.iter().map(|&(i, j)| (i as u32, j as u32)).collect();
            prop_assert_eq!(&listed[1..], &unlisted[..]);
            prop_assert_eq!(listed[0], (7, 7));
            fast.sort();
            let mut slow = Vec::new();
            for i in 0..points.len() {
                for j in i + 1..points.len() {
                    if dist2(points[i], points[j]) < r * r {
                        slow.push((i, j));
                    }
                }
            }
            prop_assert_eq!(fast, slow);
        }

        /// Candidates within a reach larger than the cell side: every point
        /// closer than the reach is among them, each once, never `i` itself.
        #[test]
        fn candidates_within_a_reach_cover_the_disc(
            pts in prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0), 1..120),
            side in 0.5f64..10.0,
            reach in 0.1f64..40.0,
        ) {
            let points: Vec<Point> = pts.iter().map(|&(x, y)| [x, y]).collect();
            let list = CellList::new(&points, side);
            for i in 0..points.len() {
                let mut seen = vec![0u32; points.len()];
                list.for_each_candidate_within(i, reach, |j| seen[j] += 1);
                prop_assert_eq!(seen[i], 0);
                for j in 0..points.len() {
                    prop_assert!(seen[j] <= 1);
                    if j != i && dist2(points[i], points[j]) < reach * reach {
                        prop_assert_eq!(seen[j], 1, "point {} missed from {}", j, i);
                    }
                }
            }
        }
    }
}
