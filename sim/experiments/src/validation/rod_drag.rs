//! Test 3: the thesis' drag rod (Fig. 35–36, §3.1). A stainless steel cylinder, 15.8 mm across
//! and 40 mm long, rod–grain friction 0.15, its centre 76.2 mm below the surface of the loose
//! 3 mm glass bed, dragged horizontally at 5 cm/s with its axis at ψ to the motion (0° along it,
//! 90° across); and across the motion at the speeds of the thesis' Fig. 35. The drag is the
//! grains' force against the motion averaged once the rod has moved its steady-state distance.
//!
//! Criteria: drag rises with ψ (broadside at least 1.2× end-on, and increasing with ψ in rank
//! order, ρ ≥ 0.8, in the full suite), and across the speeds within 10 % of the drag at the
//! reference, allowing two standard errors of the estimates' noise.
//!
//! Fig. 35's "force only changed by 10 %" over 1–30 cm/s was measured in 0.3 mm glass; the
//! thesis' 3 mm medium was checked at 5 cm/s only (Fig. 36). Granular drag depends on speed
//! through the inertial number of the shear ([`inertial_number`]), which is ten times larger in
//! 3 mm grains at one speed. So the speed sweep drags the rod at the speeds that give the 0.3 mm
//! experiment's inertial numbers ([`at_experiments_inertial_number`]): 1–30 cm/s become 0.1–3 cm/s.
//! The quick suite drags a half-size rod 18 mm deep in a small bed, at the speeds that give its
//! shear the full-size rod's inertial numbers ([`quick_speed`]).

use super::packing::glass_bed;
use super::trial::{self, Trial, Until};
use super::Progress;
use super::{cells, mean, Figure, Options, Outcome, Series, Table};
use sandswim_dem::bed::Packing;
use sandswim_dem::bed_store::BedInfo;
use sandswim_dem::contact::ContactLaw;
use sandswim_dem::intruder::{Intruder, Motion};
use sandswim_dem::media::Medium;
use sandswim_dem::solid::Solid;
use sandswim_dem::vec3;

/// The rod and its drag, scaled for the suite.
#[derive(Clone, Copy, Debug)]
pub struct Rod {
    pub diameter: f64,
    pub length: f64,
    pub depth: f64,
    pub mu: f64,
    /// Start of the centre (x, m), distance dragged, and from where on the force is averaged.
    pub start_x: f64,
    pub travel: f64,
    pub steady_from: f64,
}

pub fn rod(opts: &Options) -> Rod {
    rod_of(opts.quick)
}

/// The quick suite's rod (`quick`) or the thesis' full-size one.
pub fn rod_of(quick: bool) -> Rod {
    if quick {
        Rod { diameter: 0.0079, length: 0.02, depth: 0.018, mu: 0.15, start_x: 0.012, travel: 0.008, steady_from: 0.003 }
    } else {
        Rod { diameter: 0.0158, length: 0.04, depth: 0.0762, mu: 0.15, start_x: 0.03, travel: 0.036, steady_from: 0.016 }
    }
}

/// Angles ψ (degrees) and speeds (m/s) of the sweep.
pub fn angles(opts: &Options) -> Vec<f64> {
    if opts.quick {
        vec![0.0, 90.0]
    } else {
        vec![0.0, 45.0, 90.0]
    }
}

/// The speeds of the thesis' Fig. 35 (m/s), in 0.3 mm glass, and its reference (the speed of
/// every other drag test).
pub const EXPERIMENT_SPEEDS: [f64; 5] = [0.01, 0.05, 0.10, 0.20, 0.30];
pub const EXPERIMENT_REFERENCE: f64 = 0.05;
/// The grain size of Fig. 35's experiment (m).
pub const EXPERIMENT_GRAIN: f64 = 0.0003;

/// Speeds (m/s) of the drags across the motion (ψ = 90°): Fig. 35's, at the 0.3 mm experiment's
/// inertial numbers (0.1, 0.5, 1, 2 and 3 cm/s for 1–30 cm/s).
///
/// The quick suite's rod is half the size and a quarter as deep, so at one speed it shears the
/// grains faster under less pressure: more inertial. Its speeds are the full suite's at the same
/// inertial number ([`quick_speed`]); it drags at the matches of the experiment's 10 and 30 cm/s
/// (0.24 and 0.73 cm/s), the reference the first: the slower ones would take 0.35–1.7 million
/// steps, many times the rest of the suite.
pub fn speeds(opts: &Options) -> Vec<f64> {
    if opts.quick {
        [0.10, 0.30].map(|v| quick_speed(at_experiments_inertial_number(v))).to_vec()
    } else {
        EXPERIMENT_SPEEDS.map(at_experiments_inertial_number).to_vec()
    }
}

