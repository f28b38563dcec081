//! Neighbour search: particles binned into cubic cells at least one interaction range wide,
//! the bins laid out by a counting sort (cell-ordered index, flat arrays), and each pair within
//! range found by looking at a cell and its 13 "forward" neighbours — every pair once.
//!
//! Cells are numbered x fastest, then y, then z ([`CellOrder::Layers`]), or z fastest, then y,
//! then x ([`CellOrder::Slabs`]: slabs across x, for a domain simulated in a window moving along
//! x — the grains outside it then sit in whole runs of the arrays); the particle order the sort
//! gives is the order the engine will reorder its arrays by, so neighbouring particles sit near
//! each other in memory.

use rayon::prelude::*;

/// How cells are numbered: which axis varies slowest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CellOrder {
    /// z slowest, x fastest: horizontal layers.
    #[default]
    Layers,
    /// x slowest, z fastest: slabs across x.
    Slabs,
}

impl CellOrder {
    /// The axes from slowest to fastest.
    fn axes(self) -> [usize; 3] {
        match self {
            CellOrder::Layers => [2, 1, 0],
            CellOrder::Slabs => [0, 1, 2],
        }
    }
}

/// Cells of a box `[lo, hi]` (m) of side at least `range`.
#[derive(Clone, Debug)]
pub struct CellGrid {
    pub lo: [f64; 3],
    pub cell: f64,
    pub dims: [usize; 3],
    pub order: CellOrder,
}

impl CellGrid {
    pub fn new(lo: [f64; 3], hi: [f64; 3], range: f64) -> CellGrid {
        let dims = [0, 1, 2].map(|d| (((hi[d] - lo[d]) / range).floor() as usize).max(1));
        // Cells at least `range` wide: the box divided into whole cells.
        let cell = (0..3).map(|d| (hi[d] - lo[d]) / dims[d] as f64).fold(f64::INFINITY, f64::min).max(range);
        let dims = [0, 1, 2].map(|d| (((hi[d] - lo[d]) / cell).ceil() as usize).max(1));
        CellGrid { lo, cell, dims, order: CellOrder::Layers }
    }

    pub fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// The cell of a point (points outside the box, by less than a cell, are clamped into its
    /// border cells and still meet their neighbours).
    #[inline]
    pub fn cell_of(&self, p: [f64; 3]) -> usize {
        self.index(self.coords_of(p))
    }

    /// The cell coordinates (x, y, z) of a point, clamped into the box as [`CellGrid::cell_of`].
    #[inline]
    pub fn coords_of(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|d| (((p[d] - self.lo[d]) / self.cell).floor().max(0.0) as usize).min(self.dims[d] - 1))
    }

    /// The number of the cell at coordinates `c` (x, y, z), in the grid's order.
    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        let [a, b, f] = self.order.axes();
        (c[a] * self.dims[b] + c[b]) * self.dims[f] + c[f]
    }
}

/// Particles sorted by cell: `order[start[c]..start[c + 1]]` are the particles in cell `c`.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    pub order: Vec<u32>,
    pub start: Vec<u32>,
}

impl CellList {
    /// Bins `positions` by a counting sort (stable: within a cell, particles keep their order).
    pub fn build(grid: &CellGrid, positions: &[[f64; 3]]) -> CellList {
        let n_cells = grid.cells();
        let cell: Vec<u32> = positions.par_iter().with_min_len(4096).map(|p| grid.cell_of(*p) as u32).collect();
        let mut start = vec![0u32; n_cells + 1];
        for &c in &cell {
            start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; positions.len()];
        for (i, &c) in cell.iter().enumerate() {
            order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        CellList { order, start }
    }

    /// Calls `visit(i, j)` for every pair closer than `range` (each pair once, i ≠ j).
    pub fn for_each_pair(&self, grid: &CellGrid, positions: &[[f64; 3]], range: f64, mut visit: impl FnMut(usize, usize)) {
        let r2 = range * range;
        let [nx, ny, nz] = grid.dims;
        // The cell itself and the 13 neighbours "after" it: each neighbouring pair of cells once.
        const FORWARD: [(isize, isize, isize); 13] = [
            (1, 0, 0),
            (-1, 1, 0),
            (0, 1, 0),
            (1, 1, 0),
            (-1, -1, 1),
            (0, -1, 1),
            (1, -1, 1),
            (-1, 0, 1),
            (0, 0, 1),
            (1, 0, 1),
            (-1, 1, 1),
            (0, 1, 1),
            (1, 1, 1),
        ];
        let members = |c: usize| &self.order[self.start[c] as usize..self.start[c + 1] as usize];
        let close = |a: usize, b: usize| {
            let (p, q) = (positions[a], positions[b]);
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < r2
        };
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = grid.index([x, y, z]);
                    let here = members(c);
                    for (k, &a) in here.iter().enumerate() {
                        for &b in &here[k + 1..] {
                            if close(a as usize, b as usize) {
                                visit(a as usize, b as usize);
                            }
                        }
                    }
                    for (dx, dy, dz) in FORWARD {
                        let (xx, yy, zz) = (x as isize + dx, y as isize + dy, z as isize + dz);
                        if xx < 0 || yy < 0 || zz < 0 || xx >= nx as isize || yy >= ny as isize || zz >= nz as isize {
                            continue;
                        }
                        let other = members(grid.index([xx as usize, yy as usize, zz as usize]));
                        for &a in here {
                            for &b in other {
                                if close(a as usize, b as usize) {
                                    visit(a as usize, b as usize);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Against every pair by brute force, for random clouds (some points outside the box).
    #[test]
    fn finds_every_pair_once() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        for trial in 0..20 {
            let n = 50 + trial * 37;
            let range = 0.003 + 0.001 * (trial % 3) as f64;
            let (lo, hi) = ([0.0, 0.0, 0.0], [0.03, 0.02, 0.025]);
            let pts: Vec<[f64; 3]> =
                (0..n).map(|_| [rng.random_range(-0.001..0.031), rng.random_range(0.0..0.02), rng.random_range(0.0..0.026)]).collect();
            let mut grid = CellGrid::new(lo, hi, range);
            if trial % 2 == 1 {
                grid.order = CellOrder::Slabs;
            }
            assert!(grid.cell >= range);
            let list = CellList::build(&grid, &pts);
            let mut found = Vec::new();
            list.for_each_pair(&grid, &pts, range, |a, b| found.push((a.min(b), a.max(b))));
            let mut sorted = found.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), found.len(), "a pair visited twice");
            let mut brute = Vec::new();
            for a in 0..n {
                for b in a + 1..n {
                    let d: f64 = (0..3).map(|k| (pts[a][k] - pts[b][k]).powi(2)).sum();
                    if d < range * range {
                        brute.push((a, b));
                    }
                }
            }
            assert_eq!(sorted, brute, "trial {trial}");
        }
    }
}
