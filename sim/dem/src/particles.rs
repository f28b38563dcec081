//! The grains' state in flat arrays (one entry per sphere), and the benchmark's lattice bed.

use rayon::prelude::*;

/// Particle state, one entry per sphere (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    pub pos: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    pub omega: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// A label that follows each particle through the engine's reorderings (its index when it
    /// was pushed), so snapshots can follow the same grains.
    pub id: Vec<u32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn push(&mut self, p: [f64; 3], radius: f64, density: f64) {
        self.pos.push(p);
        self.vel.push([0.0; 3]);
        self.omega.push([0.0; 3]);
        self.radius.push(radius);
        self.mass.push(density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3));
        self.id.push(self.id.len() as u32);
    }
    /// Keeps the first `n` particles.
    pub fn truncate(&mut self, n: usize) {
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.omega.truncate(n);
        self.radius.truncate(n);
        self.mass.truncate(n);
        self.id.truncate(n);
    }
    /// Keeps the particles for which `keep(index)` holds.
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let order: Vec<u32> = (0..self.len()).filter(|&i| keep(i)).map(|i| i as u32).collect();
        self.permute(&order);
    }
    pub(crate) fn permute(&mut self, order: &[u32]) {
        fn take<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
            order.iter().map(|&i| v[i as usize]).collect()
        }
        self.pos = take(&self.pos, order);
        self.vel = take(&self.vel, order);
        self.omega = take(&self.omega, order);
        self.radius = take(&self.radius, order);
        self.mass = take(&self.mass, order);
        self.id = take(&self.id, order);
    }
    /// FNV-1a over the bits of every position, velocity and spin, in array order: equal for
    /// bit-identical states (any thread count), changed by any change of the arithmetic.
    pub fn digest(&self) -> u64 {
        digest_of(self.pos.iter().chain(&self.vel).chain(&self.omega).flatten().copied())
    }
    /// [`Particles::permute`] for an `order` that is the identity outside `lo..hi` (and so maps
    /// that span onto itself): only the span is moved.
    pub(crate) fn permute_span(&mut self, order: &[u32], lo: usize, hi: usize) {
        fn take_span<T: Copy + Send + Sync>(v: &mut [T], order: &[u32], lo: usize, hi: usize) {
            let span: Vec<T> = order[lo..hi].par_iter().map(|&i| v[i as usize]).collect();
            v[lo..hi].copy_from_slice(&span);
        }
        take_span(&mut self.pos, order, lo, hi);
        take_span(&mut self.vel, order, lo, hi);
        take_span(&mut self.omega, order, lo, hi);
        take_span(&mut self.radius, order, lo, hi);
        take_span(&mut self.mass, order, lo, hi);
        take_span(&mut self.id, order, lo, hi);
    }
}

/// The benchmark bed of `bench/liggghts-bed.in`: spheres of `diameter` on the simple
/// cubic lattice of spacing `spacing` whose points fall inside `[lo, hi]` (m).
pub fn lattice_bed(lo: [f64; 3], hi: [f64; 3], spacing: f64, diameter: f64, density: f64) -> Particles {
    let mut p = Particles::default();
    let first = |d: usize| (lo[d] / spacing).ceil() as i64;
    let last = |d: usize| (hi[d] / spacing).floor() as i64;
    for k in first(2)..=last(2) {
        for j in first(1)..=last(1) {
            for i in first(0)..=last(0) {
                p.push([i as f64 * spacing, j as f64 * spacing, k as f64 * spacing], diameter / 2.0, density);
            }
        }
    }
    p
}

/// FNV-1a over the bits of `values`, in order (the state digests).
pub fn digest_of(values: impl Iterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in values {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}
