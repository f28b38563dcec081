//! One block's part of a step's forces: its grains' own forces (gravity, air, walls, intruders)
//! and every pair of their half lists once — j's share added on the spot when j is in the same
//! block (the block's sums start from zero), put in its slot otherwise — and the block's share
//! of each intruder's force and torque.
//!
//! The pass is compiled four ways ([`block_forces`] picks), by whether the block has held
//! grains and whether an intruder is near it. The plain block, with neither — every block of
//! the benchmark — runs a loop that carries no test for either. The
//! arithmetic is the same in all four, so the bits do not depend on which one ran.

use super::cells::Cells;
use super::contact::{advance_spring, ContactLaw, Tangential, TANGENTIAL_RATIO};
use super::intruder::Intruder;
use super::neighbour_list::{NeighbourList, BLOCK, SAME_BLOCK};
use super::spring_history::{surface_key, surface_spring, WALLS};
use super::vec3::{self, cross, dot, scale, sub, V3};

/// A grain's deepest overlap with an intruder (fraction of the grain's radius), which intruder,
/// and where on it (the contact point in the intruder's frame, m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeakOverlap {
    pub fraction: f64,
    pub intruder: usize,
    pub local: V3,
}

/// Whether grain `i` is held fixed, from the engine's flags (`frozen`, empty when none is).
#[inline]
pub(crate) fn held(frozen: &[bool], i: usize) -> bool {
    !frozen.is_empty() && frozen[i]
}

/// The grains as a force pass reads them: positions, velocities and spins shared with the
/// threads that move their own blocks' grains meanwhile ([`Cells`]; a block reads only grains of
/// its own and later blocks, which are not moved until their forces are whole).
#[derive(Clone, Copy)]
pub(super) struct Grains<'a> {
    pub pos: Cells<'a, V3>,
    pub vel: Cells<'a, V3>,
    pub omega: Cells<'a, V3>,
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub id: &'a [u32],
}

/// What every block reads: the grains, their lists, the laws, the box and the bodies.
pub(super) struct Shared<'a> {
    pub p: Grains<'a>,
    pub neighbours: &'a NeighbourList,
    pub law: &'a ContactLaw,
    pub wall: &'a ContactLaw,
    pub size: [f64; 3],
    pub gravity: f64,
    pub air: f64,
    pub intruders: &'a [Intruder],
    /// The intruders' bounding spheres.
    pub bounds: &'a [f64],
    /// Which grains are held (empty when none is).
    pub frozen: &'a [bool],
    /// The walls' and intruders' springs of the last step, sorted by key.
    pub old_surface: &'a [(u64, V3)],
    /// The springs' advance (the step, or 0 to evaluate without advancing) and the step.
    pub advance: f64,
    pub step_dt: f64,
}

/// A block's share of each intruder's force, torque and end force; the springs of its grains'
/// wall and intruder contacts; its deepest intruder overlap.
pub(super) type BlockOut = (Vec<(V3, V3, V3)>, Vec<(u64, V3)>, PeakOverlap);

/// Block `b`'s forces and torques into `fs`, `ts` (its grains), the shares of its pairs that
/// cross blocks into `out` (its slots), its pairs' springs advanced in `springs`.
pub(super) fn block_forces(s: &Shared, b: usize, fs: &mut [V3], ts: &mut [V3], out: &mut [(V3, V3)], springs: &mut [V3]) -> BlockOut {
    let lo = b * BLOCK;
    let held = !s.frozen.is_empty() && s.frozen[lo..lo + fs.len()].iter().any(|&f| f);
    let nearby = nearby_intruders(s, lo, fs.len());
    let reach = nearby.iter().fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), &k| {
        let (c, r) = (s.intruders[k].pos, s.bounds[k]);
        ([0, 1, 2].map(|d| lo[d].min(c[d] - r)), [0, 1, 2].map(|d| hi[d].max(c[d] + r)))
    });
    let block = Block { lo, fs, ts, out, springs, nearby: &nearby, reach };
    match (held, !nearby.is_empty()) {
        (false, false) => grains::<false, false>(s, block),
        (true, false) => grains::<true, false>(s, block),
        (false, true) => grains::<false, true>(s, block),
        (true, true) => grains::<true, true>(s, block),
    }
}

