//! The DEM engine: spheres in flat arrays, in a box open at the top, under gravity, stepped by
//! velocity Verlet (translation and rotation) with the thesis' contact law.
//!
//! Each step: half kick, drift, neighbour search (Verlet lists with a skin of [`SKIN`] diameters,
//! rebuilt through a cell list when a particle has moved half the skin — and then the arrays are
//! reordered by cell so neighbours sit together in memory), forces, half kick. Forces are *gathered*: each particle sums its own contacts, in the fixed order the
//! cells give, in parallel over particles — so the result does not depend on the thread count
//! (each pair is evaluated from both sides; the two evaluations are exact mirrors).

use super::cell_list::{CellGrid, CellList};
use super::contact::ContactLaw;
use super::neighbour_list::NeighbourList;
use rayon::prelude::*;

/// The neighbour lists' skin, in largest diameters.
pub const SKIN: f64 = 0.1;

/// Particle state, one entry per sphere (SI units).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    pub pos: Vec<[f64; 3]>,
    pub vel: Vec<[f64; 3]>,
    pub omega: Vec<[f64; 3]>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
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
    }
    /// Keeps the first `n` particles.
    pub fn truncate(&mut self, n: usize) {
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.omega.truncate(n);
        self.radius.truncate(n);
        self.mass.truncate(n);
    }
    fn permute(&mut self, order: &[u32]) {
        fn take<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
            order.iter().map(|&i| v[i as usize]).collect()
        }
        self.pos = take(&self.pos, order);
        self.vel = take(&self.vel, order);
        self.omega = take(&self.omega, order);
        self.radius = take(&self.radius, order);
        self.mass = take(&self.mass, order);
    }
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Velocity of the point at `arm` from the centre of a sphere moving at `v` and spinning at `w`.
#[inline]
fn surface_velocity(v: [f64; 3], w: [f64; 3], arm: [f64; 3]) -> [f64; 3] {
    let spin = cross(w, arm);
    [v[0] + spin[0], v[1] + spin[1], v[2] + spin[2]]
}

/// Force and torque on a sphere (centre `c`, radius `r`, velocity `v`, spin `w`) touching a
/// surface along unit normal `n` (from the sphere towards the surface) with overlap `delta`, the
/// surface moving at `v_other` at the contact point.
#[inline]
fn contact(law: &ContactLaw, n: [f64; 3], delta: f64, r: f64, v: [f64; 3], w: [f64; 3], v_other: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let arm = scale(n, r);
    // Velocity of the other surface relative to this sphere's contact point.
    let rel = sub(v_other, surface_velocity(v, w, arm));
    let v_sep = dot(rel, n);
    let f_n = law.normal_force(delta, v_sep);
    let vt = sub(rel, scale(n, v_sep));
    // This sphere slides at −vt against the other surface: friction along +vt.
    let fs = law.friction(f_n, [-vt[0], -vt[1], -vt[2]]);
    let force = [fs[0] - f_n * n[0], fs[1] - f_n * n[1], fs[2] - f_n * n[2]];
    (force, cross(arm, fs))
}

/// A box [0, size] open at the top, with its particles, law, gravity and time step.
pub struct Engine {
    pub particles: Particles,
    pub law: ContactLaw,
    pub wall_law: ContactLaw,
    pub size: [f64; 3],
    pub gravity: f64,
    pub dt: f64,
    pub steps: usize,
    grid: CellGrid,
    neighbours: NeighbourList,
    force: Vec<[f64; 3]>,
    torque: Vec<[f64; 3]>,
    /// Wall time (s) spent in neighbour search (staleness checks, reordering, list builds), in
    /// forces and in the integration's kicks and drift.
    pub time_neighbours_s: f64,
    pub time_forces_s: f64,
    pub time_integrate_s: f64,
}

impl Engine {
    pub fn new(particles: Particles, law: ContactLaw, wall_law: ContactLaw, size: [f64; 3], dt: f64) -> Engine {
        let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
        // Cells one diameter and the skin wide; the box's height doubled so a splashing grain
        // stays binned.
        let skin = SKIN * 2.0 * r_max;
        let grid = CellGrid::new([0.0; 3], [size[0], size[1], 2.0 * size[2]], 2.0 * r_max + skin);
        let n = particles.len();
        let mut e = Engine { particles, law, wall_law, size, gravity: 9.81, dt, steps: 0, grid, neighbours: NeighbourList::new(skin), force: vec![[0.0; 3]; n], torque: vec![[0.0; 3]; n], time_neighbours_s: 0.0, time_forces_s: 0.0, time_integrate_s: 0.0 };
        e.reorder();
        e.compute_forces();
        e
    }

    /// Reorders the particle arrays by cell (and rebuilds the neighbour lists for the new order).
    fn reorder(&mut self) {
        let list = CellList::build(&self.grid, &self.particles.pos);
        self.particles.permute(&list.order);
        self.neighbours.build(&self.grid, &self.particles.pos, &self.particles.radius);
    }

    /// Times the neighbour lists have been built.
    pub fn neighbour_builds(&self) -> usize {
        self.neighbours.builds
    }

