//! Static value-noise textures at a feature size (grain texture, surface relief).

/// Deterministic hash of a lattice point to [−1, 1].
#[inline]
fn lattice(seed: u64, i: i64, j: i64) -> f32 {
    let mut h = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^= h >> 33;
    (h >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

/// Value noise of feature size `cell_px` (smoothstep between lattice values), scaled to zero
/// mean and unit standard deviation over the image.
pub fn value_noise(width: usize, height: usize, cell_px: f64, seed: u64) -> Vec<f32> {
    let cell = cell_px.max(0.5);
    let mut out = Vec::with_capacity(width * height);
    for y in 0..height {
        let fy = y as f64 / cell;
        let (j, ty) = (fy.floor() as i64, fy - fy.floor());
        let sy = (ty * ty * (3.0 - 2.0 * ty)) as f32;
        for x in 0..width {
            let fx = x as f64 / cell;
            let (i, tx) = (fx.floor() as i64, fx - fx.floor());
            let sx = (tx * tx * (3.0 - 2.0 * tx)) as f32;
            let a = lattice(seed, i, j) + sx * (lattice(seed, i + 1, j) - lattice(seed, i, j));
            let b = lattice(seed, i, j + 1) + sx * (lattice(seed, i + 1, j + 1) - lattice(seed, i, j + 1));
            out.push(a + sy * (b - a));
        }
    }
    let n = out.len() as f64;
    let mean = out.iter().map(|&v| v as f64).sum::<f64>() / n;
    let sd = (out.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n).sqrt().max(1e-12);
    for v in &mut out {
        *v = ((*v as f64 - mean) / sd) as f32;
    }
    out
}