/// The intruders whose bounding spheres reach the box of the simulated grains of the block
/// starting at `lo` (most blocks meet a few of a body's segments, or none).
fn nearby_intruders(s: &Shared, lo: usize, len: usize) -> Vec<usize> {
    if s.intruders.is_empty() {
        return Vec::new();
    }
    let (mut blo, mut bhi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for i in lo..lo + len {
        if !held(s.frozen, i) {
            let (x, r) = (s.p.pos.get(i), s.p.radius[i]);
            for c in 0..3 {
                blo[c] = blo[c].min(x[c] - r);
                bhi[c] = bhi[c].max(x[c] + r);
            }
        }
    }
    (0..s.intruders.len())
        .filter(|&k| {
            let c = s.intruders[k].pos;
            let gap2: f64 = (0..3).map(|d| (blo[d] - c[d]).max(c[d] - bhi[d]).max(0.0).powi(2)).sum();
            gap2 < s.bounds[k] * s.bounds[k]
        })
        .collect()
}

/// What a block writes, and the intruders near it with the box that holds their bounding
/// spheres (a grain outside it touches none).
struct Block<'b> {
    lo: usize,
    fs: &'b mut [V3],
    ts: &'b mut [V3],
    out: &'b mut [(V3, V3)],
    springs: &'b mut [V3],
    nearby: &'b [usize],
    reach: (V3, V3),
}

