//! The DEM tier's swimmer: the multi-segment body in a prepared granular bed. Each segment is a
//! rigid box (its length, the body's width at its centre — tapered for the sandfish — and the
//! body's height) touching the grains with the particle–body law (μ_pb); the joint angles follow
//! the gait exactly; the body's planar rigid motion (x, y, yaw) follows Newton–Euler from the
//! grains' forces on all segments, its depth, roll and pitch held fixed (thesis §3.2: the model
//! was kept from rolling out of its plane of motion).
//!
//! The rigid motion is carried as the centre of mass C with the momentum P, and the yaw φ of the
//! shape frame with the angular momentum L about C: with the shape (segment centres r_i and
//! angles θ_i in the frame, their rates from the gait) given at every instant,
//! Ċ = P / M, Ω = (L − L_shape) / J, where J = Σ m_i |ρ_i|² + I_i and L_shape =
//! Σ m_i ρ_i × R(ṙ_i − ċ) + I_i θ̇_i (ρ_i the segment's arm from C), and Ṗ = F, L̇ = τ from the
//! grains (symplectic Euler at the DEM's step). Each step the segments are placed at their poses
//! with their velocities, the grains stepped, and the forces read back.
//!
//! The bed spans what the body sweeps plus a margin — its length, a travel allowance ahead, its
//! lateral reach — not a lab container; a body that comes within the margin of an end wall stops
//! the run with an error that says so. The bed is prepared once along the whole path (and kept),
//! but only the grains within the margin of the body are simulated: a window moved with the
//! body at every record, the grains it comes near joining from rest, those it leaves held where
//! they are ([`sandswim_dem::engine::Window`], [`SwimWindow`]). Joints whose wedge opens wide enough to
//! take a grain wear caps ([`super::joint_cap`]), as the thesis' robot wears a skin.

use super::joint_cap::{self, JointCap};
use crate::body::Body;
use crate::gait::Gait;
use crate::shape::{shape_with, Shape};
use crate::truth::DemCost;
use sandswim_dem::bed::{BedSpec, Packing};
use sandswim_dem::cell_list::CellOrder;
use sandswim_dem::checkpoint;
use sandswim_dem::engine::{Engine, Window};
use sandswim_dem::intruder::{Intruder, Motion};
use sandswim_dem::media::Medium;
use sandswim_dem::solid::Solid;
use sandswim_dem::vec3;
use std::path::Path;

/// How the body is placed in the bed and for how long it swims (lengths in m).
#[derive(Clone, Debug)]
pub struct Setup {
    pub medium: Medium,
    pub packing: Packing,
    /// Depth of the body's mid-plane below the surface.
    pub depth: f64,
    /// Clearance between the body's reach and the walls, and below it to the floor.
    pub margin: f64,
    /// Travel allowed for, as a fraction of the wave speed × the duration (η ≤ this).
    pub travel_allowance: f64,
    pub cycles: f64,
    /// Time step (s); when None the longest within a tenth of the medium's contact time that
    /// divides the record interval ([`Medium::step_dividing`]).
    pub dt: Option<f64>,
    pub seed: u64,
    /// Records of the body every this many seconds (and the window moved with it as often).
    pub record_every_s: f64,
    /// Which grains are simulated (the rest held fixed): the domain moves with the body.
    pub window: SwimWindow,
    /// Whether the joints that open wide enough to take a grain wear a cap ([`super::joint_cap`]).
    pub joint_caps: bool,
    /// The angle (rad) from the body's mean axis at t = 0 to the direction it will travel
    /// ([`predicted_travel_turn`]): the body starts turned back by it, so that it travels along
    /// the bed rather than drifting towards a side wall.
    pub travel_turn: f64,
    pub taper: Taper,
    /// The particle–particle friction the bed is prepared with, when not the medium's: the
    /// bed's packing is then that friction's, and the swim runs with the medium's.
    pub bed_mu_pp: Option<f64>,
}

/// How a tapered body's segments take its taper (`[dem] taper` of a scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taper {
    /// Each segment a block whose width runs from the body's width at its back joint to that at
    /// its front one ([`Solid::tapered_block`]): the sides run on from segment to segment, as
    /// the thesis' model tapers "uniformly" (the default).
    Smooth,
    /// Each segment a box of the body's width at its centre: the width steps at every joint,
    /// each step a ledge facing forward along the snout's taper (what the tier did before).
    Stepped,
}

impl Taper {
    /// The taper named `name` (`smooth` or `stepped`).
    pub fn parse(name: &str) -> Option<Taper> {
        match name {
            "smooth" => Some(Taper::Smooth),
            "stepped" => Some(Taper::Stepped),
            _ => None,
        }
    }
}

/// Which of a swim's grains are simulated, the others held fixed where they are (`[dem] window`
/// of a scene: `"around"`, the default, or `true`; `"along"`; `false`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwimWindow {
    /// Every grain of the bed.
    Whole,
    /// The grains within the margin of the body's reach along the bed (x), across the bed's
    /// whole width and depth.
    Along,
    /// The grains within the margin of a segment's surface: the swath the body can disturb now
    /// (a travelling wave fills a fraction of its bounding box).
    Around,
}

impl SwimWindow {
    /// The window of a scene's `[dem] window` value.
    pub fn parse(value: &toml::Value) -> Option<SwimWindow> {
        match value {
            toml::Value::Boolean(false) => Some(SwimWindow::Whole),
            toml::Value::Boolean(true) => Some(SwimWindow::Around),
            toml::Value::String(s) if s == "around" => Some(SwimWindow::Around),
            toml::Value::String(s) if s == "along" => Some(SwimWindow::Along),
            _ => None,
        }
    }
}

