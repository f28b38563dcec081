//! The DEM tier's swimmer: the multi-segment body in a prepared granular bed. Each segment is a
//! rigid box (its length, the body's width at its centre — tapered for the sandfish — and the
//! body's height) touching the grains with the particle–body law (μ_pb); the joint angles follow
//! the gait exactly; the body's planar rigid motion (x, y, yaw) follows Newton–Euler from the
//! grains' forces on all segments, its depth, roll and pitch held fixed (thesis §3.2: the model
//! was kept from rolling out of its plane of motion).
//!
//! The rigid motion is in [`super::body_motion`], the segments' solids in [`super::segments`], the
//! shape in its frame in [`super::body_frame`].
//!
//! The bed spans what the body sweeps plus a margin — its length, a travel allowance ahead, its
//! lateral reach — not a lab container; a body that comes within the margin of an end wall stops
//! the run with an error that says so. The bed is prepared once along the whole path (and kept),
//! but only the grains within the margin of the body are simulated: a window moved with the
//! body at every record, the grains it comes near joining from rest, those it leaves held where
//! they are ([`sandswim_dem::engine::Window`], [`SwimWindow`]). Joints whose wedge opens wide enough to
//! take a grain wear caps ([`super::joint_cap`]), as the thesis' robot wears a skin.

use super::body_frame::{frame_at, mean_axis, sweep, turn, Frame};
use super::body_motion::BodyMotion;
use super::joint_cap::{self, JointCap};
use super::segments::Segments;
pub use super::swim_setup::{Setup, SwimWindow, Taper};
use crate::body::Body;
use crate::gait::Gait;
use crate::truth::DemCost;
use sandswim_dem::bed::BedSpec;
use sandswim_dem::bed_store::BedInfo;
use sandswim_dem::cell_list::CellOrder;
use sandswim_dem::checkpoint;
use sandswim_dem::engine::{Engine, Window};
use sandswim_dem::intruder::{Intruder, Motion};
use std::path::Path;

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
    /// Depth of the centre of mass below the bed's surface (m) and the pitch (degrees, nose
    /// down positive): constant unless the scene frees them (`[dem] free`).
    pub depth: f64,
    pub pitch_deg: f64,
}

/// What a DEM swim gives.
#[derive(Clone, Debug)]
pub struct DemSwim {
    /// The shape frame's path: (t s, x mm, y mm, heading rad), origin where the frame started.
    pub frame_path: Vec<[f64; 4]>,
    /// Centre of mass (mm, same origin) after each whole cycle, from t = 0.
    pub centre_per_cycle: Vec<[f64; 2]>,
    /// The centre of mass's depth below the surface (mm) after each whole cycle, from t = 0.
    pub depth_per_cycle_mm: Vec<f64>,
    /// Rise of the centre of mass per cycle (mm, positive up) over the cycles after the first,
    /// and the mean pitch (degrees, nose down) over them: 0 for a body held in depth.
    pub rise_per_cycle_mm: f64,
    pub pitch_deg: f64,
    /// Change of pitch per cycle (degrees, nose down) over the same cycles.
    pub pitch_change_per_cycle_deg: f64,
    pub records: Vec<Record>,
    /// Each segment's velocity, axis and the grains' in-plane force on it between records.
    pub segment_drags: Vec<super::segment_drag::SegmentDrag>,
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
    let clock = SwimClock::new(gait, setup);
    let (dt, period) = (clock.dt, clock.period);
    let geometry = gait.traveling_wave_geometry(body.length_mm);
    let lambda_mm = crate::rft::swimmer::wavelength_mm(body, gait);
    let segs = Segments::of(body, setup.taper).with_head(&setup.head).map_err(|e| crate::SimError::tier(format!("the head: {e}")))?;
    let caps = caps_needed(body, gait, geometry, &segs, setup);
    let head_frame = geometry.is_none();
    let (lo, hi) = sweep(body, gait, geometry, &segs.mass, &segs.lengths, &segs.widths, -setup.travel_turn);
    let room = BedRoom::new(body, &segs, setup, lo, hi, setup.travel_allowance * clock.f * lambda_mm * 1e-3 * clock.duration);
    let (mut e, bed, bed_wall_s) = load_bed(&room, setup, dt, cache, progress)?;
    let z = bed.surface_z - setup.depth;
    if z - segs.height / 2.0 < 3.0 * m.diameter_m {
        return Err(crate::SimError::tier(format!(
            "the body at {:.0} mm deep would touch the floor of the {:.0} mm bed",
            1e3 * setup.depth,
            1e3 * bed.surface_z
        )));
    }

