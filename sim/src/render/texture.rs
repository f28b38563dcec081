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

/// Value noise of feature size `cell_px` (quintic fade between lattice values, plus an octave
/// at half the size so the lattice does not show), scaled to zero mean and unit standard
/// deviation over the image.
pub fn value_noise(width: usize, height: usize, cell_px: f64, seed: u64) -> Vec<f32> {
    let mut out = vec![0f32; width * height];
    for (octave, weight) in [(1.0, 1.0f32), (0.5, 0.5)] {
        let cell = (cell_px * octave).max(0.5);
        let seed = seed ^ (octave * 1000.0) as u64;
        let fade = |t: f64| (t * t * t * (t * (t * 6.0 - 15.0) + 10.0)) as f32;
        for y in 0..height {
            let fy = y as f64 / cell + 0.37;
            let (j, sy) = (fy.floor() as i64, fade(fy - fy.floor()));
            for x in 0..width {
                let fx = x as f64 / cell + 0.61;
                let (i, sx) = (fx.floor() as i64, fade(fx - fx.floor()));
                let a = lattice(seed, i, j) + sx * (lattice(seed, i + 1, j) - lattice(seed, i, j));
                let b = lattice(seed, i, j + 1) + sx * (lattice(seed, i + 1, j + 1) - lattice(seed, i, j + 1));
                out[y * width + x] += weight * (a + sy * (b - a));
            }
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
