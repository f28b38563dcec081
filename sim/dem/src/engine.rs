//! The DEM engine: spheres in flat arrays, in a box open at the top, under gravity, stepped by
//! velocity Verlet (translation and rotation) with the thesis' contact law.
//!
//! Each step: half kick, drift, neighbour search (Verlet lists with a skin of [`SKIN`] diameters,
//! rebuilt through a cell list when a particle has moved half the skin — and then the arrays are
//! reordered by cell so neighbours sit together in memory), forces, half kick. Each pair is
//! evaluated once (half lists) and its force given to both, in parallel over fixed blocks of
//! particles, with the pairs that cross blocks passed through slots in an order fixed when the
//! lists are built — so the result does not depend on the thread count. Every contact carries
//! its tangential spring from step to step ([`super::spring_history`]).
//!
//! The forces, the closing half kick and, in a run of steps ([`Engine::run`]), the next step's
//! opening half kick and drift are one pass over the blocks: a block is finished as soon as
//! every block whose pairs reach it has its forces (a half list reaches only later grains). The
//! blocks are cut into a segment per thread; during a run the pool's other threads wait for
//! each pass spinning (`team`) and keep their segments, so the grains stay in the cache
//! of the core that moves them.
//!
//! A [`Window`] holds the grains outside it fixed. A block none of whose grains is within reach
//! of the window is idle: every pass skips it, and a list rebuild keeps the idle span's lists
//! when it can ([`NeighbourList::plan_part`]) — with the same bits as stepping it. Cells in
//! slabs across x ([`CellOrder::Slabs`]) make a window moving along x leave whole blocks idle.

pub use super::block_forces::PeakOverlap;
use super::block_forces::{block_forces, BlockOut, Grains, Shared};
use super::cell_list::{CellGrid, CellList, CellOrder};
use super::cells::Cells;
use super::contact::ContactLaw;
use super::intruder::Intruder;
use super::neighbour_list::{moved_past, NeighbourList, BLOCK};
use super::spring_history;
use super::team::Team;
use super::vec3::{dot, sub, V3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::Relaxed, Ordering::SeqCst};
use std::sync::Mutex;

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
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in self.pos.iter().chain(&self.vel).chain(&self.omega) {
            for x in v {
                for b in x.to_bits().to_le_bytes() {
                    h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
                }
            }
        }
        h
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

/// A box [0, size] open at the top, with its particles, intruders, laws, gravity and time step.
pub struct Engine {
    // The parameters and the state: read through the accessors below; the grains' arrays and the
    // caches built on their order (lists, springs, kick factors) change only through the engine.
    pub(crate) particles: Particles,
    pub(crate) law: ContactLaw,
    pub(crate) wall_law: ContactLaw,
    pub(crate) size: [f64; 3],
    pub(crate) gravity: f64,
    pub(crate) dt: f64,
    pub(crate) steps: usize,
    pub(crate) intruders: Vec<Intruder>,
    /// Drag on every grain, −m·air_drag·v (1/s): the air of a fluidised bed while it is prepared
    /// (0 otherwise).
    pub(crate) air_drag: f64,
    grid: CellGrid,
    pub(crate) neighbours: NeighbourList,
    pub(crate) force: Vec<[f64; 3]>,
    pub(crate) torque: Vec<[f64; 3]>,
    /// The shares (force, torque) of the pairs whose second particle is in a later block.
    slots: Vec<([f64; 3], [f64; 3])>,
    /// Tangential springs (m): one per neighbour-list entry (zero when apart), and one per grain
    /// touching a wall or intruder, sorted by [`surface_key`].
    pub(crate) pair_springs: Vec<V3>,
    pub(crate) surface_springs: Vec<(u64, V3)>,
    /// Wall time spent in each stage so far (counters, not state).
    times: StepTimes,
    /// The region simulated, when not the whole box ([`Engine::set_window`]), and which grains
    /// lie outside it (held fixed), in the arrays' current order (empty when there is none).
    window: Option<Window>,
    frozen: Vec<bool>,
    /// Per block of [`BLOCK`] grains, whether any of them is simulated or within contact reach
    /// of one (empty when every block is): the others are skipped outright.
    busy: Vec<bool>,
    /// Whether idle blocks are skipped (the tests compare against not skipping them).
    skip_idle: bool,
    /// Each grain's half-kick factors (0.5 dt / m, 0.5 dt / I), in the arrays' order, and the
    /// (dt's bits, grains, reorderings) they were computed for ([`Engine::refresh_kicks`]).
    kicks: Vec<[f64; 2]>,
    kicks_for: (u64, usize, u64),
    /// Reorderings of the arrays so far (the kick factors follow them).
    reorders: u64,
    /// The deepest overlap of a grain with an intruder since [`Engine::take_peak_intruder_overlap`],
    /// as a fraction of the grain's radius (a diagnostic: not part of the state).
    peak_intruder_overlap: PeakOverlap,
    /// Each block's time in the last force pass (ns), to cut the next pass's segments evenly
    /// (timing only: the bits do not depend on the cut).
    block_cost: Vec<f64>,
}

/// Wall time (s) an engine has spent in each stage of its steps: neighbour search (staleness
/// checks, reordering, list builds), forces, and the integration's kicks and drift.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimes {
    pub neighbours_s: f64,
    pub forces_s: f64,
    pub integrate_s: f64,
}

impl std::ops::Sub for StepTimes {
    type Output = StepTimes;
    fn sub(self, before: StepTimes) -> StepTimes {
        StepTimes {
            neighbours_s: self.neighbours_s - before.neighbours_s,
            forces_s: self.forces_s - before.forces_s,
            integrate_s: self.integrate_s - before.integrate_s,
        }
    }
}

/// An axis-aligned region of the box (m): grains whose centres lie outside it are held fixed —
/// at rest where they are, not stepped, their contacts with each other not evaluated — and act
/// on the grains inside as a rough, rigid boundary (they touch neither walls nor intruders, so
/// a window must hold every intruder with a margin). A swimmer's window moves with it: the
/// domain grows ahead of the body and is trimmed behind it.
///
/// With `around` set, a grain inside the box is simulated only while its centre lies within
/// that distance (m) of an intruder's surface: the region a moving body can disturb, rather
/// than the box around it (a swimmer's wave fills a fraction of its bounding box).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub lo: V3,
    pub hi: V3,
    pub around: Option<f64>,
}

impl Window {
    /// The box alone.
    pub fn boxed(lo: V3, hi: V3) -> Window {
        Window { lo, hi, around: None }
    }

    /// Whether a grain at `x` is simulated, the window grown by `extra` (m) every way; `bodies`
    /// are the engine's intruders with their bounding radii.
    #[inline]
    pub fn simulates(&self, x: V3, bodies: &[(&Intruder, f64)], extra: f64) -> bool {
        if !(0..3).all(|k| x[k] >= self.lo[k] - extra && x[k] <= self.hi[k] + extra) {
            return false;
        }
        let Some(around) = self.around else { return true };
        let within = around + extra;
        bodies.iter().any(|&(b, bound)| {
            let d = sub(x, b.pos);
            let reach = bound + within;
            dot(d, d) < reach * reach && b.holds(x, within)
        })
    }
}

impl Engine {
    pub fn new(particles: Particles, law: ContactLaw, wall_law: ContactLaw, size: [f64; 3], dt: f64) -> Engine {
        let mut e = Engine::unforced(particles, law, wall_law, size, dt);
        e.reorder(None);
        e.compute_forces(false);
        e
    }

