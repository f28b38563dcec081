//! `sandswim bench ingest`: decode speed of each input format, through the same `RunFolder`
//! path `process` uses, on one thread.

use anyhow::Context;
use sandswim_ingest::sample_runs::write_sample_run;
use sandswim_ingest::{FrameFormat, RunFolder};
use std::path::Path;
use std::time::Instant;

/// A tracking benchmark's condition: its name, the values swept, and each value's scene keys
/// (render, and tracking when it has any).
type Condition<'a> = (&'a str, &'a [f64], &'a dyn Fn(f64) -> (String, String));

pub fn ingest(frames: usize, size: u32, markdown: Option<&Path>, quiet: bool) -> anyhow::Result<()> {
    anyhow::ensure!(frames >= 10, "--frames must be at least 10");
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let fps = 1000.0;
    let toml = format!("fps = {fps}\nmm_per_px = 0.1\nview = \"xray-dorsal\"\n");
    let mut table = "| format | frames | frames/s | ms/frame | MB on disk |\n|---|---|---|---|---|\n".to_string();
    if !quiet {
        println!("decoding {frames} frames of {size}x{size} 8-bit per format, one thread");
    }
    for format in FrameFormat::ALL {
        let dir = tmp.path().join(format.name());
        write_sample_run(&dir, format, frames, size, false, &toml, fps).with_context(|| format!("writing the {} run", format.name()))?;
        let run = RunFolder::open(&dir)?;
        let bytes = disk_bytes(&dir);
        // One warm-up pass brings the files into the page cache; the timed pass decodes only.
        let _ = run.frames(None)?.count();
        let start = Instant::now();
        let mut it = run.frames(None)?;
        let mut checksum = 0u64;
        let mut n = 0;
        for f in it.by_ref() {
            if let sandswim_ingest::Pixels::Gray8(p) = &f.pixels {
                checksum = checksum.wrapping_add(p[p.len() / 2] as u64);
            }
            n += 1;
        }
        let secs = start.elapsed().as_secs_f64();
        anyhow::ensure!(n == frames && it.faults.is_empty(), "{}: read {n} of {frames} frames: {:?}", format.name(), it.faults.first());
        std::hint::black_box(checksum);
        let line =
            format!("| {} | {n} | {:.0} | {:.3} | {:.1} |\n", format.name(), n as f64 / secs, 1e3 * secs / n as f64, bytes as f64 / 1e6);
        if !quiet {
            print!("{line}");
        }
        table.push_str(&line);
    }
    if quiet {
        print!("{table}");
    }
    if let Some(path) = markdown {
        sandswim_core::atomic_file::write_bytes_atomic(path, table.as_bytes())?;
    }
    Ok(())
}

fn disk_bytes(dir: &Path) -> u64 {
    let mut total = 0;
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        total += if p.is_dir() { disk_bytes(&p) } else { e.metadata().map(|m| m.len()).unwrap_or(0) };
    }
    total
}

/// Renders `frames` 512x512 8-bit dorsal x-ray frames of the default sandfish scene on one
/// thread and prints frames/s, for rendering alone and with PNG encoding.
pub fn render(frames: usize) -> anyhow::Result<()> {
    use sandswim_sim::render::xray::MediumLook;
    use sandswim_sim::render::{Camera, XrayDorsal, XraySettings};
    anyhow::ensure!(frames >= 10, "--frames must be at least 10");
    let scene_text = include_str!("../scenes/sandfish-kinematic.toml");
    let scene = sandswim_sim::Scene::parse(scene_text, Path::new("scenes/sandfish-kinematic.toml"))?.remove(0);
    let spec = &scene.views[0];
    let mut scene = scene.clone();
    scene.duration_s = frames as f64 / scene.fps;
    let motion = sandswim_sim::simulate::motion(&scene)?;
    let cam = Camera { width: 512, height: 512, mm_per_px: spec.mm_per_px, centre_mm: motion.centre_mm };
    let look = MediumLook { grain_mm: scene.medium.grain_mm, packing_fraction: scene.medium.packing_fraction };
    let setup = Instant::now();
    let renderer = XrayDorsal::new(cam, XraySettings { ..spec.xray.clone() }, look, scene.seed);
    let setup_s = setup.elapsed().as_secs_f64();
    let start = Instant::now();
    let mut sum = 0u64;
    let mut rendered = Vec::with_capacity(16);
    for (i, pose) in motion.poses.iter().enumerate() {
        let f = renderer.render(i, &scene.body, pose, &motion.depth_mm[i]);
        if let sandswim_ingest::Pixels::Gray8(p) = &f.pixels {
            sum = sum.wrapping_add(p[p.len() / 2] as u64);
        }
        if rendered.len() < 16 {
            rendered.push(f);
        }
    }
    let secs = start.elapsed().as_secs_f64();
    std::hint::black_box(sum);
    let n = motion.poses.len();
    let enc = Instant::now();
    for f in &rendered {
        std::hint::black_box(sandswim_ingest::mcap_writer::encode_png(f).map_err(anyhow::Error::msg)?);
    }
    let png_ms = enc.elapsed().as_secs_f64() * 1e3 / rendered.len() as f64;
    println!("dorsal x-ray 512x512 8-bit, sandfish (50 segments), one thread:");
    println!("  render: {n} frames in {secs:.3} s = {:.0} frames/s ({:.3} ms/frame)", n as f64 / secs, 1e3 * secs / n as f64);
    println!("  PNG encode: {png_ms:.3} ms/frame; render + encode: {:.0} frames/s", 1e3 / (1e3 * secs / n as f64 + png_ms));
    println!("  per-run setup (bed texture, blur, vignetting): {:.1} ms", setup_s * 1e3);
    Ok(())
}