/// The speed (m/s) at which the full-size rod in the 3 mm glass shears its bed at the inertial
/// number Fig. 35's rod reached at `experiment_speed` in 0.3 mm glass: the grain size enters I
/// linearly, the rod, its depth and the packing are the same.
pub fn at_experiments_inertial_number(experiment_speed: f64) -> f64 {
    let rod = rod_of(false);
    let grain = Medium::glass_3mm().diameter_m;
    experiment_speed * inertial_number(rod, 1.0, 1.0, EXPERIMENT_GRAIN) / inertial_number(rod, 1.0, 1.0, grain)
}

/// The speed at which the quick suite's rod shears its bed at the inertial number the full-size
/// rod reaches at `full_speed`. The inertial number of the shear about a rod of diameter D at
/// depth h is I = (v / D) d / √(φ g h) (d the grain size): equal for
/// v_quick = v_full (D_quick / D_full) √(h_quick / h_full) ([`inertial_number`] per unit speed of
/// each rod; the bed's φ and grain size cancel).
pub fn quick_speed(full_speed: f64) -> f64 {
    let per_unit_speed = |rod| inertial_number(rod, 1.0, 1.0, 1.0);
    full_speed * per_unit_speed(rod_of(false)) / per_unit_speed(rod_of(true))
}

/// The inertial number of the shear about `rod` at `speed` in a bed of packing fraction `phi`
/// and grain diameter `grain` (m): I = (v / D) d / √(φ g h), the shear rate v/D over the grains'
/// rearrangement rate under the pressure at the rod's depth. Granular friction rises with it
/// (the μ(I) rheology); it is what the quick suite's speeds match.
pub fn inertial_number(rod: Rod, speed: f64, phi: f64, grain: f64) -> f64 {
    (speed / rod.diameter) * grain / (phi * 9.81 * rod.depth).sqrt()
}

/// The drags against speed are compared with the drag at this one: the match of Fig. 35's
/// 5 cm/s (quick: of its 10 cm/s, see [`speeds`]).
pub fn reference_speed(opts: &Options) -> f64 {
    if opts.quick {
        speeds(opts)[0]
    } else {
        at_experiments_inertial_number(EXPERIMENT_REFERENCE)
    }
}