    // Start: the centre of mass placed so the body's reach starts a margin from the back wall,
    // its mean axis along the bed turned back by the travel turn; `origin` is where the shape
    // frame's origin starts.
    let frame = |t: f64| frame_at(body, gait, geometry, t, &segs.mass);
    let now = frame(0.0);
    let phi0 = -mean_axis(&now, &segs.mass, head_frame) - setup.travel_turn;
    let start = [setup.margin - lo[0], room.floor[1] / 2.0 - (hi[1] + lo[1]) / 2.0];
    // Eq. 3's reach is in frame coordinates (start is the frame's origin), the others' about the
    // centre of mass (start is the centre of mass).
    let (origin, com_w) = if head_frame {
        let c = turn(phi0, now.com);
        ([start[0] - c[0], start[1] - c[1]], start)
    } else {
        (start, [start[0] + now.com[0], start[1] + now.com[1]])
    };
    let mut motion = BodyMotion::at_rest([frame(-dt), now, frame(dt)], com_w, phi0, dt, z, setup.free, head_frame);
    let carved = place_body(&mut e, &motion, &segs, &caps, m);
    let capped = if caps.is_empty() { String::new() } else { format!(", {} joints capped", caps.len()) };
    progress(&format!(
        "DEM swim: {} grains ({} carved), {} steps of {dt:e} s{capped}{}",
        e.particles().len(),
        carved,
        clock.steps,
        match setup.window {
            SwimWindow::Around => format!(", those within {:.0} mm of the body simulated", 1e3 * setup.margin),
            SwimWindow::Along => format!(", those within {:.0} mm of the body's reach along the bed simulated", 1e3 * setup.margin),
            SwimWindow::Whole => String::new(),
        }
    ));

    let mut log = SwimLog::new(&e, origin, &motion, super::crush::crushing_overlap(m), bed.surface_z);
    let mut drags = super::segment_drag::SegmentDragLog::new(&segs.lengths);
    let reach = segs.reaches();
    let meter = CostMeter { bed_s: bed_wall_s, split0: e.times(), builds0: e.neighbour_builds() };
    for step in 0..clock.steps {
        let t = step as f64 * dt;
        let drive = motion.drive(&segs, &caps, e.intruders_mut());
        if step % clock.record_every == 0 {
            if setup.window != SwimWindow::Whole {
                e.set_window(Some(window_around(e.intruders(), &reach, setup)));
            }
            log.count_active(&e);
        }
        e.step();
        let (force, torque) = motion.advance(&drive, e.intruders(), segs.total_mass, frame(t + 2.0 * dt));
        drags.add_step(e.intruders());
        if (step + 1) % clock.record_every == 0 {
            drags.record(t + dt, log.cycle);
            log.record(&mut e, &motion, &segs, t + dt, force, torque, progress);
        }
        if step + 1 == clock.next_cycle_step(log.cycle) {
            log.end_cycle(&motion);
        }
        if (step + 1) % (50 * clock.record_every) == 0 || step + 1 == clock.steps {
            let c = meter.so_far(&e);
            progress(&format!(
                "DEM swim: t = {:.2} of {:.2} s, cycle {} ({:.0} s: neighbours {:.0} s, forces {:.0} s, integration \
                {:.0} s; lists built {} times)",
                t + dt,
                clock.duration,
                log.cycle,
                started.elapsed().as_secs_f64(),
                c.neighbours_s,
                c.forces_s,
                c.integration_s,
                c.neighbour_builds
            ));
        }
        check_under_way(&e, &motion, &segs, &room, setup, step, t)?;
    }
    log.report_crushed(&e, progress);
    let whole = log.centre_per_cycle.len() - 1;
    if whole == 0 {
        return Err(crate::SimError::tier(format!("a DEM swim needs at least one whole cycle (got {} cycles)", setup.cycles)));
    }
    let mut frame_path = log.frame_path;
    frame_path.insert(0, [0.0, 0.0, 0.0, phi0]);
    let (v, v_run) = cycle_speeds(&log.centre_per_cycle, period);
    let from = steady_from_cycle(whole);
    let rise_per_cycle_mm = (log.depth_per_cycle_mm[from] - log.depth_per_cycle_mm[whole]) / (whole - from) as f64;
    let steady_t = from as f64 * period;
    let pitches: Vec<f64> = log.records.iter().filter(|r| r.t >= steady_t).map(|r| r.pitch_deg).collect();
    let pitch_deg = pitches.iter().sum::<f64>() / pitches.len().max(1) as f64;
    // The pitch at the steady part's start and at the end, over the cycles between.
    let pitch_at = |t: f64| log.records.iter().min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs())).map_or(0.0, |r| r.pitch_deg);
    let pitch_change_per_cycle_deg = (pitch_at(whole as f64 * period) - pitch_at(steady_t)) / (whole - from) as f64;
    let records = log.records;
    let peak_overlap = records.iter().map(|r| r.peak_overlap).fold(0.0, f64::max);
    let crushed_s = records.iter().filter(|r| r.peak_overlap > log.crushing).count() as f64 * clock.record_every as f64 * dt;
    Ok(DemSwim {
        frame_path,
        centre_per_cycle: log.centre_per_cycle,
        depth_per_cycle_mm: log.depth_per_cycle_mm,
        rise_per_cycle_mm,
        pitch_deg,
        pitch_change_per_cycle_deg,
        records,
        segment_drags: drags.records,
        forward_speed_mm_s: v,
        wave_efficiency: v / (clock.f * lambda_mm),
        bl_per_cycle: v / (clock.f * body.length_mm),
        forward_speed_over_run_mm_s: v_run,
        wavelength_mm: lambda_mm,
        particles: e.particles().len(),
        bed_particles: bed.particles,
        bed_phi: bed.phi,
        steps: clock.steps,
        dt,
        mean_active_particles: log.active_sum / log.active_samples.max(1) as f64,
        wall_s: started.elapsed().as_secs_f64(),
        peak_overlap,
        crushing_overlap: log.crushing,
        crushed_s,
        cost: meter.so_far(&e),
    })
}

