//! Test 4: the thesis' group I wedge heads (Fig. 65 A, 67) dragged through 6 mm plastic: height
//! 50 mm, width 55 mm (transverse area 27.5 cm²), a flat base, a vertical trailing face and the
//! leading face at α to the direction of motion, measured at the face's lower edge — so below
//! 90° the top overhangs the base and the face looks forward and down, above 90° it is a ramp
//! (the thesis: α < 90° "pushes the media downward"; each shape reflected is 180° − α); the side
//! area fixed (mean length 60 mm); the top 40 mm below the surface (centre 65 mm), 5 cm/s.
//! Lift (up) and drag against α.
//!
//! Criteria, the thesis' sign pattern: positive lift below ~80°, none in ~80–120° (|lift| under
//! 15 % of the drag at 90° and 100°), negative above ~120°: lift > 0 at every α ≤ 60° and < 0 at
//! every α ≥ 140°. The quick suite drags half-size wedges at 40°, 90° and 140°.

use super::packing::plastic_bed;
use super::rod_drag::drag;
use super::Progress;
use super::{cells, Figure, Options, Outcome, Series, Table};
use sandswim_dem::media::Medium;
use sandswim_dem::solid::Solid;
use sandswim_dem::vec3;

pub fn angles(opts: &Options) -> Vec<f64> {
    if opts.quick {
        vec![40.0, 90.0, 140.0]
    } else {
        vec![40.0, 60.0, 90.0, 100.0, 140.0, 155.0]
    }
}

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 4, name: "wedge drag".into(), ..Default::default() };
    let bed = plastic_bed(opts, progress)?;
    let medium = Medium::plastic_6mm();
    let s = if opts.quick { 0.5 } else { 1.0 };
    let (height, width, mean_length, top_depth) = (0.05 * s, 0.055 * s, 0.06 * s, 0.04 * s);
    let (start_x, travel, steady) = if opts.quick { (0.032, 0.025, 0.01) } else { (0.09, 0.045, 0.015) };
    let mut table = Table {
        name: "wedge-drag".into(),
        columns: ["alpha_deg", "drag_n", "drag_se_n", "lift_n", "side_n", "lift_over_drag", "grains", "steps", "wall_s"]
            .map(String::from)
            .to_vec(),
        rows: Vec::new(),
    };
    let mut fig = Figure {
        name: "wedge-drag".into(),
        title: format!(
            "Wedge lift and drag against wedge angle α ({:.0} mm high, top {:.0} mm deep, 5 cm/s, 6 mm plastic)",
            1e3 * height,
            1e3 * top_depth
        ),
        x_label: "wedge angle α (degrees)".into(),
        y_label: "force (N)".into(),
        series: vec![Series { label: "drag".into(), ..Default::default() }, Series { label: "lift".into(), ..Default::default() }],
    };
    let mut results = Vec::new();
    let alphas = angles(opts);
    let drags = super::par_each(&alphas, progress, |&alpha, progress| {
        // [`Solid::wedge`] takes the angle inside the solid at the base's leading corner.
        let solid = Solid::wedge(std::f64::consts::PI - alpha.to_radians(), height, width, mean_length)?;
        drag(
            opts,
            &format!("wedge-alpha{alpha:.0}"),
            &bed,
            solid,
            vec3::IDENTITY,
            top_depth + height / 2.0,
            0.05,
            start_x,
            travel,
            steady,
            medium.particle_body,
            medium.default_dt(),
            progress,
        )
    })?;
    for (alpha, d) in alphas.into_iter().zip(drags) {
        progress(&format!("wedge α = {alpha:.0}°: drag {:.3} N, lift {:+.3} N", d.drag, d.lift));
        let mut row = cells(&[alpha, d.drag, d.drag_se, d.lift, d.side, d.lift / d.drag]);
        row.extend([d.particles.to_string(), d.steps.to_string(), format!("{:.1}", d.wall_s)]);
        table.rows.push(row);
        fig.series[0].points.push((alpha, d.drag));
        fig.series[1].points.push((alpha, d.lift));
        out.particles = out.particles.max(d.particles);
        out.steps += d.steps;
        out.wall_s += d.wall_s;
        results.push((alpha, d));
    }
    for (alpha, d) in &results {
        if *alpha <= 60.0 {
            out.check(d.lift > 0.0, format!("α = {alpha:.0}°: positive lift ({:+.3} N)", d.lift));
        } else if *alpha >= 140.0 {
            out.check(d.lift < 0.0, format!("α = {alpha:.0}°: negative lift ({:+.3} N)", d.lift));
        } else if (90.0..=100.0).contains(alpha) {
            let allow = 0.15 * d.drag + if opts.quick { 2.0 * d.lift_se } else { 0.0 };
            out.check(
                d.lift.abs() < allow,
                format!(
                    "α = {alpha:.0}°: no lift to speak of (|lift| {:.3} N < 15 % of drag {:.3} N{})",
                    d.lift.abs(),
                    d.drag,
                    if opts.quick { " + 2 SE in the quick bed" } else { "" }
                ),
            );
        }
    }
    out.tables.push(table);
    out.figures.push(fig);
    Ok(out)
}
