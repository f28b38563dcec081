//! Bed preparation: grains poured into a box and settled under gravity into a loosely or a
//! closely packed state, and the packing fraction φ measured in the bulk.
//!
//! The thesis sets φ with a fluidised bed (loose, φ ≈ 0.58: air flow raised above fluidisation
//! and slowly lowered; close, φ ≈ 0.62: 200 air pulses). Our equivalent protocol:
//!
//! 1. **Pour**: the grains (diameters uniform within ±`spread` of the medium's, so they do not
//!    crystallise as equal spheres do) start on a jittered lattice 1.02 largest diameters apart
//!    with small random velocities, in a column over the whole box floor, and sediment through
//!    "air": a drag −m v / τ with τ = `air_speed` / g, so no grain falls faster than `air_speed`
//!    (the slowly lowered air flow of the fluidised bed, which lets grains land gently).
//! 2. **Settle**: until the grains' mean speed is below [`REST_SPEED`], with particle–particle friction
//!    `settle_mu` — for the loose state more friction than the medium's (grains lock where they
//!    land), for the close state the medium's own.
//! 3. **Tap** (close state): `taps` times, every grain is given the upward speed of a fall from
//!    half a diameter, as the floor of a tapped box would, and the bed settles again.
//! 4. The air is turned off, the medium's own friction restored, and the bed settles again; φ
//!    and the surface are measured then.
//!
//! φ is the volume of the grains whose centres lie in a bulk region — three diameters from the
//! walls, the floor and the surface — divided by the region's volume.

use super::engine::{Engine, EngineSetup, Particles, STANDARD_GRAVITY};
use super::media::Medium;
use super::vec3::dot;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Version of the preparation protocol (a bed kept on disk by another version is made again).
pub const PROTOCOL: u32 = 3;

/// A bed whose grains move slower than this on average (m/s) counts as at rest.
pub const REST_SPEED: f64 = 0.002;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packing {
    /// Settled with more friction than the medium's (the fluidised bed slowly de-fluidised).
    Loose,
    /// Settled, then tapped (the air pulses).
    Close,
    /// Settled with the medium's friction, no taps (the thesis' "as-poured" robot bed).
    Poured,
}

impl Packing {
    pub fn name(self) -> &'static str {
        match self {
            Packing::Loose => "loose",
            Packing::Close => "close",
            Packing::Poured => "poured",
        }
    }
}

/// How to prepare a bed.
#[derive(Clone, Debug)]
pub struct BedSpec {
    pub medium: Medium,
    /// Box floor (x, y), m.
    pub floor: [f64; 2],
    /// Depth of the settled bed aimed at, m (the grains poured are enough for it at φ ≈ 0.6;
    /// the surface is then measured).
    pub depth: f64,
    pub packing: Packing,
    /// Grain diameters uniform within ±spread (relative) of the medium's.
    pub spread: f64,
    pub seed: u64,
    pub dt: f64,
    /// Friction while settling, taps, and the sedimentation speed (see the module's protocol).
    pub settle_mu: f64,
    pub taps: usize,
    pub air_speed: f64,
}

impl BedSpec {
    /// The protocol's defaults for a packing: loose settles with μ = 0.5 and no taps; close
    /// with the medium's μ and 3 taps; poured with the medium's μ and none; all sediment at 0.2 m/s at most.
    pub fn new(medium: Medium, floor: [f64; 2], depth: f64, packing: Packing, dt: f64, seed: u64) -> BedSpec {
        let (settle_mu, taps) = match packing {
            Packing::Loose => (0.5, 0),
            Packing::Close => (medium.particle_particle.mu, 3),
            Packing::Poured => (medium.particle_particle.mu, 0),
        };
        BedSpec { medium, floor, depth, packing, spread: 0.1, seed, dt, settle_mu, taps, air_speed: 0.2 }
    }
}

/// A prepared bed: the settled engine, its surface height and bulk packing fraction.
pub struct Bed {
    pub engine: Engine,
    pub surface_z: f64,
    pub phi: f64,
    /// The standard error of `phi` ([`packing_fraction_se`]).
    pub phi_se: f64,
    /// Steps the preparation took.
    pub steps: usize,
}