/// A swim's clock: the step, the gait's frequency and period, how long it swims and in how
/// many steps, and how many steps apart the body is recorded.
struct SwimClock {
    dt: f64,
    f: f64,
    period: f64,
    duration: f64,
    steps: usize,
    record_every: usize,
}

impl SwimClock {
    fn new(gait: &Gait, setup: &Setup) -> SwimClock {
        let dt = setup.dt.unwrap_or_else(|| setup.medium.step_dividing(setup.record_every_s));
        let f = gait.frequency_hz();
        let period = 1.0 / f;
        let duration = setup.cycles * period;
        let steps = (duration / dt).round() as usize;
        let record_every = ((setup.record_every_s / dt).round() as usize).max(1);
        SwimClock { dt, f, period, duration, steps, record_every }
    }

    /// The step that ends cycle `c`.
    fn next_cycle_step(&self, c: usize) -> usize {
        ((c as f64 * self.period) / self.dt).round() as usize
    }
}

/// Caps over the joints that open wide enough over a cycle to take a grain (none when the
/// setup wears none).
fn caps_needed(body: &Body, gait: &Gait, geometry: Option<(f64, f64)>, segs: &Segments, setup: &Setup) -> Vec<JointCap> {
    if !setup.joint_caps {
        return Vec::new();
    }
    let period = 1.0 / gait.frequency_hz();
    let angles: Vec<Vec<f64>> = (0..32).map(|k| frame_at(body, gait, geometry, k as f64 * period / 32.0, &segs.mass).theta).collect();
    joint_cap::caps_needed(&angles, &segs.widths, setup.medium.diameter_m)
}

/// The bed a swim needs: its floor (m, along and across) and depth.
struct BedRoom {
    floor: [f64; 2],
    depth: f64,
}