impl Setup {
    pub fn new(medium: Medium, packing: Packing, depth: f64, cycles: f64) -> Setup {
        let margin = (8.0 * medium.diameter_m).max(0.02);
        Setup {
            medium,
            packing,
            depth,
            margin,
            travel_allowance: 0.75,
            cycles,
            dt: None,
            seed: 2010,
            record_every_s: 1e-3,
            window: SwimWindow::Around,
            joint_caps: true,
            travel_turn: 0.0,
            taper: Taper::Smooth,
            bed_mu_pp: None,
        }
    }
}

/// One record of the body: time (s), centre of mass (m, world), frame yaw (rad), the grains'
/// total force (N, x y z) and torque about the centre of mass (N m, z), and the deepest overlap
/// of a grain with a segment since the last record (fraction of the grain's radius).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Record {
    pub t: f64,
    pub com: [f64; 2],
    pub yaw: f64,
    pub force: [f64; 3],
    pub torque_z: f64,
    pub peak_overlap: f64,
}

/// What a DEM swim gives.
#[derive(Clone, Debug)]
pub struct DemSwim {
    /// The shape frame's path: (t s, x mm, y mm, heading rad), origin where the frame started.
    pub frame_path: Vec<[f64; 4]>,
    /// Centre of mass (mm, same origin) after each whole cycle, from t = 0.
    pub centre_per_cycle: Vec<[f64; 2]>,
    pub records: Vec<Record>,
    /// Speed over the cycles after the first (the start from rest is a transient), or over the
    /// first when there is only one.
    pub forward_speed_mm_s: f64,
    pub wave_efficiency: f64,
    pub bl_per_cycle: f64,
    /// Speed over every whole cycle from t = 0, the start from rest included: what a render of
    /// the whole run shows, and so what `process` on it measures ([`cycle_speeds`]).
    pub forward_speed_over_run_mm_s: f64,
    pub wavelength_mm: f64,
    pub particles: usize,
    pub bed_particles: usize,
    pub bed_phi: f64,
    pub steps: usize,
    pub dt: f64,
    /// Grains simulated (not held fixed outside the window), averaged over the run's steps.
    pub mean_active_particles: f64,
    /// Wall time of the swim (s) and of preparing its bed (0 when it was kept from before).
    pub wall_s: f64,
    /// The deepest grain–segment overlap of the run (fraction of a radius), the overlap that
    /// means a crushed grain of this medium ([`super::crush`]), and the simulated time
    /// (s) over which records saw one deeper.
    pub peak_overlap: f64,
    pub crushing_overlap: f64,
    pub crushed_s: f64,
    /// Where the wall time went: the bed (0 when it was kept from before), and the swim's engine
    /// time by part.
    pub cost: DemCost,
}

/// The shape at t in metres: segment centres, angles, centre of mass and the yaw inertia terms.
struct Frame {
    centre: Vec<[f64; 2]>,
    theta: Vec<f64>,
    com: [f64; 2],
}

fn frame_at(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>, t: f64, mass: &[f64]) -> Frame {
    let s: Shape = shape_with(body, gait, geometry, t);
    let centre: Vec<[f64; 2]> = (0..body.segments()).map(|i| s.segment_centre(i)).map(|c| [1e-3 * c[0], 1e-3 * c[1]]).collect();
    let m: f64 = mass.iter().sum();
    let mut com = [0.0; 2];
    for (c, mi) in centre.iter().zip(mass) {
        com[0] += mi * c[0] / m;
        com[1] += mi * c[1] / m;
    }
    Frame { centre, theta: s.theta, com }
}

