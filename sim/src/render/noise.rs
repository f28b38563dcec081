//! Quantum (Poisson) noise and quantisation to 8 or 16 bits, deterministic per frame.

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Poisson, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The generator for frame `index` of a run seeded with `seed` (independent of render order).
pub fn frame_rng(seed: u64, index: usize, stream: u64) -> Xoshiro256PlusPlus {
    let mut z = seed ^ stream.wrapping_mul(0xA24B_AED4_963E_E407) ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Xoshiro256PlusPlus::seed_from_u64(z ^ (z >> 31))
}

/// Quantum noise and quantisation in one pass, straight to pixels (`max` is 255 or 65535):
/// what the renderers use per frame: photon counts with mean `photons · I` per pixel (exact
/// Poisson below 30 counts, its normal approximation above), read out as `gain · counts /
/// photons` grey levels, rounded and clamped to `max`; `photons = 0` means noiseless.
pub fn expose_to_pixels<R: Rng, T: Copy + Default>(
    intensity: &[f32],
    photons: f64,
    gain: f64,
    max: f64,
    rng: &mut R,
    cast: impl Fn(f32) -> T,
) -> Vec<T> {
    let mut out = vec![T::default(); intensity.len()];
    let scale = (gain / photons.max(1e-300)) as f32;
    let (photons32, max32) = (photons as f32, max as f32);
    for (o, &i) in out.iter_mut().zip(intensity) {
        let grey = if photons <= 0.0 {
            gain as f32 * i
        } else {
            let mean = photons32 * i.max(0.0);
            let counts = if mean < 30.0 {
                if mean <= 0.0 {
                    0.0
                } else {
                    Poisson::new(mean as f64).map(|p| p.sample(rng) as f32).unwrap_or(mean)
                }
            } else {
                let z: f32 = StandardNormal.sample(rng);
                mean + mean.sqrt() * z
            };
            scale * counts
        };
        *o = cast((grey + 0.5).clamp(0.0, max32));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_poisson_statistics() {
        let mut rng = frame_rng(1, 0, 0);
        for photons in [5.0, 400.0] {
            let img = vec![1.0f32; 200_000];
            let v: Vec<f64> = expose_to_pixels(&img, photons, photons, 1e9, &mut rng, |g| g.floor() as f64);
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
            assert!((mean / photons - 1.0).abs() < 0.01, "mean {mean}");
            assert!((var / photons - 1.0).abs() < 0.03, "variance {var} for {photons} photons");
        }
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = frame_rng(7, 3, 0).random();
        assert_eq!(a, frame_rng(7, 3, 0).random::<u64>());
        assert_ne!(a, frame_rng(7, 4, 0).random::<u64>());
        assert_ne!(a, frame_rng(8, 3, 0).random::<u64>());
    }
}