impl BedRoom {
    /// The room for a body sweeping `lo..hi` (m) that travels up to `travel` (m): the sweep plus
    /// the travel along the bed, the margin round it, and below the body to the floor.
    fn new(body: &Body, segs: &Segments, setup: &Setup, lo: [f64; 2], hi: [f64; 2], travel: f64) -> BedRoom {
        // The body's yaw swings its reach sideways as it goes: half a body width more each side.
        let side = (hi[1] - lo[1]) / 2.0 + 0.5 * 1e-3 * body.max_width_mm + setup.margin;
        // Rounded up to a tenth of a millimetre, so runs whose reach differs only by rounding (the
        // points of a frequency sweep) find the same bed.
        let floor = [(hi[0] - lo[0]) + travel + 2.0 * setup.margin, 2.0 * side].map(|x| (x * 1e4).ceil() / 1e4);
        BedRoom { floor, depth: setup.depth + segs.height / 2.0 + setup.margin }
    }
}

/// The prepared bed for `room` (made once, then kept under `cache`), loaded and set to swim:
/// the medium's friction (a bed prepared with another), the cells in slabs across x when a
/// window moves along it, the clock started at the swim's step. Also returns the wall time
/// spent preparing the bed (0 when it was kept from before).
fn load_bed(
    room: &BedRoom,
    setup: &Setup,
    dt: f64,
    cache: &Path,
    progress: &mut sandswim_core::Progress,
) -> Result<(Engine, BedInfo, f64), crate::SimError> {
    let m = &setup.medium;
    let mut bed_medium = m.clone();
    if let Some(mu) = setup.bed_mu_pp {
        bed_medium.particle_particle.mu = mu;
    }
    let bed_law = bed_medium.particle_particle;
    let (floor, bed_depth) = (room.floor, room.depth);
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
    Ok((e, bed, bed_wall_s))
}

/// Puts the body's segments (intruders 0..n) and then its caps in the bed where `motion` has
/// them, carving out the grains they would hold. Returns how many grains were carved.
fn place_body(e: &mut Engine, motion: &BodyMotion, segs: &Segments, caps: &[JointCap], m: &sandswim_dem::media::Medium) -> usize {
    let now = &motion.now;
    let segments: Vec<Intruder> = (0..segs.count())
        .map(|i| {
            Intruder::new(
                &format!("segment{i}"),
                segs.solid(i).clone(),
                motion.segment_pose(i, segs),
                segs.rot(i, now.theta[i] + motion.phi),
                m.particle_body,
                Motion::Prescribed,
            )
        })
        .collect();
    let cap_bodies: Vec<Intruder> = caps
        .iter()
        .map(|c| {
            let (solid, rot) = joint_cap::cap_solid(c, segs.height);
            Intruder::new(&format!("joint{}", c.joint), solid, motion.joint_pose(c, segs), rot, m.particle_body, Motion::Prescribed)
        })
        .collect();
    let carved = e.remove_particles(|x, r| segments.iter().chain(&cap_bodies).any(|s| s.holds(x, r)));
    for s in segments.into_iter().chain(cap_bodies) {
        e.add_intruder(s);
    }
    carved
}

/// The simulated window: the bed's whole width and depth, along it the body's reach (`reach`,
/// each segment's from its centre) plus the margin each way — and within that, with `Around`,
/// only the grains within the margin of a segment.
fn window_around(segments: &[Intruder], reach: &[f64], setup: &Setup) -> Window {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for (s, r) in segments.iter().zip(reach) {
        lo = lo.min(s.pos[0] - r);
        hi = hi.max(s.pos[0] + r);
    }
    Window {
        lo: [lo - setup.margin, f64::MIN, f64::MIN],
        hi: [hi + setup.margin, f64::MAX, f64::MAX],
        around: (setup.window == SwimWindow::Around).then_some(setup.margin),
    }
}

/// Stops a swim that has gone wrong: the body's front within the margin of the far wall
/// (checked every 1000 steps), or its motion no longer finite.
fn check_under_way(
    e: &Engine,
    motion: &BodyMotion,
    segs: &Segments,
    room: &BedRoom,
    setup: &Setup,
    step: usize,
    t: f64,
) -> Result<(), crate::SimError> {
    if step.is_multiple_of(1000) {
        let front = e.intruders().iter().zip(&segs.lengths).map(|(s, l)| s.pos[0] + l).fold(f64::MIN, f64::max);
        if front > room.floor[0] - 0.5 * setup.margin {
            return Err(crate::SimError::tier(format!(
                "the body reached the end of its {:.0} mm bed at t = {:.3} s (it swims faster than {:.2} of the wave \
                speed the bed allowed for; raise travel_allowance)",
                1e3 * room.floor[0],
                t,
                setup.travel_allowance
            )));
        }
    }
    if !motion.com_w[0].is_finite() || !motion.phi.is_finite() || !motion.z.is_finite() || !motion.pitch.is_finite() {
        return Err(crate::SimError::tier(format!("the body's motion diverged at t = {t:.4} s")));
    }
    Ok(())
}

