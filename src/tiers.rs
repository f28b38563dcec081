//! `sandswim tiers RFT_OUT DEM_OUT [--out FILE]`: the cheap tier against the full one on the same
//! scenes. Reads the `reproduction.csv` of a `reproduce --tier rft` and a `reproduce --tier dem`
//! (or the run folders of a `simulate` of each tier's scenes), pairs their runs by scene (the
//! name without its `-rft`/`-dem`) and sweep point, and writes
//! each pair's η, bl/cycle and cost with the RFT's difference from the DEM, and whether the RFT
//! agrees (η within [`AGREES_WITHIN`]). That table (shipped as `media/tier-agreement.csv`) is
//! what a scene's `tier = "auto"` reads ([`sandswim_sim::tier_choice`]).

use anyhow::Context;
use sandswim_sim::tier_choice::{AgreementRow, AGREES_WITHIN};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// A tier's runs as rows by column name: its `reproduction.csv` when it has one (a `reproduce`
/// output), else every run folder under it (a `simulate` output: each run's truth.json and the
/// metadata of its run.toml; one view per scene and sweep point).
fn read_runs(dir: &Path) -> anyhow::Result<Vec<BTreeMap<String, String>>> {
    if dir.join("reproduction.csv").is_file() {
        return read_reproduction(dir);
    }
    let truths = crate::file_search::files_named(dir, "truth.json")?;
    anyhow::ensure!(
        !truths.is_empty(),
        "{}: neither a reproduction.csv nor run folders with truth.json (a `sandswim reproduce` or `sandswim simulate` output expected)",
        dir.display()
    );
    let mut rows: Vec<BTreeMap<String, String>> = Vec::new();
    for truth_path in truths {
        let run = truth_path.parent().unwrap_or(dir);
        let truth: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&truth_path)?).with_context(|| format!("{}: not JSON", truth_path.display()))?;
        let meta_path = run.join("run.toml");
        let meta: toml::Table = std::fs::read_to_string(&meta_path)
            .with_context(|| format!("{}: missing beside truth.json", meta_path.display()))?
            .parse()
            .with_context(|| format!("{}: not TOML", meta_path.display()))?;
        let text = |k: &str| meta.get(k).and_then(|v| v.as_str()).unwrap_or("").to_string();
        let n = |k: &str| truth[k].as_f64().map(|x| x.to_string()).unwrap_or_default();
        let mut row = BTreeMap::new();
        row.insert("scene".into(), text("scene"));
        row.insert("label".into(), text("trial"));
        row.insert("tier".into(), truth["tier"].as_str().unwrap_or("").to_string());
        row.insert("body".into(), text("subject").trim_start_matches("sim:").to_string());
        row.insert("medium".into(), text("medium"));
        // Truths before the count was written: a segments sweep's point, else the body's own.
        let segments = truth["segments"]
            .as_u64()
            .map(|n| n.to_string())
            .or_else(|| meta.get("sweep.segments").and_then(|v| v.as_str()).map(str::to_string));
        let body_default =
            || sandswim_sim::body::BodyKind::parse(&row["body"]).map(|b| b.default_segments().to_string()).unwrap_or_default();
        row.insert("segments".into(), segments.unwrap_or_else(body_default));
        for k in
            ["amplitude_to_wavelength", "periods_on_body", "wave_efficiency", "forward_speed_bl_per_cycle", "model_wall_s", "particles"]
        {
            row.insert(k.into(), n(k));
        }
        if !rows.iter().any(|r| r["scene"] == row["scene"] && r["label"] == row["label"]) {
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The rows of a reproduction.csv by column name.
fn read_reproduction(dir: &Path) -> anyhow::Result<Vec<BTreeMap<String, String>>> {
    let need = [
        "scene",
        "label",
        "tier",
        "segments",
        "amplitude_to_wavelength",
        "periods_on_body",
        "wave_efficiency",
        "forward_speed_bl_per_cycle",
        "model_wall_s",
        "particles",
        "body",
        "medium",
    ];
    Ok(crate::reproduction_csv::read(&dir.join("reproduction.csv"), &need)?.into_iter().map(|row| row.cells).collect())
}

fn stem(scene: &str) -> &str {
    scene.strip_suffix("-rft").or_else(|| scene.strip_suffix("-dem")).unwrap_or(scene)
}

/// `fresh` over the rows of `kept` (each with its line as written): a fresh pair takes the place
/// of the kept row of the same body, medium, scene and point; the rest of both are kept in order
/// (kept rows first, their lines as they were).
fn merged(kept: Vec<(AgreementRow, Vec<String>)>, fresh: Vec<AgreementRow>) -> Vec<(AgreementRow, Vec<String>)> {
    let same = |a: &AgreementRow, b: &AgreementRow| (&a.body, &a.medium, &a.scene, &a.label) == (&b.body, &b.medium, &b.scene, &b.label);
    let mut rows: Vec<(AgreementRow, Vec<String>)> =
        kept.into_iter().map(|k| fresh.iter().find(|f| same(f, &k.0)).map(|f| (f.clone(), f.cells())).unwrap_or(k)).collect();
    for f in fresh {
        if !rows.iter().any(|r| same(&r.0, &f)) {
            let cells = f.cells();
            rows.push((f, cells));
        }
    }
    rows
}

/// Pairs the tiers' runs into the table at `out` (default RFT_OUT/tier-agreement.csv); with
/// `update` the table's other rows are kept and only the pairs found here replaced or added.
pub fn tiers(rft: &Path, dem: &Path, out: Option<&Path>, update: bool) -> anyhow::Result<i32> {
    let (r_rows, d_rows) = (read_runs(rft)?, read_runs(dem)?);
    let key = |r: &BTreeMap<String, String>| (stem(&r["scene"]).to_string(), r["label"].clone());
    let dem_by: BTreeMap<(String, String), &BTreeMap<String, String>> =
        d_rows.iter().filter(|r| r["tier"] == "dem").map(|r| (key(r), r)).collect();
    let num = |r: &BTreeMap<String, String>, k: &str| r.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let mut rows = Vec::new();
    for r in r_rows.iter().filter(|r| r["tier"] == "rft") {
        let Some(d) = dem_by.get(&key(r)) else { continue };
        let count = |row: &BTreeMap<String, String>| {
            row["segments"].parse::<usize>().with_context(|| format!("{}: segments is {:?}, not a count", row["scene"], row["segments"]))
        };
        let segments = count(r)?;
        anyhow::ensure!(
            count(d)? == segments,
            "{} ({}) has {} segments in the RFT's runs but {} in the DEM's: not the same body",
            stem(&r["scene"]),
            r["label"],
            segments,
            d["segments"]
        );
        rows.push(AgreementRow {
            body: r["body"].clone(),
            segments,
            medium: r["medium"].clone(),
            scene: stem(&r["scene"]).to_string(),
            label: r["label"].clone(),
            amplitude_to_wavelength: num(r, "amplitude_to_wavelength"),
            periods_on_body: num(r, "periods_on_body"),
            eta_rft: num(r, "wave_efficiency"),
            eta_dem: num(d, "wave_efficiency"),
            bl_rft: num(r, "forward_speed_bl_per_cycle"),
            bl_dem: num(d, "forward_speed_bl_per_cycle"),
            wall_rft_s: num(r, "model_wall_s"),
            wall_dem_s: num(d, "model_wall_s"),
            particles_dem: num(d, "particles") as usize,
        });
    }
    anyhow::ensure!(
        !rows.is_empty(),
        "no scene of {} has a partner in {} (pairs are sandfish-rft with sandfish-dem, and so on)",
        rft.join("reproduction.csv").display(),
        dem.join("reproduction.csv").display()
    );
    let target = out.map(Path::to_path_buf).unwrap_or_else(|| rft.join("tier-agreement.csv"));
    let fresh = rows.len();
    let lines: Vec<(AgreementRow, Vec<String>)> = if update {
        let keeps = |e: String| anyhow::anyhow!("--update keeps the rows of the table there: {e}");
        let text = std::fs::read_to_string(&target).map_err(|e| keeps(format!("{}: {e}", target.display())))?;
        merged(sandswim_sim::tier_choice::parse_table_cells(&text, &target).map_err(|e| keeps(e.to_string()))?, rows)
    } else {
        rows.into_iter().map(|r| (r.clone(), r.cells())).collect()
    };
    let rows: Vec<AgreementRow> = lines.iter().map(|(r, _)| r.clone()).collect();
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(AgreementRow::COLUMNS)?;
    for (_, cells) in &lines {
        csv.write_record(cells)?;
    }
    sandswim_core::atomic_file::write_bytes_atomic(&target, &csv.into_inner()?)?;
    let mut md = format!(
        "| scene | point | η RFT | η DEM | RFT − DEM | bl/cycle RFT | bl/cycle DEM | RFT agrees (±{:.0} %) | RFT wall (s) | DEM wall (s), \
            grains |\n|---|---|---|---|---|---|---|---|---|---|\n",
        100.0 * AGREES_WITHIN
    );
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {:+.0} % | {:.3} | {:.3} | {} | {:.4} | {:.0}, {} |",
            r.scene,
            r.label,
            r.eta_rft,
            r.eta_dem,
            100.0 * r.difference(),
            r.bl_rft,
            r.bl_dem,
            if r.agrees() { "yes" } else { "no" },
            r.wall_rft_s,
            r.wall_dem_s,
            r.particles_dem
        );
    }
    print!("{md}");
    let updated = if update { format!(" ({fresh} paired here, the rest kept)") } else { String::new() };
    println!(
        "tiers: {} pairs{updated}, {} where the RFT agrees; {}",
        rows.len(),
        rows.iter().filter(|r| r.agrees()).count(),
        target.display()
    );
    Ok(0)
}
