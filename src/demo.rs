//! `sandswim demo --out OUT`: a small study end to end. Renders sandfish runs (kinematic tier,
//! dorsal x-ray) at three frequencies in two packing groups with different true η, and one
//! overhead robot run; processes them grouped by packing; draws the η figure (v_x/λ against f
//! with each run's SE bars and each group's slope), one run's mid-line overlay and its
//! kymograph, and the study's report.html.

use crate::progress::Progress;
use anyhow::Context;
use rayon::prelude::*;
use sandswim_reports::charts::eta_slope::eta_slope_svg;
use sandswim_reports::charts::kymograph::kymograph_svg;
use sandswim_sim::Scene;
use std::path::Path;

/// The study's scenes, built in so the demo runs from any folder.
const SCENES: [(&str, &str); 3] = [
    ("scenes/demo-loose.toml", include_str!("../scenes/demo-loose.toml")),
    ("scenes/demo-close.toml", include_str!("../scenes/demo-close.toml")),
    ("scenes/robot-kinematic.toml", include_str!("../scenes/robot-kinematic.toml")),
];

pub fn demo(out: &Path, quiet: bool) -> anyhow::Result<i32> {
    let started = std::time::Instant::now();
    let runs_dir = out.join("runs");
    let results = out.join("results");
    let figures = out.join("figures");
    for d in [&runs_dir, &figures] {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let mut scenes = Vec::new();
    for (path, text) in SCENES {
        scenes.extend(Scene::parse(text, Path::new(path))?);
    }
    // The study is processed as a folder: anything else in it would join its groups.
    let ours: std::collections::HashSet<String> = scenes.iter().map(|s| s.name.clone()).collect();
    let strangers: Vec<String> = std::fs::read_dir(&runs_dir)
        .with_context(|| format!("cannot read {}", runs_dir.display()))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !ours.contains(n))
        .collect();
    anyhow::ensure!(
        strangers.is_empty(),
        "{} holds runs that are not the demo's ({}): they would be processed and grouped with it; give an empty --out, or remove them",
        runs_dir.display(),
        strangers.join(", ")
    );
    let frames: usize = scenes.iter().map(|s| s.times().len() * s.views.len()).sum();
    let progress = Progress::new(quiet);
    let bar = progress.overall(frames, "frames rendered");
    let written: Vec<_> = scenes
        .par_iter()
        .map(|s| sandswim_sim::simulate::simulate(s, &runs_dir, Some(&sandswim_ingest::OpenCvVideo), &|| bar.inc(1)))
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    if !quiet {
        println!("rendered {} runs ({frames} frames) into {}", written.iter().map(|w| w.runs.len()).sum::<usize>(), runs_dir.display());
    }
    let opts = sandswim_tracking::TrackOptions { overlay_frames: 3, ..Default::default() };
    let group_by = vec!["packing".to_string()];
    let (code, rows) = crate::process::process(std::slice::from_ref(&runs_dir), &results, true, &opts, &group_by, quiet)?;

    // The η figure: the sandfish groups (the robot has no packing group of its own to compare),
    // each run with its SE bars and each group's slope with its band.
    let groups = crate::groups::groups(&rows, &group_by);
    let eta: Vec<_> = crate::groups::report_groups(&rows, &group_by, &groups).into_iter().map(|g| g.eta).collect();
    let eta_svg = figures.join("eta.svg");
    sandswim_reports::charts::png::write_figure(
        &eta_svg,
        &eta_slope_svg("v_x/λ against f: η is the slope", &eta).map_err(anyhow::Error::msg)?,
    )
    .map_err(anyhow::Error::msg)?;

    // One sandfish run's overlay and kymograph.
    let mut made = vec![eta_svg];
    if let Some(run) = rows.iter().find(|r| r.view == "xray-dorsal" && r.status == sandswim_reports::RunStatus::Ok) {
        let run_out = results.join(&run.run);
        if let Some(first) = std::fs::read_dir(run_out.join("overlay"))
            .ok()
            .and_then(|d| d.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "png")).min())
        {
            let dest = figures.join("overlay.png");
            std::fs::copy(&first, &dest).with_context(|| format!("copying {}", first.display()))?;
            made.push(dest);
        }
        let series = sandswim_fitting::MidlineSeries::read_csv(&run_out.join("midlines.csv")).map_err(anyhow::Error::msg)?;
        let kymo = figures.join("kymograph.svg");
        let length = run.body_length_mm.unwrap_or((series.k - 1) as f64);
        let svg = kymograph_svg(
            &format!("lateral displacement along the body: {}", run.run),
            &series.lateral_displacement(),
            series.k,
            &series.t_s,
            length,
            240,
        )
        .map_err(anyhow::Error::msg)?;
        sandswim_reports::charts::png::write_figure(&kymo, &svg).map_err(anyhow::Error::msg)?;
        made.push(kymo);
    }
    if !quiet {
        println!("figures:");
        for m in &made {
            println!("  {}", m.display());
        }
        println!("demo finished in {:.0} s", started.elapsed().as_secs_f64());
        println!("report: {}", results.join("report.html").display());
    }
    Ok(code)
}