/// The engine's time by part since the swim started, with the bed's.
struct CostMeter {
    bed_s: f64,
    split0: sandswim_dem::engine::StepTimes,
    builds0: usize,
}

impl CostMeter {
    fn so_far(&self, e: &Engine) -> DemCost {
        let spent = e.times() - self.split0;
        DemCost {
            bed_s: self.bed_s,
            neighbours_s: spent.neighbours_s,
            forces_s: spent.forces_s,
            integration_s: spent.integrate_s,
            neighbour_builds: e.neighbour_builds() - self.builds0,
        }
    }
}

/// What a swim writes down as it goes: the records, the frame's path, the centre after each
/// cycle, how many grains were simulated, and where grains were crushed.
struct SwimLog {
    records: Vec<Record>,
    frame_path: Vec<[f64; 4]>,
    /// Both in the coordinates of the later records: from `origin`, the frame turned by φ.
    centre_per_cycle: Vec<[f64; 2]>,
    origin: [f64; 2],
    /// The cycle under way (from 1).
    cycle: usize,
    active_sum: f64,
    active_samples: usize,
    /// Records whose deepest overlap (a crushed grain) was on each intruder, and the overlap
    /// that means a crushed grain.
    crushed_on: Vec<usize>,
    crushing: f64,
    /// The bed's surface (m, world z) and the centre of mass's depth below it after each cycle
    /// (mm).
    surface_z: f64,
    depth_per_cycle_mm: Vec<f64>,
}

impl SwimLog {
    fn new(e: &Engine, origin: [f64; 2], motion: &BodyMotion, crushing: f64, surface_z: f64) -> SwimLog {
        let com_w = motion.com_w;
        SwimLog {
            surface_z,
            depth_per_cycle_mm: vec![1e3 * (surface_z - motion.z)],
            records: Vec::new(),
            frame_path: Vec::new(),
            centre_per_cycle: vec![[1e3 * (com_w[0] - origin[0]), 1e3 * (com_w[1] - origin[1])]],
            origin,
            cycle: 1,
            active_sum: 0.0,
            active_samples: 0,
            crushed_on: vec![0usize; e.intruders().len()],
            crushing,
        }
    }

    /// Counts the grains simulated now.
    fn count_active(&mut self, e: &Engine) {
        self.active_sum += (e.particles().len() - e.frozen_count()) as f64;
        self.active_samples += 1;
    }

