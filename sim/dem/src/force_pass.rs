//! The force pass: every block's contact forces (`block_forces`) and, as soon as a block's
//! forces are whole, its finish — the shares other blocks left it, and then what the step asks
//! for (`Finishing`): nothing more, the step's closing half kick, or that and the next step's
//! opening half kick and drift (the fused path of [`super::engine::Engine::run`]).
//!
//! One pass over the blocks, cut into as many segments as threads, each walked in order by one
//! thread: a block's forces (its grains' own, and its half lists' pairs, whose second grains lie
//! in it or in later blocks), then, once every block that leaves it shares has run, its finish.
//! Within a segment that is at once, but for the blocks that an earlier segment's pairs reach:
//! those finish after every segment's forces, as they are read until then. A block reads only
//! its own and later blocks' grains, and those move only when they finish, so no grain is read
//! after it has moved; the sums and their order are a block's own, so the bits do not depend on
//! the cut or on which thread ran what. A team's threads keep their segments from step to step,
//! so each block's grains stay in the cache of the core that moves them.

use super::block_forces::{block_forces, BlockOut, Grains, PeakOverlap, Shared};
use super::cells::Cells;
use super::engine_parts::{Counters, Params, State, Workspace};
use super::integrate::{block_held, busy_block, kick_block, kick_kick_drift_block};
use super::neighbour_list::{NeighbourList, BLOCK};
use super::team::Team;
use super::vec3::V3;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::Relaxed, Ordering::SeqCst};
use std::sync::Mutex;

/// What a force pass does to each block once its forces are whole.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Finishing {
    /// Nothing more: the forces alone (after placing grains or bodies; the reference step).
    ForcesOnly,
    /// The step's closing half kick.
    CloseStep,
    /// The closing half kick, then the next step's opening half kick and drift.
    CloseAndOpenNext,
}

/// Forces and torques at the current state, the lists current and the kick factors refreshed;
/// `advance` moves each contact's spring on by a step of slip (a step does; an evaluation after
/// placing grains or intruders does not). Returns whether, after [`Finishing::CloseAndOpenNext`],
/// a grain has moved half the skin since the lists were built (false otherwise).
pub(crate) fn force_pass(
    params: &Params,
    state: &mut State,
    work: &mut Workspace,
    counters: &mut Counters,
    advance: bool,
    finishing: Finishing,
    team: Option<&Team>,
) -> bool {
    let started = std::time::Instant::now();
    debug_assert_eq!(work.kicks.len(), state.particles.len());
    let n_particles = state.particles.len();
    let old_surface = std::mem::take(&mut state.surface_springs);
    work.slots.resize(work.neighbours.slots(), ([0.0; 3], [0.0; 3]));
    let threads = team.map_or_else(rayon::current_num_threads, |t| t.threads());
    let segments = segments(&work.block_cost, &work.neighbours, &work.busy, n_particles.div_ceil(BLOCK), threads);
    let (per_block, next_stale) = sweep(params, state, work, &old_surface, advance, finishing, &segments, team);
    let unlisted = work.neighbours.staleness_limit(n_particles).is_none();
    gather(state, counters, per_block, old_surface.len());
    counters.times.forces_s += started.elapsed().as_secs_f64();
    next_stale || (finishing == Finishing::CloseAndOpenNext && unlisted)
}

/// The pass itself over `segments` of blocks (see the module's comment): each block's
/// [`BlockOut`], and whether a finish found the lists stale. Stores each block's cost.
#[allow(clippy::too_many_arguments)]
fn sweep(
    params: &Params,
    state: &mut State,
    work: &mut Workspace,
    old_surface: &[(u64, V3)],
    advance: bool,
    finishing: Finishing,
    segments: &[Range<usize>],
    team: Option<&Team>,
) -> (Vec<BlockOut>, bool) {
    let n_particles = state.particles.len();
    let n_blocks = n_particles.div_ceil(BLOCK);
    let (neighbours, frozen, busy) = (&work.neighbours, &work.frozen[..], &work.busy[..]);
    let (law, wall, size, g, air) = (&params.law, &params.wall_law, params.size, params.gravity, params.air_drag);
    let (h, step_dt) = (if advance { params.dt } else { 0.0 }, params.dt);
    let intruders = &state.intruders;
    // The intruders' bounding spheres.
    let bounds: Vec<f64> = intruders.iter().map(|b| b.solid.bound()).collect();
    let bounds = &bounds;
    let deferred: Vec<bool> =
        segments.iter().flat_map(|r| r.clone().map(|c| busy_block(busy, c) && first_source(neighbours, c) < r.start)).collect();
    let p = &mut state.particles;
    let grains = Grains {
        pos: Cells::new(&mut p.pos),
        vel: Cells::new(&mut p.vel),
        omega: Cells::new(&mut p.omega),
        radius: &p.radius,
        mass: &p.mass,
        id: &p.id,
    };
    let (force, torque, slots, springs) =
        (Cells::new(&mut state.force), Cells::new(&mut state.torque), Cells::new(&mut work.slots), Cells::new(&mut state.pair_springs));
    let finish = Finish {
        neighbours,
        frozen,
        kicks: &work.kicks,
        slots,
        kick: finishing != Finishing::ForcesOnly,
        open_next: finishing == Finishing::CloseAndOpenNext,
        limit: neighbours.staleness_limit(n_particles),
        built_at: neighbours.built_at(),
        dt: params.dt,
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
    share_out(segments.len(), team, &run_segment, &finish_deferred);
    work.block_cost = costs.into_iter().map(|c| c.into_inner() as f64).collect();
    let per_block: Vec<BlockOut> =
        outs.into_iter().map(|o| o.into_inner().unwrap().unwrap_or_else(|| (Vec::new(), Vec::new(), PeakOverlap::default()))).collect();
    (per_block, next_stale.into_inner())
}

/// Runs every segment's forces (`run_segment`), then every segment's deferred finishes
/// (`finish_deferred`): on `team`'s threads, each taking its own segment first, or on the pool.
fn share_out(n_segments: usize, team: Option<&Team>, run_segment: &(dyn Fn(usize) + Sync), finish_deferred: &(dyn Fn(usize) + Sync)) {
    match team {
        Some(team) => {
            let claimed: Vec<AtomicBool> = (0..n_segments).map(|_| AtomicBool::new(false)).collect();
            let forces_left = AtomicUsize::new(n_segments);
            team.run(&|| {
                // This thread's own segment first, then any no thread has taken.
                let own = rayon::current_thread_index().unwrap_or(0) % n_segments;
                let mut mine = Vec::new();
                for k in (own..n_segments).chain(0..own) {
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
            (0..n_segments).into_par_iter().with_max_len(1).for_each(run_segment);
            (0..n_segments).for_each(finish_deferred);
        }
    }
}

/// The blocks' outputs joined: the surface springs in key order, the deepest intruder overlap,
/// and each intruder's force, torque and end forces summed over the blocks in block order.
fn gather(state: &mut State, counters: &mut Counters, per_block: Vec<BlockOut>, surface_hint: usize) {
    let mut surface: Vec<(u64, V3)> = Vec::with_capacity(surface_hint + 16);
    let mut shares = Vec::with_capacity(per_block.len());
    for (share, touching, peak) in per_block {
        if peak.fraction > counters.peak_intruder_overlap.fraction {
            counters.peak_intruder_overlap = peak;
        }
        shares.push(share);
        surface.extend(touching);
    }
    surface.sort_unstable_by_key(|e| e.0);
    state.surface_springs = surface;
    for (b, body) in state.intruders.iter_mut().enumerate() {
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
