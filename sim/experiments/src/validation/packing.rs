//! Test 2: packing fractions of the prepared beds, and the beds the other tests share.
//!
//! The glass beds (3 mm, table 1) are sized for the drag rod of test 3 at its 76.2 mm depth, the
//! plastic bed (6 mm, table 4) for the wedges of test 4 and the ball of test 5; `quick` beds are
//! a few thousand grains. The targets say what the thesis says: its loose 0.58 and close 0.62
//! (§2.1.1) are its 0.3 mm glass experiment, prepared by air fluidisation, and it gives no φ for
//! its simulated 3 mm beds. So the loose glass bed is judged against the random loose packing of
//! frictional spheres at the medium's μ (0.60–0.61 at μ = 0.1 in the jamming literature: below
//! it such spheres, without rolling resistance, do not hold), the close bed as at least the
//! thesis' 0.62, the close as the denser of the two, and the poured 6 mm plastic bed against the
//! thesis' robot bed (as poured, φ 0.62 ± 0.01, §4.1). Each allows two standard errors of the
//! bed's own φ (from eight columns of it, `sandswim_dem::bed::packing_fraction_se`): about
//! ±0.001 for a full bed, ±0.006–0.014 for a quick one.

use super::Progress;
use super::{Options, Outcome, Table};
use sandswim_dem::bed::{BedSpec, Packing};
use sandswim_dem::bed_store::BedInfo;
use sandswim_dem::media::Medium;

/// The random loose packing of frictional spheres at μ = 0.1 (the 3 mm glass medium's
/// grain–grain friction), from the jamming literature (Silbert 2010, Soft Matter 6, 2918;
/// Farrell, Martini & Menon 2010, Soft Matter 6, 2925): the loose bed's target range.
pub const RLP_AT_MU_0_1: (f64, f64) = (0.60, 0.61);
/// The thesis' close packing fraction (§2.1.1, its 0.3 mm glass): the close bed's least.
pub const THESIS_CLOSE: f64 = 0.62;
/// The thesis' robot bed, 6 mm plastic as poured: φ 0.62 ± 0.01 (§4.1).
pub const THESIS_POURED: (f64, f64) = (0.62, 0.01);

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

/// A bed's φ standard error (every bed the suite prepares has one).
fn se(b: &BedInfo) -> f64 {
    b.phi_se.unwrap_or(0.0)
}

pub fn run(opts: &Options, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let mut out = Outcome { number: 2, name: "packing fractions".into(), ..Default::default() };
    let loose = glass_bed(opts, Packing::Loose, progress)?;
    let close = glass_bed(opts, Packing::Close, progress)?;
    let plastic = plastic_bed(opts, progress)?;
    let mut table = Table {
        name: "packing".into(),
        columns: ["bed", "grains", "phi_bulk", "phi_se", "surface_mm", "preparation_steps", "preparation_wall_s"]
            .map(String::from)
            .to_vec(),
        rows: Vec::new(),
    };
    for b in [&loose, &close, &plastic] {
        table.rows.push(vec![
            b.name.clone(),
            b.particles.to_string(),
            format!("{:.4}", b.phi),
            format!("{:.4}", se(b)),
            format!("{:.2}", 1e3 * b.surface_z),
            b.steps.to_string(),
            format!("{:.1}", b.wall_s),
        ]);
        out.particles = out.particles.max(b.particles);
        out.steps += b.steps;
        out.wall_s += b.wall_s;
    }
    let mu = Medium::glass_3mm().particle_particle.mu;
    let (rlp_lo, rlp_hi) = RLP_AT_MU_0_1;
    let (l, c, p) = (2.0 * se(&loose), 2.0 * se(&close), 2.0 * se(&plastic));
    out.check(
        loose.phi >= rlp_lo - l && loose.phi <= rlp_hi + l,
        format!(
            "loose glass bed φ = {:.3} ± {:.3} within the random loose packing of frictional spheres at μ = {mu} ({rlp_lo}–{rlp_hi}; ± 2 SE)",
            loose.phi,
            se(&loose)
        ),
    );
    out.check(
        close.phi >= THESIS_CLOSE - c,
        format!("close glass bed φ = {:.3} ± {:.3} at least the thesis' {THESIS_CLOSE} (less 2 SE)", close.phi, se(&close)),
    );
    let (diff, diff_se) = (close.phi - loose.phi, (se(&loose).powi(2) + se(&close).powi(2)).sqrt());
    out.check(diff > -2.0 * diff_se, format!("close not looser than loose: denser by {diff:.3} ± {diff_se:.3} (not under −2 SE)"));
    let (poured, tol) = THESIS_POURED;
    out.check(
        (plastic.phi - poured).abs() <= tol + p,
        format!("6 mm plastic bed φ = {:.3} ± {:.3} within the robot bed's {poured} ± {tol} (and 2 SE)", plastic.phi, se(&plastic)),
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