/// The pass over a block's grains; `HELD` when some of them are held, `NEAR` when an intruder
/// is near (otherwise those tests are compiled out).
#[inline(always)]
fn grains<const HELD: bool, const NEAR: bool>(s: &Shared, block: Block) -> BlockOut {
    let Block { lo, fs, ts, out, springs, nearby, reach } = block;
    let (p, neighbours, law, wall, size, g, air, h, step_dt) =
        (s.p, s.neighbours, s.law, s.wall, s.size, s.gravity, s.air, s.advance, s.step_dt);
    let first_slot = neighbours.slot_start[lo / BLOCK] as usize;
    let first_pair = neighbours.start[lo] as usize;
    let mut share = vec![([0.0; 3], [0.0; 3], [0.0; 3]); s.intruders.len()];
    let mut touching = Vec::new();
    let mut peak_overlap = PeakOverlap::default();
    fs.fill([0.0; 3]);
    ts.fill([0.0; 3]);
    for k in 0..fs.len() {
        let i = lo + k;
        let (xi, ri, vi, wi) = (p.pos.get(i), p.radius[i], p.vel.get(i), p.omega.get(i));
        let i_held = HELD && s.frozen[i];
        // A held grain's own forces are not needed (it is not kicked); its pairs with
        // simulated grains act on those.
        let (mut force, mut torque) = if i_held {
            ([0.0; 3], [0.0; 3])
        } else {
            let mi = p.mass[i];
            let mut force = if air == 0.0 { [0.0, 0.0, -mi * g] } else { [-mi * air * vi[0], -mi * air * vi[1], -mi * (g + air * vi[2])] };
            let mut torque = [0.0; 3];
            let mut add = |df: V3, dt: V3| {
                for c in 0..3 {
                    force[c] += df[c];
                    torque[c] += dt[c];
                }
            };
            // Walls: the floor and the four sides (the top is open) — most grains touch none.
            // (`|`, not `||`: five compares and one branch, not five branches)
            let by_wall = (xi[2] < ri) | (xi[0] < ri) | (size[0] - xi[0] < ri) | (xi[1] < ri) | (size[1] - xi[1] < ri);
            if by_wall {
                let walls = [
                    ([0.0, 0.0, -1.0], xi[2]),
                    ([-1.0, 0.0, 0.0], xi[0]),
                    ([1.0, 0.0, 0.0], size[0] - xi[0]),
                    ([0.0, -1.0, 0.0], xi[1]),
                    ([0.0, 1.0, 0.0], size[1] - xi[1]),
                ];
                for (w, (n, gap)) in walls.into_iter().enumerate() {
                    if gap < ri {
                        let key = surface_key(p.id[i], w as u64);
                        let (df, dt, spring) = contact(
                            wall,
                            n,
                            ri - gap,
                            ri,
                            vi,
                            wi,
                            [0.0; 3],
                            surface_spring(s.old_surface, key),
                            h,
                            stop_of(wall, || mi, step_dt),
                        );
                        add(df, dt);
                        touching.push((key, spring));
                    }
                }
            }
            // The nearby intruders' common bounding box first: most grains are far from all.
            let near = NEAR
                && xi[0] + ri > reach.0[0]
                && xi[0] - ri < reach.1[0]
                && xi[1] + ri > reach.0[1]
                && xi[1] - ri < reach.1[1]
                && xi[2] + ri > reach.0[2]
                && xi[2] - ri < reach.1[2];
            if near {
                for &b in nearby {
                    let (body, acc) = (&s.intruders[b], &mut share[b]);
                    if let Some((delta, n, point)) = body.touch_within(xi, ri, s.bounds[b]) {
                        if delta / ri > peak_overlap.fraction {
                            peak_overlap =
                                PeakOverlap { fraction: delta / ri, intruder: b, local: vec3::apply_t(&body.rot, sub(point, body.pos)) };
                        }
                        let key = surface_key(p.id[i], WALLS + b as u64);
                        let (df, dt, spring) = contact(
                            &body.law,
                            n,
                            delta,
                            ri,
                            vi,
                            wi,
                            body.velocity_at(point),
                            surface_spring(s.old_surface, key),
                            h,
                            stop_of(&body.law, || mi, step_dt),
                        );
                        add(df, dt);
                        touching.push((key, spring));
                        // The reaction on the body, at the contact point.
                        let arm = sub(point, body.pos);
                        let reaction = scale(df, -1.0);
                        let tq = cross(arm, reaction);
                        let end = body.on_end(point);
                        for c in 0..3 {
                            acc.0[c] += reaction[c];
                            acc.1[c] += tq[c];
                            if end {
                                acc.2[c] += reaction[c];
                            }
                        }
                    }
                }
            }
            (force, torque)
        };
        let (from, to) = (neighbours.start[i] as usize, neighbours.start[i + 1] as usize);
        let pairs = to - from;
        let (list, slots, spring_of) =
            (&neighbours.index[from..to], &neighbours.slot[from..to], &mut springs[from - first_pair..][..pairs]);
        for q in 0..pairs {
            let (j, slot, spring) = (list[q] as usize, slots[q], &mut spring_of[q]);
            // Two held grains: their contact is held as it is.
            if HELD && i_held && s.frozen[j] {
                if slot != SAME_BLOCK {
                    out[slot as usize - first_slot] = ([0.0; 3], [0.0; 3]);
                }
                continue;
            }
            let d = sub(p.pos.get(j), xi);
            let dist2 = dot(d, d);
            let rj = p.radius[j];
            let reach = ri + rj;
            if dist2 >= reach * reach || dist2 == 0.0 {
                if slot != SAME_BLOCK {
                    out[slot as usize - first_slot] = ([0.0; 3], [0.0; 3]);
                }
                *spring = [0.0; 3];
                continue;
            }
            let share = {
                let dist = dist2.sqrt();
                let n = scale(d, 1.0 / dist);
                // j's surface point relative to i's: v_j − v_i − (r_j ω_j + r_i ω_i) × n.
                let (vj, wj) = (p.vel.get(j), p.omega.get(j));
                let spin = cross([rj * wj[0] + ri * wi[0], rj * wj[1] + ri * wi[1], rj * wj[2] + ri * wi[2]], n);
                let rel = [vj[0] - vi[0] - spin[0], vj[1] - vi[1] - spin[1], vj[2] - vi[2] - spin[2]];
                let stop = stop_of(law, || p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]), step_dt);
                let (df, dt, kept) = contact_at(law, n, reach - dist, ri, rel, *spring, h, stop);
                *spring = kept;
                for c in 0..3 {
                    force[c] += df[c];
                    torque[c] += dt[c];
                }
                // j feels the opposite force; its torque is i's scaled by r_j / r_i (both arms
                // along the normal, the friction opposite).
                (scale(df, -1.0), scale(dt, rj / ri))
            };
            if slot == SAME_BLOCK {
                for c in 0..3 {
                    fs[j - lo][c] += share.0[c];
                    ts[j - lo][c] += share.1[c];
                }
            } else {
                out[slot as usize - first_slot] = share;
            }
        }
        for c in 0..3 {
            fs[k][c] += force[c];
            ts[k][c] += torque[c];
        }
    }
    (share, touching, peak_overlap)
}

