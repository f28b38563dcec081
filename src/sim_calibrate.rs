//! `sandswim sim calibrate-rft --medium M [--quick] [--mu-pp X] [--mu-pb Y] --out DIR`: the RFT
//! force law of a medium from DEM drags of a body element (`sandswim_experiments::rft_calibration`):
//! `DIR/rft-M.toml` (the law, for scenes: its table and the smooth law fitted to it, with the
//! fit's parameters and residuals), `DIR/rft-M.csv` (the drags), `DIR/rft-M.svg` (the law
//! against ψ); with frictions other than the medium's, `rft-M-muppX-mupbY.*`. The bed and each
//! drag are kept in DIR (`beds/`, `trials/`), so a killed run resumes.

use sandswim_core::atomic_file::write_bytes_atomic;
use sandswim_dem::contact::Tangential;
use sandswim_experiments::rft_calibration::{calibrate, friction_tag, setup};
use sandswim_experiments::validation::Options;
use sandswim_sim::rft::force_law::{ForceLaw, LawFit};
use std::path::Path;

#[allow(clippy::too_many_arguments)]
pub fn calibrate_rft(
    medium_name: &str,
    quick: bool,
    mu_pp: Option<f64>,
    mu_pb: Option<f64>,
    friction: Tangential,
    angles: Option<Vec<f64>>,
    out: &Path,
    quiet: bool,
) -> anyhow::Result<()> {
    let mut s = setup(medium_name, quick).map_err(anyhow::Error::msg)?;
    let angles_arg =
        angles.as_ref().map(|a| format!(" --angles {}", a.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","))).unwrap_or_default();
    if let Some(a) = angles {
        anyhow::ensure!(
            a.len() >= 2 && a[0] == 0.0 && a[a.len() - 1] == 90.0 && a.windows(2).all(|w| w[1] > w[0]),
            "--angles {a:?}: angles rising from 0 to 90 (degrees) are expected"
        );
        s.angles_deg = a;
    }
    for (what, mu) in [("--mu-pp", mu_pp), ("--mu-pb", mu_pb)] {
        if let Some(mu) = mu {
            anyhow::ensure!(mu.is_finite() && (0.0..=2.0).contains(&mu), "{what} {mu}: a friction coefficient between 0 and 2 is expected");
        }
    }
    if let Some(mu) = mu_pp {
        s.medium.particle_particle.mu = mu;
    }
    if let Some(mu) = mu_pb {
        s.medium.particle_body.mu = mu;
    }
    s.medium.set_tangential(friction);
    // Files named after the frictions when they are not the medium's own, as its bed and drags.
    let medium = format!("{medium_name}{}", friction_tag(&s.medium));
    let medium = medium.as_str();
    let opts = Options { quick, dir: out.to_path_buf(), stop_after: None, seed: sandswim_experiments::validation::SEED };
    let bar = indicatif::ProgressBar::new_spinner();
    if quiet {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let frictions: String = [("--mu-pp", mu_pp), ("--mu-pb", mu_pb)].iter().filter_map(|(w, m)| m.map(|m| format!(" {w} {m}"))).collect();
    let command = format!(
        "sandswim sim calibrate-rft --medium {medium_name}{}{frictions}{angles_arg}{}",
        if quick { " --quick" } else { "" },
        if friction == Tangential::default() { String::new() } else { format!(" --friction {}", friction.name()) }
    );
    let c = calibrate(&opts, &s, &command, &mut |m| bar.set_message(m.to_owned())).map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    write_bytes_atomic(&out.join(format!("rft-{medium}.toml")), toml::to_string(&c.law)?.as_bytes())?;
    let mut table = csv::Writer::from_writer(Vec::new());
    table.write_record(["psi_deg", "drag_n", "side_n", "ends_drag_n", "perp_n_per_m", "par_n_per_m"])?;
    for r in &c.rows {
        let cells = [
            r[0].to_string(),
            format!("{:.5}", r[1]),
            format!("{:.5}", r[2]),
            format!("{:.5}", r[3]),
            format!("{:.4}", r[4]),
            format!("{:.4}", r[5]),
        ];
        table.write_record(&cells)?;
    }
    let csv = table.into_inner()?;
    write_bytes_atomic(&out.join(format!("rft-{medium}.csv")), &csv)?;
    let mut series = vec![
        ("across (perp), DEM".to_string(), c.rows.iter().map(|r| (r[0], r[4])).collect()),
        ("along (par), DEM".to_string(), c.rows.iter().map(|r| (r[0], r[5])).collect()),
    ];
    if c.law.fit.is_some() {
        series.extend(law_curves(&c.law, "across, fitted", "along, fitted"));
    }
    let title = format!(
        "RFT force law, {medium}: {:.0} × {:.0} mm element, {:.0} mm deep, 5 cm/s",
        1e3 * s.element[0],
        1e3 * s.element[1],
        1e3 * s.depth
    );
    write_bytes_atomic(
        &out.join(format!("rft-{medium}.svg")),
        sandswim_reports::charts::lines::lines_svg(&title, "ψ (degrees)", "force per length (N/m)", &series)?.as_bytes(),
    )?;
    for r in &c.rows {
        println!("ψ = {:>5.1}°: perp {:>8.2} N/m, par {:>8.2} N/m (sides; the end faces {:.3} N)", r[0], r[4], r[5], r[3]);
    }
    if let Some(f) = &c.law.fit {
        println!("{}", describe_fit(f));
    }
    println!(
        "calibrated {medium} ({} grains, {} steps, {:.0} s): {}",
        c.particles,
        c.steps,
        c.wall_s,
        out.join(format!("rft-{medium}.toml")).display()
    );
    Ok(())
}

