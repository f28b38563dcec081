//! `sandswim compare SIM_OUT MEASURED_OUT [--by medium,packing]`: simulated runs beside measured
//! ones. Both folders are `sandswim process` outputs (one `RUN/summary.json` per run); the
//! accepted runs of each are grouped by the metadata keys `--by` (from each run's run.toml —
//! a simulated run's carries its scene's medium, packing, gait and sweep values), and each group
//! found on both sides gets one line: runs on each side, and for η (the runs' mean and the slope
//! of v_x/λ against f), A/λ, f and the speed in body lengths per second, the simulated and
//! measured means and their difference. Groups on one side only are listed as unmatched. The
//! table is printed and written to `--out` (default SIM_OUT/compare.csv), with a page beside it
//! (compare.html: the table, and simulated against measured η, A/λ and f with SEs, compare.svg).
//!
//! `--match amplitude_to_wavelength=0.02,frequency_hz=0.5` also holds runs to kinematics: a run
//! takes part only when the other side has a run of the same group within every tolerance (a
//! fitted quantity of `summary.csv`, or a numeric metadata key); the runs left out are listed.

use crate::groups::{groups, Group};
use sandswim_reports::{read_row_json, SummaryRow};
use std::path::Path;

/// The processed rows in `dir` (its `*/summary.json`), or an error naming the folder.
pub fn read_rows(dir: &Path) -> anyhow::Result<Vec<SummaryRow>> {
    std::fs::read_dir(dir).map_err(|e| anyhow::anyhow!("{}: {e} (expected a `sandswim process` output folder)", dir.display()))?;
    // Runs sit at any depth (a scene's views are RUN/VIEW).
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).map_err(|e| anyhow::anyhow!("{}: {e}", d.display()))?.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n == "summary.json") {
                found.push(p);
            }
        }
    }
    found.sort();
    let mut rows: Vec<SummaryRow> = Vec::new();
    for path in found {
        rows.push(
            read_row_json(&path)
                .ok_or_else(|| anyhow::anyhow!("{}: not a run summary (expected the JSON `sandswim process` writes)", path.display()))?,
        );
    }
    anyhow::ensure!(
        !rows.is_empty(),
        "{}: no processed runs (expected RUN/summary.json files, as `sandswim process --out {}` writes)",
        dir.display(),
        dir.display()
    );
    Ok(rows)
}

/// A run's value of `key`: a fitted quantity of its kinematics, else a numeric metadata value.
pub fn quantity(r: &SummaryRow, key: &str) -> Option<f64> {
    let fitted = r.kinematics.columns().into_iter().find(|(name, _)| *name == key).map(|(_, v)| v.value);
    let v = match (key, fitted) {
        (_, Some(v)) => v,
        ("body_length_mm", None) => r.body_length_mm,
        _ => r.metadata.get(key).and_then(|v| v.trim().parse().ok()),
    };
    v.filter(|x: &f64| x.is_finite())
}

/// Parses `--match`: `key=tolerance` pairs.
pub fn parse_match(pairs: &[String]) -> anyhow::Result<Vec<(String, f64)>> {
    pairs
        .iter()
        .map(|p| {
            let (k, t) = p.split_once('=').ok_or_else(|| anyhow::anyhow!("--match {p}: expected KEY=TOLERANCE, e.g. frequency_hz=0.5"))?;
            let tol: f64 = t.trim().parse().map_err(|_| anyhow::anyhow!("--match {p}: `{t}` is not a number"))?;
            anyhow::ensure!(tol >= 0.0 && tol.is_finite(), "--match {p}: the tolerance must be a number ≥ 0");
            Ok((k.trim().to_string(), tol))
        })
        .collect()
}

