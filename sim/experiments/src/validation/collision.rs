//! Test 1: binary collisions. Two equal grains meet head on at 0.1–2 m/s; the engine's scheme
//! (velocity Verlet, half-step velocity in the damping) against classical Runge–Kutta at 20 000
//! steps per contact ([`sandswim_dem::binary_collision`]). Criterion: restitution and contact
//! duration within 0.5 % at a time step of a fiftieth of the fastest contact; the errors at the
//! time step the other tests use are reported beside them.

use super::{Figure, Options, Outcome, Series, Table};
use sandswim_dem::binary_collision::{integrate, reference};
use sandswim_dem::media::Medium;

pub const SPEEDS: [f64; 6] = [0.1, 0.2, 0.5, 1.0, 1.5, 2.0];

pub fn run(_opts: &Options) -> Outcome {
    let started = std::time::Instant::now();
    let mut out = Outcome { number: 1, name: "binary collision".into(), ..Default::default() };
    let mut table = Table {
        name: "collision".into(),
        columns: [
            "medium",
            "v0_m_s",
            "dt_s",
            "restitution",
            "restitution_ref",
            "restitution_err_pct",
            "contact_us",
            "contact_ref_us",
            "contact_err_pct",
            "restitution_err_pct_at_default_dt",
            "contact_err_pct_at_default_dt",
        ]
        .map(String::from)
        .to_vec(),
        rows: Vec::new(),
    };
    let mut fig_e = Figure {
        name: "collision-restitution".into(),
        title: "Binary collision: restitution against impact speed".into(),
        x_label: "impact speed (m/s)".into(),
        y_label: "restitution e".into(),
        series: Vec::new(),
    };
    let mut worst = (0.0f64, 0.0f64);
    for medium in [Medium::glass_3mm(), Medium::plastic_6mm()] {
        let m_eff = medium.particle_mass() / 2.0;
        let law = medium.particle_particle;
        let dt = law.contact_time(m_eff, 2.0) / 50.0;
        let (mut engine_pts, mut ref_pts) = (
            Series { label: format!("{} engine", medium.name), ..Default::default() },
            Series { label: format!("{} reference", medium.name), ..Default::default() },
        );
        for v0 in SPEEDS {
            let (got, want, coarse) =
                (integrate(&law, m_eff, v0, dt), reference(&law, m_eff, v0), integrate(&law, m_eff, v0, medium.default_dt()));
            let pct = |a: f64, b: f64| 100.0 * (a / b - 1.0);
            let (e_err, t_err) = (pct(got.restitution, want.restitution), pct(got.duration_s, want.duration_s));
            worst = (worst.0.max(e_err.abs()), worst.1.max(t_err.abs()));
            let mut row = vec![medium.name.clone(), format!("{v0}"), format!("{dt:.3e}")];
            row.extend(super::cells(&[
                got.restitution,
                want.restitution,
                e_err,
                1e6 * got.duration_s,
                1e6 * want.duration_s,
                t_err,
                pct(coarse.restitution, want.restitution),
                pct(coarse.duration_s, want.duration_s),
            ]));
            table.rows.push(row);
            engine_pts.points.push((v0, got.restitution));
            ref_pts.points.push((v0, want.restitution));
        }
        fig_e.series.push(engine_pts);
        fig_e.series.push(ref_pts);
    }
    out.check(worst.0 < 0.5, format!("restitution within 0.5 % of the reference over 0.1–2 m/s (worst {:.3} %)", worst.0));
    out.check(worst.1 < 0.5, format!("contact duration within 0.5 % of the reference (worst {:.3} %)", worst.1));
    out.tables.push(table);
    out.figures.push(fig_e);
    out.particles = 2;
    out.wall_s = started.elapsed().as_secs_f64();
    out
}
