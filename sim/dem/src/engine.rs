//! The DEM engine: spheres in flat arrays, in a box open at the top, under gravity, stepped by
//! velocity Verlet (translation and rotation) with the thesis' contact law.
//!
//! A step is four stages, as [`Engine::step_reference`] does them one after another:
//!
//! 1. **integrate** ([`super::integrate`]): the bodies' and grains' half kick and drift;
//! 2. **neighbours**: when a grain has moved half the skin ([`SKIN`] diameters), the arrays
//!    reordered by cell (neighbours sit together in memory) and the Verlet lists rebuilt through a
//!    cell list, carrying each contact's tangential spring over ([`super::spring_history`]);
//! 3. **forces** ([`super::force_pass`]): each pair evaluated once (half lists) and its force
//!    given to both, in parallel over fixed blocks of grains, the pairs that cross blocks passed
//!    through slots in an order fixed when the lists are built — so the bits do not depend on
//!    the thread count;
//! 4. **integrate**: the grains' and bodies' closing half kick.
//!
//! [`Engine::run`] is the fast path: the forces, the closing half kick and the next step's
//! opening half kick and drift are one pass over the blocks (a block is finished as soon as every
//! block whose pairs reach it has its forces), run by a team of threads that keep their
//! segments from step to step, so the grains stay in the cache of the core that moves them. A
//! test checks it against the reference step by state digest.
//!
//! A [`Window`] holds the grains outside it fixed. A block none of whose grains is within reach
//! of the window is idle: every pass skips it, and a list rebuild keeps the idle span's lists
//! when it can ([`crate::neighbour_list::NeighbourList::plan_part`]) — with the same bits as
//! stepping it. Cells in slabs across x ([`CellOrder::Slabs`]) make a window moving along x leave
//! whole blocks idle.

pub use super::block_forces::PeakOverlap;
use super::cell_list::{CellList, CellOrder};
use super::contact::ContactLaw;
use super::engine_parts::{Counters, Params, State, Workspace};
pub use super::engine_parts::{EngineSetup, StepTimes, STANDARD_GRAVITY};
use super::force_pass::{force_pass, Finishing};
use super::integrate::{block_held, busy_block, drift_block, kick_block};
use super::intruder::Intruder;
use super::neighbour_list::BLOCK;
pub use super::particles::{lattice_bed, Particles};
use super::spring_history;
use super::team::Team;
use super::vec3::{dot, sub, V3};
pub use super::window::Window;
use rayon::prelude::*;

/// The neighbour lists' skin, in largest diameters.
pub const SKIN: f64 = 0.1;

/// A box [0, size] open at the top, with its grains, intruders, laws, gravity and time step.
///
/// Its data are in four parts ([`super::engine_parts`]): what it is run with, what it advances,
/// what it derives to save work (in the grains' order, which only the engine changes: the
/// grains are read through [`Engine::particles`], changed through its methods) and what it
/// counts. A step ([`Engine::run`]) goes through the stages named in the module's comment.
pub struct Engine {
    params: Params,
    state: State,
    work: Workspace,
    counters: Counters,
}

impl Engine {
    /// An engine for `particles` with what `setup` names, its forces evaluated.
    pub fn new(particles: Particles, setup: EngineSetup) -> Engine {
        let mut e = Engine::unforced(particles, setup);
        e.reorder(None);
        e.compute_forces(false);
        e
    }

    /// The engine without its first force evaluation (a checkpoint supplies the forces).
    pub(crate) fn unforced(particles: Particles, setup: EngineSetup) -> Engine {
        let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
        Engine {
            params: Params::new(setup),
            work: Workspace::new(setup.size, r_max, SKIN),
            state: State::new(particles),
            counters: Counters::default(),
        }
    }

