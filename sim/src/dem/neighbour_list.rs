//! Verlet neighbour lists: for each particle, the particles within its contact range plus a
//! skin, found once through the cell list and reused for as many steps as no particle has moved
//! more than half the skin since (then no pair can have come into contact unlisted). The forces
//! then visit a handful of candidates per particle instead of 27 cells' worth, and the cells
//! are rebuilt only with the list.
//!
//! The lists are *half* lists: particle i lists only the j > i, so each pair is evaluated once
//! and its force given to both. For the parallel force loop the particles are cut into fixed
//! blocks of [`BLOCK`]; a pair within one block is added to both on the spot, a pair reaching
//! into a later block writes j's share into a slot of its own (slots laid out by source block,
//! assigned here), and each block then adds its incoming slots in the order recorded here. Each
//! particle's candidates are kept in the order the cell scan meets them (cells z, y, x, then the
//! cell's particles in array order). So every sum has one fixed order whatever the thread count.

use super::cell_list::{CellGrid, CellList};
use rayon::prelude::*;

/// Particles per block of the force loop.
pub const BLOCK: usize = 512;

/// No slot: the pair's two particles share a block.
pub const SAME_BLOCK: u32 = u32::MAX;

/// Candidates per particle, flat: `index[start[i]..start[i + 1]]` (all > i), and for each the
/// slot j's share goes to when j is in a later block.
#[derive(Clone, Debug, Default)]
pub struct NeighbourList {
    pub start: Vec<u32>,
    pub index: Vec<u32>,
    pub slot: Vec<u32>,
    /// Slots written by block a: `slot_start[a]..slot_start[a + 1]`.
    pub slot_start: Vec<u32>,
    /// Slots read by block b, in order: `incoming[in_start[b]..in_start[b + 1]]` as (slot, j).
    pub in_start: Vec<u32>,
    pub incoming: Vec<(u32, u32)>,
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
        let Some(limit) = self.staleness_limit(pos.len()) else {
            return true;
        };
        pos.par_iter().zip(self.built_at.par_iter()).any(|(p, q)| {
            let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > limit
        })
    }

    /// The squared displacement from where the lists were built past which they are stale
    /// (half the skin), or None when they were built for another number of particles.
    pub fn staleness_limit(&self, particles: usize) -> Option<f64> {
        (self.built_at.len() == particles).then_some(0.25 * self.skin * self.skin)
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
                let [cx, cy, cz] = grid.coords_of(xi);
                let mut out = Vec::with_capacity(16);
                for z in cz.saturating_sub(1)..=(cz + 1).min(nz - 1) {
                    for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                        for x in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                            let cell = grid.index([x, y, z]);
                            for &j in &list.order[list.start[cell] as usize..list.start[cell + 1] as usize] {
                                if j as usize <= i {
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
        // Slots for the pairs that cross blocks, by source block; the incoming lists by target.
        let blocks = pos.len().div_ceil(BLOCK);
        self.slot.clear();
        self.slot.reserve(self.index.len());
        self.slot_start.clear();
        let mut by_target: Vec<Vec<(u32, u32)>> = vec![Vec::new(); blocks];
        let mut next = 0u32;
        for i in 0..pos.len() {
            if i % BLOCK == 0 {
                self.slot_start.push(next);
            }
            for k in self.start[i] as usize..self.start[i + 1] as usize {
                let j = self.index[k];
                if j as usize / BLOCK == i / BLOCK {
                    self.slot.push(SAME_BLOCK);
                } else {
                    self.slot.push(next);
                    by_target[j as usize / BLOCK].push((next, j));
                    next += 1;
                }
            }
        }
        self.slot_start.push(next);
        self.in_start.clear();
        self.incoming.clear();
        self.in_start.push(0);
        for v in by_target {
            self.incoming.extend_from_slice(&v);
            self.in_start.push(self.incoming.len() as u32);
        }
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.builds += 1;
    }

    /// The positions the list was built at.
    pub fn built_at(&self) -> &[[f64; 3]] {
        &self.built_at
    }

    /// Particle `i`'s candidates (all > i).
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// The slots of particle `i`'s candidates ([`SAME_BLOCK`] or an index).
    #[inline]
    pub fn slots_of(&self, i: usize) -> &[u32] {
        &self.slot[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Number of slots (pairs crossing blocks).
    pub fn slots(&self) -> usize {
        *self.slot_start.last().unwrap_or(&0) as usize
    }

    /// Bytes held per particle (the lists, slots, offsets, incoming lists, the positions they
    /// were built at, and the slots' force and torque).
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.built_at.len().max(1) as f64;
        (self.index.len() * 8 + self.start.len() * 4 + self.incoming.len() * 8 + self.built_at.len() * 24 + self.slots() * 48) as f64 / n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair within range appears once, in the lower index's list, and nothing beyond
    /// range + skin; every pair crossing blocks has a slot, read by the higher one's block.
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
                assert_eq!(listed, j > i && d < radius[i] + radius[j] + skin, "pair {i} {j} at {d}");
            }
        }
        assert!(!nl.stale(&pos));
        let mut read = 0;
        for b in 0..pos.len().div_ceil(BLOCK) {
            for &(slot, j) in &nl.incoming[nl.in_start[b] as usize..nl.in_start[b + 1] as usize] {
                assert_eq!(j as usize / BLOCK, b);
                let (i, k) = (0..pos.len()).flat_map(|i| (0..nl.of(i).len()).map(move |k| (i, k))).find(|&(i, k)| nl.slots_of(i)[k] == slot).unwrap();
                assert_eq!(nl.of(i)[k], j);
                assert!(i / BLOCK < b);
                read += 1;
            }
        }
        assert_eq!(read, nl.slots());
        let mut moved = pos.clone();
        moved[7][0] += 0.6 * skin;
        assert!(nl.stale(&moved));
    }
}
