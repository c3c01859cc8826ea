#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub mod percolation;

use petgraph::unionfind::UnionFind;

/// Cluster observables of one graph of `n` nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Clusters {
    /// Number of nodes `N`.
    pub n: usize,
    /// Number of undirected edges `E` (each edge given counts once, even
    /// inside a cluster).
    pub edges: usize,
    /// Size of the largest cluster, S_max.
    pub largest: usize,
    /// Sum over clusters of s^2.
    pub sum_squares: u64,
}

impl Clusters {
    /// Components of the graph with the given undirected edges.
    ///
    /// # Complexity
    ///
    /// O((n + edges) alpha(n)).
    pub fn from_edges(n: usize, edges: &[(u32, u32)]) -> Self {
        let mut g = Growing::new(n);
        for &(a, b) in edges {
            g.add(a, b);
        }
        g.clusters()
    }

    /// Mean cluster size excluding the largest cluster:
    /// `<S> = sum' s^2 n(s) / sum' s n(s)` (one largest cluster removed); 0 when
    /// the largest cluster holds every node.
    pub fn mean_size(&self) -> f64 {
        let rest = self.n - self.largest;
        if rest == 0 { 0.0 } else { (self.sum_squares - (self.largest as u64).pow(2)) as f64 / rest as f64 }
    }

    /// S_max / N.
    pub fn largest_fraction(&self) -> f64 {
        self.largest as f64 / self.n.max(1) as f64
    }

    /// Mean degree `<k> = 2 E / N`.
    pub fn mean_degree(&self) -> f64 {
        2.0 * self.edges as f64 / self.n.max(1) as f64
    }
}

/// A graph that only gains edges, with cluster sizes kept up to date.
#[derive(Debug, Clone)]
pub struct Growing {
    sets: UnionFind<u32>,
    size: Vec<u32>,
    largest: usize,
    sum_squares: u64,
    edges: usize,
}

impl Growing {
    /// `n` isolated nodes, no edges.
    pub fn new(n: usize) -> Self {
        Growing { sets: UnionFind::new(n), size: vec![1; n], largest: n.min(1), sum_squares: n as u64, edges: 0 }
    }

    /// Adds the undirected edge `(a, b)`.
    pub fn add(&mut self, a: u32, b: u32) {
        self.edges += 1;
        let (ra, rb) = (self.sets.find_mut(a), self.sets.find_mut(b));
        if ra == rb {
            return;
        }
        let (sa, sb) = (self.size[ra as usize] as u64, self.size[rb as usize] as u64);
        self.sets.union(ra, rb);
        let root = self.sets.find_mut(a) as usize;
        self.size[root] = (sa + sb) as u32;
        self.sum_squares += 2 * sa * sb;
        self.largest = self.largest.max((sa + sb) as usize);
    }

    /// The cluster observables of the edges added so far.
    pub fn clusters(&self) -> Clusters {
        Clusters { n: self.size.len(), edges: self.edges, largest: self.largest, sum_squares: self.sum_squares }
    }

    /// Every cluster once, as `(root node, size)`.
    pub fn roots(&mut self) -> Vec<(usize, usize)> {
        (0..self.size.len())
            .filter(|&i| self.sets.find_mut(i as u32) as usize == i)
            .map(|i| (i, self.size[i] as usize))
            .collect()
    }
}

/// Cluster observables at every radius of `radii` (ascending), where an edge
/// `(a, b, length)` is present at radius r when `length < r`.
///
/// # Complexity
///
/// O(E log E) to sort, then O(E alpha(n) + radii); memory O(n + E).
///
/// # Panics
///
/// When `radii` is not ascending.
pub fn sweep(n: usize, edges: &[(u32, u32, f64)], radii: &[f64]) -> Vec<Clusters> {
    assert!(radii.windows(2).all(|w| w[0] <= w[1]), "radii must be ascending");
    let mut sorted: Vec<(u32, u32, f64)> = edges.to_vec();
    sorted.sort_by(|a, b| a.2.total_cmp(&b.2));
    let mut g = Growing::new(n);
    let mut next = 0;
    radii
        .iter()
        .map(|&r| {
            while next < sorted.len() && sorted[next].2 < r {
                g.add(sorted[next].0, sorted[next].1);
                next += 1;
            }
            g.clusters()
        })
        .collect()
}

