//! Velocity Verlet's grain updates, one block of grains at a time: the half kick, the drift
//! (which also tells whether a grain has moved far enough to make the lists stale), and the
//! fused kick–kick–drift a run of steps uses between two force passes. Grains held fixed by a
//! window are skipped.

use super::neighbour_list::moved_past;
use super::vec3::V3;

/// The held flags of the `n` grains from `lo` (empty when none is held anywhere).
#[inline]
pub(crate) fn block_held(frozen: &[bool], lo: usize, n: usize) -> &[bool] {
    if frozen.is_empty() {
        &[]
    } else {
        &frozen[lo..lo + n]
    }
}

/// Whether block `b` is stepped, from the engine's flags (`busy`, empty when all are).
#[inline]
pub(crate) fn busy_block(busy: &[bool], b: usize) -> bool {
    busy.is_empty() || busy[b]
}

/// Velocity Verlet's half kick of one block's grains not held fixed (`held`, the block's flags,
/// empty when none is), with their kick factors `ks` ([`Engine::refresh_kicks`]).
#[inline(always)]
pub(crate) fn kick_block(vs: &mut [V3], ws: &mut [V3], fs: &[V3], ts: &[V3], ks: &[[f64; 2]], held: &[bool]) {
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
pub(crate) fn drift_block(xs: &mut [V3], vs: &[V3], built_at: &[V3], held: &[bool], dt: f64, limit: Option<f64>) -> bool {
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

/// [`kick_block`] twice, then [`drift_block`], in one loop.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn kick_kick_drift_block(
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