    /// Bytes per particle: its state and force arrays, and its share of the neighbour lists.
    pub fn bytes_per_particle(&self) -> f64 {
        // pos, vel, omega (3 × 24), radius, mass (2 × 8), force, torque (2 × 24).
        (3 * 24 + 2 * 8 + 2 * 24) as f64 + self.neighbours.bytes_per_particle()
    }

    fn compute_forces(&mut self) {
        let started = std::time::Instant::now();
        if self.neighbours.stale(&self.particles.pos) {
            self.reorder();
        }
        self.time_neighbours_s += started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let p = &self.particles;
        let (neighbours, law, wall, size, g) = (&self.neighbours, &self.law, &self.wall_law, self.size, self.gravity);
        self.force.par_iter_mut().zip(self.torque.par_iter_mut()).enumerate().for_each(|(i, (f, t))| {
            let (xi, ri, vi, wi) = (p.pos[i], p.radius[i], p.vel[i], p.omega[i]);
            let mut force = [0.0, 0.0, -p.mass[i] * g];
            let mut torque = [0.0; 3];
            let mut add = |(df, dt): ([f64; 3], [f64; 3])| {
                for k in 0..3 {
                    force[k] += df[k];
                    torque[k] += dt[k];
                }
            };
            for &j in neighbours.of(i) {
                let j = j as usize;
                let d = sub(p.pos[j], xi);
                let dist2 = dot(d, d);
                let reach = ri + p.radius[j];
                if dist2 >= reach * reach || dist2 == 0.0 {
                    continue;
                }
                let dist = dist2.sqrt();
                let n = scale(d, 1.0 / dist);
                let v_other = surface_velocity(p.vel[j], p.omega[j], scale(n, -p.radius[j]));
                add(contact(law, n, reach - dist, ri, vi, wi, v_other));
            }
            // Walls: the floor and the four sides (the top is open).
            let walls = [([0.0, 0.0, -1.0], xi[2]), ([-1.0, 0.0, 0.0], xi[0]), ([1.0, 0.0, 0.0], size[0] - xi[0]), ([0.0, -1.0, 0.0], xi[1]), ([0.0, 1.0, 0.0], size[1] - xi[1])];
            for (n, gap) in walls {
                if gap < ri {
                    add(contact(wall, n, ri - gap, ri, vi, wi, [0.0; 3]));
                }
            }
            *f = force;
            *t = torque;
        });
        self.time_forces_s += started.elapsed().as_secs_f64();
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        let started = std::time::Instant::now();
        let dt = self.dt;
        let kick = |p: &mut Particles, force: &[[f64; 3]], torque: &[[f64; 3]]| {
            p.vel.par_iter_mut().zip(p.omega.par_iter_mut()).zip(force.par_iter().zip(torque.par_iter())).zip(p.mass.par_iter().zip(p.radius.par_iter())).for_each(|(((v, w), (f, t)), (m, r))| {
                let inv_i = 1.0 / (0.4 * m * r * r);
                for k in 0..3 {
                    v[k] += 0.5 * dt * f[k] / m;
                    w[k] += 0.5 * dt * t[k] * inv_i;
                }
            });
        };
        kick(&mut self.particles, &self.force, &self.torque);
        let p = &mut self.particles;
        p.pos.par_iter_mut().zip(p.vel.par_iter()).for_each(|(x, v)| {
            for k in 0..3 {
                x[k] += dt * v[k];
            }
        });
        self.steps += 1;
        self.time_integrate_s += started.elapsed().as_secs_f64();
        // New lists when a particle has moved half the skin (the arrays reordered by cell first;
        // the force arrays are recomputed next).
        self.compute_forces();
        let started = std::time::Instant::now();
        kick(&mut self.particles, &self.force, &self.torque);
        self.time_integrate_s += started.elapsed().as_secs_f64();
    }

    /// Kinetic energy (translation and rotation), J.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len()).map(|i| 0.5 * p.mass[i] * dot(p.vel[i], p.vel[i]) + 0.5 * 0.4 * p.mass[i] * p.radius[i].powi(2) * dot(p.omega[i], p.omega[i])).sum()
    }
}

/// The benchmark bed of `../shared/bench/liggghts-bed.in`: spheres of `diameter` on the simple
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::media::Medium;

    #[test]
    fn the_benchmark_bed_has_29184_spheres() {
        let p = lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0984, 0.06], 0.00305, 0.003, 2470.0);
        assert_eq!(p.len(), 48 * 32 * 19);
    }

    fn small_bed(threads: usize) -> Particles {
        let m = Medium::glass_3mm();
        let p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5);
            for _ in 0..3000 {
                e.step();
            }
            e.particles
        })
    }

    /// A small bed falls and settles: it stays in the box, and the result is the same bit for
    /// bit on one thread and on several.
    #[test]
    fn a_bed_settles_the_same_on_any_number_of_threads() {
        let one = small_bed(1);
        let three = small_bed(3);
        assert_eq!(one, three);
        for (x, r) in one.pos.iter().zip(&one.radius) {
            assert!(x[0] > 0.0 && x[0] < 0.03 && x[1] > 0.0 && x[1] < 0.02 && x[2] > 0.5 * r, "{x:?}");
        }
        // The lattice drops ~0.05 mm (no gaps to fall into); nothing is flung out of it.
        let top = one.pos.iter().map(|x| x[2]).fold(0.0, f64::max);
        assert!(top < 0.0305, "{top}");
    }
}