/// The fit's parameters and residuals in a line.
fn describe_fit(f: &LawFit) -> String {
    format!(
        "fitted: perp = {:.3} sin β₀ with tan β₀ = {:.3} sin ψ (rms {:.3} N/m); par = {:.3} cos ψ + {:.3} (1 − sin ψ) (rms {:.3} N/m); worst point {:.1} % of the largest force",
        f.c_s_n_per_m,
        f.gamma,
        f.perp_rms_n_per_m,
        f.c_f_n_per_m,
        f.c_l_n_per_m,
        f.par_rms_n_per_m,
        100.0 * f.worst_relative
    )
}

/// `sandswim sim fit-rft LAW [--out FILE]`: the smooth law fitted to LAW's table, written with
/// the law (atomically) to `out`.
pub fn fit_rft(law: &Path, out: &Path) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(law).map_err(|e| anyhow::anyhow!("{}: cannot read the force law: {e}", law.display()))?;
    let fitted = ForceLaw::from_toml(&text, &law.display().to_string())?.fitted()?;
    write_bytes_atomic(out, toml::to_string(&fitted)?.as_bytes())?;
    if let Some(f) = &fitted.fit {
        println!("{}", describe_fit(f));
    }
    println!("wrote {}", out.display());
    Ok(())
}

