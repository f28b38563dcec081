//! Test 5: the thesis' impact test of the 6 mm plastic medium (Fig. 54, §4.2): an aluminium
//! ball, 63.5 mm across and 385 g (instrumented), meets the bed's surface at 0.5–3 m/s and is
//! free under gravity and the grains' forces. Its acceleration (the grains' force over its
//! weight, minus 1: in g, up positive) against time from impact.
//!
//! Criteria: the ball comes to rest (under 2 % of its impact speed) inside the bed (above its floor by at least two grains),
//! and the peak deceleration and the penetration both grow with impact speed. The quick suite
//! drops a half-size ball (an eighth of the mass) at 1 and 2 m/s into the small bed. The full
//! suite's bed is deeper than test 4's ([`super::packing::impact_spec`]).

use super::packing::impact_bed;
use super::trial::{self, Trial, Until};
use super::Progress;
use super::{cells, Figure, Options, Outcome, Series, Table};
use sandswim_dem::intruder::{Intruder, Motion};
use sandswim_dem::media::Medium;
use sandswim_dem::solid::Solid;
use sandswim_dem::vec3;

pub fn speeds(opts: &Options) -> Vec<f64> {
    if opts.quick {
        vec![1.0, 2.0]
    } else {
        vec![0.5, 1.0, 1.4, 2.0, 3.0]
    }
}

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 5, name: "sphere impact".into(), ..Default::default() };
    let bed = impact_bed(opts, progress)?;
    let medium = Medium::plastic_6mm();
    let dt = medium.default_dt();
    let s = if opts.quick { 0.5 } else { 1.0 };
    let (diameter, mass) = (0.0635 * s, 0.385 * s * s * s);
    let g = 9.81;
    let mut table = Table {
        name: "sphere-impact".into(),
        columns: ["impact_m_s", "peak_deceleration_g", "time_to_peak_ms", "stop_time_ms", "penetration_mm", "grains", "steps", "wall_s"]
            .map(String::from)
            .to_vec(),
        rows: Vec::new(),
    };
    let mut fig = Figure {
        name: "sphere-impact".into(),
        title: format!(
            "Ball ({:.1} mm, {:.0} g) into 6 mm plastic ({:.0} mm deep, φ {:.3}): acceleration against time",
            1e3 * diameter,
            1e3 * mass,
            1e3 * bed.surface_z,
            bed.phi
        ),
        x_label: "time from impact (ms)".into(),
        y_label: "acceleration (g)".into(),
        series: Vec::new(),
    };
    let mut peaks = Vec::new();
    let trial_at = |v0: f64| {
        let body = {
            let solid = Solid::Sphere { radius: diameter / 2.0 };
            let inertia = solid.inertia(mass);
            let mut b = Intruder::new(
                "ball",
                solid,
                [bed.floor[0] / 2.0, bed.floor[1] / 2.0, bed.surface_z + diameter / 2.0],
                vec3::IDENTITY,
                medium.particle_body,
                Motion::Free { mass, inertia, rotate: false },
            );
            b.vel = [0.0, 0.0, -v0];
            b
        };
        let record_every = ((0.0002 / dt).round() as usize).max(1); // every 0.2 ms
        Trial {
            name: format!("impact-v{:.1}", v0),
            bed: bed.clone(),
            intruder: body,
            dt,
            until: Until::Stopped { slow: 0.02 * v0, settle: (0.02 / dt) as usize, max: (0.5 / dt) as usize },
            record_every,
            snapshots: 10,
            checkpoint_every: trial::CHECKPOINT_EVERY,
        }
    };
    let impacts = speeds(opts);
    let trials = super::par_each(&impacts, progress, |&v0, progress| trial::run(opts, &trial_at(v0), progress))?;
    for (v0, o) in impacts.into_iter().zip(trials) {
        let start_z = bed.surface_z + diameter / 2.0;
        let accel: Vec<(f64, f64)> = o.records.iter().map(|r| (1e3 * r.t, r.force[2] / (mass * g) - 1.0)).collect();
        let (i_peak, peak) = accel.iter().enumerate().fold((0, f64::MIN), |b, (i, p)| if p.1 > b.1 { (i, p.1) } else { b });
        // Stopped: moving down at under 2 % of the impact speed.
        let stop = o.records.iter().position(|r| r.vel[2] >= -0.02 * v0).map(|i| o.records[i].t).unwrap_or(f64::NAN);
        let lowest = o.records.iter().map(|r| r.pos[2]).fold(f64::MAX, f64::min);
        let penetration = start_z - lowest;
        let bottom_gap = lowest - diameter / 2.0;
        progress(&format!("ball at {v0} m/s: peak {peak:.1} g, penetration {:.1} mm", 1e3 * penetration));
        let mut row = cells(&[v0, peak, accel.get(i_peak).map(|p| p.0).unwrap_or(f64::NAN), 1e3 * stop, 1e3 * penetration]);
        row.extend([o.particles.to_string(), o.steps.to_string(), format!("{:.1}", o.wall_s)]);
        table.rows.push(row);
        fig.series.push(Series { label: format!("{v0} m/s"), points: accel });
        out.check(
            stop.is_finite() && bottom_gap > 2.0 * medium.diameter_m,
            format!("{v0} m/s: the ball stops in the bed ({:.1} mm above the floor)", 1e3 * bottom_gap),
        );
        peaks.push((v0, peak, penetration));
        out.particles = out.particles.max(o.particles);
        out.steps += o.steps;
        out.wall_s += o.wall_s;
    }
    let rising = |f: fn(&(f64, f64, f64)) -> f64| peaks.windows(2).all(|w| f(&w[1]) > f(&w[0]));
    out.check(
        rising(|p| p.1),
        format!(
            "peak deceleration grows with impact speed ({})",
            peaks.iter().map(|p| format!("{:.1} g", p.1)).collect::<Vec<_>>().join(", ")
        ),
    );
    out.check(
        rising(|p| p.2),
        format!(
            "penetration grows with impact speed ({})",
            peaks.iter().map(|p| format!("{:.1} mm", 1e3 * p.2)).collect::<Vec<_>>().join(", ")
        ),
    );
    out.tables.push(table);
    out.figures.push(fig);
    Ok(out)
}
