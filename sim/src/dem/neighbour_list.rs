//! Verlet neighbour lists: for each particle, the particles within its contact range plus a
//! skin, found once through the cell list and reused for as many steps as no particle has moved
//! more than half the skin since (then no pair can have come into contact unlisted). The forces
//! then visit a handful of candidates per particle instead of 27 cells' worth, and the cells
//! are rebuilt only with the list.
//!
//! Each particle's candidates are kept in the order the cell scan meets them (cells z, y, x,
//! then the cell's particles in array order), so the forces are summed in the same fixed order
//! whatever the thread count.

use super::cell_list::{CellGrid, CellList};
use rayon::prelude::*;

/// Candidates per particle, flat: `index[start[i]..start[i + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    pub start: Vec<u32>,
    pub index: Vec<u32>,
    /// Positions when the list was built.
    built_at: Vec<[f64; 3]>,
    pub skin: f64,
    /// How many times it has been built.
    pub builds: usize,
}

impl NeighbourList {
    pub fn new(skin: f64) -> NeighbourList {
        NeighbourList { skin, ..Default::default() }
    }

    /// Whether some particle has moved more than half the skin since the list was built (or the
    /// particles are not the ones it was built for).
    pub fn stale(&self, pos: &[[f64; 3]]) -> bool {
        if self.built_at.len() != pos.len() {
            return true;
        }
        let limit = 0.25 * self.skin * self.skin;
        pos.par_iter().zip(self.built_at.par_iter()).any(|(p, q)| {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > limit
        })
    }

    /// Rebuilds from the particles' positions and radii; `grid`'s cells must be at least the
    /// largest diameter plus the skin wide.
    pub fn build(&mut self, grid: &CellGrid, pos: &[[f64; 3]], radius: &[f64]) {
        let list = CellList::build(grid, pos);
        let [nx, ny, nz] = grid.dims;
        let skin = self.skin;
        let per: Vec<Vec<u32>> = (0..pos.len())
            .into_par_iter()
            .map(|i| {
                let (xi, ri) = (pos[i], radius[i]);
                let c = grid.cell_of(xi);
                let (cx, cy, cz) = (c % nx, (c / nx) % ny, c / (nx * ny));
                let mut out = Vec::with_capacity(16);
                for z in cz.saturating_sub(1)..=(cz + 1).min(nz - 1) {
                    for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                        for x in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                            let cell = (z * ny + y) * nx + x;
                            for &j in &list.order[list.start[cell] as usize..list.start[cell + 1] as usize] {
                                if j as usize == i {
                                    continue;
                                }
                                let q = pos[j as usize];
                                let d = [q[0] - xi[0], q[1] - xi[1], q[2] - xi[2]];
                                let range = ri + radius[j as usize] + skin;
                                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < range * range {
                                    out.push(j);
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect();
        self.start.clear();
        self.start.reserve(pos.len() + 1);
        self.start.push(0);
        let mut total = 0u32;
        for v in &per {
            total += v.len() as u32;
            self.start.push(total);
        }
        self.index.clear();
        self.index.reserve(total as usize);
        for v in per {
            self.index.extend_from_slice(&v);
        }
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.builds += 1;
    }

    /// The positions the list was built at.
    pub fn built_at(&self) -> &[[f64; 3]] {
        &self.built_at
    }

    /// Particle `i`'s candidates.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Bytes held per particle (the list, its offsets and the positions it was built at).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.built_at.len().max(1) as f64;
        (self.index.len() * 4 + self.start.len() * 4 + self.built_at.len() * 24) as f64 / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair within range appears in both particles' lists, and nothing beyond range + skin.
    #[test]
    fn lists_hold_exactly_the_pairs_in_range() {
        let mut pos = Vec::new();
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..600 {
            pos.push([0.03 * next(), 0.02 * next(), 0.02 * next()]);
        }
        let radius: Vec<f64> = (0..pos.len()).map(|i| 0.0012 + 0.0003 * (i % 3) as f64).collect();
        let skin = 0.0004;
        let grid = CellGrid::new([0.0; 3], [0.03, 0.02, 0.02], 2.0 * 0.0018 + skin);
        let mut nl = NeighbourList::new(skin);
        nl.build(&grid, &pos, &radius);
        for i in 0..pos.len() {
            for j in 0..pos.len() {
                if i == j {
                    continue;
                }
                let d: f64 = (0..3).map(|k| (pos[i][k] - pos[j][k]).powi(2)).sum::<f64>().sqrt();
                let listed = nl.of(i).contains(&(j as u32));
                assert_eq!(listed, d < radius[i] + radius[j] + skin, "pair {i} {j} at {d}");
            }
        }
        assert!(!nl.stale(&pos));
        let mut moved = pos.clone();
        moved[7][0] += 0.6 * skin;
        assert!(nl.stale(&moved));
    }
}