/// `sandswim sim swim-law RUN… --law LONE [--bins N] --out FILE`: the drags the segments of DEM
/// swims felt ([`sandswim_sim::rft::swim_drags`]), binned by ψ, the smooth law fitted to them
/// written to FILE with its bins (FILE.csv) and a figure against the lone element's (FILE.svg).
pub fn swim_law(runs: &[std::path::PathBuf], lone_path: &Path, bins: usize, out: &Path) -> anyhow::Result<()> {
    use sandswim_sim::dem_tier::segment_drag::from_csv;
    use sandswim_sim::rft::swim_drags;
    anyhow::ensure!((3..=90).contains(&bins), "--bins {bins}: between 3 and 90 bins of ψ are expected");
    let text =
        std::fs::read_to_string(lone_path).map_err(|e| anyhow::anyhow!("{}: cannot read the force law: {e}", lone_path.display()))?;
    let lone = ForceLaw::from_toml(&text, &lone_path.display().to_string())?;
    let mut files = Vec::new();
    for run in runs {
        anyhow::ensure!(run.is_dir(), "{}: not a folder (a DEM run of `sandswim simulate` expected)", run.display());
        files.extend(crate::file_search::files_named(run, "segments.csv")?);
    }
    files.sort();
    files.dedup();
    anyhow::ensure!(
        !files.is_empty(),
        "no segments.csv under {} (DEM runs record their segments' drags there; runs made before this version do not)",
        runs.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    let mut samples = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?;
        let records = from_csv(&text, &f.display().to_string()).map_err(anyhow::Error::msg)?;
        let s = swim_drags::samples(&records);
        anyhow::ensure!(!s.is_empty(), "{}: no segment moving in its steady cycles", f.display());
        samples.extend(s);
    }
    let binned = swim_drags::bins(&samples, bins);
    let command = format!(
        "sandswim sim swim-law {} --law {} --bins {bins}",
        runs.iter().map(|r| r.display().to_string()).collect::<Vec<_>>().join(" "),
        lone_path.display()
    );
    let law = swim_drags::law_from_bins(&lone, &binned, 90.0 / bins as f64, &command)?;
    write_bytes_atomic(out, toml::to_string(&law)?.as_bytes())?;
    let mut table = csv::Writer::from_writer(Vec::new());
    table.write_record([
        "psi_deg",
        "count",
        "perp_n_per_m",
        "perp_se",
        "par_n_per_m",
        "par_se",
        "lone_perp_n_per_m",
        "lone_par_n_per_m",
    ])?;
    println!(
        "{} samples from {} run(s); the swim's drags against the lone element's ({}):",
        samples.len(),
        files.len(),
        lone_path.display()
    );
    for b in &binned {
        let (lp, lq) = lone.at(b.psi_deg.to_radians());
        table.write_record([
            format!("{:.2}", b.psi_deg),
            b.count.to_string(),
            format!("{:.4}", b.perp),
            format!("{:.4}", b.perp_se),
            format!("{:.4}", b.par),
            format!("{:.4}", b.par_se),
            format!("{lp:.4}"),
            format!("{lq:.4}"),
        ])?;
        println!(
            "ψ = {:>5.1}° ({:>5} samples): perp {:>6.2} ± {:.2} N/m (lone {:>6.2}), par {:>5.2} ± {:.2} N/m (lone {:>5.2})",
            b.psi_deg, b.count, b.perp, b.perp_se, lp, b.par, b.par_se, lq
        );
    }
    write_bytes_atomic(&out.with_extension("csv"), &table.into_inner()?)?;
    let mut series = vec![
        ("across, the swim's bins".to_string(), binned.iter().map(|b| (b.psi_deg, b.perp)).collect()),
        ("along, the swim's bins".to_string(), binned.iter().map(|b| (b.psi_deg, b.par)).collect()),
    ];
    series.extend(law_curves(&law, "across, fitted to the swim", "along, fitted to the swim"));
    series.extend(law_curves(&lone, "across, the lone element", "along, the lone element"));
    let title = format!("RFT force law in a swimming body, {}: {} samples", law.medium, samples.len());
    write_bytes_atomic(
        &out.with_extension("svg"),
        sandswim_reports::charts::lines::lines_svg(&title, "ψ (degrees)", "force per length (N/m)", &series)?.as_bytes(),
    )?;
    if let Some(f) = &law.fit {
        println!("{}", describe_fit(f));
    }
    println!("wrote {}", out.display());
    Ok(())
}

/// A law's two curves against ψ (0–90° every 2°), across and along, named for a figure.
fn law_curves(law: &ForceLaw, across: &str, along: &str) -> [(String, Vec<(f64, f64)>); 2] {
    let at: Vec<(f64, (f64, f64))> = (0..=45).map(|i| 2.0 * i as f64).map(|d| (d, law.at(d.to_radians()))).collect();
    [
        (across.to_string(), at.iter().map(|&(d, (perp, _))| (d, perp)).collect()),
        (along.to_string(), at.iter().map(|&(d, (_, par))| (d, par)).collect()),
    ]
}