#[inline]
fn turn(phi: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = phi.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The mean direction of the body in its shape frame: 0 for eq. 3 (whose frame lies along the
/// wave's axis), the mass-weighted mean segment angle for the joint-angle gaits (eqs. 5–6, whose
/// frame is the head's).
fn mean_axis(fr: &Frame, mass: &[f64], head_frame: bool) -> f64 {
    if !head_frame {
        return 0.0;
    }
    fr.theta.iter().zip(mass).map(|(th, mi)| th * mi).sum::<f64>() / mass.iter().sum::<f64>()
}

/// How far a segment of `length` by `width` reaches from its centre in the plane: half its
/// diagonal.
fn segment_reach(length: f64, width: f64) -> f64 {
    0.5 * (length * length + width * width).sqrt()
}

/// The region the body sweeps over a cycle (m): its segments' reach, for eq. 3 in the shape
/// frame's own coordinates, for eqs. 5–6 about the centre of mass in axes along the body's mean
/// direction — the head frame swings with the head, a free body's mean axis keeps its direction
/// (the robot's bed is then a third as wide as the head frame's sweep would make it); both
/// turned by `turn_by` (the start's turn back from its travel, [`Setup::travel_turn`]).
fn sweep(
    body: &Body,
    gait: &Gait,
    geometry: Option<(f64, f64)>,
    mass: &[f64],
    lengths: &[f64],
    widths: &[f64],
    turn_by: f64,
) -> ([f64; 2], [f64; 2]) {
    let period = 1.0 / gait.frequency_hz();
    let head_frame = geometry.is_none();
    let mut lo = [f64::MAX; 2];
    let mut hi = [f64::MIN; 2];
    for k in 0..32 {
        let fr = frame_at(body, gait, geometry, k as f64 * period / 32.0, mass);
        let (alpha, about) = if head_frame { (mean_axis(&fr, mass, true), fr.com) } else { (0.0, [0.0, 0.0]) };
        for (i, c) in fr.centre.iter().enumerate() {
            let c = turn(turn_by, turn(-alpha, [c[0] - about[0], c[1] - about[1]]));
            let reach = segment_reach(lengths[i], widths[i]);
            for d in 0..2 {
                lo[d] = lo[d].min(c[d] - reach);
                hi[d] = hi[d].max(c[d] + reach);
            }
        }
    }
    (lo, hi)
}

/// The angle from the body's mean axis at t = 0 to the direction it travels over its first
/// cycle, as the RFT tier predicts it with `law` (< 1 ms): the serpenoid robot's head frame
/// travels 10° off its mean axis, the sandfish's wave axis −5.6°. The DEM swims then drift
/// 12° and −11° off the bed's axis when started along it (docs/reproduction.md).
pub fn predicted_travel_turn(
    body: &Body,
    gait: &Gait,
    law: &crate::rft::force_law::ForceLaw,
    options: crate::rft::swimmer::RftOptions,
) -> Result<f64, crate::SimError> {
    let rft = crate::rft::swimmer::swim(body, gait, law, options, 1, body.segments() + 40)?;
    let (a, b) = (rft.centre_per_cycle[0], rft.centre_per_cycle[1]);
    let mass: Vec<f64> = body.segment_mass_g.iter().map(|g| 1e-3 * g).collect();
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let axis = mean_axis(&frame_at(body, gait, geometry, 0.0, &mass), &mass, geometry.is_none());
    let turn = (b[1] - a[1]).atan2(b[0] - a[0]) - axis;
    Ok((turn + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI)
}

/// Swims the body in a bed of `setup`'s medium; beds are kept (and reused) under `cache`.
pub fn swim(
    body: &Body,
    gait: &Gait,
    setup: &Setup,
    cache: &Path,
    progress: &mut sandswim_core::Progress,
) -> Result<DemSwim, crate::SimError> {
    let started = std::time::Instant::now();
    let m = &setup.medium;
    let dt = setup.dt.unwrap_or_else(|| m.step_dividing(setup.record_every_s));
    let f = gait.frequency_hz();
    let period = 1.0 / f;
    let duration = setup.cycles * period;
    let steps = (duration / dt).round() as usize;
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let lambda_mm = crate::rft::swimmer::wavelength_mm(body, gait);
    let n = body.segments();
    let mass: Vec<f64> = body.segment_mass_g.iter().map(|g| 1e-3 * g).collect();
    let total_mass: f64 = mass.iter().sum();
    let (height, lengths) = (1e-3 * body.height_mm, body.segment_length_mm.iter().map(|l| 1e-3 * l).collect::<Vec<f64>>());
    let widths: Vec<f64> = {
        let mut s0 = 0.0;
        body.segment_length_mm
            .iter()
            .map(|l| {
                let w = body.width_at(s0 + l / 2.0);
                s0 += l;
                1e-3 * w
            })
            .collect()
    };
    // Each segment's solid and the turn that lays it in the segment's frame: a box where the
    // body's width does not change along it (or with `Taper::Stepped`), a tapered block where
    // it does. Segment i runs forward from its back joint to its front one (snout side).
    let solids: Vec<(Solid, Option<vec3::M3>)> = {
        let mut s0 = 0.0;
        body.segment_length_mm
            .iter()
            .zip(&widths)
            .map(|(l, &w)| {
                let (front, back) = (1e-3 * body.width_at(s0), 1e-3 * body.width_at(s0 + l));
                s0 += l;
                if setup.taper == Taper::Stepped || (front - back).abs() < 1e-9 {
                    (Solid::cuboid([1e-3 * l, w, height]), None)
                } else {
                    let (solid, lay) = Solid::tapered_block(1e-3 * l, back, front, height);
                    (solid, Some(lay))
                }
            })
            .collect()
    };
    let segment_rot = |i: usize, yaw: f64| match &solids[i].1 {
        Some(lay) => vec3::matmul(&vec3::about_z(yaw), lay),
        None => vec3::about_z(yaw),
    };
    let inertia: Vec<f64> = (0..n).map(|i| mass[i] * (lengths[i].powi(2) + widths[i].powi(2)) / 12.0).collect();

    // Caps over the joints that open wide enough over a cycle to take a grain.
    let caps: Vec<JointCap> = if setup.joint_caps {
        let angles: Vec<Vec<f64>> = (0..32).map(|k| frame_at(body, gait, geometry, k as f64 * period / 32.0, &mass).theta).collect();
        joint_cap::caps_needed(&angles, &widths, m.diameter_m)
    } else {
        Vec::new()
    };

    let head_frame = geometry.is_none();
    let mean_axis = |fr: &Frame| mean_axis(fr, &mass, head_frame);
    let (lo, hi) = sweep(body, gait, geometry, &mass, &lengths, &widths, -setup.travel_turn);
    let travel = setup.travel_allowance * f * lambda_mm * 1e-3 * duration;
    // The body's yaw swings its reach sideways as it goes: half a body width more each side.
    let side = (hi[1] - lo[1]) / 2.0 + 0.5 * 1e-3 * body.max_width_mm + setup.margin;
    // Rounded up to a tenth of a millimetre, so runs whose reach differs only by rounding (the
    // points of a frequency sweep) find the same bed.
    let floor = [(hi[0] - lo[0]) + travel + 2.0 * setup.margin, 2.0 * side].map(|x| (x * 1e4).ceil() / 1e4);
    let bed_depth = setup.depth + height / 2.0 + setup.margin;
    let mut bed_medium = m.clone();
    if let Some(mu) = setup.bed_mu_pp {
        bed_medium.particle_particle.mu = mu;
    }
    let bed_law = bed_medium.particle_particle;
    let spec = BedSpec::new(bed_medium, floor, bed_depth, setup.packing, dt, setup.seed);
    let name = format!(
        "swim-{}-{}-mupp{}{}-seed{}-{:.0}x{:.0}x{:.0}mm",
        m.name,
        setup.packing.name(),
        bed_law.mu,
        bed_law.tangential.tag(),
        setup.seed,
        1e3 * floor[0],
        1e3 * floor[1],
        1e3 * bed_depth
    );
    let bed_started = std::time::Instant::now();
    let bed = sandswim_dem::bed_store::bed(&cache.join("beds"), &name, &spec, progress)?;
    let bed_wall_s = if bed_started.elapsed().as_secs_f64() > 1.0 { bed.wall_s } else { 0.0 };
    let mut e = checkpoint::load(&bed.checkpoint)?;
    if setup.bed_mu_pp.is_some() {
        // A bed prepared with another friction swims with the medium's.
        e.set_law(m.particle_particle);
    }
    if setup.window != SwimWindow::Whole {
        // The window moves along x: cells in slabs across x put the grains it holds in whole
        // blocks, skipped outright.
        e.set_cell_order(CellOrder::Slabs);
    }
    e.restart_clock(dt);
    let z = bed.surface_z - setup.depth;
    if z - height / 2.0 < 3.0 * m.diameter_m {
        return Err(crate::SimError::tier(format!(
            "the body at {:.0} mm deep would touch the floor of the {:.0} mm bed",
            1e3 * setup.depth,
            1e3 * bed.surface_z
        )));
    }

    // Start: the centre of mass placed so the body's reach starts a margin from the back wall,
    // its mean axis along the bed turned back by the travel turn; `origin` is where the shape
    // frame's origin starts.
    let h = dt;
    let mut prev = frame_at(body, gait, geometry, -h, &mass);
    let mut now = frame_at(body, gait, geometry, 0.0, &mass);
    let mut next = frame_at(body, gait, geometry, h, &mass);
    let mut phi = -mean_axis(&now) - setup.travel_turn;
    let phi0 = phi;
    let start = [setup.margin - lo[0], floor[1] / 2.0 - (hi[1] + lo[1]) / 2.0];
    // Eq. 3's reach is in frame coordinates (start is the frame's origin), the others' about the
    // centre of mass (start is the centre of mass).
    let (origin, mut com_w) = if head_frame {
        let c = turn(phi, now.com);
        ([start[0] - c[0], start[1] - c[1]], start)
    } else {
        (start, [start[0] + now.com[0], start[1] + now.com[1]])
    };
    let mut momentum = [0.0f64; 2];
    let mut ang_momentum = 0.0f64;
    let pose = |fr: &Frame, com_w: [f64; 2], phi: f64, i: usize| -> [f64; 3] {
        let arm = turn(phi, [fr.centre[i][0] - fr.com[0], fr.centre[i][1] - fr.com[1]]);
        [com_w[0] + arm[0], com_w[1] + arm[1], z]
    };
    let segments: Vec<Intruder> = (0..n)
        .map(|i| {
            Intruder::new(
                &format!("segment{i}"),
                solids[i].0.clone(),
                pose(&now, com_w, phi, i),
                segment_rot(i, now.theta[i] + phi),
                m.particle_body,
                Motion::Prescribed,
            )
        })
        .collect();
    let joint_at = |fr: &Frame, c: &JointCap| joint_cap::joint_point(&fr.centre, &fr.theta, &lengths, c.joint);
    // A joint's arm from the centre of mass in the world, the frame turned by φ.
    let joint_arm = |fr: &Frame, c: &JointCap, phi: f64| {
        let p = joint_at(fr, c);
        turn(phi, [p[0] - fr.com[0], p[1] - fr.com[1]])
    };
    let cap_bodies: Vec<Intruder> = caps
        .iter()
        .map(|c| {
            let (solid, rot) = joint_cap::cap_solid(c, height);
            let arm = joint_arm(&now, c, phi);
            Intruder::new(
                &format!("joint{}", c.joint),
                solid,
                [com_w[0] + arm[0], com_w[1] + arm[1], z],
                rot,
                m.particle_body,
                Motion::Prescribed,
            )
        })
        .collect();
    let carved = e.remove_particles(|x, r| segments.iter().chain(&cap_bodies).any(|s| s.holds(x, r)));
    // The segments first (intruders 0..n), then the caps.
    for s in segments.into_iter().chain(cap_bodies) {
        e.add_intruder(s);
    }
    let capped = if caps.is_empty() { String::new() } else { format!(", {} joints capped", caps.len()) };
    progress(&format!(
        "DEM swim: {} grains ({} carved), {steps} steps of {dt:e} s{capped}{}",
        e.particles().len(),
        carved,
        match setup.window {
            SwimWindow::Around => format!(", those within {:.0} mm of the body simulated", 1e3 * setup.margin),
            SwimWindow::Along => format!(", those within {:.0} mm of the body's reach along the bed simulated", 1e3 * setup.margin),
            SwimWindow::Whole => String::new(),
        }
    ));

    let record_every = ((setup.record_every_s / dt).round() as usize).max(1);
    let mut records = Vec::new();
    let mut frame_path = Vec::new();
    let frame_origin = |com_w: [f64; 2], fr: &Frame, phi: f64| {
        let c = turn(phi, fr.com);
        [1e3 * (com_w[0] - c[0] - origin[0]), 1e3 * (com_w[1] - c[1] - origin[1])]
    };
    // Both in the coordinates of the later records: from `origin`, the frame turned by φ.
    let mut centre_per_cycle = vec![[1e3 * (com_w[0] - origin[0]), 1e3 * (com_w[1] - origin[1])]];
    // The simulated window: the bed's whole width and depth, along it the body's reach plus the
    // margin each way — and within that, with `Around`, only the grains within the margin of a
    // segment — moved with the body at every record.
    let reach: Vec<f64> = (0..n).map(|i| segment_reach(lengths[i], widths[i])).collect();
    let window_of = |segments: &[Intruder]| {
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for (s, r) in segments.iter().zip(&reach) {
            lo = lo.min(s.pos[0] - r);
            hi = hi.max(s.pos[0] + r);
        }
        Window {
            lo: [lo - setup.margin, f64::MIN, f64::MIN],
            hi: [hi + setup.margin, f64::MAX, f64::MAX],
            around: (setup.window == SwimWindow::Around).then_some(setup.margin),
        }
    };
    let (mut active_sum, mut active_samples) = (0.0, 0usize);
    let split0 = e.times();
    let builds0 = e.neighbour_builds();
    let cost_so_far = |e: &Engine| {
        let spent = e.times() - split0;
        DemCost {
            bed_s: bed_wall_s,
            neighbours_s: spent.neighbours_s,
            forces_s: spent.forces_s,
            integration_s: spent.integrate_s,
            neighbour_builds: e.neighbour_builds() - builds0,
        }
    };
    let next_cycle_step = |c: usize| ((c as f64 * period) / dt).round() as usize;
    let mut cycle = 1;
    // Records whose deepest overlap (a crushed grain) was on each intruder.
    let mut crushed_on = vec![0usize; e.intruders().len()];
    let crushing = super::crush::crushing_overlap(m);
    for step in 0..steps {
        let t = step as f64 * dt;
        // The shape's rates (central differences over ±dt), the frame's from the momenta.
        let mut l_shape = 0.0;
        let mut j = 0.0;
        let cdot = [(next.com[0] - prev.com[0]) / (2.0 * h), (next.com[1] - prev.com[1]) / (2.0 * h)];
        // Per segment, in the world: its arm from the centre of mass, its velocity in the shape
        // frame relative to the centre of mass, and its turning rate.
        let arms: Vec<([f64; 2], [f64; 2], f64)> = (0..n)
            .map(|i| {
                let rho = turn(phi, [now.centre[i][0] - now.com[0], now.centre[i][1] - now.com[1]]);
                let v = turn(
                    phi,
                    [
                        (next.centre[i][0] - prev.centre[i][0]) / (2.0 * h) - cdot[0],
                        (next.centre[i][1] - prev.centre[i][1]) / (2.0 * h) - cdot[1],
                    ],
                );
                (rho, v, (next.theta[i] - prev.theta[i]) / (2.0 * h))
            })
            .collect();
        for (i, (rho, v, spin)) in arms.iter().enumerate() {
            l_shape += mass[i] * (rho[0] * v[1] - rho[1] * v[0]) + inertia[i] * spin;
            j += mass[i] * (rho[0] * rho[0] + rho[1] * rho[1]) + inertia[i];
        }
        let omega = (ang_momentum - l_shape) / j;
        let vel = [momentum[0] / total_mass, momentum[1] / total_mass];
        for (i, (s, (rho, v, spin))) in e.intruders_mut().iter_mut().zip(&arms).enumerate() {
            s.pos = [com_w[0] + rho[0], com_w[1] + rho[1], z];
            s.rot = segment_rot(i, now.theta[i] + phi);
            s.vel = [vel[0] - omega * rho[1] + v[0], vel[1] + omega * rho[0] + v[1], 0.0];
            s.omega = [0.0, 0.0, omega + spin];
        }
        // The caps move with their joints, turning at the mean of their two segments' rates.
        for (c, s) in caps.iter().zip(e.intruders_mut()[n..].iter_mut()) {
            let (rho, before, after) = (joint_arm(&now, c, phi), joint_at(&prev, c), joint_at(&next, c));
            let v = turn(phi, [(after[0] - before[0]) / (2.0 * h) - cdot[0], (after[1] - before[1]) / (2.0 * h) - cdot[1]]);
            let spin = 0.5 * (arms[c.joint].2 + arms[c.joint + 1].2);
            s.pos = [com_w[0] + rho[0], com_w[1] + rho[1], z];
            s.vel = [vel[0] - omega * rho[1] + v[0], vel[1] + omega * rho[0] + v[1], 0.0];
            s.omega = [0.0, 0.0, omega + spin];
        }
        if step % record_every == 0 {
            if setup.window != SwimWindow::Whole {
                e.set_window(Some(window_of(e.intruders())));
            }
            active_sum += (e.particles().len() - e.frozen_count()) as f64;
            active_samples += 1;
        }
        e.step();
        // The grains' force and torque about the centre of mass (the segments were moved by
        // their velocities over the step; their arms are taken there).
        let (mut force, mut torque) = ([0.0; 3], 0.0);
        let com_next = [com_w[0] + vel[0] * dt, com_w[1] + vel[1] * dt];
        for s in e.intruders() {
            for k in 0..3 {
                force[k] += s.force[k];
            }
            let arm = [s.pos[0] - com_next[0], s.pos[1] - com_next[1]];
            torque += arm[0] * s.force[1] - arm[1] * s.force[0] + s.torque[2];
        }
        momentum[0] += force[0] * dt;
        momentum[1] += force[1] * dt;
        ang_momentum += torque * dt;
        com_w = [com_w[0] + momentum[0] / total_mass * dt, com_w[1] + momentum[1] / total_mass * dt];
        // Ω over the step from the updated momentum, with the shape terms of this instant.
        phi += (ang_momentum - l_shape) / j * dt;
        prev = now;
        now = next;
        next = frame_at(body, gait, geometry, t + 2.0 * h, &mass);
        if (step + 1) % record_every == 0 {
            let o = frame_origin(com_w, &now, phi);
            frame_path.push([t + dt, o[0], o[1], phi]);
            let at = e.take_peak_intruder_overlap();
            if at.fraction > crushing {
                crushed_on[at.intruder] += 1;
                if crushed_on.iter().sum::<usize>() <= 3 {
                    let (b, l) = (&e.intruders()[at.intruder], at.local);
                    progress(&format!(
                        "DEM swim: a grain crushed on {} at t = {:.3} s ({:.0} % of its radius), at ({:.1}, {:.1}, {:.1}) mm \
                        in the {} frame",
                        b.name,
                        t + dt,
                        100.0 * at.fraction,
                        1e3 * l[0],
                        1e3 * l[1],
                        1e3 * l[2],
                        b.name
                    ));
                }
            }
            records.push(Record { t: t + dt, com: com_w, yaw: phi, force, torque_z: torque, peak_overlap: at.fraction });
        }
        if step + 1 == next_cycle_step(cycle) {
            centre_per_cycle.push([1e3 * (com_w[0] - origin[0]), 1e3 * (com_w[1] - origin[1])]);
            cycle += 1;
        }
        if (step + 1) % (50 * record_every) == 0 || step + 1 == steps {
            let c = cost_so_far(&e);
            progress(&format!(
                "DEM swim: t = {:.2} of {duration:.2} s, cycle {} ({:.0} s: neighbours {:.0} s, forces {:.0} s, integration \
                {:.0} s; lists built {} times)",
                t + dt,
                cycle,
                started.elapsed().as_secs_f64(),
                c.neighbours_s,
                c.forces_s,
                c.integration_s,
                c.neighbour_builds
            ));
        }
        // The far wall: the body's front within the margin of it.
        if step % 1000 == 0 {
            let front = e.intruders().iter().zip(&lengths).map(|(s, l)| s.pos[0] + l).fold(f64::MIN, f64::max);
            if front > floor[0] - 0.5 * setup.margin {
                return Err(crate::SimError::tier(format!(
                    "the body reached the end of its {:.0} mm bed at t = {:.3} s (it swims faster than {:.2} of the wave \
                    speed the bed allowed for; raise travel_allowance)",
                    1e3 * floor[0],
                    t,
                    setup.travel_allowance
                )));
            }
        }
        if !com_w[0].is_finite() || !phi.is_finite() {
            return Err(crate::SimError::tier(format!("the body's motion diverged at t = {t:.4} s")));
        }
    }
    if crushed_on.iter().any(|&c| c > 0) {
        let on: Vec<String> =
            e.intruders().iter().zip(&crushed_on).filter(|(_, &c)| c > 0).map(|(b, c)| format!("{} {c}", b.name)).collect();
        progress(&format!("DEM swim: records with a crushed grain, by where: {}", on.join(", ")));
    }
    frame_path.insert(0, [0.0, 0.0, 0.0, phi0]);
    let whole = centre_per_cycle.len() - 1;
    if whole == 0 {
        return Err(crate::SimError::tier(format!("a DEM swim needs at least one whole cycle (got {} cycles)", setup.cycles)));
    }
    let (v, v_run) = cycle_speeds(&centre_per_cycle, period);
    let peak_overlap = records.iter().map(|r| r.peak_overlap).fold(0.0, f64::max);
    let crushed_s = records.iter().filter(|r| r.peak_overlap > crushing).count() as f64 * record_every as f64 * dt;
    Ok(DemSwim {
        frame_path,
        centre_per_cycle,
        records,
        forward_speed_mm_s: v,
        wave_efficiency: v / (f * lambda_mm),
        bl_per_cycle: v / (f * body.length_mm),
        forward_speed_over_run_mm_s: v_run,
        wavelength_mm: lambda_mm,
        particles: e.particles().len(),
        bed_particles: bed.particles,
        bed_phi: bed.phi,
        steps,
        dt,
        mean_active_particles: active_sum / active_samples.max(1) as f64,
        wall_s: started.elapsed().as_secs_f64(),
        peak_overlap,
        crushing_overlap: crushing,
        crushed_s,
        cost: cost_so_far(&e),
    })
}

/// The first whole cycle a swim's speed is taken from: the second when there are two or more
/// (the start from rest is a transient), else the first.
pub fn steady_from_cycle(whole_cycles: usize) -> usize {
    usize::from(whole_cycles >= 2)
}

/// The speeds (mm/s) between the centres of mass after each whole cycle (`centres[k]` at t = k
/// periods): over the cycles after the first ([`steady_from_cycle`]), and over every whole cycle
/// from the start.
pub fn cycle_speeds(centres: &[[f64; 2]], period: f64) -> (f64, f64) {
    let whole = centres.len() - 1;
    let over = |from: usize| {
        let (a, b) = (centres[from], centres[whole]);
        (b[0] - a[0]).hypot(b[1] - a[1]) / ((whole - from) as f64 * period)
    };
    (over(steady_from_cycle(whole)), over(0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The robot's serpenoid frame is its head's: its sweep, taken along the body's mean axis,
    /// spans about the wave's lateral excursion (2A plus a segment's reach), not the head
    /// frame's swing of the whole body.
    #[test]
    fn the_robot_sweeps_its_wave_not_its_head_s_swing() {
        let body = crate::body::robot(7);
        let gait = Gait::Serpenoid {
            beta0_rad: crate::truth::serpenoid_beta0_for(&body, 0.2, 1.0).unwrap(),
            periods_on_body: 1.0,
            frequency_hz: 0.5,
        };
        let mass: Vec<f64> = body.segment_mass_g.iter().map(|g| 1e-3 * g).collect();
        let lengths: Vec<f64> = body.segment_length_mm.iter().map(|l| 1e-3 * l).collect();
        let widths = vec![1e-3 * body.max_width_mm; body.segments()];
        let (lo, hi) = sweep(&body, &gait, None, &mass, &lengths, &widths, 0.0);
        let amplitude = 0.2 * crate::rft::swimmer::wavelength_mm(&body, &gait) * 1e-3;
        let reach = 0.5 * (lengths[0].powi(2) + widths[0].powi(2)).sqrt();
        let lateral = hi[1] - lo[1];
        assert!(lateral < 2.0 * amplitude + 2.0 * reach + 0.02, "lateral sweep {lateral} m against 2A = {}", 2.0 * amplitude);
        assert!(hi[0] - lo[0] < 1e-3 * body.length_mm + 2.0 * reach, "{lo:?} {hi:?}");
        // The head frame's own sweep would be far wider.
        let head_frame_lateral = (0..32)
            .map(|k| frame_at(&body, &gait, None, k as f64 / 16.0, &mass))
            .flat_map(|fr| fr.centre.into_iter().map(|c| c[1]))
            .fold((f64::MAX, f64::MIN), |(a, b), y| (a.min(y), b.max(y)));
        assert!(head_frame_lateral.1 - head_frame_lateral.0 > 1.5 * lateral, "{head_frame_lateral:?} vs {lateral}");
    }

    /// The robot's head frame starts turned (its mean axis along the bed): the path and the
    /// centres it reports start from that pose, not from an unturned frame — one bad first
    /// frame had set the measured travel axis 27° off and the speed along it 9 % low.
    #[test]
    fn a_turned_start_is_the_path_s_first_pose() {
        let mut body = crate::body::robot(4);
        let k = 40.0 / body.length_mm;
        body.length_mm *= k;
        body.height_mm *= k;
        body.max_width_mm *= k;
        body.segment_length_mm.iter_mut().for_each(|l| *l *= k);
        body.segment_mass_g.iter_mut().for_each(|m| *m *= k * k * k);
        let gait = Gait::Serpenoid { beta0_rad: 0.9, periods_on_body: 1.0, frequency_hz: 10.0 };
        let mut setup = Setup::new(Medium::glass_3mm(), Packing::Poured, 0.012, 1.0);
        setup.margin = 0.01;
        setup.travel_turn = 0.2;
        let dir = tempfile::tempdir().unwrap();
        let a = swim(&body, &gait, &setup, dir.path(), &mut |_| {}).unwrap();
        let (p0, p1) = (a.frame_path[0], a.frame_path[1]);
        let mass: Vec<f64> = body.segment_mass_g.iter().map(|g| 1e-3 * g).collect();
        let axis = mean_axis(&frame_at(&body, &gait, None, 0.0, &mass), &mass, true);
        assert!(
            axis.abs() > 0.1 && (p0[3] + axis + 0.2).abs() < 1e-12,
            "the head frame starts turned by its mean axis and the travel turn: {p0:?}, axis {axis}"
        );
        assert!(
            (p1[3] - p0[3]).abs() < 0.05 && (p1[1] - p0[1]).hypot(p1[2] - p0[2]) < 0.5,
            "first pose {p0:?}, a millisecond later {p1:?}"
        );
        // The first centre in the later ones' coordinates: a cycle's travel from it is short.
        let (c0, c1) = (a.centre_per_cycle[0], a.centre_per_cycle[1]);
        assert!((c1[0] - c0[0]).hypot(c1[1] - c0[1]) < 0.5 * body.length_mm, "{c0:?} → {c1:?}");
    }

    /// The RFT's heading for the serpenoid robot in plastic: its head frame travels about 10°
    /// off its mean axis at t = 0 (the DEM drifted 12° when started along that axis).
    #[test]
    fn the_robot_s_predicted_travel_is_off_its_mean_axis() {
        let body = crate::body::robot(7);
        let gait = Gait::Serpenoid {
            beta0_rad: crate::truth::serpenoid_beta0_for(&body, 0.2, 1.0).unwrap(),
            periods_on_body: 1.0,
            frequency_hz: 0.5,
        };
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../media/rft-plastic-6mm.toml");
        let law = crate::rft::force_law::ForceLaw::from_toml(&std::fs::read_to_string(&path).unwrap(), "plastic").unwrap();
        let turn = predicted_travel_turn(&body, &gait, &law, Default::default()).unwrap().to_degrees();
        assert!(turn > 5.0 && turn < 15.0, "{turn}°");
    }

    /// Grains crushed in a fold are caught: the small sandfish below bent tighter than its width
    /// allows (A/λ 0.4: a 2.9 mm radius against its 4 mm half-width) presses grains far past the
    /// contact law's range — where at A/λ 0.2, unfolded, it does not
    /// ([`a_small_swimmer_moves_head_first`]).
    #[test]
    fn grains_caught_in_a_fold_are_reported_crushed() {
        let body = small_sandfish();
        let mut setup = Setup::new(Medium::glass_3mm(), Packing::Poured, 0.012, 1.0);
        setup.margin = 0.01;
        let dir = tempfile::tempdir().unwrap();
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.4, periods_on_body: 1.0, frequency_hz: 10.0 };
        let bend = crate::bend::tightest_bend(&body, &gait, 64);
        assert!(bend.ratio() < 0.8, "{bend:?}");
        let mut said = Vec::new();
        let a = swim(&body, &gait, &setup, dir.path(), &mut |m| said.push(m.to_string())).unwrap();
        // Its joints are capped (they open wide at this bend), and the fold's inside still
        // closes on grains; the log says on which part of the body.
        assert!(said.iter().any(|m| m.contains("joints capped")), "{said:?}");
        assert!(said.iter().any(|m| m.contains("records with a crushed grain, by where: segment")), "{said:?}");
        assert!(
            a.crushed_s > 0.0 && a.peak_overlap > a.crushing_overlap,
            "peak overlap {} of a radius (crushed past {}), crushed for {} s",
            a.peak_overlap,
            a.crushing_overlap,
            a.crushed_s
        );
        let records = a.records.iter().filter(|r| r.peak_overlap > a.crushing_overlap).count() as f64;
        assert!((a.crushed_s - records * 1e-3).abs() < 1e-12, "{} s against {records} records", a.crushed_s);
    }

    /// The sandfish shrunk to 4 cm (8 segments), widened 1.5× so a few grains span it.
    fn small_sandfish() -> Body {
        let mut body = crate::body::sandfish(8);
        let k = 40.0 / body.length_mm;
        body.length_mm *= k;
        body.height_mm *= k * 1.5;
        body.max_width_mm *= k * 1.5;
        body.segment_length_mm.iter_mut().for_each(|l| *l *= k);
        body.segment_mass_g.iter_mut().for_each(|m| *m *= k * k * k);
        body.width_knots.iter_mut().for_each(|w| *w = (w.0 * k, w.1 * k * 1.5));
        body
    }

    /// The steady speed leaves out the first cycle (the start from rest) once there are two;
    /// the run's speed keeps it: a slow first cycle lowers only the second.
    #[test]
    fn the_start_from_rest_counts_only_in_the_run_s_speed() {
        let centres = [[0.0, 0.0], [30.0, 40.0], [90.0, 120.0], [150.0, 200.0]];
        let (steady, run) = cycle_speeds(&centres, 0.5);
        assert!((steady - 200.0).abs() < 1e-9 && (run - 250.0 / 1.5).abs() < 1e-9, "{steady} {run}");
        let (one, one_run) = cycle_speeds(&centres[..2], 0.5);
        assert!((one - 100.0).abs() < 1e-9 && one == one_run, "one cycle: {one} {one_run}");
    }

    /// A sandfish shrunk to 4 cm in a small bed of 3 mm glass, one cycle at 10 Hz: the grains
    /// push it forward, head first, by a fraction of the wave speed; a kept bed is reused; the
    /// run repeats bit for bit.
    #[test]
    fn a_small_swimmer_moves_head_first() {
        let body = small_sandfish();
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.2, periods_on_body: 1.0, frequency_hz: 10.0 };
        let mut setup = Setup::new(Medium::glass_3mm(), Packing::Poured, 0.012, 1.0);
        setup.margin = 0.01;
        let dir = tempfile::tempdir().unwrap();
        let a = swim(&body, &gait, &setup, dir.path(), &mut |_| {}).unwrap();
        // Unfolded, the body's deepest overlap with a grain stays in the contact law's range.
        let bend = crate::bend::tightest_bend(&body, &gait, 64);
        assert!(
            !bend.folds() && a.crushed_s == 0.0 && a.peak_overlap < a.crushing_overlap,
            "{bend:?}: peak overlap {} of a radius (crushed past {})",
            a.peak_overlap,
            a.crushing_overlap
        );
        assert!(a.bed_particles > 500 && a.particles < a.bed_particles, "{} of {}", a.particles, a.bed_particles);
        assert!(a.wave_efficiency > 0.05 && a.wave_efficiency < 1.0, "η = {}", a.wave_efficiency);
        let (c0, c1) = (a.centre_per_cycle[0], a.centre_per_cycle[1]);
        assert!(c1[0] - c0[0] > 0.5 * (c1[1] - c0[1]).abs(), "forward along +x: {c0:?} → {c1:?}");
        // A record every millisecond, on a step: the step divides it.
        let per_record = (setup.record_every_s / a.dt).round() as usize;
        assert!((per_record as f64 * a.dt - setup.record_every_s).abs() < 1e-15 && a.dt > Medium::glass_3mm().default_dt(), "dt {}", a.dt);
        assert_eq!(a.records.len(), a.steps / per_record);
        let b = swim(&body, &gait, &setup, dir.path(), &mut |_| {}).unwrap();
        assert_eq!(b.cost.bed_s, 0.0, "the bed was kept");
        assert_eq!(a.centre_per_cycle, b.centre_per_cycle);
        // The moving window simulated fewer grains than the bed holds; the whole bed swims the
        // body too. In a bed this small (a 4 cm body, 3 grains of margin) η spreads by ±30 %
        // from seed to seed with or without the window (the window's mean over 6 seeds and
        // margins: 0.163, the whole bed's 0.168), so only a gross failure — grains outside
        // pushing on the body, or none ahead joining — is caught here; the full-size comparison
        // is in docs/reproduction.md.
        assert!(a.mean_active_particles < 0.9 * a.particles as f64, "{} of {} simulated", a.mean_active_particles, a.particles);
        setup.window = SwimWindow::Whole;
        let whole = swim(&body, &gait, &setup, dir.path(), &mut |_| {}).unwrap();
        assert_eq!(whole.mean_active_particles, whole.particles as f64);
        let ratio = a.wave_efficiency / whole.wave_efficiency;
        assert!(ratio > 0.5 && ratio < 2.0, "η {} with the window, {} without", a.wave_efficiency, whole.wave_efficiency);
    }
}