/// Prepares a bed; `progress` is told the simulated time as it goes.
pub fn prepare(spec: &BedSpec, progress: &mut dyn FnMut(f64)) -> Result<Bed, crate::DemError> {
    let m = &spec.medium;
    let d = m.diameter_m;
    if spec.floor[0] < 8.0 * d || spec.floor[1] < 8.0 * d || spec.depth < 8.0 * d {
        return Err(crate::DemError::Bed {
            message: format!(
                "a bed of {:.0}×{:.0} mm, {:.0} mm deep is too small for {} grains (at least 8 diameters each way)",
                1e3 * spec.floor[0],
                1e3 * spec.floor[1],
                1e3 * spec.depth,
                m.name
            ),
        });
    }
    if let Some(w) = m.dt_warning(spec.dt) {
        tracing::warn!("{w}");
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    let d_max = d * (1.0 + spec.spread);
    let v_mean = std::f64::consts::PI / 6.0 * d.powi(3) * (1.0 + spec.spread * spec.spread); // E[d³] for uniform ±spread
    let n = (0.6 * spec.floor[0] * spec.floor[1] * spec.depth / v_mean).round() as usize;
    let s = 1.02 * d_max;
    let nx = (spec.floor[0] / s).floor() as usize;
    let ny = (spec.floor[1] / s).floor() as usize;
    let layers = n.div_ceil(nx * ny);
    let mut p = Particles::default();
    'fill: for k in 0..layers {
        for j in 0..ny {
            for i in 0..nx {
                if p.len() == n {
                    break 'fill;
                }
                let jit = |r: &mut Xoshiro256PlusPlus| 0.04 * d * (2.0 * r.random::<f64>() - 1.0);
                let x = [s * (i as f64 + 0.5) + jit(&mut rng), s * (j as f64 + 0.5) + jit(&mut rng), s * (k as f64 + 0.5) + jit(&mut rng)];
                let dia = d * (1.0 + spec.spread * (2.0 * rng.random::<f64>() - 1.0));
                p.push(x, dia / 2.0, m.density_kg_m3);
                let v = [0, 1, 2].map(|_| 0.05 * (2.0 * rng.random::<f64>() - 1.0));
                *p.vel.last_mut().unwrap() = v;
            }
        }
    }
    let height = s * (layers as f64 + 1.0);
    let mut law = m.particle_particle;
    law.mu = spec.settle_mu;
    let size = [spec.floor[0], spec.floor[1], height.max(2.0 * spec.depth)];
    let mut e = Engine::new(p, EngineSetup { law, wall_law: m.particle_body, size, gravity: STANDARD_GRAVITY, dt: spec.dt });
    e.set_air_drag(e.gravity() / spec.air_speed);
    settle(&mut e, progress)?;
    let tap_speed = (2.0 * e.gravity() * 0.5 * d).sqrt();
    for _ in 0..spec.taps {
        e.kick_all_grains([0.0, 0.0, tap_speed]);
        settle(&mut e, progress)?;
    }
    e.set_friction(m.particle_particle.mu);
    e.set_air_drag(0.0);
    settle(&mut e, progress)?;
    let surface_z = surface(e.particles(), spec.floor, d);
    let (lo, hi) = ([3.0 * d, 3.0 * d, 3.0 * d], [spec.floor[0] - 3.0 * d, spec.floor[1] - 3.0 * d, surface_z - 3.0 * d]);
    let (phi, phi_se) = (packing_fraction(e.particles(), lo, hi), packing_fraction_se(e.particles(), lo, hi));
    let steps = e.steps();
    Ok(Bed { engine: e, surface_z, phi, phi_se, steps })
}

/// Steps until the grains' mean speed is below [`REST_SPEED`] (checked every 100 steps after at
/// least 0.02 s), or fails after 3 s of simulated time.
pub fn settle(e: &mut Engine, progress: &mut dyn FnMut(f64)) -> Result<(), crate::DemError> {
    let start = e.time();
    loop {
        e.run(100);
        progress(e.time());
        if e.time() - start > 0.02 && mean_speed(e.particles()) < REST_SPEED {
            return Ok(());
        }
        if e.time() - start > 3.0 {
            return Err(crate::DemError::Bed {
                message: format!("the bed did not settle in 3 s of simulated time (mean grain speed {:.4} m/s)", mean_speed(e.particles())),
            });
        }
    }
}

/// The free surface's height: in columns two diameters square, the top of the highest grain;
/// the median over the columns away from the walls.
pub fn surface(p: &Particles, floor: [f64; 2], d: f64) -> f64 {
    let c = 2.0 * d;
    let (nx, ny) = ((floor[0] / c).floor().max(1.0) as usize, (floor[1] / c).floor().max(1.0) as usize);
    let mut top = vec![0.0f64; nx * ny];
    for (x, r) in p.pos.iter().zip(&p.radius) {
        let (i, j) = (((x[0] / c) as usize).min(nx - 1), ((x[1] / c) as usize).min(ny - 1));
        top[j * nx + i] = top[j * nx + i].max(x[2] + r);
    }
    let mut inner: Vec<f64> =
        (1..ny.saturating_sub(1)).flat_map(|j| (1..nx.saturating_sub(1)).map(move |i| (i, j))).map(|(i, j)| top[j * nx + i]).collect();
    if inner.is_empty() {
        inner = top;
    }
    inner.sort_by(|a, b| a.total_cmp(b));
    inner[inner.len() / 2]
}

/// Volume of the grains whose centres lie in the box `[lo, hi]`, over its volume.
pub fn packing_fraction(p: &Particles, lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let vol: f64 = (0..3).map(|k| (hi[k] - lo[k]).max(0.0)).product();
    if vol <= 0.0 {
        return f64::NAN;
    }
    let inside: f64 = p
        .pos
        .iter()
        .zip(&p.radius)
        .filter(|(x, _)| (0..3).all(|k| x[k] >= lo[k] && x[k] < hi[k]))
        .map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    inside / vol
}