    /// The engine without its first force evaluation (a checkpoint supplies the forces).
    pub(crate) fn unforced(particles: Particles, law: ContactLaw, wall_law: ContactLaw, size: [f64; 3], dt: f64) -> Engine {
        let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
        // Cells one diameter and the skin wide; the box's height doubled so a splashing grain
        // stays binned.
        let skin = SKIN * 2.0 * r_max;
        let grid = CellGrid::new([0.0; 3], [size[0], size[1], 2.0 * size[2]], 2.0 * r_max + skin);
        let n = particles.len();
        Engine {
            particles,
            law,
            wall_law,
            size,
            gravity: 9.81,
            dt,
            steps: 0,
            intruders: Vec::new(),
            air_drag: 0.0,
            grid,
            neighbours: NeighbourList::new(skin),
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            slots: Vec::new(),
            pair_springs: Vec::new(),
            surface_springs: Vec::new(),
            times: StepTimes::default(),
            window: None,
            frozen: Vec::new(),
            busy: Vec::new(),
            skip_idle: true,
            kicks: Vec::new(),
            kicks_for: (0, usize::MAX, 0),
            reorders: 0,
            peak_intruder_overlap: PeakOverlap::default(),
            block_cost: Vec::new(),
        }
    }

    /// The grains.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// The grain–grain contact law.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }
    /// Replaces the grain–grain law (a bed prepared with one friction, swum with another).
    pub fn set_law(&mut self, law: ContactLaw) {
        self.law = law;
    }
    /// The grain–wall contact law.
    pub fn wall_law(&self) -> &ContactLaw {
        &self.wall_law
    }
    /// The box (m).
    pub fn size(&self) -> [f64; 3] {
        self.size
    }
    /// Gravity (m/s², downwards).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Steps taken since the clock was last started.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Starts the clock again at step 0 with the step `dt` (a trial or swim in a prepared bed).
    pub fn restart_clock(&mut self, dt: f64) {
        self.steps = 0;
        self.dt = dt;
    }
    /// The intruders (walls of bodies moving through the grains).
    pub fn intruders(&self) -> &[Intruder] {
        &self.intruders
    }
    /// The intruders, to set their poses and velocities (prescribed motion) or read their forces.
    pub fn intruders_mut(&mut self) -> &mut [Intruder] {
        &mut self.intruders
    }
    /// Wall time spent in each stage so far.
    pub fn times(&self) -> StepTimes {
        self.times
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Reorders the particle arrays by cell and rebuilds the neighbour lists for the new order,
    /// carrying the pairs' springs over. `prior` is a permutation already applied since the
    /// lists were built (new index → old), if any.
    fn reorder(&mut self, prior: Option<Vec<u32>>) {
        self.reorders += 1;
        let list = CellList::build(&self.grid, &self.particles.pos);
        if prior.is_none() {
            if let Some((from, moved, to)) = self.part_to_rebuild(&list) {
                // Outside `moved..to` the order is the identity (the plan checked it).
                self.particles.permute_span(&list.order, moved, to);
                let (old_start, old_index) =
                    self.neighbours.build_part(&self.grid, &list.start, &self.particles.pos, &self.particles.radius, from, to);
                let carried =
                    spring_history::carry_pairs_of(&old_start, &old_index, &self.pair_springs, &list.order, &self.neighbours, from..to);
                let (head, tail) = (old_start[from] as usize, old_start[to] as usize);
                self.pair_springs.splice(head..tail, carried);
                self.refreeze();
                return;
            }
        }
        self.particles.permute(&list.order);
        let old_of_new: Vec<u32> = match prior {
            Some(p) => list.order.iter().map(|&k| p[k as usize]).collect(),
            None => list.order.clone(),
        };
        let old_start = std::mem::take(&mut self.neighbours.start);
        let old_index = std::mem::take(&mut self.neighbours.index);
        self.neighbours.build(&self.grid, &self.particles.pos, &self.particles.radius);
        self.pair_springs = spring_history::carry_pairs(&old_start, &old_index, &self.pair_springs, &old_of_new, &self.neighbours);
        self.refreeze();
    }

    /// The particles whose lists a reordering by `list` must rebuild, when the others' can be
    /// kept ([`NeighbourList::plan_part`]): those from the first busy block to the last.
    /// Returns where the rebuilt lists start, the first busy particle and the end of the span.
    fn part_to_rebuild(&self, list: &CellList) -> Option<(usize, usize, usize)> {
        let n = self.particles.len();
        let first = self.busy.iter().position(|&b| b)?;
        let last = self.busy.iter().rposition(|&b| b)?;
        let (a, b) = (first * BLOCK, ((last + 1) * BLOCK).min(n));
        if self.pair_springs.len() != self.neighbours.index.len() {
            return None;
        }
        self.neighbours.plan_part(&self.grid, list, &self.particles.pos, a, b).map(|from| (from, a, b))
    }

    /// Simulates only the grains inside `window` from now on (None: all of them again). Grains
    /// outside are stopped where they are; a grain the window reaches starts from rest.
    pub fn set_window(&mut self, window: Option<Window>) {
        self.window = window;
        self.refreeze();
    }

    pub fn window(&self) -> Option<Window> {
        self.window
    }

    /// Numbers the cells (and so orders the arrays) by `order` from now on: [`CellOrder::Slabs`]
    /// for a window moving along x puts the held grains in whole blocks, which are then skipped.
    /// The arrays are reordered and the forces evaluated again (springs not advanced).
    pub fn set_cell_order(&mut self, order: CellOrder) {
        if self.grid.order != order {
            self.grid.order = order;
            // Every list is rebuilt in the new order.
            self.busy.clear();
            self.reorder(None);
            self.compute_forces(false);
        }
    }

    pub fn cell_order(&self) -> CellOrder {
        self.grid.order
    }

    /// Sets the cell order without reordering (a checkpoint's resume, whose arrays are in it).
    pub(crate) fn set_cell_order_unlisted(&mut self, order: CellOrder) {
        self.grid.order = order;
    }

    /// Blocks skipped outright now (all their grains held, none within reach of a simulated one).
    pub fn idle_blocks(&self) -> usize {
        self.busy.iter().filter(|&&b| !b).count()
    }

    /// Grains held fixed now.
    pub fn frozen_count(&self) -> usize {
        self.frozen.iter().filter(|&&f| f).count()
    }

    /// The frozen flags from the window and the current positions; a grain newly outside loses
    /// its velocity and spin (held fixed), and its force and torque (not kicked).
    fn refreeze(&mut self) {
        let Some(w) = self.window else {
            self.frozen.clear();
            self.busy.clear();
            return;
        };
        let p = &mut self.particles;
        let bodies: Vec<(&Intruder, f64)> = self.intruders.iter().map(|b| (b, b.solid.bound())).collect();
        let bodies = &bodies[..];
        self.frozen = p.pos.par_iter().map(|&x| !w.simulates(x, bodies, 0.0)).collect();
        // A held grain listed with a simulated one is within a contact range and a skin of it
        // now (each has moved less than half a skin since the lists were built): a block with no
        // grain within a cell and a skin of the window pairs only held grains with held grains
        // (within that of a simulated grain is within the window grown by it).
        let m = self.grid.cell + self.neighbours.skin;
        self.busy = if self.skip_idle {
            p.pos.par_chunks(BLOCK).map(|block| block.iter().any(|&x| w.simulates(x, bodies, m))).collect()
        } else {
            Vec::new()
        };
        let frozen = &self.frozen;
        p.vel
            .par_iter_mut()
            .zip(p.omega.par_iter_mut())
            .zip(self.force.par_iter_mut().zip(self.torque.par_iter_mut()))
            .enumerate()
            .for_each(|(i, ((v, w), (f, t)))| {
                if frozen[i] {
                    *v = [0.0; 3];
                    *w = [0.0; 3];
                    *f = [0.0; 3];
                    *t = [0.0; 3];
                }
            });
    }

    /// Rebuilds the neighbour lists from the positions they were last built at (a checkpoint's
    /// resume: the same lists, so the same sums, as the run that saved it).
    pub(crate) fn rebuild_lists_at(&mut self, built_at: &[[f64; 3]]) {
        self.reorders += 1;
        self.neighbours.build(&self.grid, built_at, &self.particles.radius);
        self.pair_springs = vec![[0.0; 3]; self.neighbours.index.len()];
    }

    pub(crate) fn lists_built_at(&self) -> &[[f64; 3]] {
        self.neighbours.built_at()
    }

    /// Removes the particles for which `remove(position, radius)` holds (carving room for an
    /// intruder placed in a bed) and recomputes the forces.
    pub fn remove_particles(&mut self, remove: impl Fn([f64; 3], f64) -> bool) -> usize {
        let before = self.particles.len();
        let p = &self.particles;
        let kept: Vec<u32> = (0..p.len()).filter(|&i| !remove(p.pos[i], p.radius[i])).map(|i| i as u32).collect();
        self.particles.permute(&kept);
        let n = self.particles.len();
        self.force = vec![[0.0; 3]; n];
        self.torque = vec![[0.0; 3]; n];
        self.reorder(Some(kept));
        self.compute_forces(false);
        before - n
    }

    /// Adds an intruder (forces recomputed so its first step starts from them).
    pub fn add_intruder(&mut self, intruder: Intruder) {
        self.intruders.push(intruder);
        self.compute_forces(false);
    }

    /// Sets the particle–particle friction (bed preparation settles under its own friction).
    pub fn set_friction(&mut self, mu: f64) {
        self.law.mu = mu;
    }

    /// Times the neighbour lists have been built.
    pub fn neighbour_builds(&self) -> usize {
        self.neighbours.builds
    }

    /// Pairs in the neighbour lists, and how many of them touch now.
    pub fn listed_and_touching_pairs(&self) -> (usize, usize) {
        let p = &self.particles;
        let touching = (0..p.len())
            .into_par_iter()
            .map(|i| {
                self.neighbours
                    .of(i)
                    .iter()
                    .filter(|&&j| {
                        let d = sub(p.pos[j as usize], p.pos[i]);
                        let reach = p.radius[i] + p.radius[j as usize];
                        dot(d, d) < reach * reach
                    })
                    .count()
            })
            .sum();
        (self.neighbours.index.len(), touching)
    }

    /// Bytes per particle: its state and force arrays, and its share of the neighbour lists.
    pub fn bytes_per_particle(&self) -> f64 {
        // pos, vel, omega (3 × 24), radius, mass (2 × 8), id (4), force, torque (2 × 24), the
        // kick factors (16); the springs of its pairs and surface contacts.
        let n = self.particles.len().max(1) as f64;
        let springs = (self.pair_springs.len() * 24 + self.surface_springs.len() * 32) as f64 / n;
        (3 * 24 + 2 * 8 + 4 + 2 * 24 + 16) as f64 + self.neighbours.bytes_per_particle() + springs
    }

    /// The half-kick factors for the current step and order: recomputed, with the same
    /// expressions as a kick's own, when the step, the number of grains or their order changed.
    fn refresh_kicks(&mut self) {
        let key = (self.dt.to_bits(), self.particles.len(), self.reorders);
        if self.kicks_for != key {
            let (dt, p) = (self.dt, &self.particles);
            self.kicks = p.mass.par_iter().zip(p.radius.par_iter()).map(|(&m, &r)| [0.5 * dt / m, 0.5 * dt / (0.4 * m * r * r)]).collect();
            self.kicks_for = key;
        }
    }

    /// Forces and torques at the current state; `advance` moves each contact's spring on by a
    /// step of slip (a step does; an evaluation after placing particles or intruders does not).
    pub(crate) fn compute_forces(&mut self, advance: bool) {
        self.compute_forces_knowing(advance, None, None, false, None);
    }

    /// [`Engine::compute_forces`], told whether the lists are stale when the caller knows (the
    /// drift checks each grain's displacement as it moves it), and given the time step of the
    /// half kick that follows a step's forces (`kick_dt`), which each block then does as soon as
    /// its grains' forces are whole — the same arithmetic as a pass of its own, one pass fewer
    /// over the arrays. With `open_next`, each block then opens the next step as well (its half
    /// kick and drift, [`Engine::run`]); returns whether a grain has then moved half the skin
    /// since the lists were built (false when the next step is not opened).
    fn compute_forces_knowing(
        &mut self,
        advance: bool,
        stale: Option<bool>,
        kick_dt: Option<f64>,
        open_next: bool,
        team: Option<&Team>,
    ) -> bool {
        let started = std::time::Instant::now();
        if stale.unwrap_or_else(|| self.neighbours.stale(&self.particles.pos)) {
            self.reorder(None);
        }
        // Always: the pass that adds the shares walks the factors beside the grains.
        self.refresh_kicks();
        debug_assert_eq!(self.kicks.len(), self.particles.len());
        let (h, step_dt) = (if advance { self.dt } else { 0.0 }, self.dt);
        self.times.neighbours_s += started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let n_particles = self.particles.len();
        let n_blocks = n_particles.div_ceil(BLOCK);
        let (neighbours, law, wall, size, g) = (&self.neighbours, &self.law, &self.wall_law, self.size, self.gravity);
        let (intruders, air) = (&self.intruders, self.air_drag);
        let frozen = &self.frozen[..];
        let busy = &self.busy[..];
        // The intruders' bounding spheres.
        let bounds: Vec<f64> = intruders.iter().map(|b| b.solid.bound()).collect();
        let bounds = &bounds;
        let old_surface = std::mem::take(&mut self.surface_springs);
        let old_surface = &old_surface;
        self.slots.resize(neighbours.slots(), ([0.0; 3], [0.0; 3]));
        // One pass over the blocks, cut into as many segments as threads, each walked in order
        // by one thread: a block's forces ([`block_forces`]: its grains' own, and its half
        // lists' pairs, whose second grains lie in it or in later blocks), then, once every
        // block that leaves it shares has run, its finish ([`finish_block`]: the shares added,
        // the half kick, and the next step's opening). Within a segment that is at once, but for
        // the blocks that an earlier segment's pairs reach: those finish after every segment's
        // forces, as they are read until then. A block reads only its own and later blocks'
        // grains, and those move only when they finish, so no grain is read after it has moved;
        // the sums and their order are a block's own, so the bits do not depend on the cut or
        // on which thread ran what. A team's threads keep their segments from step to step, so
        // each block's grains stay in the cache of the core that moves them.
        let threads = team.map_or_else(rayon::current_num_threads, |t| t.threads());
        let segments = segments(&self.block_cost, neighbours, busy, n_blocks, threads);
        let deferred: Vec<bool> =
            segments.iter().flat_map(|r| r.clone().map(|c| busy_block(busy, c) && first_source(neighbours, c) < r.start)).collect();
        let p = &mut self.particles;
        let grains = Grains {
            pos: Cells::new(&mut p.pos),
            vel: Cells::new(&mut p.vel),
            omega: Cells::new(&mut p.omega),
            radius: &p.radius,
            mass: &p.mass,
            id: &p.id,
        };
        let (force, torque, slots, springs) =
            (Cells::new(&mut self.force), Cells::new(&mut self.torque), Cells::new(&mut self.slots), Cells::new(&mut self.pair_springs));
        let finish = Finish {
            neighbours,
            frozen,
            kicks: &self.kicks,
            slots,
            kick: kick_dt.is_some(),
            open_next,
            limit: neighbours.staleness_limit(n_particles),
            built_at: neighbours.built_at(),
            dt: self.dt,
        };
        let shared =
            Shared { p: grains, neighbours, law, wall, size, gravity: g, air, intruders, bounds, frozen, old_surface, advance: h, step_dt };
        let range = |b: usize| (b * BLOCK, ((b + 1) * BLOCK).min(n_particles));
        let next_stale = AtomicBool::new(false);
        // SAFETY (the parts below): a segment is run by one thread, which alone touches its
        // blocks' parts meanwhile; a block finishes after every block's forces that read its
        // grains (the comment above).
        let finish_one = |b: usize| {
            let (lo, hi) = range(b);
            let (xs, vs, ws) = unsafe { (grains.pos.part(lo, hi), grains.vel.part(lo, hi), grains.omega.part(lo, hi)) };
            let (fs, ts) = unsafe { (force.part(lo, hi), torque.part(lo, hi)) };
            if finish_block(&finish, b, fs, ts, xs, vs, ws) {
                next_stale.store(true, SeqCst);
            }
        };
        let outs: Vec<Mutex<Option<BlockOut>>> = (0..n_blocks).map(|_| Mutex::new(None)).collect();
        let costs: Vec<AtomicU64> = (0..n_blocks).map(|_| AtomicU64::new(0)).collect();
        let run_segment = |k: usize| {
            for b in segments[k].clone() {
                if !busy_block(busy, b) {
                    // All held, paired only with held grains: forces zero since they were held.
                    continue;
                }
                let t0 = std::time::Instant::now();
                let (lo, hi) = range(b);
                let (pairs_lo, pairs_hi) = (neighbours.start[lo] as usize, neighbours.start[hi] as usize);
                let (slots_lo, slots_hi) = (neighbours.slot_start[b] as usize, neighbours.slot_start[b + 1] as usize);
                let (fs, ts) = unsafe { (force.part(lo, hi), torque.part(lo, hi)) };
                let (out, spr) = unsafe { (slots.part(slots_lo, slots_hi), springs.part(pairs_lo, pairs_hi)) };
                *outs[b].lock().unwrap() = Some(block_forces(&shared, b, fs, ts, out, spr));
                if !deferred[b] {
                    finish_one(b);
                }
                costs[b].store(t0.elapsed().as_nanos() as u64, Relaxed);
            }
        };
        let finish_deferred = |k: usize| segments[k].clone().filter(|&b| deferred[b]).for_each(finish_one);
        match team {
            Some(team) => {
                let claimed: Vec<AtomicBool> = segments.iter().map(|_| AtomicBool::new(false)).collect();
                let forces_left = AtomicUsize::new(segments.len());
                team.run(&|| {
                    // This thread's own segment first, then any no thread has taken.
                    let own = rayon::current_thread_index().unwrap_or(0) % segments.len();
                    let mut mine = Vec::new();
                    for k in (own..segments.len()).chain(0..own) {
                        if !claimed[k].swap(true, SeqCst) {
                            run_segment(k);
                            forces_left.fetch_sub(1, SeqCst);
                            mine.push(k);
                        }
                    }
                    if mine.is_empty() {
                        return;
                    }
                    // Every segment is taken by a thread that is running it: wait for them.
                    while forces_left.load(SeqCst) > 0 {
                        std::hint::spin_loop();
                    }
                    mine.into_iter().for_each(finish_deferred);
                });
            }
            None => {
                (0..segments.len()).into_par_iter().with_max_len(1).for_each(run_segment);
                (0..segments.len()).for_each(finish_deferred);
            }
        }
        self.block_cost = costs.into_iter().map(|c| c.into_inner() as f64).collect();
        let per_block: Vec<BlockOut> =
            outs.into_iter().map(|o| o.into_inner().unwrap().unwrap_or_else(|| (Vec::new(), Vec::new(), PeakOverlap::default()))).collect();
        let next_stale = next_stale.into_inner() || (open_next && finish.limit.is_none());
        let mut surface: Vec<(u64, V3)> = Vec::with_capacity(old_surface.len() + 16);
        let mut shares = Vec::with_capacity(per_block.len());
        for (share, touching, peak) in per_block {
            if peak.fraction > self.peak_intruder_overlap.fraction {
                self.peak_intruder_overlap = peak;
            }
            shares.push(share);
            surface.extend(touching);
        }
        surface.sort_unstable_by_key(|e| e.0);
        self.surface_springs = surface;
        for (b, body) in self.intruders.iter_mut().enumerate() {
            let (mut f, mut t, mut ends) = ([0.0; 3], [0.0; 3], [0.0; 3]);
            for share in shares.iter().filter(|s| !s.is_empty()) {
                for k in 0..3 {
                    f[k] += share[b].0[k];
                    t[k] += share[b].1[k];
                    ends[k] += share[b].2[k];
                }
            }
            body.force = f;
            body.torque = t;
            body.force_ends = ends;
        }
        self.times.forces_s += started.elapsed().as_secs_f64();
        next_stale
    }

    /// The deepest overlap of a grain with an intruder since the last call (fraction of the
    /// grain's radius, on which intruder and where), and starts the next watch. The contact law holds for small overlaps (the
    /// thesis chose its hardness to keep them under 0.4 % of a radius); far deeper ones mean grains
    /// crushed between surfaces closing on them.
    pub fn take_peak_intruder_overlap(&mut self) -> PeakOverlap {
        std::mem::take(&mut self.peak_intruder_overlap)
    }

    /// One velocity-Verlet step.
    pub fn step(&mut self) {
        self.run(1);
    }

    /// `n` velocity-Verlet steps, the same bits as `n` calls of [`Engine::step`] but with one
    /// pass over the grains a step: each block's forces are followed by its finish, which
    /// closes the step (the shares, the half kick) and opens the next one (its half kick and
    /// drift — the same forces, the same operations in the same order). Between the calls the
    /// state is whole, as after a step.
    pub fn run(&mut self, n: usize) {
        let helpers = rayon::current_num_threads() - 1;
        if n < 2 || helpers == 0 {
            return self.run_with(n, None);
        }
        // The pool's other threads wait for each step's force pass spinning ([`Team`]).
        let team = Team::new(helpers);
        rayon::scope(|scope| {
            team.lead();
            for _ in 0..helpers {
                scope.spawn(|_| team.help());
            }
            self.run_with(n, Some(&team));
            team.stop();
        });
    }

    /// [`Engine::run`], its force passes run by `team` when there is one.
    fn run_with(&mut self, n: usize, team: Option<&Team>) {
        let (dt, g) = (self.dt, self.gravity);
        // Whether the lists are stale, when this step's grains were kicked and drifted already.
        let mut opened: Option<bool> = None;
        for s in 0..n {
            let started = std::time::Instant::now();
            for body in &mut self.intruders {
                body.kick_and_drift(dt, g);
            }
            let stale = match opened.take() {
                Some(stale) => stale,
                None => self.open_step(),
            };
            self.steps += 1;
            self.times.integrate_s += started.elapsed().as_secs_f64();
            // New lists when a particle has moved half the skin (the arrays reordered by cell
            // first; the force arrays are recomputed next); each block's second half kick
            // follows its forces (counted in their time), and before the last step the next
            // step's first half kick and drift.
            let ahead = s + 1 < n;
            let next_stale = self.compute_forces_knowing(true, Some(stale), Some(dt), ahead, team);
            for body in &mut self.intruders {
                body.half_kick(dt, g);
            }
            if ahead {
                opened = Some(next_stale);
            }
        }
    }

    /// A step's opening: the grains' half kick and drift in one pass, and whether a grain has
    /// moved half the skin since the lists were built.
    fn open_step(&mut self) -> bool {
        let dt = self.dt;
        self.refresh_kicks();
        let p = &mut self.particles;
        let (frozen, busy) = (&self.frozen, &self.busy);
        let limit = self.neighbours.staleness_limit(p.len());
        let built_at = self.neighbours.built_at();
        let (force, torque) = (&self.force, &self.torque);
        let grains = p
            .pos
            .par_chunks_mut(BLOCK)
            .zip(p.vel.par_chunks_mut(BLOCK).zip(p.omega.par_chunks_mut(BLOCK)))
            .zip(force.par_chunks(BLOCK).zip(torque.par_chunks(BLOCK)))
            .zip(self.kicks.par_chunks(BLOCK));
        grains
            .enumerate()
            .map(|(b, (((xs, (vs, ws)), (fs, ts)), ks))| {
                if !busy_block(busy, b) {
                    return false;
                }
                let lo = b * BLOCK;
                let held = block_held(frozen, lo, xs.len());
                kick_block(vs, ws, fs, ts, ks, held);
                drift_block(xs, vs, &built_at[lo..], held, dt, limit)
            })
            .reduce(|| false, |a, b| a || b)
            || limit.is_none()
    }

    /// Kinetic energy (translation and rotation), J.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|i| 0.5 * p.mass[i] * dot(p.vel[i], p.vel[i]) + 0.5 * 0.4 * p.mass[i] * p.radius[i].powi(2) * dot(p.omega[i], p.omega[i]))
            .sum()
    }