/// The rows of each side that have a partner on the other — same values of `keys`, and within
/// every tolerance of `tolerances` — and the names of those that have none (side, run, why).
pub fn matched_rows(
    sim: &[SummaryRow],
    measured: &[SummaryRow],
    keys: &[String],
    tolerances: &[(String, f64)],
) -> (Vec<SummaryRow>, Vec<SummaryRow>, Vec<(&'static str, String)>) {
    let group = |r: &SummaryRow| keys.iter().map(|k| r.metadata.get(k).cloned().unwrap_or_default()).collect::<Vec<_>>();
    let near = |a: &SummaryRow, b: &SummaryRow| {
        group(a) == group(b)
            && tolerances.iter().all(|(k, tol)| matches!((quantity(a, k), quantity(b, k)), (Some(x), Some(y)) if (x - y).abs() <= *tol))
    };
    let ok = |r: &&SummaryRow| r.status == sandswim_reports::RunStatus::Ok;
    let mut unmatched = Vec::new();
    let mut keep = |side: &'static str, mine: &[SummaryRow], theirs: &[SummaryRow]| -> Vec<SummaryRow> {
        let mut kept = Vec::new();
        for r in mine.iter().filter(ok) {
            if theirs.iter().filter(ok).any(|o| near(r, o)) {
                kept.push(r.clone());
            } else {
                let at: Vec<String> =
                    tolerances.iter().map(|(k, _)| format!("{k} {}", quantity(r, k).map_or("—".into(), |v| format!("{v:.4}")))).collect();
                unmatched.push((side, format!("{} ({})", r.run, at.join(", "))));
            }
        }
        kept
    };
    let (s, m) = (keep("simulated", sim, measured), keep("measured", measured, sim));
    (s, m, unmatched)
}

