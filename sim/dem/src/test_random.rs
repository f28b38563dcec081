//! The tests' jumbles of grains ([`jumble`]) and the seeded uniform generator they are drawn
//! from: a 64-bit linear congruential generator, so every machine draws the same numbers.

/// Numbers in [0, 1) from `seed`.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` grains of glass (2470 kg/m³) drawn from `seed`, uniform in the box from `lo` to `hi`
/// (m), radii uniform in `radius` (m), velocities uniform in ±0.5 m/s — and, with `spin`,
/// spins uniform in ±50 rad/s about x and y. Each grain draws position, radius, velocity and
/// spin in that order.
pub(crate) fn jumble(seed: u64, n: usize, lo: [f64; 3], hi: [f64; 3], radius: [f64; 2], spin: bool) -> super::engine::Particles {
    let mut next = uniform(seed);
    let mut p = super::engine::Particles::default();
    for _ in 0..n {
        let x = [0, 1, 2].map(|d| lo[d] + (hi[d] - lo[d]) * next());
        p.push(x, radius[0] + (radius[1] - radius[0]) * next(), 2470.0);
        *p.vel.last_mut().unwrap() = [next() - 0.5, next() - 0.5, next() - 0.5];
        if spin {
            *p.omega.last_mut().unwrap() = [100.0 * (next() - 0.5), 100.0 * (next() - 0.5), 0.0];
        }
    }
    p
}
