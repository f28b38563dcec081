//! Test 2: packing fractions of the prepared beds, and the beds the other tests share.
//!
//! The glass beds (3 mm, table 1) are sized for the drag rod of test 3 at its 76.2 mm depth, the
//! plastic bed (6 mm, table 4) for the wedges of test 4 and the ball of test 5; `quick` beds are
//! a few thousand grains. Criteria: φ within 0.015 of the thesis' loose (0.58) and close (0.62)
//! states, and the close bed denser than the loose by at least 0.02.

use super::trial::{self, BedInfo};
use super::{Options, Outcome, Table};
use crate::dem::bed::{BedSpec, Packing};
use crate::dem::media::Medium;

/// The thesis' loose and close packing fractions (§2.1.1): the targets.
pub const THESIS_LOOSE: f64 = 0.58;
pub const THESIS_CLOSE: f64 = 0.62;

/// The glass bed spec: floor and depth (m) for the full and quick suites.
pub fn glass_spec(opts: &Options, packing: Packing) -> BedSpec {
    let m = Medium::glass_3mm();
    let dt = m.default_dt();
    let (floor, depth) = if opts.quick { ([0.044, 0.036], 0.032) } else { ([0.12, 0.08], 0.105) };
    BedSpec::new(m, floor, depth, packing, dt, opts.seed)
}

/// The 6 mm plastic bed, as poured (the thesis' robot bed: "as-poured", φ 0.62 ± 0.01).
pub fn plastic_spec(opts: &Options) -> BedSpec {
    let m = Medium::plastic_6mm();
    let dt = m.default_dt();
    let (floor, depth) = if opts.quick { ([0.10, 0.08], 0.075) } else { ([0.24, 0.20], 0.15) };
    BedSpec::new(m, floor, depth, Packing::Poured, dt, opts.seed)
}

pub fn glass_bed(opts: &Options, packing: Packing, progress: &mut dyn FnMut(&str)) -> Result<BedInfo, String> {
    trial::bed(opts, &format!("glass-3mm-{}", packing.name()), &glass_spec(opts, packing), progress)
}

pub fn plastic_bed(opts: &Options, progress: &mut dyn FnMut(&str)) -> Result<BedInfo, String> {
    trial::bed(opts, "plastic-6mm-poured", &plastic_spec(opts), progress)
}

pub fn run(opts: &Options, progress: &mut dyn FnMut(&str)) -> Result<Outcome, String> {
    let mut out = Outcome { number: 2, name: "packing fractions".into(), ..Default::default() };
    let loose = glass_bed(opts, Packing::Loose, progress)?;
    let close = glass_bed(opts, Packing::Close, progress)?;
    let plastic = plastic_bed(opts, progress)?;
    let mut table = Table { name: "packing".into(), columns: ["bed", "grains", "phi_bulk", "surface_mm", "preparation_steps", "preparation_wall_s"].map(String::from).to_vec(), rows: Vec::new() };
    for b in [&loose, &close, &plastic] {
        table.rows.push(vec![b.name.clone(), b.particles.to_string(), format!("{:.4}", b.phi), format!("{:.2}", 1e3 * b.surface_z), b.steps.to_string(), format!("{:.1}", b.wall_s)]);
        out.particles = out.particles.max(b.particles);
        out.steps += b.steps;
        out.wall_s += b.wall_s;
    }
    out.check((loose.phi - THESIS_LOOSE).abs() <= 0.015, format!("loose glass bed φ = {:.3} within 0.015 of {THESIS_LOOSE}", loose.phi));
    out.check((close.phi - THESIS_CLOSE).abs() <= 0.015, format!("close glass bed φ = {:.3} within 0.015 of {THESIS_CLOSE}", close.phi));
    out.check(close.phi - loose.phi >= 0.02, format!("close denser than loose by ≥ 0.02 (by {:.3})", close.phi - loose.phi));
    out.check((plastic.phi - THESIS_CLOSE).abs() <= 0.015, format!("6 mm plastic bed φ = {:.3} within 0.015 of the robot bed's {THESIS_CLOSE}", plastic.phi));
    out.tables.push(table);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--seed` reaches every bed of the suite (so a bed kept under another seed is prepared
    /// again, its spec's text differing).
    #[test]
    fn the_suite_s_seed_reaches_its_beds() {
        let opts = |seed| Options { quick: true, dir: std::path::PathBuf::new(), stop_after: None, seed };
        for packing in [Packing::Loose, Packing::Close] {
            assert_eq!(glass_spec(&opts(super::super::SEED), packing).seed, 2010);
            assert_eq!(glass_spec(&opts(7), packing).seed, 7);
            assert_ne!(format!("{:?}", glass_spec(&opts(7), packing)), format!("{:?}", glass_spec(&opts(2010), packing)));
        }
        assert_eq!(plastic_spec(&opts(7)).seed, 7);
    }
}
