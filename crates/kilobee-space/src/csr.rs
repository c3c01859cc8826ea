use crate::{CellList, Point};

/// Neighbour lists in compressed sparse row form: the neighbours of `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, ascending. Symmetric, no self loops.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Csr {
    offsets: Vec<u32>,
    indices: Vec<u32>,
}

impl Csr {
    /// Symmetric lists from undirected edges `(i, j)`, `i != j`, over `n` nodes.
    ///
    /// # Panics
    ///
    /// When an edge names a node `>= n`, or there are 2^32 or more directed edges.
    pub fn from_edges(n: usize, edges: &[(u32, u32)]) -> Self {
        let mut degree = vec![0u32; n + 1];
        for &(i, j) in edges {
            degree[i as usize + 1] += 1;
            degree[j as usize + 1] += 1;
        }
        for i in 0..n {
            degree[i + 1] += degree[i];
        }
        let offsets = degree;
        let mut fill = offsets.clone();
        let mut indices = vec![0u32; offsets[n] as usize];
        for &(i, j) in edges {
            indices[fill[i as usize] as usize] = j;
            fill[i as usize] += 1;
            indices[fill[j as usize] as usize] = i;
            fill[j as usize] += 1;
        }
        for i in 0..n {
            indices[offsets[i] as usize..offsets[i + 1] as usize].sort_unstable();
        }
        Csr { offsets, indices }
    }

    /// Agents whose centres are closer than `r_int`.
    ///
    /// # Complexity
    ///
    /// O(N + edges) time and memory.
    pub fn within(points: &[Point], r_int: f64) -> Self {
        let mut edges = Vec::new();
        CellList::pairs_within(points, r_int, |i, j, _| edges.push((i as u32, j as u32)));
        Csr::from_edges(points.len(), &edges)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Undirected edges.
    pub fn edges(&self) -> usize {
        self.indices.len() / 2
    }

    /// The neighbours of node `i`, ascending.
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Number of neighbours of node `i`.
    ///
    /// # Panics
    ///
    /// When `i >= len()`.
    pub fn degree(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_are_symmetric_and_sorted() {
        let csr = Csr::from_edges(4, &[(2, 0), (0, 1), (3, 1)]);
        assert_eq!(csr.neighbours(0), &[1, 2]);
        assert_eq!(csr.neighbours(1), &[0, 3]);
        assert_eq!(csr.neighbours(2), &[0]);
        assert_eq!(csr.degree(3), 1);
        assert_eq!(csr.edges(), 3);
        let line = Csr::within(&[[0.0, 0.0], [1.0, 0.0], [2.5, 0.0]], 1.2);
        assert_eq!(line.neighbours(1), &[0]);
        assert_eq!(line.degree(2), 0);
    }
}
