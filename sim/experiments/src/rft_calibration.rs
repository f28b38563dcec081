//! `sandswim sim calibrate-rft`: the RFT force laws from the DEM. A short element of the body's
//! cross-section is dragged through a prepared bed at the body's depth, its axis at ψ = 0–90° to
//! the motion, 5 cm/s; the grains' mean force on its sides (its two end faces left out: a body
//! segment's ends are joined to its neighbours), split into the part against the motion along
//! the element and the part across it, per unit length, is the table of a [`ForceLaw`]. The end
//! faces' drag at ψ = 0 is kept as the law's head drag (the front face of a body moving head
//! first).
//!
//! - glass-3mm: the sandfish's 16 × 16 mm section, an element 32 mm long, its centre 29 mm deep
//!   (the back's top 21 mm down: thesis §2.2.6, 2.1 ± 0.5 cm), in the loose bed.
//! - plastic-6mm: the robot's 28 × 54 mm section (wide × high), 69 mm long (one of its seven
//!   segments), the top 40 mm down (thesis §4.2: "submerged 4 cm below the surface"), in the
//!   poured bed.
//!
//! By symmetry an element moving along itself feels no force across, and one moving across
//! itself none along: the table's perp(0°) and par(90°) are set to zero. The law's smooth form
//! is then fitted to the table (`sandswim_sim::rft::law_fit`), and the swimmer reads the fit.

use crate::validation::rod_drag::{drag, rod_rotation};
use crate::validation::Options;
use crate::validation::Progress;
use sandswim_dem::bed::{BedSpec, Packing};
use sandswim_dem::media::Medium;
use sandswim_dem::solid::Solid;
use sandswim_sim::rft::force_law::ForceLaw;

/// One medium's calibration set-up (lengths in m).
#[derive(Clone, Debug)]
pub struct Setup {
    pub medium: Medium,
    pub packing: Packing,
    /// Element width (across, horizontal), height and length.
    pub element: [f64; 3],
    pub depth: f64,
    pub floor: [f64; 2],
    pub bed_depth: f64,
    pub start_x: f64,
    pub travel: f64,
    pub steady_from: f64,
    pub angles_deg: Vec<f64>,
    pub speed: f64,
}

pub fn setup(medium_name: &str, quick: bool) -> Result<Setup, crate::ExperimentError> {
    let medium = Medium::by_name(medium_name).ok_or_else(|| crate::ExperimentError::UnknownMedium(medium_name.to_string()))?;
    let angles_deg = if quick { vec![0.0, 45.0, 90.0] } else { vec![0.0, 22.5, 45.0, 67.5, 90.0] };
    let s = match (medium_name, quick) {
        ("glass-3mm", false) => Setup {
            medium,
            packing: Packing::Loose,
            element: [0.016, 0.016, 0.032],
            depth: 0.029,
            floor: [0.14, 0.10],
            bed_depth: 0.07,
            start_x: 0.035,
            travel: 0.032,
            steady_from: 0.016,
            angles_deg,
            speed: 0.05,
        },
        ("glass-3mm", true) => Setup {
            medium,
            packing: Packing::Loose,
            element: [0.008, 0.008, 0.016],
            depth: 0.015,
            floor: [0.05, 0.04],
            bed_depth: 0.03,
            start_x: 0.014,
            travel: 0.008,
            steady_from: 0.003,
            angles_deg,
            speed: 0.05,
        },
        ("plastic-6mm", false) => Setup {
            medium,
            packing: Packing::Poured,
            element: [0.028, 0.054, 0.069],
            depth: 0.067,
            floor: [0.30, 0.22],
            bed_depth: 0.13,
            start_x: 0.07,
            travel: 0.05,
            steady_from: 0.025,
            angles_deg,
            speed: 0.05,
        },
        ("plastic-6mm", true) => Setup {
            medium,
            packing: Packing::Poured,
            element: [0.014, 0.027, 0.035],
            depth: 0.034,
            floor: [0.10, 0.08],
            bed_depth: 0.065,
            start_x: 0.03,
            travel: 0.02,
            steady_from: 0.008,
            angles_deg,
            speed: 0.05,
        },
        _ => unreachable!(),
    };
    Ok(s)
}

