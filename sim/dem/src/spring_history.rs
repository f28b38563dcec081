//! The tangential springs' memory (see [`super::contact`]): one spring per touching pair, kept
//! beside the pair's entry in the neighbour lists, and one per grain touching a wall or an
//! intruder, kept by the grain's id and the surface.
//!
//! When the lists are rebuilt — and the particle arrays reordered by cell with them — each new
//! pair takes its spring from the old lists, found through the permutation, with its sign turned
//! when the pair's two particles swapped which one lists the other.

use super::neighbour_list::NeighbourList;
use super::vec3::V3;
use rayon::prelude::*;

/// The surfaces a grain can touch besides another grain: the floor and four side walls, then
/// the intruders in order.
pub const WALLS: u64 = 5;

/// The key of grain `id`'s contact with surface `surface` (a wall 0–4, intruder b at 5 + b).
#[inline]
pub fn surface_key(id: u32, surface: u64) -> u64 {
    ((id as u64) << 16) | surface
}

/// The spring of a surface contact in `springs` (sorted by key), zero when it is new.
#[inline]
pub fn surface_spring(springs: &[(u64, V3)], key: u64) -> V3 {
    match springs.binary_search_by_key(&key, |e| e.0) {
        Ok(at) => springs[at].1,
        Err(_) => [0.0; 3],
    }
}

/// The pairs' springs for the `new` lists, from the `old` lists (`old_start`, `old_index`) and
/// their springs; `old_of_new[i]` is new particle i's index in the old arrays. Empty history
/// (all zero) when the old lists do not fit the permutation.
pub fn carry_pairs(old_start: &[u32], old_index: &[u32], old_springs: &[V3], old_of_new: &[u32], new: &NeighbourList) -> Vec<V3> {
    carry_pairs_of(old_start, old_index, old_springs, old_of_new, new, 0..old_of_new.len())
}

/// [`carry_pairs`] for the lists of new particles `range` only (their entries, in order).
pub fn carry_pairs_of(
    old_start: &[u32],
    old_index: &[u32],
    old_springs: &[V3],
    old_of_new: &[u32],
    new: &NeighbourList,
    range: std::ops::Range<usize>,
) -> Vec<V3> {
    let old_n = old_start.len().saturating_sub(1);
    let fits = old_springs.len() == old_index.len() && old_of_new.par_iter().all(|&o| (o as usize) < old_n);
    let first = new.start[range.start] as usize;
    let mut carried = vec![[0.0; 3]; new.start[range.end] as usize - first];
    if !fits || old_springs.par_iter().all(|s| *s == [0.0; 3]) {
        return carried;
    }
    let find = |a: u32, b: u32| -> V3 {
        let (lo, hi) = (old_start[a as usize] as usize, old_start[a as usize + 1] as usize);
        match old_index[lo..hi].iter().position(|&j| j == b) {
            Some(k) => old_springs[lo + k],
            None => [0.0; 3],
        }
    };
    // In chunks of particles, each filling its own part of the output.
    const CHUNK: usize = 2048;
    let mut parts = Vec::with_capacity(range.len().div_ceil(CHUNK));
    let mut rest = &mut carried[..];
    for lo in range.clone().step_by(CHUNK) {
        let hi = (lo + CHUNK).min(range.end);
        let (part, tail) = rest.split_at_mut((new.start[hi] - new.start[lo]) as usize);
        parts.push((lo..hi, part));
        rest = tail;
    }
    parts.into_par_iter().for_each(|(particles, part)| {
        let mut k = 0;
        for i in particles {
            let oi = old_of_new[i];
            for &j in new.of(i) {
                let oj = old_of_new[j as usize];
                part[k] = if oi < oj {
                    find(oi, oj)
                } else {
                    let s = find(oj, oi);
                    [-s[0], -s[1], -s[2]]
                };
                k += 1;
            }
        }
    });
    carried
}