    /// Largest particle speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.particles.vel.par_iter().map(|v| dot(*v, *v)).reduce(|| 0.0, f64::max).sqrt()
    }
}

/// The held flags of the `n` grains from `lo` (empty when none is held anywhere).
#[inline]
fn block_held(frozen: &[bool], lo: usize, n: usize) -> &[bool] {
    if frozen.is_empty() {
        &[]
    } else {
        &frozen[lo..lo + n]
    }
}

/// What a block's finish reads besides its own grains ([`finish_block`]).
struct Finish<'a> {
    neighbours: &'a NeighbourList,
    frozen: &'a [bool],
    kicks: &'a [[f64; 2]],
    slots: Cells<'a, (V3, V3)>,
    /// The step's closing half kick, and the next step's opening half kick and drift.
    kick: bool,
    open_next: bool,
    /// The squared displacement past which the lists are stale, and where they were built.
    limit: Option<f64>,
    built_at: &'a [V3],
    dt: f64,
}

/// Block `b`'s finish, once every block has added its own pairs' shares: it adds the shares
/// the earlier blocks left it, in the order the lists fixed; held grains keep no force (their
/// contacts with free grains act on the free grain only); then, in a step, the half kick, and
/// before a step that follows in the same run its opening half kick and drift. Returns whether
/// a grain then lies half the skin from where the lists were built.
fn finish_block(f: &Finish, b: usize, fs: &mut [V3], ts: &mut [V3], xs: &mut [V3], vs: &mut [V3], ws: &mut [V3]) -> bool {
    let (lo, n) = (b * BLOCK, fs.len());
    let nl = f.neighbours;
    for &(slot, j) in &nl.incoming[nl.in_start[b] as usize..nl.in_start[b + 1] as usize] {
        let (sf, st) = f.slots.get(slot as usize);
        let j = j as usize - lo;
        for c in 0..3 {
            fs[j][c] += sf[c];
            ts[j][c] += st[c];
        }
    }
    if !f.frozen.is_empty() {
        for (k, (fk, tk)) in fs.iter_mut().zip(ts.iter_mut()).enumerate() {
            if f.frozen[lo + k] {
                *fk = [0.0; 3];
                *tk = [0.0; 3];
            }
        }
    }
    let (held, ks) = (block_held(f.frozen, lo, n), &f.kicks[lo..lo + n]);
    match (f.kick, f.open_next) {
        // The step's closing half kick, then the next step's opening half kick and drift with
        // the same forces, a grain at a time (each grain's operations as in three passes).
        (true, true) => kick_kick_drift_block(xs, vs, ws, fs, ts, ks, held, &f.built_at[lo..], f.dt, f.limit),
        (true, false) => {
            kick_block(vs, ws, fs, ts, ks, held);
            false
        }
        (false, open) => {
            assert!(!open, "a step opened without the last one closed");
            false
        }
    }
}