/// `-muppX-mupbY` when `m`'s frictions are not those of the preset of its name, then `-coulomb`
/// when its tangential law is Coulomb's, else empty: what the calibration's bed, drags and files
/// are named with.
pub fn friction_tag(m: &Medium) -> String {
    let mu = match Medium::by_name(&m.name) {
        Some(o) if o.particle_particle.mu == m.particle_particle.mu && o.particle_body.mu == m.particle_body.mu => String::new(),
        _ => format!("-mupp{}-mupb{}", m.particle_particle.mu, m.particle_body.mu),
    };
    format!("{mu}{}", m.particle_particle.tangential.tag())
}

/// A calibrated law and the drags it came from: (ψ, drag N, sideways N, the end faces' drag N,
/// perp N/m, par N/m).
pub struct Calibration {
    pub law: ForceLaw,
    pub rows: Vec<[f64; 6]>,
    pub particles: usize,
    pub steps: usize,
    pub wall_s: f64,
}

pub fn calibrate(opts: &Options, setup: &Setup, command: &str, progress: &mut Progress) -> Result<Calibration, crate::ExperimentError> {
    let m = &setup.medium;
    let dt = m.default_dt();
    let spec = BedSpec::new(m.clone(), setup.floor, setup.bed_depth, setup.packing, dt, 2009);
    // A bed or drag kept in the same folder under other frictions is not taken for this one's.
    let tag = friction_tag(m);
    let bed = sandswim_dem::bed_store::bed(&opts.beds(), &format!("rft-{}-{}{tag}", m.name, setup.packing.name()), &spec, progress)?;
    let [w, h, l] = setup.element;
    let (mut rows, mut perp, mut par) = (Vec::new(), Vec::new(), Vec::new());
    let (mut particles, mut steps, mut wall) = (0, 0, 0.0);
    let mut head_drag = None;
    // The drags side by side, each in its own copy of the bed.
    let drags = crate::validation::par_each(&setup.angles_deg, progress, |&psi, progress| {
        drag(
            opts,
            &format!("rft-element-psi{psi}{tag}"),
            &bed,
            Solid::cuboid([w, l, h]),
            rod_rotation(psi),
            setup.depth,
            setup.speed,
            setup.start_x,
            setup.travel,
            setup.steady_from,
            m.particle_body,
            dt,
            progress,
        )
    })?;
    for (&psi, d) in setup.angles_deg.iter().zip(drags) {
        let (s, c) = psi.to_radians().sin_cos();
        // The grains' force on the sides F = (−drag, side); along the axis t = (cos ψ, sin ψ)
        // against the motion: −F·t; across, n = (sin ψ, −cos ψ): −F·n.
        let (drag, side) = (d.drag - d.ends_drag, d.side - d.ends_side);
        let along = (drag * c - side * s) / l;
        let across = (drag * s + side * c) / l;
        if psi == 0.0 {
            head_drag = Some(d.ends_drag / 2.0);
        }
        progress(&format!("element at ψ = {psi}°: {across:.1} N/m across, {along:.1} N/m along"));
        let (p, q) = (if psi == 0.0 { 0.0 } else { across.max(0.0) }, if psi == 90.0 { 0.0 } else { along.max(0.0) });
        rows.push([psi, d.drag, d.side, d.ends_drag, p, q]);
        perp.push(p);
        par.push(q);
        particles = particles.max(d.particles);
        steps += d.steps;
        wall += d.wall_s;
    }
    let law = ForceLaw {
        medium: m.name.clone(),
        width_mm: 1e3 * w,
        depth_mm: 1e3 * setup.depth,
        source: command.into(),
        psi_deg: setup.angles_deg.clone(),
        perp_n_per_m: perp,
        par_n_per_m: par,
        head_drag_n: head_drag,
        fit: None,
    };
    law.validate("calibration")?;
    let law = law.fitted()?;
    Ok(Calibration { law, rows, particles, steps, wall_s: wall })
}
