//! Test 6: time-step convergence. The rod of test 3 (ψ = 90°, 5 cm/s) dragged at the default
//! time step and at half of it; criterion: the drag changes by under 2 %, allowing two standard
//! errors of the pair's noise (the thesis gives no step criterion; the 2 % is ours).

use super::packing::glass_bed;
use super::rod_drag::rod_drag;
use super::Progress;
use super::{cells, Options, Outcome, Table};
use sandswim_dem::bed::Packing;
use sandswim_dem::media::Medium;

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 6, name: "time-step convergence".into(), ..Default::default() };
    let bed = glass_bed(opts, Packing::Loose, progress)?;
    let dt = Medium::glass_3mm().default_dt();
    let mut table = Table {
        name: "time-step".into(),
        columns: ["dt_s", "drag_n", "drag_se_n", "lift_n", "steps", "wall_s"].map(String::from).to_vec(),
        rows: Vec::new(),
    };
    let mut drags: Vec<(f64, f64)> = Vec::new();
    // The drag at dt is test 3's (kept when that test has run: the suite runs 6 after 3).
    let steps = [dt, dt / 2.0];
    let drags_at = super::par_each(&steps, progress, |&step, progress| rod_drag(opts, &bed, 90.0, 0.05, step, progress))?;
    for (step, d) in steps.into_iter().zip(drags_at) {
        progress(&format!("rod at dt = {step:.1e} s: drag {:.4} N", d.drag));
        let mut row = vec![format!("{step:.2e}")];
        row.extend(cells(&[d.drag, d.drag_se, d.lift]));
        row.extend([d.steps.to_string(), format!("{:.1}", d.wall_s)]);
        table.rows.push(row);
        out.particles = out.particles.max(d.particles);
        if step < dt {
            out.steps += d.steps;
            out.wall_s += d.wall_s;
        }
        drags.push((d.drag, d.drag_se));
    }
    let (ok, change, allow) = super::rod_drag::within(drags[1].0, drags[1].1, drags[0].0, drags[0].1, 0.02);
    out.check(
        ok,
        format!(
            "halving dt ({dt:.0e} → {:.0e} s) changes the drag by {:.2} % (< 2 %; the noise allows {:.1} %)",
            dt / 2.0,
            100.0 * change,
            100.0 * allow
        ),
    );
    out.tables.push(table);
    Ok(out)
}