/// [`kick_block`] twice, then [`drift_block`], in one loop.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn kick_kick_drift_block(
    xs: &mut [V3],
    vs: &mut [V3],
    ws: &mut [V3],
    fs: &[V3],
    ts: &[V3],
    ks: &[[f64; 2]],
    held: &[bool],
    built_at: &[V3],
    dt: f64,
    limit: Option<f64>,
) -> bool {
    let n = vs.len();
    let (xs, ws, fs, ts, ks, built_at) = (&mut xs[..n], &mut ws[..n], &fs[..n], &ts[..n], &ks[..n], &built_at[..n]);
    let some_held = held.iter().any(|&h| h);
    let mut stale = false;
    for k in 0..n {
        if some_held && held[k] {
            continue;
        }
        let [dv, dw] = ks[k];
        let (mut v, mut w, mut x) = (vs[k], ws[k], xs[k]);
        for c in 0..3 {
            v[c] += dv * fs[k][c];
            w[c] += dw * ts[k][c];
        }
        for c in 0..3 {
            v[c] += dv * fs[k][c];
            w[c] += dw * ts[k][c];
            x[c] += dt * v[c];
        }
        (vs[k], ws[k], xs[k]) = (v, w, x);
        if let Some(limit) = limit {
            stale |= moved_past(x, built_at[k], limit);
        }
    }
    stale
}