/// Every pair of `points` closer than `r_max`, with its length: the input of
/// [`sweep`] for positions.
pub fn candidate_edges(points: &[kilobee_space::Point], r_max: f64) -> Vec<(u32, u32, f64)> {
    let mut edges = Vec::new();
    kilobee_space::CellList::pairs_within(points, r_max, |i, j, d| edges.push((i as u32, j as u32, d)));
    edges
}

#[cfg(test)]
mod tests {
    use super::*;
    use kilobee_space::{Arena, Csr};
    use rand::SeedableRng;

    /// Brute force: component sizes by breadth-first search.
    fn bfs_sizes(csr: &Csr) -> Vec<usize> {
        let n = csr.len();
        let mut seen = vec![false; n];
        let mut sizes = Vec::new();
        for s in 0..n {
            if seen[s] {
                continue;
            }
            seen[s] = true;
            let mut queue = vec![s];
            let mut count = 0;
            while let Some(v) = queue.pop() {
                count += 1;
                for &w in csr.neighbours(v) {
                    if !seen[w as usize] {
                        seen[w as usize] = true;
                        queue.push(w as usize);
                    }
                }
            }
            sizes.push(count);
        }
        sizes
    }

    #[test]
    fn one_pass_sweep_equals_recomputation_at_every_radius() {
        let arena = Arena::new(20.0, 3.3).unwrap();
        let radii: Vec<f64> = (0..=200).map(|i| 2.0 + i as f64 * 0.05).collect();
        for rep in 0..20 {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(rep);
            let points = arena.place(35, &mut rng).unwrap();
            let swept = sweep(points.len(), &candidate_edges(&points, 12.0), &radii);
            for (r, c) in radii.iter().zip(&swept) {
                let csr = Csr::within(&points, *r);
                let sizes = bfs_sizes(&csr);
                assert_eq!(c.largest, *sizes.iter().max().unwrap(), "r = {r}");
                assert_eq!(c.sum_squares, sizes.iter().map(|&s| (s * s) as u64).sum::<u64>());
                assert_eq!(c.edges, csr.edges());
                let mut rest = sizes.clone();
                rest.sort_unstable();
                let largest = rest.pop().unwrap();
                let expect = if rest.is_empty() {
                    0.0
                } else {
                    rest.iter().map(|&s| (s * s) as f64).sum::<f64>() / rest.iter().sum::<usize>() as f64
                };
                assert!((c.mean_size() - expect).abs() < 1e-12 && largest == c.largest);
            }
        }
    }

    proptest::proptest! {
        /// Union-find components against BFS on random graphs.
        #[test]
        fn components_match_bfs(n in 1usize..60, raw in proptest::collection::vec((0u32..60, 0u32..60), 0..120)) {
            let edges: Vec<(u32, u32)> = raw.into_iter().map(|(a, b)| (a % n as u32, b % n as u32)).filter(|(a, b)| a != b).collect();
            let c = Clusters::from_edges(n, &edges);
            let mut dedup = edges.iter().map(|&(a, b)| (a.min(b), a.max(b))).collect::<Vec<_>>();
            dedup.sort_unstable();
            dedup.dedup();
            let sizes = bfs_sizes(&Csr::from_edges(n, &dedup));
            proptest::prop_assert_eq!(c.largest, *sizes.iter().max().unwrap());
            proptest::prop_assert_eq!(c.sum_squares, sizes.iter().map(|&s| (s * s) as u64).sum::<u64>());
        }
    }
}