/// The standard error of [`packing_fraction`] over the box `[lo, hi]`, from the box itself: the
/// spread of φ over eight columns of it (4 × 2 across the floor, each the box's full height: a
/// bed is denser at depth, and a split by height would count that as noise), over √8. A bed of
/// a few thousand grains holds a few hundred in the box.
pub fn packing_fraction_se(p: &Particles, lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let (nx, ny) = if hi[0] - lo[0] >= hi[1] - lo[1] { (4, 2) } else { (2, 4) };
    let at = |k: usize, i: usize, n: usize| lo[k] + (hi[k] - lo[k]) * i as f64 / n as f64;
    let columns: Vec<f64> = (0..nx * ny)
        .map(|c| {
            let (i, j) = (c % nx, c / nx);
            packing_fraction(p, [at(0, i, nx), at(1, j, ny), lo[2]], [at(0, i + 1, nx), at(1, j + 1, ny), hi[2]])
        })
        .collect();
    let n = columns.len() as f64;
    let mean = columns.iter().sum::<f64>() / n;
    (columns.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
}

/// Mean speed of the grains (m/s), for reports.
pub fn mean_speed(p: &Particles) -> f64 {
    p.vel.iter().map(|v| dot(*v, *v).sqrt()).sum::<f64>() / p.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small bed pours and settles: every grain in the box, the surface near the depth aimed
    /// at, φ a random packing's (between loose and crystalline), and the same bed from the same
    /// seed.
    #[test]
    fn a_small_bed_settles_into_a_random_packing() {
        let spec = BedSpec::new(Medium::plastic_6mm(), [0.06, 0.05], 0.05, Packing::Poured, Medium::plastic_6mm().default_dt(), 7);
        let bed = prepare(&spec, &mut |_| {}).unwrap();
        for x in &bed.engine.particles().pos {
            assert!(x[0] > 0.0 && x[0] < 0.06 && x[1] > 0.0 && x[1] < 0.05 && x[2] > 0.0, "{x:?}");
        }
        assert!((bed.surface_z / 0.05 - 1.0).abs() < 0.2, "surface {}", bed.surface_z);
        // This bed is too small for the three-diameter bulk region to hold many grains: φ over
        // a region 1.5 diameters in from the walls.
        let d = 0.009;
        let phi = packing_fraction(bed.engine.particles(), [d, d, d], [0.06 - d, 0.05 - d, bed.surface_z - d]);
        assert!(phi > 0.55 && phi < 0.67, "phi {phi}");
        assert!(mean_speed(bed.engine.particles()) < REST_SPEED);
        let again = prepare(&spec, &mut |_| {}).unwrap();
        assert_eq!(again.engine.particles(), bed.engine.particles());
        let err = prepare(&BedSpec { floor: [0.02, 0.05], ..spec }, &mut |_| {}).err().unwrap().to_string();
        assert!(err.contains("too small"), "{err}");
    }

    #[test]
    fn packing_fraction_counts_the_grains_in_the_region() {
        let mut p = Particles::default();
        p.push([0.5, 0.5, 0.5], 0.1, 1.0);
        p.push([1.5, 0.5, 0.5], 0.1, 1.0);
        let phi = packing_fraction(&p, [0.0; 3], [1.0, 1.0, 1.0]);
        assert!((phi - 4.0 / 3.0 * std::f64::consts::PI * 1e-3).abs() < 1e-12);
    }

    /// A regular lattice fills every column alike (no error); grains all in one column give the
    /// spread of one full column among seven empty ones.
    #[test]
    fn the_packing_fraction_s_error_is_its_columns_spread() {
        let mut lattice = Particles::default();
        for i in 0..64 {
            lattice.push([(i % 8) as f64 + 0.5, (i / 8 % 4) as f64 + 0.5, (i / 32) as f64 + 0.5], 0.4, 1.0);
        }
        assert!(packing_fraction_se(&lattice, [0.0; 3], [8.0, 4.0, 2.0]) < 1e-12);
        let mut corner = Particles::default();
        for i in 0..8 {
            corner.push([(i % 2) as f64 + 0.5, (i / 2 % 2) as f64 + 0.5, (i / 4) as f64 + 0.5], 0.4, 1.0);
        }
        // φ = v in the full column (8 grains of volume v in its 8 units), 0 in the others: the
        // columns' sample variance is v²/8, and the error of their mean v/8.
        let v = 4.0 / 3.0 * std::f64::consts::PI * 0.4f64.powi(3);
        let expected = v / 8.0;
        let se = packing_fraction_se(&corner, [0.0; 3], [8.0, 4.0, 2.0]);
        assert!((se - expected).abs() < 1e-12, "{se} against {expected}");
    }
}