/// The first block that leaves block `c` shares (`c` when none does): the incoming slots are
/// in the order of the blocks that write them.
fn first_source(nl: &NeighbourList, c: usize) -> usize {
    match nl.incoming.get(nl.in_start[c] as usize) {
        Some(&(slot, _)) if nl.in_start[c] < nl.in_start[c + 1] => nl.slot_start.partition_point(|&s| s <= slot) - 1,
        _ => c,
    }
}

/// The blocks cut into up to `threads` runs of about equal cost: each busy block's time in the
/// last pass (`cost`, when it has one a block), else its grains and listed pairs.
fn segments(cost: &[f64], nl: &NeighbourList, busy: &[bool], n_blocks: usize, threads: usize) -> Vec<std::ops::Range<usize>> {
    let weight: Vec<f64> = if cost.len() == n_blocks && cost.iter().any(|&c| c > 0.0) {
        cost.to_vec()
    } else {
        (0..n_blocks)
            .map(|b| {
                let (lo, hi) = (b * BLOCK, ((b + 1) * BLOCK).min(nl.start.len() - 1));
                if busy_block(busy, b) {
                    (hi - lo) as f64 + (nl.start[hi] - nl.start[lo]) as f64
                } else {
                    0.0
                }
            })
            .collect()
    };
    let total: f64 = weight.iter().sum();
    let parts = threads.clamp(1, n_blocks.max(1));
    let mut cuts = vec![0];
    let mut sum = 0.0;
    for (b, w) in weight.iter().enumerate() {
        sum += w;
        if cuts.len() < parts && sum >= total * cuts.len() as f64 / parts as f64 && b + 1 < n_blocks {
            cuts.push(b + 1);
        }
    }
    cuts.push(n_blocks);
    let mut cut: Vec<std::ops::Range<usize>> = cuts.windows(2).filter(|w| w[1] > w[0]).map(|w| w[0]..w[1]).collect();
    if cut.is_empty() {
        cut.push(0..n_blocks);
    }
    cut
}