/// A speed (m/s) in a trial's name, in cm/s: "5", "0.5", "0.24".
pub fn speed_tag(speed: f64) -> String {
    let t = format!("{:.2}", 100.0 * speed);
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// What one drag gives.
#[derive(Clone, Debug)]
pub struct Drag {
    /// Mean force against the motion, lift (up) and sideways (N), over the steady part.
    pub drag: f64,
    pub lift: f64,
    pub side: f64,
    /// Standard errors of the drag's and the lift's means (blocks of records, N).
    pub drag_se: f64,
    pub lift_se: f64,
    /// The part of the mean force on the end faces, as (drag, sideways) (N).
    pub ends_drag: f64,
    pub ends_side: f64,
    /// Drag against distance travelled (m, N), every record.
    pub trace: Vec<(f64, f64)>,
    pub particles: usize,
    pub steps: usize,
    pub wall_s: f64,
}

/// Drags `solid` at `rot` from (start_x, mid y, surface − depth) along +x at `speed` over
/// `travel`, averaging from `steady_from`.
#[allow(clippy::too_many_arguments)]
pub fn drag(
    opts: &Options,
    name: &str,
    bed: &BedInfo,
    solid: Solid,
    rot: vec3::M3,
    depth: f64,
    speed: f64,
    start_x: f64,
    travel: f64,
    steady_from: f64,
    law: ContactLaw,
    dt: f64,
    progress: &mut Progress,
) -> Result<Drag, crate::ExperimentError> {
    let mut body = Intruder::new(name, solid, [start_x, bed.floor[1] / 2.0, bed.surface_z - depth], rot, law, Motion::Prescribed);
    body.vel = [speed, 0.0, 0.0];
    let steps = (travel / speed / dt).round() as usize;
    // Every 0.5 mm, or often enough for eight records in a short steady part.
    let spacing = 0.0005f64.min((travel - steady_from) / 8.0);
    let record_every = ((spacing / speed / dt).round() as usize).max(1);
    let t = Trial {
        name: name.into(),
        bed: bed.clone(),
        intruder: body,
        dt,
        until: Until::Steps(steps),
        record_every,
        snapshots: 8,
        checkpoint_every: trial::CHECKPOINT_EVERY,
    };
    let out = trial::run(opts, &t, progress)?;
    let steady: Vec<&trial::Record> = out.records.iter().filter(|r| r.pos[0] - start_x >= steady_from).collect();
    if steady.len() < 4 {
        return Err(crate::ExperimentError::Trial {
            trial: name.to_string(),
            message: format!("only {} records in the steady part of the drag", steady.len()),
        });
    }
    let drag: Vec<f64> = steady.iter().map(|r| -r.force[0]).collect();
    let lift: Vec<f64> = steady.iter().map(|r| r.force[2]).collect();
    Ok(Drag {
        drag: mean(&drag),
        lift: mean(&lift),
        side: mean(&steady.iter().map(|r| r.force[1]).collect::<Vec<_>>()),
        drag_se: block_se(&drag),
        lift_se: block_se(&lift),
        ends_drag: mean(&steady.iter().map(|r| -r.force_ends[0]).collect::<Vec<_>>()),
        ends_side: mean(&steady.iter().map(|r| r.force_ends[1]).collect::<Vec<_>>()),
        trace: out.records.iter().map(|r| (r.pos[0] - start_x, -r.force[0])).collect(),
        particles: out.particles,
        steps: out.steps,
        wall_s: out.wall_s,
    })
}

/// Standard error of a mean of correlated records, from four consecutive blocks.
pub fn block_se(v: &[f64]) -> f64 {
    let blocks: Vec<f64> = v.chunks(v.len().div_ceil(4).max(1)).map(mean).collect();
    let (m, k) = (mean(&blocks), blocks.len() as f64);
    (blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>() / (k * (k - 1.0).max(1.0))).sqrt()
}

/// Whether `a` is within `tol` (relative) of `b`, allowing two standard errors of the ratio's
/// noise: a drag in one bed carries its grains' noise, which a criterion on the estimates alone
/// would read as an effect. Returns (holds, |a/b − 1|, allowance).
pub fn within(a: f64, a_se: f64, b: f64, b_se: f64, tol: f64) -> (bool, f64, f64) {
    let diff = (a / b - 1.0).abs();
    let noise = (a / b) * ((a_se / a).powi(2) + (b_se / b).powi(2)).sqrt();
    let allow = tol + 2.0 * noise;
    (diff <= allow, diff, allow)
}

/// The rod at angle ψ (degrees) to the motion: its axis (the body's y) turned to (cos ψ, sin ψ, 0).
pub fn rod_rotation(psi_deg: f64) -> vec3::M3 {
    vec3::about_z(psi_deg.to_radians() - std::f64::consts::FRAC_PI_2)
}

/// One rod drag at angle ψ and speed (m/s), at time step `dt`.
pub fn rod_drag(
    opts: &Options,
    bed: &BedInfo,
    psi: f64,
    speed: f64,
    dt: f64,
    progress: &mut Progress,
) -> Result<Drag, crate::ExperimentError> {
    let r = rod(opts);
    // Slow drags are shorter (the same steady start, a shorter average after it).
    let slow = if opts.quick { quick_speed(0.03) } else { 0.03 };
    let travel = if speed < 0.99 * slow { r.steady_from + (r.travel - r.steady_from) * 0.25 } else { r.travel };
    let steady = r.steady_from;
    let name = format!("rod-psi{psi:.0}-v{}-dt{dt:.0e}", speed_tag(speed));
    let mut law = Medium::glass_3mm().particle_body;
    law.mu = r.mu;
    drag(
        opts,
        &name,
        bed,
        Solid::cylinder(r.diameter, r.length),
        rod_rotation(psi),
        r.depth,
        speed,
        r.start_x,
        travel,
        steady,
        law,
        dt,
        progress,
    )
}

/// Spearman's rank correlation (no ties expected).
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    let rank = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        for (k, &i) in idx.iter().enumerate() {
            r[i] = k as f64;
        }
        r
    };
    let (rx, ry) = (rank(x), rank(y));
    let n = x.len() as f64;
    let d2: f64 = rx.iter().zip(&ry).map(|(a, b)| (a - b).powi(2)).sum();
    1.0 - 6.0 * d2 / (n * (n * n - 1.0))
}

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 3, name: "rod drag".into(), ..Default::default() };
    let bed = glass_bed(opts, Packing::Loose, progress)?;
    let dt = Medium::glass_3mm().default_dt();
    let mut by_angle = Table {
        name: "rod-drag-angle".into(),
        columns: ["psi_deg", "speed_m_s", "drag_n", "drag_se_n", "lift_n", "side_n", "grains", "steps", "wall_s"]
            .map(String::from)
            .to_vec(),
        rows: Vec::new(),
    };
    let mut fig = Figure {
        name: "rod-drag-angle".into(),
        title: format!(
            "Rod drag against orientation ψ ({:.1} mm × {:.0} mm, {:.1} mm deep, 5 cm/s, loose 3 mm glass)",
            1e3 * rod(opts).diameter,
            1e3 * rod(opts).length,
            1e3 * rod(opts).depth
        ),
        x_label: "ψ (degrees)".into(),
        y_label: "drag (N)".into(),
        series: vec![Series { label: "drag".into(), ..Default::default() }, Series { label: "lift".into(), ..Default::default() }],
    };
    let mut trace = Figure {
        name: "rod-drag-trace".into(),
        title: "Rod drag against distance dragged".into(),
        x_label: "distance (mm)".into(),
        y_label: "drag (N)".into(),
        series: Vec::new(),
    };
    // Every drag of the test side by side first, each once; the tables below take them from here.
    let mut wanted: Vec<(f64, f64)> = vec![(90.0, 0.05)];
    for w in angles(opts)
        .into_iter()
        .map(|psi| (psi, 0.05))
        .chain(std::iter::once((90.0, reference_speed(opts))))
        .chain(speeds(opts).into_iter().map(|v| (90.0, v)))
    {
        if !wanted.contains(&w) {
            wanted.push(w);
        }
    }
    let drags = super::par_each(&wanted, progress, |&(psi, v), progress| rod_drag(opts, &bed, psi, v, dt, progress))?;
    let drag_at =
        |psi: f64, v: f64| drags[wanted.iter().position(|&w| w == (psi, v)).expect("every drag asked for is in `wanted`")].clone();
    let (mut psis, mut forces) = (Vec::new(), Vec::new());
    for psi in angles(opts) {
        let d = drag_at(psi, 0.05);
        progress(&format!("rod ψ = {psi:.0}°: drag {:.3} ± {:.3} N", d.drag, d.drag_se));
        let mut row = cells(&[psi, 0.05, d.drag, d.drag_se, d.lift, d.side]);
        row.extend([d.particles.to_string(), d.steps.to_string(), format!("{:.1}", d.wall_s)]);
        by_angle.rows.push(row);
        fig.series[0].points.push((psi, d.drag));
        fig.series[1].points.push((psi, d.lift));
        if psi == 0.0 || psi == 90.0 {
            trace.series.push(Series { label: format!("ψ = {psi:.0}°"), points: d.trace.iter().map(|p| (1e3 * p.0, p.1)).collect() });
        }
        psis.push(psi);
        forces.push(d.drag);
        out.particles = out.particles.max(d.particles);
        out.steps += d.steps;
        out.wall_s += d.wall_s;
    }
    let (end_on, broadside) = (forces[0], *forces.last().unwrap());
    out.check(broadside > 1.2 * end_on, format!("broadside drag ≥ 1.2× end-on ({broadside:.3} N vs {end_on:.3} N)"));
    if psis.len() > 2 {
        let rho = spearman(&psis, &forces);
        out.check(rho >= 0.8, format!("drag increases with ψ (Spearman ρ = {rho:.2} ≥ 0.8)"));
    }
    let mut columns = by_angle.columns.clone();
    columns.push("inertial_number".into());
    let mut by_speed = Table { name: "rod-drag-speed".into(), columns, rows: Vec::new() };
    let mut fig_v = Figure {
        name: "rod-drag-speed".into(),
        title: "Rod drag against speed (ψ = 90°)".into(),
        x_label: "speed (cm/s)".into(),
        y_label: "drag (N)".into(),
        series: vec![Series { label: "drag".into(), ..Default::default() }],
    };
    let (mut all_within, mut worst, mut worst_allow) = (true, 0.0f64, 0.0f64);
    let v_ref = reference_speed(opts);
    let reference = drag_at(90.0, v_ref);
    for v in speeds(opts) {
        let d = drag_at(90.0, v);
        progress(&format!("rod at {} cm/s: drag {:.3} ± {:.3} N", speed_tag(v), d.drag, d.drag_se));
        let mut row = cells(&[90.0, v, d.drag, d.drag_se, d.lift, d.side]);
        row.extend([
            d.particles.to_string(),
            d.steps.to_string(),
            format!("{:.1}", d.wall_s),
            format!("{:.4}", inertial_number(rod(opts), v, bed.phi, Medium::glass_3mm().diameter_m)),
        ]);
        by_speed.rows.push(row);
        fig_v.series[0].points.push((100.0 * v, d.drag));
        let (ok, diff, allow) = within(d.drag, d.drag_se, reference.drag, reference.drag_se, 0.10);
        all_within &= ok;
        if diff > worst {
            (worst, worst_allow) = (diff, allow);
        }
        if v != 0.05 {
            out.steps += d.steps;
            out.wall_s += d.wall_s;
        }
    }
    let matched = if opts.quick { "the full rod's at the 0.3 mm experiment's" } else { "the 0.3 mm experiment's" };
    out.check(
        all_within,
        format!(
            "drag at every speed within 10 % of the drag at {} cm/s (worst {:.1} %, noise allowing {:.1} %; speeds at {matched} inertial numbers)",
            speed_tag(v_ref),
            100.0 * worst,
            100.0 * worst_allow
        ),
    );
    out.tables.extend([by_angle, by_speed]);
    out.figures.extend([fig, fig_v, trace]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shear rate over the square root of the pressure, (v / D) / √h, is what the inertial
    /// number depends on for one medium: a quick speed gives the full rod's.
    #[test]
    fn quick_speeds_match_the_full_rods_inertial_numbers() {
        let inertial = |r: Rod, v: f64| (v / r.diameter) / r.depth.sqrt();
        for v in [0.01, 0.05, 0.3] {
            let (q, f) = (inertial(rod_of(true), quick_speed(v)), inertial(rod_of(false), v));
            assert!((q / f - 1.0).abs() < 1e-12, "{v} m/s: {q} against {f}");
        }
        let quick = Options { quick: true, dir: std::path::PathBuf::new(), stop_after: None, seed: super::super::SEED };
        let v = speeds(&quick);
        assert!(v.windows(2).all(|w| w[0] < w[1]) && v.contains(&reference_speed(&quick)), "{v:?}");
        assert!((quick_speed(0.3) - 0.0729).abs() < 5e-4, "30 cm/s matches {} m/s", quick_speed(0.3));
        // And the inertial number itself: the full rod at 30 cm/s in a bed of φ 0.61.
        let i = inertial_number(rod_of(false), 0.3, 0.61, 0.003);
        assert!((i - 0.0844).abs() < 5e-4, "I = {i}");
        assert!((inertial_number(rod_of(true), quick_speed(0.3), 0.61, 0.003) / i - 1.0).abs() < 1e-12);
    }

    /// Fig. 35's speeds in 0.3 mm glass are a tenth as fast in 3 mm glass at the same inertial
    /// number; the full sweep holds its reference, and the trials' names tell them apart.
    #[test]
    fn full_speeds_match_the_experiments_inertial_numbers() {
        let full = Options { quick: false, dir: std::path::PathBuf::new(), stop_after: None, seed: super::super::SEED };
        let v = speeds(&full);
        for (v3, v03) in v.iter().zip(EXPERIMENT_SPEEDS) {
            assert!((v3 / v03 - 0.1).abs() < 1e-12, "{v3} m/s for {v03} m/s");
            let (i3, i03) = (inertial_number(rod_of(false), *v3, 0.6, 0.003), inertial_number(rod_of(false), v03, 0.6, EXPERIMENT_GRAIN));
            assert!((i3 / i03 - 1.0).abs() < 1e-12);
        }
        assert!(v.contains(&reference_speed(&full)), "{v:?}");
        let tags: Vec<String> = v.iter().map(|&s| speed_tag(s)).collect();
        assert_eq!(tags, ["0.1", "0.5", "1", "2", "3"]);
        assert_eq!(speed_tag(0.05), "5");
    }

    /// The allowance is the tolerance plus two standard errors of the ratio: a difference past
    /// it fails however noisy.
    #[test]
    fn within_allows_two_standard_errors() {
        let (ok, diff, allow) = within(1.09, 0.0, 1.0, 0.0, 0.10);
        assert!(ok && (diff - 0.09).abs() < 1e-12 && (allow - 0.1).abs() < 1e-12);
        assert!(!within(1.11, 0.0, 1.0, 0.0, 0.10).0);
        let (ok, _, allow) = within(1.165, 0.029, 1.0, 0.0, 0.10);
        assert!(!ok && (allow - (0.1 + 2.0 * 0.029)).abs() < 1e-9, "{allow}");
        assert!(within(0.96, 0.01, 1.0, 0.01, 0.02).0 && !within(0.9, 0.01, 1.0, 0.01, 0.02).0);
    }
}