/// Velocity of the point at `arm` from the centre of a sphere moving at `v` and spinning at `w`.
#[inline(always)]
pub(super) fn surface_velocity(v: [f64; 3], w: [f64; 3], arm: [f64; 3]) -> [f64; 3] {
    let spin = cross(w, arm);
    [v[0] + spin[0], v[1] + spin[1], v[2] + spin[2]]
}

/// Force and torque on a sphere (radius `r`, velocity `v`, spin `w`) touching a surface along
/// unit normal `n` (from the sphere towards the surface) with overlap `delta`, the surface moving
/// at `v_other` at the contact point, with the contact's tangential `spring` from the last step
/// advanced by `dt` of slip (0 to evaluate without advancing); `stop` is the Coulomb law's cap
/// per unit slip ([`stop_of`]). Returns force, torque and the spring to keep.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(super) fn contact(
    law: &ContactLaw,
    n: V3,
    delta: f64,
    r: f64,
    v: V3,
    w: V3,
    v_other: V3,
    spring: V3,
    dt: f64,
    stop: f64,
) -> (V3, V3, V3) {
    // Velocity of the other surface relative to this sphere's contact point.
    contact_at(law, n, delta, r, sub(v_other, surface_velocity(v, w, scale(n, r))), spring, dt, stop)
}

/// m_t / dt for the Coulomb law's cap (the force per unit slip that stops a slip in one step of
/// `dt`), m_t being 2/7 of the reduced mass `m_red`; 0 for the springs, which do not use it.
#[inline(always)]
fn stop_of(law: &ContactLaw, m_red: impl FnOnce() -> f64, dt: f64) -> f64 {
    if law.tangential == Tangential::Coulomb {
        TANGENTIAL_RATIO * m_red() / dt
    } else {
        0.0
    }
}

/// [`contact`] given the other surface's velocity relative to this sphere's contact point.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn contact_at(law: &ContactLaw, n: V3, delta: f64, r: f64, rel: V3, spring: V3, dt: f64, stop: f64) -> (V3, V3, V3) {
    let v_sep = dot(rel, n);
    // Every caller's overlap is positive: one root serves the normal force and the friction.
    let root = delta.sqrt();
    let f_n = law.normal_force_rooted(delta, root, v_sep);
    let vt = sub(rel, scale(n, v_sep));
    // This sphere slides at −vt against the other surface.
    let slip = [-vt[0], -vt[1], -vt[2]];
    let spring = advance_spring(spring, n, slip, dt);
    let (fs, spring) = if f_n > 0.0 { law.friction_rooted(f_n, root, slip, spring, stop) } else { ([0.0; 3], [0.0; 3]) };
    let force = [fs[0] - f_n * n[0], fs[1] - f_n * n[1], fs[2] - f_n * n[2]];
    (force, scale(cross(n, fs), r), spring)
}