/// Whether block `b` is stepped, from the engine's flags (`busy`, empty when all are).
#[inline]
fn busy_block(busy: &[bool], b: usize) -> bool {
    busy.is_empty() || busy[b]
}

/// Velocity Verlet's half kick of one block's grains not held fixed (`held`, the block's flags,
/// empty when none is), with their kick factors `ks` ([`Engine::refresh_kicks`]).
#[inline(always)]
fn kick_block(vs: &mut [V3], ws: &mut [V3], fs: &[V3], ts: &[V3], ks: &[[f64; 2]], held: &[bool]) {
    let n = vs.len();
    let (ws, fs, ts, ks) = (&mut ws[..n], &fs[..n], &ts[..n], &ks[..n]);
    // A block with no held grain runs its loop without the test.
    let some_held = held.iter().any(|&h| h);
    for k in 0..n {
        if some_held && held[k] {
            continue;
        }
        let [dv, dw] = ks[k];
        for c in 0..3 {
            vs[k][c] += dv * fs[k][c];
            ws[k][c] += dw * ts[k][c];
        }
    }
}

/// The drift of one block's grains not held fixed (`held` as for [`kick_block`]), and whether
/// one has moved more than √`limit` since the lists were built (`built_at`, from the block's
/// first grain; no limit: the lists are to be rebuilt anyway).
#[inline(always)]
fn drift_block(xs: &mut [V3], vs: &[V3], built_at: &[V3], held: &[bool], dt: f64, limit: Option<f64>) -> bool {
    let n = xs.len();
    let vs = &vs[..n];
    let some_held = held.iter().any(|&h| h);
    let mut stale = false;
    for k in 0..n {
        if some_held && held[k] {
            continue;
        }
        let x = &mut xs[k];
        for c in 0..3 {
            x[c] += dt * vs[k][c];
        }
        if let Some(limit) = limit {
            stale |= moved_past(*x, built_at[k], limit);
        }
    }
    stale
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block_forces::{contact, surface_velocity};
    use crate::media::Medium;
    use crate::test_random::jumble;
    use crate::vec3::scale;

    #[test]
    fn the_benchmark_bed_has_29184_spheres() {
        let p = lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0984, 0.06], 0.00305, 0.003, 2470.0);
        assert_eq!(p.len(), 48 * 32 * 19);
    }

    /// Gives every grain a velocity of up to ±0.1 m/s on each axis, from a seeded sequence.
    fn stir(p: &mut Particles, seed: u64) {
        let mut state = seed;
        for v in p.vel.iter_mut() {
            for c in v.iter_mut() {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *c = 0.2 * ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            }
        }
    }

    /// A plate pushed through the top layers of the small beds at 0.2 m/s, turning at `spin`
    /// rad/s, and a ball dropped at x = `ball_x` beside it.
    fn plate_and_ball(e: &mut Engine, m: &Medium, spin: f64, ball_x: f64) {
        use crate::intruder::Motion;
        use crate::solid::Solid;
        use crate::vec3;
        let mut plate = Intruder::new(
            "plate",
            Solid::cuboid([0.004, 0.012, 0.01]),
            [0.006, 0.01, 0.026],
            vec3::about_z(0.3),
            m.particle_body,
            Motion::Prescribed,
        );
        plate.vel = [0.2, 0.0, 0.0];
        plate.omega = [0.0, 0.0, spin];
        let mut ball = Intruder::new(
            "ball",
            Solid::Sphere { radius: 0.003 },
            [ball_x, 0.01, 0.036],
            vec3::IDENTITY,
            m.particle_body,
            Motion::Free { mass: 5e-4, inertia: [2e-9; 3], rotate: true },
        );
        ball.vel = [0.0, 0.0, -0.3];
        e.remove_particles(|x, r| plate.holds(x, r));
        e.add_intruder(plate);
        e.add_intruder(ball);
    }

    fn small_bed(threads: usize, intruders: bool) -> (Particles, Vec<Intruder>) {
        let m = Medium::glass_3mm();
        let p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5);
            if intruders {
                plate_and_ball(&mut e, &m, 1.0, 0.022);
            }
            for _ in 0..3000 {
                e.step();
            }
            (e.particles, e.intruders)
        })
    }

    /// A small bed falls and settles: it stays in the box, and the result is the same bit for
    /// bit on one thread and on several.
    #[test]
    fn a_bed_settles_the_same_on_any_number_of_threads() {
        let (one, _) = small_bed(1, false);
        let (three, _) = small_bed(3, false);
        assert_eq!(one, three);
        for (x, r) in one.pos.iter().zip(&one.radius) {
            assert!(x[0] > 0.0 && x[0] < 0.03 && x[1] > 0.0 && x[1] < 0.02 && x[2] > 0.5 * r, "{x:?}");
        }
        // The lattice drops ~0.05 mm (no gaps to fall into); nothing is flung out of it.
        let top = one.pos.iter().map(|x| x[2]).fold(0.0, f64::max);
        assert!(top < 0.0305, "{top}");
    }

    /// With intruders moving through it (one prescribed, one free), the grains and the
    /// intruders' forces are still the same bits on any thread count, and the intruders feel
    /// the grains.
    #[test]
    fn intruders_are_deterministic_and_pushed_back() {
        let (p1, b1) = small_bed(1, true);
        let (p3, b3) = small_bed(3, true);
        assert_eq!(p1, p3);
        assert_eq!(b1, b3);
        let plate = &b1[0];
        assert!(plate.force[0] < 0.0, "the grains resist the plate: {:?}", plate.force);
        // 3000 steps of 10 µs at 0.2 m/s: 6 mm along x, turned by 0.03 rad.
        assert!((plate.pos[0] - 0.012).abs() < 1e-12, "{:?}", plate.pos);
        let ball = &b1[1];
        assert!(ball.vel[2] > -0.3 - 9.81 * 0.03 + 0.05, "the ball was slowed by the grains: {:?}", ball.vel);
    }

    /// A run of n steps is n steps, bit for bit — grains, springs, forces and intruders — with
    /// intruders moving, grains held outside a window and the lists rebuilt on the way, on any
    /// number of threads; a run of no steps changes nothing.
    #[test]
    fn a_run_is_the_same_bits_as_its_steps() {
        let m = Medium::glass_3mm();
        let go = |threads: usize, runs: &[usize]| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
            stir(&mut p, 11);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5);
                plate_and_ball(&mut e, &m, 0.0, 0.018);
                e.set_window(Some(Window::boxed([-1.0; 3], [0.024, 1.0, 1.0])));
                let builds = e.neighbour_builds();
                for &n in runs {
                    if n == usize::MAX {
                        e.step();
                    } else {
                        e.run(n);
                    }
                }
                assert!(e.neighbour_builds() > builds + 2, "the lists were rebuilt {} times", e.neighbour_builds() - builds);
                assert!(e.frozen_count() > 0);
                (e.steps, e.particles, e.intruders, e.force, e.torque, e.pair_springs, e.surface_springs)
            })
        };
        let stepped = go(1, &[usize::MAX; 1200]);
        assert_eq!(stepped.0, 1200);
        assert_eq!(go(1, &[1200]), stepped);
        assert_eq!(go(3, &[0, 1, 517, 0, 682]), stepped);
        let mut e = Engine::new(
            lattice_bed([0.0016; 3], [0.0184; 3], 0.00305, 0.003, 2470.0),
            m.particle_particle,
            m.particle_particle,
            [0.02; 3],
            1e-5,
        );
        let before = e.particles.clone();
        e.run(0);
        assert_eq!((e.steps, &e.particles), (0, &before));
    }

    /// Two runs at once in one pool of two threads — as sweep points and tests run — each
    /// with its team: they end with the bits of the same runs one after the other. (Should
    /// a thread pick up the other run's helper while it waits, the helper leaves after
    /// `team::GIVE_UP`; this test does not force that interleaving.)
    #[test]
    fn two_runs_at_once_end_with_the_same_bits() {
        let m = Medium::glass_3mm();
        let bed = |seed: u64| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
            stir(&mut p, seed);
            Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5)
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let (mut a, mut b) = (bed(5), bed(6));
        pool.install(|| {
            for _ in 0..4 {
                rayon::join(|| a.run(150), || b.run(150));
            }
        });
        let (mut a1, mut b1) = (bed(5), bed(6));
        pool.install(|| {
            a1.run(600);
            b1.run(600);
        });
        assert_eq!(a.particles, a1.particles);
        assert_eq!(b.particles, b1.particles);
        assert_ne!(a.particles, b.particles);
    }

    /// A window over the whole box changes nothing, bit for bit; a window over part of it holds
    /// the grains outside exactly where they were (and at rest) while those inside move — the
    /// same on any number of threads.
    #[test]
    fn a_window_holds_the_grains_outside_it() {
        let m = Medium::glass_3mm();
        let run = |threads: usize, window: Option<Window>| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
            stir(&mut p, 3);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5);
                for _ in 0..500 {
                    e.step();
                }
                let before = e.particles.clone();
                e.set_window(window);
                for _ in 0..1500 {
                    e.step();
                }
                (before, e.particles.clone(), e.frozen_count())
            })
        };
        let (_, free, _) = run(1, None);
        let (_, whole, held) = run(1, Some(Window::boxed([-1.0; 3], [1.0; 3])));
        assert_eq!(free, whole, "a window over the whole box");
        assert_eq!(held, 0);
        let half = Window::boxed([-1.0; 3], [0.015, 1.0, 1.0]);
        let (before, after, held) = run(1, Some(half));
        assert!(held > 100 && held < after.len() - 100, "{held} of {} held", after.len());
        let at = |p: &Particles, id: u32| p.id.iter().position(|&k| k == id).unwrap();
        let (mut still, mut moved) = (0, 0);
        for (k, &id) in before.id.iter().enumerate() {
            let j = at(&after, id);
            if before.pos[k][0] > 0.015 {
                assert_eq!(after.pos[j], before.pos[k], "grain {id} outside the window moved");
                assert_eq!(after.vel[j], [0.0; 3]);
                still += 1;
            } else if after.pos[j] != before.pos[k] {
                moved += 1;
            }
        }
        assert!(still > 100 && moved > 100, "{still} held, {moved} moved");
        let (_, three, _) = run(3, Some(half));
        assert_eq!(after, three, "the same on 3 threads");
    }

    /// With the arrays in slabs across x, a window over the first third of a bed of several
    /// blocks leaves whole blocks idle; skipping them — and rebuilding only the busy blocks'
    /// lists — gives the same bits as stepping them and rebuilding every list (and the same on
    /// 3 threads), the held grains exactly where they were.
    #[test]
    fn idle_blocks_are_skipped_without_changing_a_bit() {
        let m = Medium::glass_3mm();
        let run = |threads: usize, skip: bool| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0184, 0.02], 0.00305, 0.003, 2470.0);
            stir(&mut p, 5);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.15, 0.02, 0.03], 1e-5);
                e.skip_idle = skip;
                e.set_cell_order(CellOrder::Slabs);
                for _ in 0..300 {
                    e.step();
                }
                let before = e.particles.clone();
                let mut idle = 0;
                // The window moves along x as a swimmer's does.
                for k in 0..1200 {
                    if k % 100 == 0 {
                        let x0 = 0.01 + 0.01 * (k / 100) as f64 / 12.0;
                        e.set_window(Some(Window::boxed([x0 - 0.01, -1.0, -1.0], [x0 + 0.02, 1.0, 1.0])));
                        idle = idle.max(e.idle_blocks());
                    }
                    e.step();
                }
                (before, e.particles.clone(), e.force.clone(), idle, e.neighbours.part_builds)
            })
        };
        let (before, skipped, force, idle, part) = run(1, true);
        assert!(idle >= 2, "{idle} blocks idle of {}", skipped.len().div_ceil(BLOCK));
        assert!(part > 0, "no list rebuilt only in part");
        let (_, stepped, stepped_force, none, whole) = run(1, false);
        assert_eq!((none, whole), (0, 0));
        assert_eq!(skipped, stepped, "skipping idle blocks changed the grains");
        assert_eq!(force, stepped_force);
        let (_, three, _, _, _) = run(3, true);
        assert_eq!(skipped, three, "the same on 3 threads");
        let at = |p: &Particles, id: u32| p.id.iter().position(|&k| k == id).unwrap();
        let far = before
            .id
            .iter()
            .enumerate()
            .filter(|&(k, _)| before.pos[k][0] > 0.05)
            .map(|(k, &id)| (k, at(&skipped, id)))
            .collect::<Vec<_>>();
        assert!(far.len() > 300);
        for (k, j) in far {
            assert_eq!(skipped.pos[j], before.pos[k]);
        }
    }

    /// A window around a body simulates exactly the grains within its distance of the body's
    /// surface (moved with the body), holds the others where they are, and skipping the blocks
    /// that leaves idle gives the same bits as stepping them — on any number of threads.
    #[test]
    fn a_window_around_a_body_follows_it() {
        use crate::intruder::Motion;
        use crate::solid::Solid;
        use crate::vec3;
        let m = Medium::glass_3mm();
        let around = 0.008;
        let run = |threads: usize, skip: bool| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0184, 0.02], 0.00305, 0.003, 2470.0);
            stir(&mut p, 7);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.15, 0.02, 0.03], 1e-5);
                e.skip_idle = skip;
                e.set_cell_order(CellOrder::Slabs);
                let mut plate = Intruder::new(
                    "plate",
                    Solid::cuboid([0.004, 0.008, 0.008]),
                    [0.03, 0.01, 0.012],
                    vec3::about_z(0.4),
                    m.particle_body,
                    Motion::Prescribed,
                );
                plate.vel = [0.5, 0.0, 0.0];
                e.remove_particles(|x, r| plate.holds(x, r));
                e.add_intruder(plate);
                let before = e.particles.clone();
                let (mut idle, mut held) = (0, 0);
                for k in 0..1200 {
                    if k % 100 == 0 {
                        e.set_window(Some(Window { lo: [-1.0; 3], hi: [1.0; 3], around: Some(around) }));
                        let body = &e.intruders[0];
                        for (i, &x) in e.particles.pos.iter().enumerate() {
                            assert_eq!(e.frozen[i], !body.holds(x, around), "grain {i} at {x:?}");
                        }
                        idle = idle.max(e.idle_blocks());
                        held = held.max(e.frozen_count());
                    }
                    e.step();
                }
                (before, e.particles.clone(), e.intruders[0].force, idle, held)
            })
        };
        let (before, skipped, force, idle, held) = run(1, true);
        assert!(idle >= 2, "{idle} blocks idle of {}", skipped.len().div_ceil(BLOCK));
        assert!(held > skipped.len() / 2 && held < skipped.len() - 100, "{held} of {} held", skipped.len());
        assert!(force[0] < 0.0, "the grains resist the plate: {force:?}");
        let (_, stepped, stepped_force, none, _) = run(1, false);
        assert_eq!(none, 0);
        assert_eq!((&skipped, force), (&stepped, stepped_force), "skipping idle blocks changed the grains");
        let (_, three, three_force, _, _) = run(3, true);
        assert_eq!((&skipped, force), (&three, three_force), "the same on 3 threads");
        // Grains that never came within reach of the plate's path (6 mm along x) stayed put.
        let at = |p: &Particles, id: u32| p.id.iter().position(|&k| k == id).unwrap();
        let far: Vec<(usize, usize)> =
            before.id.iter().enumerate().filter(|&(k, _)| before.pos[k][0] > 0.07).map(|(k, &id)| (k, at(&skipped, id))).collect();
        assert!(far.len() > 300);
        for (k, j) in far {
            assert_eq!(skipped.pos[j], before.pos[k]);
        }
    }

    /// Each grain's kick factors are its own, 0.5 dt / m and 0.5 dt / I, through the
    /// reorderings of the arrays, a removal of grains and a change of the step — in a bed of
    /// grains of different sizes, where another grain's factors would differ.
    #[test]
    fn kick_factors_follow_the_grains() {
        let m = Medium::glass_3mm();
        let p = jumble(7, 1200, [0.0, 0.0, 0.01], [0.04, 0.03, 0.04], [0.0012, 0.0018], false);
        let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.04, 0.03, 0.05], 1e-5);
        let own = |e: &Engine| {
            let p = &e.particles;
            (0..p.len()).all(|i| e.kicks[i] == [0.5 * e.dt / p.mass[i], 0.5 * e.dt / (0.4 * p.mass[i] * p.radius[i] * p.radius[i])])
        };
        let builds = e.neighbour_builds();
        for _ in 0..300 {
            e.step();
        }
        assert!(e.neighbour_builds() > builds + 1, "the arrays were reordered");
        assert!(own(&e), "after the reorderings");
        e.remove_particles(|x, _| x[0] < 0.01);
        e.step();
        assert!(own(&e), "after a removal");
        e.dt = 5e-6;
        e.step();
        assert!(own(&e), "after a change of the step");
    }

    /// The forces the blocks and slots give are the direct sum over every touching pair
    /// (brute force, each particle gathering its own), to rounding — for a jumble of grains
    /// spread over several blocks, touching, moving and spinning.
    #[test]
    fn forces_match_a_brute_force_sum() {
        let m = Medium::glass_3mm();
        let p = jumble(99, 1500, [0.0; 3], [0.04, 0.03, 0.03], [0.00135, 0.00165], true);
        let e = Engine::new(p, m.particle_particle, m.particle_particle, [0.04, 0.03, 0.03], 1e-5);
        let p = &e.particles;
        let mut touching = 0;
        for i in 0..p.len() {
            let mut f = [0.0, 0.0, -p.mass[i] * e.gravity];
            let mut t = [0.0; 3];
            let xi = p.pos[i];
            let walls = [
                ([0.0, 0.0, -1.0], xi[2]),
                ([-1.0, 0.0, 0.0], xi[0]),
                ([1.0, 0.0, 0.0], e.size[0] - xi[0]),
                ([0.0, -1.0, 0.0], xi[1]),
                ([0.0, 1.0, 0.0], e.size[1] - xi[1]),
            ];
            for (n, gap) in walls {
                if gap < p.radius[i] {
                    let (df, dt, _) =
                        contact(&e.wall_law, n, p.radius[i] - gap, p.radius[i], p.vel[i], p.omega[i], [0.0; 3], [0.0; 3], 0.0, 0.0);
                    (0..3).for_each(|c| (f[c] += df[c], t[c] += dt[c]).1);
                }
            }
            for j in 0..p.len() {
                let d = sub(p.pos[j], xi);
                let dist = dot(d, d).sqrt();
                let reach = p.radius[i] + p.radius[j];
                if j == i || dist >= reach {
                    continue;
                }
                touching += 1;
                let n = scale(d, 1.0 / dist);
                let v_other = surface_velocity(p.vel[j], p.omega[j], scale(n, -p.radius[j]));
                let (df, dt, _) = contact(&e.law, n, reach - dist, p.radius[i], p.vel[i], p.omega[i], v_other, [0.0; 3], 0.0, 0.0);
                (0..3).for_each(|c| (f[c] += df[c], t[c] += dt[c]).1);
            }
            let scale_f = f.iter().chain(&e.force[i]).map(|x| x.abs()).fold(1e-9, f64::max);
            let scale_t = t.iter().chain(&e.torque[i]).map(|x| x.abs()).fold(1e-12, f64::max);
            for c in 0..3 {
                assert!((f[c] - e.force[i][c]).abs() < 1e-9 * scale_f, "particle {i}: force {:?} vs brute force {f:?}", e.force[i]);
                assert!((t[c] - e.torque[i][c]).abs() < 1e-9 * scale_t, "particle {i}: torque {:?} vs brute force {t:?}", e.torque[i]);
            }
        }
        assert!(touching > 1000, "{touching} touching pairs");
        assert!(p.len() > 2 * BLOCK);
    }

    /// The springs follow their contacts through a reordering of the arrays and a rebuild of
    /// the lists: the forces after it are the forces before it, grain by grain — and the springs
    /// matter (without them the forces differ).
    #[test]
    fn springs_survive_a_reordering() {
        let m = Medium::glass_3mm();
        let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0284, 0.0184, 0.03], 0.00305, 0.003, 2470.0);
        // Stirred, so the grains slide and roll on each other as they settle.
        stir(&mut p, 7);
        let mut e = Engine::new(p, m.particle_particle, m.particle_particle, [0.03, 0.02, 0.04], 1e-5);
        for _ in 0..2000 {
            e.step();
        }
        let by_id = |e: &Engine| {
            let mut f = vec![[0.0; 3]; e.particles.len()];
            for (i, &id) in e.particles.id.iter().enumerate() {
                f[id as usize] = e.force[i];
            }
            f
        };
        e.compute_forces(false);
        let before = by_id(&e);
        let reverse: Vec<u32> = (0..e.particles.len() as u32).rev().collect();
        e.particles.permute(&reverse);
        e.reorder(Some(reverse));
        e.compute_forces(false);
        let after = by_id(&e);
        let worst = before.iter().zip(&after).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        let weight = 2470.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.0015f64.powi(3) * 9.81;
        assert!(worst < 1e-9 * weight, "forces changed by {worst} N through the reordering");
        e.pair_springs.iter_mut().for_each(|s| *s = [0.0; 3]);
        e.surface_springs.clear();
        e.compute_forces(false);
        let unsprung = by_id(&e);
        let change = before.iter().zip(&unsprung).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        assert!(change > 0.01 * weight, "the springs carry force: {change} N");
    }
}
