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
//!
//! When only a span of the particles can have moved (the rest held fixed outside a window), the
//! lists can be rebuilt over that span alone ([`NeighbourList::plan_part`], then
//! [`NeighbourList::build_part`]), giving exactly the lists a whole rebuild would.

use super::cell_list::{CellGrid, CellList, CellOrder};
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
    /// How many times it has been built, and of those how many only in part.
    pub builds: usize,
    pub part_builds: usize,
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
        pos.par_iter().zip(self.built_at.par_iter()).any(|(p, q)| moved_past(*p, *q, limit))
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
        // Arrays already in cell order (as after a reordering) are scanned without the index.
        let sorted = list.order.par_iter().enumerate().all(|(k, &i)| k == i as usize);
        let chunks = scan(grid, &list.start, if sorted { None } else { Some(&list.order) }, pos, radius, self.skin, 0..pos.len());
        self.start.clear();
        self.start.reserve(pos.len() + 1);
        self.start.push(0);
        self.index.clear();
        append(&mut self.start, &mut self.index, chunks);
        self.assign_slots(pos.len());
        self.built_at.clear();
        self.built_at.extend_from_slice(pos);
        self.builds += 1;
    }

    /// Rebuilds the lists of particles `from..to` only, the others' kept: exactly what
    /// [`NeighbourList::build`] would give when the arrays are in cell order (`cell_start`, the
    /// cell list's starts), the particles outside `from..to` are where the lists were built and
    /// keep their indices, and their lists name none of the particles in `from..to` that could
    /// have changed — as [`NeighbourList::plan_part`] checks. Returns the lists it replaced
    /// (starts, candidates), for the springs to be carried from.
    pub fn build_part(
        &mut self,
        grid: &CellGrid,
        cell_start: &[u32],
        pos: &[[f64; 3]],
        radius: &[f64],
        from: usize,
        to: usize,
    ) -> (Vec<u32>, Vec<u32>) {
        let chunks = scan(grid, cell_start, None, pos, radius, self.skin, from..to);
        let (old_start, old_index) = (std::mem::take(&mut self.start), std::mem::take(&mut self.index));
        let (lo, hi) = (old_start[from] as usize, old_start[to] as usize);
        self.start.extend_from_slice(&old_start[..=from]);
        self.index.extend_from_slice(&old_index[..lo]);
        append(&mut self.start, &mut self.index, chunks);
        let shift = *self.start.last().unwrap() as i64 - hi as i64;
        self.start.extend(old_start[to + 1..].iter().map(|&s| (s as i64 + shift) as u32));
        self.index.extend_from_slice(&old_index[hi..]);
        self.assign_slots(pos.len());
        self.built_at[from..to].copy_from_slice(&pos[from..to]);
        self.builds += 1;
        self.part_builds += 1;
        (old_start, old_index)
    }

    /// Whether a reordering by `list` (the cell list of `pos`, before it is applied) can keep
    /// the lists of all but the particles from `a` to `b` and some before `a`, and rebuild only
    /// those ([`NeighbourList::build_part`], after the reordering): the particles outside `a..b`
    /// must keep their places in the order and be where the lists were built, and the kept lists
    /// must name none of the particles that may move. Returns where the rebuilt lists start:
    /// a cell's reach before the span (the first cell whose neighbours may lie in it).
    pub fn plan_part(&self, grid: &CellGrid, list: &CellList, pos: &[[f64; 3]], a: usize, b: usize) -> Option<usize> {
        let n = pos.len();
        if a >= b || b > n || self.built_at.len() != n || self.start.len() != n + 1 {
            return None;
        }
        let built_at = &self.built_at;
        let kept = |k: usize| list.order[k] as usize == k && pos[k] == built_at[k];
        if !(0..a).into_par_iter().chain((b..n).into_par_iter()).all(kept) {
            return None;
        }
        // The span's first particle after the reordering has the lowest cell in it; a cell's
        // neighbours are numbered at most one step of each axis below it.
        let [d_mid, d_fast] = match grid.order {
            CellOrder::Layers => [grid.dims[1], grid.dims[0]],
            CellOrder::Slabs => [grid.dims[1], grid.dims[2]],
        };
        let lowest = grid.cell_of(pos[list.order[a] as usize]);
        let from = list.start[lowest.saturating_sub(d_mid * d_fast + d_fast + 1)] as usize;
        let hold = self.index[..self.start[from.min(a)] as usize].par_iter().all(|&j| (j as usize) < a);
        (from <= a && hold).then_some(from)
    }

    /// Slots for the pairs that cross blocks, by source block; the incoming lists by target.
    fn assign_slots(&mut self, n: usize) {
        let blocks = n.div_ceil(BLOCK);
        self.slot.clear();
        self.slot.reserve(self.index.len());
        self.slot_start.clear();
        let mut by_target: Vec<Vec<(u32, u32)>> = vec![Vec::new(); blocks];
        let mut next = 0u32;
        for i in 0..n {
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

/// Whether a particle at `x`, listed at `q`, has moved farther than √`limit` (the squared
/// displacement of [`NeighbourList::staleness_limit`]).
#[inline(always)]
pub fn moved_past(x: [f64; 3], q: [f64; 3], limit: f64) -> bool {
    let d = [x[0] - q[0], x[1] - q[1], x[2] - q[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > limit
}

/// Particles `range`'s candidates, in chunks (counts per particle, candidates flat): the cells
/// around each particle scanned z, y, x, each cell's particles in array order (`order`, or the
/// arrays themselves when None — already in cell order, when a cell numbered before a
/// particle's own holds only particles before it and is passed over whole).
fn scan(
    grid: &CellGrid,
    cell_start: &[u32],
    order: Option<&[u32]>,
    pos: &[[f64; 3]],
    radius: &[f64],
    skin: f64,
    range: std::ops::Range<usize>,
) -> Vec<(Vec<u32>, Vec<u32>)> {
    const CHUNK: usize = 2048;
    let [nx, ny, nz] = grid.dims;
    let first = range.start;
    (0..range.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (lo, hi) = (first + c * CHUNK, (first + (c + 1) * CHUNK).min(range.end));
            let mut counts = Vec::with_capacity(hi - lo);
            let mut out = Vec::with_capacity(8 * (hi - lo));
            for i in lo..hi {
                let before = out.len();
                let (xi, ri) = (pos[i], radius[i]);
                let [cx, cy, cz] = grid.coords_of(xi);
                let own = grid.index([cx, cy, cz]);
                let mut consider = |j: usize| {
                    if j <= i {
                        return;
                    }
                    let q = pos[j];
                    let d = [q[0] - xi[0], q[1] - xi[1], q[2] - xi[2]];
                    let reach = ri + radius[j] + skin;
                    if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach {
                        out.push(j as u32);
                    }
                };
                for z in cz.saturating_sub(1)..=(cz + 1).min(nz - 1) {
                    for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                        for x in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                            let cell = grid.index([x, y, z]);
                            let members = cell_start[cell] as usize..cell_start[cell + 1] as usize;
                            match order {
                                Some(order) => order[members].iter().for_each(|&j| consider(j as usize)),
                                None if cell >= own => members.for_each(&mut consider),
                                None => {}
                            }
                        }
                    }
                }
                counts.push((out.len() - before) as u32);
            }
            (counts, out)
        })
        .collect()
}

/// Appends scanned chunks to flat lists (`start` holds its first offset already).
fn append(start: &mut Vec<u32>, index: &mut Vec<u32>, chunks: Vec<(Vec<u32>, Vec<u32>)>) {
    let mut total = *start.last().unwrap();
    for (counts, v) in chunks {
        for c in counts {
            total += c;
            start.push(total);
        }
        index.extend_from_slice(&v);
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
        let mut next = crate::test_random::uniform(12345);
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
                let (i, k) = (0..pos.len())
                    .flat_map(|i| (0..nl.of(i).len()).map(move |k| (i, k)))
                    .find(|&(i, k)| nl.slots_of(i)[k] == slot)
                    .unwrap();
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

    /// Rebuilding only a span of the lists (particles moved only in it) gives exactly the lists
    /// of a whole rebuild — starts, candidates in order, slots and incoming lists — in either
    /// cell order, for spans that start mid-block and clouds where the span's particles change
    /// cells.
    #[test]
    fn a_part_rebuild_equals_a_whole_one() {
        let mut state = 777u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (skin, r) = (0.0003, 0.0015);
        let mut planned = 0;
        for trial in 0..12 {
            let mut grid = CellGrid::new([0.0; 3], [0.12, 0.02, 0.03], 2.0 * r + skin);
            grid.order = if trial % 2 == 0 { CellOrder::Slabs } else { CellOrder::Layers };
            let mut pos: Vec<[f64; 3]> = (0..3000).map(|_| [0.12 * next(), 0.02 * next(), 0.015 * next()]).collect();
            let radius = vec![r; pos.len()];
            let sort = |pos: &mut Vec<[f64; 3]>| {
                let list = CellList::build(&grid, pos);
                *pos = list.order.iter().map(|&k| pos[k as usize]).collect();
            };
            sort(&mut pos);
            let mut kept = NeighbourList::new(skin);
            kept.build(&grid, &pos, &radius);
            let (a, b) = (700 + 37 * trial, 2100 + 11 * trial);
            // Only the span's inner particles move (its edges, like a window's, are held).
            for x in &mut pos[a + 150..b - 150] {
                for c in 0..3 {
                    x[c] += 0.3 * skin * (next() - 0.5) * if trial < 6 { 1.0 } else { 6.0 };
                }
            }
            let list = CellList::build(&grid, &pos);
            let Some(from) = kept.plan_part(&grid, &list, &pos, a, b) else {
                continue;
            };
            planned += 1;
            let moved: Vec<[f64; 3]> = list.order.iter().map(|&k| pos[k as usize]).collect();
            let _ = kept.build_part(&grid, &list.start, &moved, &radius, from, b);
            let mut whole = NeighbourList::new(skin);
            whole.build(&grid, &moved, &radius);
            assert!(from < a, "trial {trial}: rebuilt from {from}, span from {a}");
            assert_eq!((&kept.start, &kept.index, &kept.slot), (&whole.start, &whole.index, &whole.slot), "trial {trial}");
            assert_eq!(
                (&kept.slot_start, &kept.in_start, &kept.incoming),
                (&whole.slot_start, &whole.in_start, &whole.incoming),
                "trial {trial}"
            );
            assert_eq!(kept.built_at(), whole.built_at());
        }
        assert!(planned >= 6, "{planned} of 12 trials could rebuild in part");
    }
}
