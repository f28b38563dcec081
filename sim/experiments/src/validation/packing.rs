//! Test 2: packing fractions of the prepared beds, and the beds the other tests share.
//!
//! The glass beds (3 mm, table 1) are sized for the drag rod of test 3 at its 76.2 mm depth, the
//! plastic bed (6 mm, table 4) for the wedges of test 4 and the ball of test 5; `quick` beds are
//! a few thousand grains. Criteria: φ within 0.015 of the thesis' loose (0.58) and close (0.62)
//! states, and the close bed denser than the loose by at least 0.02.

use super::Progress;
use super::{Options, Outcome, Table};
use sandswim_dem::bed::{BedSpec, Packing};
use sandswim_dem::bed_store::BedInfo;
use sandswim_dem::media::Medium;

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

/// Test 5's bed: the full suite's ball at 3 m/s would reach the 150 mm plastic bed's floor
/// (its bottom 149 mm down there, the floor's reaction its 31 g "peak"), so it falls into the
/// same poured bed made 240 mm deep — 40 grains, the penetration's trend over 0.5–2 m/s
/// (86–137 mm, about 34 mm per m/s) carried to 3 m/s (≈ 170 mm) plus more than a ball's
/// diameter. The thesis' container was 23 grains deep (§4.2), where our 3 m/s ball would touch
/// the floor as well. (The quick suite's half-size ball stops well inside the small bed, which
/// it shares with test 4: see [`beds_of`].)
pub fn impact_spec(opts: &Options) -> BedSpec {
    BedSpec { depth: 0.24, ..plastic_spec(opts) }
}

/// A bed to prepare: the name it is kept under in `DIR/beds/`, and its spec.
pub type NamedBed = (String, BedSpec);

fn glass(opts: &Options, packing: Packing) -> NamedBed {
    (format!("glass-3mm-{}", packing.name()), glass_spec(opts, packing))
}

fn plastic(opts: &Options) -> NamedBed {
    ("plastic-6mm-poured".into(), plastic_spec(opts))
}

fn impact(opts: &Options) -> NamedBed {
    if opts.quick {
        plastic(opts)
    } else {
        ("plastic-6mm-poured-deep".into(), impact_spec(opts))
    }
}

/// The beds each test stands in: test 2 measures three, 3 and 6 drag the rod through the loose
/// glass bed, 4 the wedges through the plastic one, 5 drops its ball into [`impact_spec`]'s.
pub fn beds_of(opts: &Options, test: usize) -> Vec<NamedBed> {
    match test {
        2 => vec![glass(opts, Packing::Loose), glass(opts, Packing::Close), plastic(opts)],
        3 | 6 => vec![glass(opts, Packing::Loose)],
        4 => vec![plastic(opts)],
        5 => vec![impact(opts)],
        _ => Vec::new(),
    }
}

/// The beds of a set of tests, each once (to prepare them side by side before the tests run).
pub fn beds_of_tests(opts: &Options, tests: &[usize]) -> Vec<NamedBed> {
    let mut beds: Vec<NamedBed> = Vec::new();
    for b in tests.iter().flat_map(|&t| beds_of(opts, t)) {
        if !beds.iter().any(|k| k.0 == b.0) {
            beds.push(b);
        }
    }
    beds
}

/// A bed kept in the suite's folder, or prepared now.
pub fn bed(opts: &Options, (name, spec): &NamedBed, progress: &mut Progress) -> Result<BedInfo, crate::ExperimentError> {
    Ok(sandswim_dem::bed_store::bed(&opts.beds(), name, spec, progress)?)
}

pub fn impact_bed(opts: &Options, progress: &mut Progress) -> Result<BedInfo, crate::ExperimentError> {
    bed(opts, &impact(opts), progress)
}

pub fn glass_bed(opts: &Options, packing: Packing, progress: &mut Progress) -> Result<BedInfo, crate::ExperimentError> {
    bed(opts, &glass(opts, packing), progress)
}

pub fn plastic_bed(opts: &Options, progress: &mut Progress) -> Result<BedInfo, crate::ExperimentError> {
    bed(opts, &plastic(opts), progress)
}

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 2, name: "packing fractions".into(), ..Default::default() };
    let loose = glass_bed(opts, Packing::Loose, progress)?;
    let close = glass_bed(opts, Packing::Close, progress)?;
    let plastic = plastic_bed(opts, progress)?;
    let mut table = Table {
        name: "packing".into(),
        columns: ["bed", "grains", "phi_bulk", "surface_mm", "preparation_steps", "preparation_wall_s"].map(String::from).to_vec(),
        rows: Vec::new(),
    };
    for b in [&loose, &close, &plastic] {
        table.rows.push(vec![
            b.name.clone(),
            b.particles.to_string(),
            format!("{:.4}", b.phi),
            format!("{:.2}", 1e3 * b.surface_z),
            b.steps.to_string(),
            format!("{:.1}", b.wall_s),
        ]);
        out.particles = out.particles.max(b.particles);
        out.steps += b.steps;
        out.wall_s += b.wall_s;
    }
    out.check((loose.phi - THESIS_LOOSE).abs() <= 0.015, format!("loose glass bed φ = {:.3} within 0.015 of {THESIS_LOOSE}", loose.phi));
    out.check((close.phi - THESIS_CLOSE).abs() <= 0.015, format!("close glass bed φ = {:.3} within 0.015 of {THESIS_CLOSE}", close.phi));
    out.check(close.phi - loose.phi >= 0.02, format!("close denser than loose by ≥ 0.02 (by {:.3})", close.phi - loose.phi));
    out.check(
        (plastic.phi - THESIS_CLOSE).abs() <= 0.015,
        format!("6 mm plastic bed φ = {:.3} within 0.015 of the robot bed's {THESIS_CLOSE}", plastic.phi),
    );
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

    /// Test 5's full bed is deeper than test 4's and kept under a name of its own; the quick
    /// suite's two plastic tests share one bed; every test's beds are among test 2's or 5's.
    #[test]
    fn each_test_names_the_beds_it_stands_in() {
        let opts = |quick| Options { quick, dir: std::path::PathBuf::new(), stop_after: None, seed: 2010 };
        let full = beds_of(&opts(false), 5);
        assert_eq!(full[0].0, "plastic-6mm-poured-deep");
        assert!(full[0].1.depth > beds_of(&opts(false), 4)[0].1.depth + 0.05);
        assert_eq!(beds_of(&opts(true), 5)[0].0, beds_of(&opts(true), 4)[0].0);
        let names = |q, t| beds_of_tests(&opts(q), t).into_iter().map(|b| b.0).collect::<Vec<_>>();
        assert_eq!(names(true, &[1, 2, 3, 4, 5, 6]), ["glass-3mm-loose", "glass-3mm-close", "plastic-6mm-poured"]);
        assert_eq!(names(false, &[3, 5, 6]), ["glass-3mm-loose", "plastic-6mm-poured-deep"]);
        assert!(names(false, &[1]).is_empty());
    }
}