/// One rendered run for the tracking benchmark: the scene's text with `view_extra` added to its
/// view, rendered to TIFF frames under `dir`.
fn render_bench_run(dir: &Path, view_extra: &str, gait_extra: &str, frames: usize) -> anyhow::Result<std::path::PathBuf> {
    let fps = 120.0;
    let scene = format!(
        "name = \"bench\"\nbody = \"sandfish\"\nduration_s = {}\nfps = {fps}\nheading_deg = 17\n[gait]\nfrequency_hz = \
            2.0\nwave_efficiency = 0.54\n{}\n[[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = 0.5\nformat = \
            \"tiff\"\n{view_extra}\n",
        frames as f64 / fps,
        if gait_extra.contains("amplitude_to_wavelength") {
            gait_extra.to_string()
        } else {
            format!("amplitude_to_wavelength = 0.22\n{gait_extra}")
        }
    );
    let s = sandswim_sim::Scene::parse(&scene, Path::new("bench.toml"))?.remove(0);
    sandswim_sim::simulate::simulate(&s, dir, Some(&sandswim_ingest::OpenCvVideo), &|| {})?;
    Ok(dir.join("bench/xray-dorsal"))
}

/// Tracks a rendered run with `method`; returns (ms per frame with decode, median RMS px to the
/// true centre line, fraction of frames tracked, frames whose head was swapped).
fn track_bench_run(run: &Path, out: &Path, method: sandswim_tracking::Method) -> anyhow::Result<(f64, f64, f64, usize)> {
    let folder = sandswim_ingest::RunFolder::open(run)?;
    let samples = sandswim_tracking::track::background_samples(&folder, None).map_err(anyhow::Error::msg)?;
    let opts = sandswim_tracking::TrackOptions { method, overlay_frames: 0, ..Default::default() };
    let summary = sandswim_tracking::track_run(&folder, None, folder.config.mm_per_px.unwrap_or(1.0), &samples, out, &opts, &|| {})
        .map_err(anyhow::Error::msg)?;
    // Per frame: the streaming pass (decode included); the per-run setup is reported apart.
    let ms = summary.track_s * 1e3 / summary.frames.max(1) as f64;
    SETUP_MS.with(|s| s.borrow_mut().push(summary.setup_s * 1e3));
    let (rms, tracked, swapped) =
        sandswim_tracking::accuracy::compare_with_truth(&run.join("truth.json"), &out.join("midlines.csv")).map_err(anyhow::Error::msg)?;
    Ok((ms, rms, tracked as f64 / summary.frames.max(1) as f64, swapped))
}