    /// The grains.
    pub fn particles(&self) -> &Particles {
        &self.state.particles
    }
    /// The grain–grain contact law.
    pub fn law(&self) -> &ContactLaw {
        &self.params.law
    }
    /// Replaces the grain–grain law (a bed prepared with one friction, swum with another).
    pub fn set_law(&mut self, law: ContactLaw) {
        self.params.law = law;
    }
    /// The grain–wall contact law.
    pub fn wall_law(&self) -> &ContactLaw {
        &self.params.wall_law
    }
    /// Replaces the grain–wall law.
    pub fn set_wall_law(&mut self, law: ContactLaw) {
        self.params.wall_law = law;
    }
    /// The box (m).
    pub fn size(&self) -> [f64; 3] {
        self.params.size
    }
    /// Gravity (m/s², downwards).
    pub fn gravity(&self) -> f64 {
        self.params.gravity
    }
    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.params.dt
    }
    /// Steps taken since the clock was last started.
    pub fn steps(&self) -> usize {
        self.state.steps
    }
    /// Starts the clock again at step 0 with the step `dt` (a trial or swim in a prepared bed).
    pub fn restart_clock(&mut self, dt: f64) {
        self.state.steps = 0;
        self.params.dt = dt;
    }
    /// The intruders (walls of bodies moving through the grains).
    pub fn intruders(&self) -> &[Intruder] {
        &self.state.intruders
    }
    /// The intruders, to set their poses and velocities (prescribed motion) or read their forces.
    pub fn intruders_mut(&mut self) -> &mut [Intruder] {
        &mut self.state.intruders
    }
    /// Wall time spent in each stage so far.
    pub fn times(&self) -> StepTimes {
        self.counters.times
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.state.steps as f64 * self.params.dt
    }

    /// Reorders the particle arrays by cell and rebuilds the neighbour lists for the new order,
    /// carrying the pairs' springs over. `prior` is a permutation already applied since the
    /// lists were built (new index → old), if any.
    fn reorder(&mut self, prior: Option<Vec<u32>>) {
        self.counters.reorders += 1;
        let list = CellList::build(&self.work.grid, &self.state.particles.pos);
        if prior.is_none() {
            if let Some((from, moved, to)) = self.part_to_rebuild(&list) {
                // Outside `moved..to` the order is the identity (the plan checked it).
                self.state.particles.permute_span(&list.order, moved, to);
                let (old_start, old_index) = self.work.neighbours.build_part(
                    &self.work.grid,
                    &list.start,
                    &self.state.particles.pos,
                    &self.state.particles.radius,
                    from,
                    to,
                );
                let carried = spring_history::carry_pairs_of(
                    &old_start,
                    &old_index,
                    &self.state.pair_springs,
                    &list.order,
                    &self.work.neighbours,
                    from..to,
                );
                let (head, tail) = (old_start[from] as usize, old_start[to] as usize);
                self.state.pair_springs.splice(head..tail, carried);
                self.refreeze();
                return;
            }
        }
        self.state.particles.permute(&list.order);
        let old_of_new: Vec<u32> = match prior {
            Some(p) => list.order.iter().map(|&k| p[k as usize]).collect(),
            None => list.order.clone(),
        };
        let old_start = std::mem::take(&mut self.work.neighbours.start);
        let old_index = std::mem::take(&mut self.work.neighbours.index);
        self.work.neighbours.build(&self.work.grid, &self.state.particles.pos, &self.state.particles.radius);
        self.state.pair_springs =
            spring_history::carry_pairs(&old_start, &old_index, &self.state.pair_springs, &old_of_new, &self.work.neighbours);
        self.refreeze();
    }

    /// The particles whose lists a reordering by `list` must rebuild, when the others' can be
    /// kept ([`NeighbourList::plan_part`]): those from the first busy block to the last.
    /// Returns where the rebuilt lists start, the first busy particle and the end of the span.
    fn part_to_rebuild(&self, list: &CellList) -> Option<(usize, usize, usize)> {
        let n = self.state.particles.len();
        let first = self.work.busy.iter().position(|&b| b)?;
        let last = self.work.busy.iter().rposition(|&b| b)?;
        let (a, b) = (first * BLOCK, ((last + 1) * BLOCK).min(n));
        if self.state.pair_springs.len() != self.work.neighbours.index.len() {
            return None;
        }
        self.work.neighbours.plan_part(&self.work.grid, list, &self.state.particles.pos, a, b).map(|from| (from, a, b))
    }

    /// Simulates only the grains inside `window` from now on (None: all of them again). Grains
    /// outside are stopped where they are; a grain the window reaches starts from rest.
    pub fn set_window(&mut self, window: Option<Window>) {
        self.params.window = window;
        self.refreeze();
    }

    pub fn window(&self) -> Option<Window> {
        self.params.window
    }

    /// Numbers the cells (and so orders the arrays) by `order` from now on: [`CellOrder::Slabs`]
    /// for a window moving along x puts the held grains in whole blocks, which are then skipped.
    /// The arrays are reordered and the forces evaluated again (springs not advanced).
    pub fn set_cell_order(&mut self, order: CellOrder) {
        if self.work.grid.order != order {
            self.work.grid.order = order;
            // Every list is rebuilt in the new order.
            self.work.busy.clear();
            self.reorder(None);
            self.compute_forces(false);
        }
    }

    pub fn cell_order(&self) -> CellOrder {
        self.work.grid.order
    }

    /// Blocks skipped outright now (all their grains held, none within reach of a simulated one).
    pub fn idle_blocks(&self) -> usize {
        self.work.busy.iter().filter(|&&b| !b).count()
    }

    /// Grains held fixed now.
    pub fn frozen_count(&self) -> usize {
        self.work.frozen.iter().filter(|&&f| f).count()
    }

    /// The frozen flags from the window and the current positions; a grain newly outside loses
    /// its velocity and spin (held fixed), and its force and torque (not kicked).
    fn refreeze(&mut self) {
        let Some(w) = self.params.window else {
            self.work.frozen.clear();
            self.work.busy.clear();
            return;
        };
        let p = &mut self.state.particles;
        let bodies: Vec<(&Intruder, f64)> = self.state.intruders.iter().map(|b| (b, b.solid.bound())).collect();
        let bodies = &bodies[..];
        self.work.frozen = p.pos.par_iter().map(|&x| !w.simulates(x, bodies, 0.0)).collect();
        // A held grain listed with a simulated one is within a contact range and a skin of it
        // now (each has moved less than half a skin since the lists were built): a block with no
        // grain within a cell and a skin of the window pairs only held grains with held grains
        // (within that of a simulated grain is within the window grown by it).
        let m = self.work.grid.cell + self.work.neighbours.skin;
        self.work.busy = if self.params.skip_idle {
            p.pos.par_chunks(BLOCK).map(|block| block.iter().any(|&x| w.simulates(x, bodies, m))).collect()
        } else {
            Vec::new()
        };
        let frozen = &self.work.frozen;
        p.vel
            .par_iter_mut()
            .zip(p.omega.par_iter_mut())
            .zip(self.state.force.par_iter_mut().zip(self.state.torque.par_iter_mut()))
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

    /// An engine that goes on from a checkpoint's `state`: its arrays in the `order` they were
    /// saved in, the lists rebuilt from the positions they were last built at (`built_at`: the
    /// same lists, so the same sums, as the run that saved it), the springs checked against them.
    /// No forces are evaluated (the state has them).
    pub(crate) fn resumed(setup: EngineSetup, order: CellOrder, state: State, built_at: &[V3]) -> Result<Engine, String> {
        let pair_springs = state.pair_springs.len();
        let r_max = state.particles.radius.iter().cloned().fold(0.0, f64::max);
        let mut e =
            Engine { params: Params::new(setup), work: Workspace::new(setup.size, r_max, SKIN), state, counters: Counters::default() };
        e.work.grid.order = order;
        e.counters.reorders += 1;
        e.work.neighbours.build(&e.work.grid, built_at, &e.state.particles.radius);
        if pair_springs != e.work.neighbours.index.len() {
            return Err(format!("{pair_springs} contact springs for {} listed pairs", e.work.neighbours.index.len()));
        }
        Ok(e)
    }

    /// What a checkpoint saves: the parameters, the state and where the lists were built.
    pub(crate) fn saved(&self) -> (&Params, &State, &[V3]) {
        (&self.params, &self.state, self.work.neighbours.built_at())
    }

    /// Sets the drag of the air on every grain (1/s, 0 for none): a fluidised bed while it is
    /// prepared.
    pub fn set_air_drag(&mut self, per_s: f64) {
        self.params.air_drag = per_s;
    }

    /// Adds `dv` (m/s) to every grain's velocity (a tap while a bed is prepared).
    pub fn kick_all_grains(&mut self, dv: V3) {
        for v in &mut self.state.particles.vel {
            for c in (0..3).filter(|&c| dv[c] != 0.0) {
                v[c] += dv[c];
            }
        }
    }

    /// Removes the particles for which `remove(position, radius)` holds (carving room for an
    /// intruder placed in a bed) and recomputes the forces.
    pub fn remove_particles(&mut self, remove: impl Fn([f64; 3], f64) -> bool) -> usize {
        let before = self.state.particles.len();
        let p = &self.state.particles;
        let kept: Vec<u32> = (0..p.len()).filter(|&i| !remove(p.pos[i], p.radius[i])).map(|i| i as u32).collect();
        self.state.particles.permute(&kept);
        let n = self.state.particles.len();
        self.state.force = vec![[0.0; 3]; n];
        self.state.torque = vec![[0.0; 3]; n];
        self.reorder(Some(kept));
        self.compute_forces(false);
        before - n
    }

    /// Adds an intruder (forces recomputed so its first step starts from them).
    pub fn add_intruder(&mut self, intruder: Intruder) {
        self.state.intruders.push(intruder);
        self.compute_forces(false);
    }

    /// Sets the particle–particle friction (bed preparation settles under its own friction).
    pub fn set_friction(&mut self, mu: f64) {
        self.params.law.mu = mu;
    }

    /// Times the neighbour lists have been built.
    pub fn neighbour_builds(&self) -> usize {
        self.work.neighbours.builds
    }

    /// Pairs in the neighbour lists, and how many of them touch now.
    pub fn listed_and_touching_pairs(&self) -> (usize, usize) {
        let p = &self.state.particles;
        let touching = (0..p.len())
            .into_par_iter()
            .map(|i| {
                self.work
                    .neighbours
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
        (self.work.neighbours.index.len(), touching)
    }

    /// Bytes per particle: its state and force arrays, and its share of the neighbour lists.
    pub fn bytes_per_particle(&self) -> f64 {
        // pos, vel, omega (3 × 24), radius, mass (2 × 8), id (4), force, torque (2 × 24), the
        // kick factors (16); the springs of its pairs and surface contacts.
        let n = self.state.particles.len().max(1) as f64;
        let springs = (self.state.pair_springs.len() * 24 + self.state.surface_springs.len() * 32) as f64 / n;
        (3 * 24 + 2 * 8 + 4 + 2 * 24 + 16) as f64 + self.work.neighbours.bytes_per_particle() + springs
    }

    /// The half-kick factors for the current step and order: recomputed, with the same
    /// expressions as a kick's own, when the step, the number of grains or their order changed.
    fn refresh_kicks(&mut self) {
        let key = (self.params.dt.to_bits(), self.state.particles.len(), self.counters.reorders);
        if self.work.kicks_for != key {
            let (dt, p) = (self.params.dt, &self.state.particles);
            self.work.kicks =
                p.mass.par_iter().zip(p.radius.par_iter()).map(|(&m, &r)| [0.5 * dt / m, 0.5 * dt / (0.4 * m * r * r)]).collect();
            self.work.kicks_for = key;
        }
    }

    /// The deepest overlap of a grain with an intruder since the last call (fraction of the
    /// grain's radius, on which intruder and where), and starts the next watch. The contact law holds for small overlaps (the
    /// thesis chose its hardness to keep them under 0.4 % of a radius); far deeper ones mean grains
    /// crushed between surfaces closing on them.
    pub fn take_peak_intruder_overlap(&mut self) -> PeakOverlap {
        std::mem::take(&mut self.counters.peak_intruder_overlap)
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

    /// [`Engine::run`], its force passes run by `team` when there is one. Each step is the
    /// stages below in order; the fused force pass also closes the step and, but for the
    /// last, opens the next one, so a grain is read and moved once a step.
    fn run_with(&mut self, n: usize, team: Option<&Team>) {
        // Whether the lists are stale, when this step's grains were kicked and drifted already.
        let mut opened: Option<bool> = None;
        for s in 0..n {
            let ahead = s + 1 < n;
            let stale = self.open_step(opened.take());
            self.refresh_neighbours(Some(stale));
            let finishing = if ahead { Finishing::CloseAndOpenNext } else { Finishing::CloseStep };
            let next_stale = self.forces(true, finishing, team);
            self.close_bodies();
            if ahead {
                opened = Some(next_stale);
            }
        }
    }

    /// One velocity-Verlet step as plain passes, one stage after another over every grain: the
    /// bodies' and the grains' half kick and drift, the neighbour lists rebuilt when a grain
    /// has moved half the skin, the forces alone, the grains' and the bodies' closing half kick.
    /// The reference [`Engine::run`]'s fused passes are checked against, bit for bit; slower, as
    /// it walks the arrays three times more a step.
    pub fn step_reference(&mut self) {
        let dt = self.params.dt;
        let started = std::time::Instant::now();
        self.open_bodies();
        self.refresh_kicks();
        self.half_kick_grains();
        for i in 0..self.state.particles.len() {
            if !self.held(i) {
                let p = &mut self.state.particles;
                for c in 0..3 {
                    p.pos[i][c] += dt * p.vel[i][c];
                }
            }
        }
        self.state.steps += 1;
        self.counters.times.integrate_s += started.elapsed().as_secs_f64();
        self.refresh_neighbours(None);
        self.forces(true, Finishing::ForcesOnly, None);
        let started = std::time::Instant::now();
        self.half_kick_grains();
        self.close_bodies();
        self.counters.times.integrate_s += started.elapsed().as_secs_f64();
    }

    /// Whether grain `i` is held fixed by the window.
    fn held(&self, i: usize) -> bool {
        !self.work.frozen.is_empty() && self.work.frozen[i]
    }

    /// The grains' half kick with the current forces, one grain at a time ([`Engine::step_reference`]).
    fn half_kick_grains(&mut self) {
        for i in 0..self.state.particles.len() {
            if self.held(i) {
                continue;
            }
            let [dv, dw] = self.work.kicks[i];
            let s = &mut self.state;
            for c in 0..3 {
                s.particles.vel[i][c] += dv * s.force[i][c];
                s.particles.omega[i][c] += dw * s.torque[i][c];
            }
        }
    }

    /// Stage 1, integrate: the bodies' half kick and drift, and the grains' in one pass unless
    /// the last force pass opened them already (`opened`: then whether it found the lists
    /// stale). Returns whether a grain has moved half the skin since the lists were built.
    fn open_step(&mut self, opened: Option<bool>) -> bool {
        let started = std::time::Instant::now();
        self.open_bodies();
        let stale = match opened {
            Some(stale) => stale,
            None => self.kick_and_drift_grains(),
        };
        self.state.steps += 1;
        self.counters.times.integrate_s += started.elapsed().as_secs_f64();
        stale
    }

    /// Stage 2, neighbours: when the lists are stale (`stale`, or checked from the positions
    /// when the caller does not know), the arrays reordered by cell and the lists rebuilt;
    /// then the kick factors for the order, which the force pass walks beside the grains.
    fn refresh_neighbours(&mut self, stale: Option<bool>) {
        let started = std::time::Instant::now();
        if stale.unwrap_or_else(|| self.work.neighbours.stale(&self.state.particles.pos)) {
            self.reorder(None);
        }
        self.refresh_kicks();
        self.counters.times.neighbours_s += started.elapsed().as_secs_f64();
    }

    /// Stage 3, forces ([`force_pass`]), with what `finishing` fuses into the pass.
    fn forces(&mut self, advance: bool, finishing: Finishing, team: Option<&Team>) -> bool {
        force_pass(&self.params, &mut self.state, &mut self.work, &mut self.counters, advance, finishing, team)
    }

    /// The bodies' opening half kick and drift.
    fn open_bodies(&mut self) {
        let (dt, g) = (self.params.dt, self.params.gravity);
        for body in &mut self.state.intruders {
            body.kick_and_drift(dt, g);
        }
    }

    /// Stage 4, integrate: the bodies' closing half kick (the grains' is in the force pass).
    fn close_bodies(&mut self) {
        let (dt, g) = (self.params.dt, self.params.gravity);
        for body in &mut self.state.intruders {
            body.half_kick(dt, g);
        }
    }

    /// Forces and torques at the current state, nothing moved; `advance` moves each contact's
    /// spring on by a step of slip (a step does; an evaluation after placing particles or
    /// intruders does not).
    pub(crate) fn compute_forces(&mut self, advance: bool) {
        self.refresh_neighbours(None);
        self.forces(advance, Finishing::ForcesOnly, None);
    }

    /// The grains' half kick and drift in one pass, and whether a grain has moved half the
    /// skin since the lists were built.
    fn kick_and_drift_grains(&mut self) -> bool {
        let dt = self.params.dt;
        self.refresh_kicks();
        let p = &mut self.state.particles;
        let (frozen, busy) = (&self.work.frozen, &self.work.busy);
        let limit = self.work.neighbours.staleness_limit(p.len());
        let built_at = self.work.neighbours.built_at();
        let (force, torque) = (&self.state.force, &self.state.torque);
        let grains = p
            .pos
            .par_chunks_mut(BLOCK)
            .zip(p.vel.par_chunks_mut(BLOCK).zip(p.omega.par_chunks_mut(BLOCK)))
            .zip(force.par_chunks(BLOCK).zip(torque.par_chunks(BLOCK)))
            .zip(self.work.kicks.par_chunks(BLOCK));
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
        let p = &self.state.particles;
        (0..p.len())
            .map(|i| 0.5 * p.mass[i] * dot(p.vel[i], p.vel[i]) + 0.5 * 0.4 * p.mass[i] * p.radius[i].powi(2) * dot(p.omega[i], p.omega[i]))
            .sum()
    }

    /// Largest particle speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.state.particles.vel.par_iter().map(|v| dot(*v, *v)).reduce(|| 0.0, f64::max).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block_forces::{contact, surface_velocity};
    use crate::media::Medium;
    use crate::particles::digest_of;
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
            let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.03, 0.02, 0.04], 1e-5));
            if intruders {
                plate_and_ball(&mut e, &m, 1.0, 0.022);
            }
            for _ in 0..3000 {
                e.step();
            }
            (e.state.particles, e.state.intruders)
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
                let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.03, 0.02, 0.04], 1e-5));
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
                (
                    e.state.steps,
                    e.state.particles,
                    e.state.intruders,
                    e.state.force,
                    e.state.torque,
                    e.state.pair_springs,
                    e.state.surface_springs,
                )
            })
        };
        let stepped = go(1, &[usize::MAX; 1200]);
        assert_eq!(stepped.0, 1200);
        assert_eq!(go(1, &[1200]), stepped);
        assert_eq!(go(3, &[0, 1, 517, 0, 682]), stepped);
        let mut e = Engine::new(
            lattice_bed([0.0016; 3], [0.0184; 3], 0.00305, 0.003, 2470.0),
            EngineSetup::one_law(m.particle_particle, [0.02; 3], 1e-5),
        );
        let before = e.state.particles.clone();
        e.run(0);
        assert_eq!((e.state.steps, &e.state.particles), (0, &before));
    }

    /// The fused run (one pass over the grains a step, on a team of threads) ends with the state
    /// digest of the plain reference step, stage after stage over every grain — with intruders
    /// moving, grains held outside a window, idle blocks skipped and the lists rebuilt.
    #[test]
    fn the_fused_run_matches_the_reference_step() {
        let m = Medium::glass_3mm();
        let go = |threads: usize, reference: bool| {
            let mut p = lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0184, 0.02], 0.00305, 0.003, 2470.0);
            stir(&mut p, 5);
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.15, 0.02, 0.03], 1e-5));
                plate_and_ball(&mut e, &m, 0.5, 0.018);
                e.set_cell_order(CellOrder::Slabs);
                e.set_window(Some(Window::boxed([-1.0; 3], [0.04, 1.0, 1.0])));
                let builds = e.neighbour_builds();
                for _ in 0..3 {
                    if reference {
                        (0..300).for_each(|_| e.step_reference());
                    } else {
                        e.run(300);
                    }
                }
                assert!(e.neighbour_builds() > builds + 2, "the lists were rebuilt {} times", e.neighbour_builds() - builds);
                assert!(e.idle_blocks() > 0 && e.frozen_count() > 0, "{} idle blocks, {} held grains", e.idle_blocks(), e.frozen_count());
                let bodies: Vec<_> = e.state.intruders.iter().map(|b| (b.pos, b.vel, b.force)).collect();
                let springs = digest_of(e.state.pair_springs.iter().chain(e.state.surface_springs.iter().map(|s| &s.1)).flatten().copied());
                (e.state.steps, e.state.particles.digest(), springs, format!("{bodies:?}"))
            })
        };
        let reference = go(1, true);
        assert_eq!(reference.0, 900);
        assert_eq!(go(3, false), reference);
        assert_eq!(go(2, false), reference);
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
            Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.03, 0.02, 0.04], 1e-5))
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
        assert_eq!(a.state.particles, a1.state.particles);
        assert_eq!(b.state.particles, b1.state.particles);
        assert_ne!(a.state.particles, b.state.particles);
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
                let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.03, 0.02, 0.04], 1e-5));
                for _ in 0..500 {
                    e.step();
                }
                let before = e.state.particles.clone();
                e.set_window(window);
                for _ in 0..1500 {
                    e.step();
                }
                (before, e.state.particles.clone(), e.frozen_count())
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
                let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.15, 0.02, 0.03], 1e-5));
                e.params.skip_idle = skip;
                e.set_cell_order(CellOrder::Slabs);
                for _ in 0..300 {
                    e.step();
                }
                let before = e.state.particles.clone();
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
                (before, e.state.particles.clone(), e.state.force.clone(), idle, e.work.neighbours.part_builds)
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
                let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.15, 0.02, 0.03], 1e-5));
                e.params.skip_idle = skip;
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
                let before = e.state.particles.clone();
                let (mut idle, mut held) = (0, 0);
                for k in 0..1200 {
                    if k % 100 == 0 {
                        e.set_window(Some(Window { lo: [-1.0; 3], hi: [1.0; 3], around: Some(around) }));
                        let body = &e.state.intruders[0];
                        for (i, &x) in e.state.particles.pos.iter().enumerate() {
                            assert_eq!(e.work.frozen[i], !body.holds(x, around), "grain {i} at {x:?}");
                        }
                        idle = idle.max(e.idle_blocks());
                        held = held.max(e.frozen_count());
                    }
                    e.step();
                }
                (before, e.state.particles.clone(), e.state.intruders[0].force, idle, held)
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
        let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.04, 0.03, 0.05], 1e-5));
        let own = |e: &Engine| {
            let p = &e.state.particles;
            (0..p.len()).all(|i| {
                e.work.kicks[i] == [0.5 * e.params.dt / p.mass[i], 0.5 * e.params.dt / (0.4 * p.mass[i] * p.radius[i] * p.radius[i])]
            })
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
        e.params.dt = 5e-6;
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
        let e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.04, 0.03, 0.03], 1e-5));
        let p = &e.state.particles;
        let mut touching = 0;
        for i in 0..p.len() {
            let mut f = [0.0, 0.0, -p.mass[i] * e.params.gravity];
            let mut t = [0.0; 3];
            let xi = p.pos[i];
            let walls = [
                ([0.0, 0.0, -1.0], xi[2]),
                ([-1.0, 0.0, 0.0], xi[0]),
                ([1.0, 0.0, 0.0], e.params.size[0] - xi[0]),
                ([0.0, -1.0, 0.0], xi[1]),
                ([0.0, 1.0, 0.0], e.params.size[1] - xi[1]),
            ];
            for (n, gap) in walls {
                if gap < p.radius[i] {
                    let (df, dt, _) =
                        contact(&e.params.wall_law, n, p.radius[i] - gap, p.radius[i], p.vel[i], p.omega[i], [0.0; 3], [0.0; 3], 0.0, 0.0);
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
                let (df, dt, _) = contact(&e.params.law, n, reach - dist, p.radius[i], p.vel[i], p.omega[i], v_other, [0.0; 3], 0.0, 0.0);
                (0..3).for_each(|c| (f[c] += df[c], t[c] += dt[c]).1);
            }
            let scale_f = f.iter().chain(&e.state.force[i]).map(|x| x.abs()).fold(1e-9, f64::max);
            let scale_t = t.iter().chain(&e.state.torque[i]).map(|x| x.abs()).fold(1e-12, f64::max);
            for c in 0..3 {
                assert!(
                    (f[c] - e.state.force[i][c]).abs() < 1e-9 * scale_f,
                    "particle {i}: force {:?} vs brute force {f:?}",
                    e.state.force[i]
                );
                assert!(
                    (t[c] - e.state.torque[i][c]).abs() < 1e-9 * scale_t,
                    "particle {i}: torque {:?} vs brute force {t:?}",
                    e.state.torque[i]
                );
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
        let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.03, 0.02, 0.04], 1e-5));
        for _ in 0..2000 {
            e.step();
        }
        let by_id = |e: &Engine| {
            let mut f = vec![[0.0; 3]; e.state.particles.len()];
            for (i, &id) in e.state.particles.id.iter().enumerate() {
                f[id as usize] = e.state.force[i];
            }
            f
        };
        e.compute_forces(false);
        let before = by_id(&e);
        let reverse: Vec<u32> = (0..e.state.particles.len() as u32).rev().collect();
        e.state.particles.permute(&reverse);
        e.reorder(Some(reverse));
        e.compute_forces(false);
        let after = by_id(&e);
        let worst = before.iter().zip(&after).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        let weight = 2470.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.0015f64.powi(3) * 9.81;
        assert!(worst < 1e-9 * weight, "forces changed by {worst} N through the reordering");
        e.state.pair_springs.iter_mut().for_each(|s| *s = [0.0; 3]);
        e.state.surface_springs.clear();
        e.compute_forces(false);
        let unsprung = by_id(&e);
        let change = before.iter().zip(&unsprung).map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        assert!(change > 0.01 * weight, "the springs carry force: {change} N");
    }
}