    /// A record at time `t`: the frame's origin and yaw, the body's centre, the grains' force
    /// and torque, and the deepest grain overlap since the last one (the first three crushed
    /// grains told as they happen).
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        e: &mut Engine,
        motion: &BodyMotion,
        segs: &Segments,
        t: f64,
        force: [f64; 3],
        torque: f64,
        progress: &mut sandswim_core::Progress,
    ) {
        let (com_w, phi) = (motion.com_w, motion.phi);
        let o = self.frame_origin(com_w, &motion.now, phi);
        self.frame_path.push([t, o[0], o[1], phi]);
        let at = e.take_peak_intruder_overlap();
        if at.fraction > self.crushing {
            self.crushed_on[at.intruder] += 1;
            if self.crushed_on.iter().sum::<usize>() <= 3 {
                let (b, l) = (&e.intruders()[at.intruder], at.local);
                progress(&format!(
                    "DEM swim: a grain crushed on {} at t = {:.3} s ({:.0} % of its radius), at ({:.1}, {:.1}, {:.1}) mm \
                    in the {} frame",
                    b.name,
                    t,
                    100.0 * at.fraction,
                    1e3 * l[0],
                    1e3 * l[1],
                    1e3 * l[2],
                    b.name
                ));
            }
        }
        self.records.push(Record {
            t,
            com: com_w,
            yaw: phi,
            force,
            torque_z: torque,
            peak_overlap: at.fraction,
            depth: self.surface_z - motion.z,
            pitch_deg: motion.nose_down_deg(segs),
        });
    }

    /// The shape frame's origin (mm, from `origin`) when the centre of mass is at `com_w`.
    fn frame_origin(&self, com_w: [f64; 2], fr: &Frame, phi: f64) -> [f64; 2] {
        let c = turn(phi, fr.com);
        [1e3 * (com_w[0] - c[0] - self.origin[0]), 1e3 * (com_w[1] - c[1] - self.origin[1])]
    }

    /// A cycle ended: the centre of mass now.
    fn end_cycle(&mut self, motion: &BodyMotion) {
        let com_w = motion.com_w;
        self.centre_per_cycle.push([1e3 * (com_w[0] - self.origin[0]), 1e3 * (com_w[1] - self.origin[1])]);
        self.depth_per_cycle_mm.push(1e3 * (self.surface_z - motion.z));
        self.cycle += 1;
    }

    /// Where the records with a crushed grain had it, when any had.
    fn report_crushed(&self, e: &Engine, progress: &mut sandswim_core::Progress) {
        if self.crushed_on.iter().any(|&c| c > 0) {
            let on: Vec<String> =
                e.intruders().iter().zip(&self.crushed_on).filter(|(_, &c)| c > 0).map(|(b, c)| format!("{} {c}", b.name)).collect();
            progress(&format!("DEM swim: records with a crushed grain, by where: {}", on.join(", ")));
        }
    }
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
    use sandswim_dem::bed::Packing;
    use sandswim_dem::media::Medium;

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
        assert!(a.records.iter().all(|r| (r.depth - setup.depth).abs() < 1e-12 && r.pitch_deg == 0.0), "held in depth, level");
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

    /// Held, a swim's records keep the body's depth and lie level; free to heave and pitch, a
    /// still body laid in the bed comes to rest on the grains: they carry its weight, and it
    /// neither sinks through them by a grain nor tips.
    #[test]
    fn a_free_body_rests_on_the_grains() {
        let body = crate::body::robot(4).scaled_to(40.0);
        let gait = Gait::Serpenoid { beta0_rad: 0.0, periods_on_body: 1.0, frequency_hz: 5.0 };
        let mut setup = Setup::new(Medium::glass_3mm(), Packing::Poured, 0.015, 1.0);
        setup.margin = 0.01;
        setup.free = crate::dem_tier::swim_setup::Freedom { heave: true, pitch: true };
        let dir = tempfile::tempdir().unwrap();
        let a = swim(&body, &gait, &setup, dir.path(), &mut |_| {}).unwrap();
        let weight = 9.81e-3 * body.segment_mass_g.iter().sum::<f64>();
        let late: Vec<&Record> = a.records.iter().filter(|r| r.t > 0.1).collect();
        let lift = late.iter().map(|r| r.force[2]).sum::<f64>() / late.len() as f64;
        assert!((lift - weight).abs() < 0.25 * weight, "the grains carry {lift} N of its {weight} N");
        let sunk = a.records.last().unwrap().depth - setup.depth;
        assert!(sunk.abs() < Medium::glass_3mm().diameter_m, "it moved {} mm in depth", 1e3 * sunk);
        assert!(a.records.iter().all(|r| r.pitch_deg.abs() < 5.0), "it tipped");
        assert!(a.records.iter().any(|r| r.depth != setup.depth), "free, its depth is not held");
        assert!((a.rise_per_cycle_mm + 1e3 * sunk).abs() < 1e-6 * (1.0 + 1e3 * sunk.abs()));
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
        // Each segment's drag at every record: the grains take work from the body, and a
        // segment moving across itself is pushed back.
        assert_eq!(a.segment_drags.len(), a.records.len() * body.segments());
        let power: f64 = a.segment_drags.iter().map(|d| d.force[0] * d.velocity[0] + d.force[1] * d.velocity[1]).sum();
        assert!(power < 0.0, "the grains' power on the segments {power} W");
        let across: Vec<f64> = crate::rft::swim_drags::samples(&a.segment_drags).iter().filter(|x| x.psi > 1.0).map(|x| x.perp).collect();
        assert!(across.len() > 10 && across.iter().sum::<f64>() > 0.0, "{across:?}");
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