/// The compared quantities of a group: (column name, value).
fn quantities(g: &Group) -> [(&'static str, f64); 5] {
    let s = &g.stats;
    let mean_eta = g.etas.iter().sum::<f64>() / g.etas.len().max(1) as f64;
    [
        ("eta_mean", mean_eta),
        ("eta_slope", s.eta_slope),
        ("amplitude_to_wavelength", s.amplitude_to_wavelength_mean),
        ("frequency_hz", s.frequency_hz_mean),
        ("forward_speed_bl_s", s.forward_speed_bl_s_mean),
    ]
}

/// The standard errors of η's slope and of the means of A/λ and f (SD/√N), in the chart's order.
fn standard_errors(g: &Group) -> [f64; 3] {
    let s = &g.stats;
    let n = (s.n.max(1) as f64).sqrt();
    [s.eta_slope_se, s.amplitude_to_wavelength_sd / n, s.frequency_hz_sd / n]
}

/// One line of the comparison: the group's key, runs on each side, and per quantity
/// (simulated, measured); the SEs of η's slope, A/λ and f on each side.
pub struct Line {
    pub key: Vec<String>,
    pub runs: (usize, usize),
    pub values: Vec<(&'static str, f64, f64)>,
    pub se: ([f64; 3], [f64; 3]),
}

/// Lines up the groups of `sim` and `measured` by `keys`; returns the matched lines and the
/// keys of the groups found on one side only (side, key).
pub fn line_up(sim: &[SummaryRow], measured: &[SummaryRow], keys: &[String]) -> (Vec<Line>, Vec<(&'static str, Vec<String>)>) {
    let (a, b) = (groups(sim, keys), groups(measured, keys));
    let mut lines = Vec::new();
    let mut unmatched = Vec::new();
    for g in &a {
        match b.iter().find(|h| h.key == g.key) {
            Some(h) => lines.push(Line {
                key: g.key.clone(),
                runs: (g.etas.len(), h.etas.len()),
                values: quantities(g).iter().zip(quantities(h).iter()).map(|(x, y)| (x.0, x.1, y.1)).collect(),
                se: (standard_errors(g), standard_errors(h)),
            }),
            None => unmatched.push(("simulated", g.key.clone())),
        }
    }
    for h in b.iter().filter(|h| !a.iter().any(|g| g.key == h.key)) {
        unmatched.push(("measured", h.key.clone()));
    }
    (lines, unmatched)
}

pub fn compare(
    sim_out: &Path,
    measured_out: &Path,
    keys: &[String],
    tolerances: &[(String, f64)],
    out: Option<&Path>,
) -> anyhow::Result<i32> {
    anyhow::ensure!(!keys.is_empty(), "--by needs at least one metadata key");
    let (mut sim, mut measured) = (read_rows(sim_out)?, read_rows(measured_out)?);
    let mut unmatched_runs = Vec::new();
    if !tolerances.is_empty() {
        let (s, m, u) = matched_rows(&sim, &measured, keys, tolerances);
        (sim, measured, unmatched_runs) = (s, m, u);
    }
    let (lines, unmatched) = line_up(&sim, &measured, keys);
    let num = |v: f64| if v.is_finite() { format!("{v:.4}") } else { String::new() };
    let mut header: Vec<String> = keys.to_vec();
    header.extend(["sim_runs".into(), "measured_runs".into()]);
    if let Some(l) = lines.first() {
        for (name, _, _) in &l.values {
            header.extend([format!("{name}_sim"), format!("{name}_measured"), format!("{name}_diff")]);
        }
    }
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(&header)?;
    let mut table: Vec<Vec<String>> = Vec::new();
    println!("{} simulated and {} measured runs, grouped by {}", sim.len(), measured.len(), keys.join(", "));
    for l in &lines {
        let mut cells: Vec<String> = l.key.clone();
        cells.extend([l.runs.0.to_string(), l.runs.1.to_string()]);
        let mut text = format!("{} ({} sim, {} measured):", l.key.join(" / "), l.runs.0, l.runs.1);
        for (name, s, m) in &l.values {
            cells.extend([num(*s), num(*m), num(s - m)]);
            text.push_str(&format!(" {name} {} vs {} ({:+.3})", num(*s), num(*m), s - m));
        }
        csv.write_record(&cells)?;
        table.push(cells);
        println!("  {text}");
    }
    for (side, key) in &unmatched {
        println!("  unmatched ({side} only): {}", key.join(" / "));
    }
    for (side, run) in &unmatched_runs {
        println!("  unmatched {side} run, no partner within --match: {run}");
    }
    let path = out.map(Path::to_path_buf).unwrap_or_else(|| sim_out.join("compare.csv"));
    sandswim_core::atomic_file::write_bytes_atomic(&path, &csv.into_inner()?)?;
    // The page beside the table: the table, and simulated against measured η (slope), A/λ and
    // f per group with their SEs.
    let page = path.with_extension("html");
    let figure = path.with_extension("svg");
    let strips: Vec<sandswim_reports::charts::strip::StripGroup> = lines
        .iter()
        .flat_map(|l| {
            let at = |name: &str| l.values.iter().find(|v| v.0 == name).map(|v| (v.1, v.2)).unwrap_or((f64::NAN, f64::NAN));
            let (eta, al, f) = (at("eta_slope"), at("amplitude_to_wavelength"), at("frequency_hz"));
            let key = l.key.join(", ");
            [
                sandswim_reports::charts::strip::StripGroup {
                    label: format!("{key}: sim"),
                    values: vec![vec![(eta.0, l.se.0[0])], vec![(al.0, l.se.0[1])], vec![(f.0, l.se.0[2])]],
                },
                sandswim_reports::charts::strip::StripGroup {
                    label: format!("{key}: measured"),
                    values: vec![vec![(eta.1, l.se.1[0])], vec![(al.1, l.se.1[1])], vec![(f.1, l.se.1[2])]],
                },
            ]
        })
        .collect();
    let drew = if strips.is_empty() {
        false
    } else {
        let svg = sandswim_reports::charts::strip::strip_svg(
            "simulated against measured (± SE)",
            &["η (slope of v_x/λ against f)", "A/λ", "f (Hz)"],
            &strips,
        )
        .map_err(anyhow::Error::msg)?;
        sandswim_reports::charts::png::write_figure(&figure, &svg).map_err(anyhow::Error::msg)?;
        true
    };
    let mut intro = format!(
        "{} simulated runs ({}) and {} measured ({}), grouped by {}; {} matched group(s), {} unmatched.",
        sim.len(),
        sim_out.display(),
        measured.len(),
        measured_out.display(),
        keys.join(", "),
        lines.len(),
        unmatched.len()
    );
    if !tolerances.is_empty() {
        let tol: Vec<String> = tolerances.iter().map(|(k, t)| format!("{k} within {t}")).collect();
        intro.push_str(&format!(" Runs matched by kinematics too ({}); without a partner:", tol.join(", ")));
        for (side, run) in &unmatched_runs {
            intro.push_str(&format!(" {side} {run};"));
        }
        if unmatched_runs.is_empty() {
            intro.push_str(" none.");
        }
    }
    sandswim_reports::html_report::write_table_page(
        &page,
        "sandswim compare",
        &intro,
        &header,
        &table,
        drew.then(|| figure.file_name().map(|n| n.to_string_lossy().into_owned())).flatten().as_deref(),
    )
    .map_err(anyhow::Error::msg)?;
    println!(
        "compare: {} matched group(s), {} unmatched; table in {}, page {}",
        lines.len(),
        unmatched.len(),
        path.display(),
        page.display()
    );
    Ok(if lines.is_empty() { 1 } else { 0 })
}