thread_local! {
    static SETUP_MS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// `sandswim bench tracking`: each method's time per frame and mid-line error against the
/// truth at several doses, and where each method breaks as one condition worsens.
pub fn tracking(frames: usize, markdown: Option<&Path>, svg: Option<&Path>) -> anyhow::Result<()> {
    use sandswim_tracking::Method;
    let tmp = tempfile::tempdir()?;
    let mut md = String::new();
    let threads = rayon::current_num_threads();
    md.push_str(&format!(
        "Rendered sandfish, 512×512 8-bit dorsal x-ray, {frames} frames per run, {threads} thread{}, decode (TIFF) included.\n\n",
        if threads == 1 { "" } else { "s" }
    ));
    print!("{md}");
    md.push_str("| method | photons/px | ms/frame | frames/s | median RMS (px) | tracked | head swaps |\n|---|---|---|---|---|---|---|\n");
    let mut points: Vec<(String, f64, f64)> = Vec::new();
    for photons in [3200.0, 800.0, 200.0, 50.0] {
        let run = render_bench_run(&tmp.path().join(format!("p{photons}")), &format!("photons_per_px = {photons}"), "", frames)?;
        for method in Method::ALL {
            let (ms, rms, tracked, swaps) = track_bench_run(&run, &tmp.path().join(format!("p{photons}-{}", method.name())), method)?;
            let line =
                format!("| {} | {photons} | {ms:.3} | {:.0} | {rms:.3} | {:.1} % | {swaps} |\n", method.name(), 1e3 / ms, 100.0 * tracked);
            print!("{line}");
            md.push_str(&line);
            points.push((format!("{} @ {photons}", method.name()), ms, rms));
        }
    }
    // Failure boundaries: one condition at a time, default elsewhere.
    md.push_str(
        "\nFailure boundary: the first value at which the median error exceeds 1 px or more than 1 % of frames are lost.\n\n| \
        condition | values | skeleton | contour | model |\n|---|---|---|---|---|\n",
    );
    let conditions: [Condition; 5] = [
        ("dose (photons/px)", &[800.0, 200.0, 50.0, 20.0, 8.0], &|v| (format!("photons_per_px = {v}"), String::new())),
        ("intensifier blur σ (px)", &[1.0, 2.0, 3.0, 4.5, 6.0], &|v| (format!("blur_px = {v}"), String::new())),
        ("A/λ", &[0.15, 0.22, 0.3, 0.4, 0.5], &|v| (String::new(), format!("amplitude_to_wavelength = {v}"))),
        ("body contrast (μ_body, 1/mm; sand 0.029)", &[0.015, 0.02, 0.024, 0.026, 0.028], &|v| {
            (format!("mu_body_per_mm = {v}"), String::new())
        }),
        ("body-to-edge: field of view (fraction)", &[0.97, 0.9, 0.8, 0.7, 0.6], &|v| (format!("field_of_view = {v}"), String::new())),
    ];
    let conditions: Vec<Condition> = conditions
        .into_iter()
        .chain(std::iter::once((
            "run length (s, body travels 94 mm/s)",
            &[1.0, 0.75, 0.5, 0.35, 0.25][..],
            &(|v: f64| (String::new(), format!("# duration {v}"))) as &dyn Fn(f64) -> (String, String),
        )))
        .collect();
    for (name, values, make) in conditions {
        let mut boundary = [None::<f64>; 3];
        for &v in values {
            let (view, gait) = make(v);
            // The run-length condition shortens the run instead of changing the scene.
            let n = if gait.starts_with("# duration") { ((v * 120.0) as usize).max(20) } else { frames };
            let gait = if gait.starts_with("# duration") { String::new() } else { gait };
            let run = render_bench_run(&tmp.path().join(format!("{name}-{v}").replace(['/', ' ', '(', ')', ','], "_")), &view, &gait, n)?;
            for (m, method) in Method::ALL.into_iter().enumerate() {
                if boundary[m].is_some() {
                    continue;
                }
                let (_, rms, tracked, swaps) = track_bench_run(
                    &run,
                    &tmp.path().join(format!("{name}-{v}-{}", method.name()).replace(['/', ' ', '(', ')', ','], "_")),
                    method,
                )?;
                if rms > 1.0 || tracked < 0.99 || swaps > 0 {
                    boundary[m] = Some(v);
                }
            }
        }
        let cell = |b: Option<f64>| b.map(|v| format!("fails at {v}")).unwrap_or_else(|| "holds over the range".into());
        let line = format!(
            "| {name} | {} | {} | {} | {} |\n",
            values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", "),
            cell(boundary[0]),
            cell(boundary[1]),
            cell(boundary[2])
        );
        print!("{line}");
        md.push_str(&line);
    }
    let setup: Vec<f64> = SETUP_MS.with(|s| s.borrow().clone());
    let mean_setup = setup.iter().sum::<f64>() / setup.len().max(1) as f64;
    let line = format!(
        "\nPer-run setup (background from 31 sampled frames, polarity, threshold): {mean_setup:.0} ms on average, not included above.\n"
    );
    print!("{line}");
    md.push_str(&line);
    if let Some(p) = markdown {
        sandswim_core::atomic_file::write_bytes_atomic(p, md.as_bytes())?;
    }
    if let Some(p) = svg {
        let chart = sandswim_reports::charts::lines::log_scatter_svg(
            "Mid-line error against time per frame",
            "ms per frame (one thread, decode included)",
            "median RMS to the true centre line (px)",
            &points,
        )
        .map_err(anyhow::Error::msg)?;
        sandswim_core::atomic_file::write_bytes_atomic(p, chart.as_bytes())?;
    }
    Ok(())
}
