//! `sandswim bench ingest`: decode speed of each input format, through the same `RunFolder`
//! path `process` uses, on one thread.

use anyhow::Context;
use sandswim_ingest::sample_runs::write_sample_run;
use sandswim_ingest::{FrameFormat, RunFolder};
use std::path::Path;
use std::time::Instant;

pub fn ingest(frames: usize, size: u32, markdown: Option<&Path>, quiet: bool) -> anyhow::Result<()> {
    anyhow::ensure!(frames >= 10, "--frames must be at least 10");
    let tmp = tempfile::tempdir().context("cannot create a temporary folder")?;
    let fps = 1000.0;
    let toml = format!("fps = {fps}\nmm_per_px = 0.1\nview = \"xray-dorsal\"\n");
    let mut table = format!(
        "| format | frames | frames/s | ms/frame | MB on disk |\n|---|---|---|---|---|\n"
    );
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
        let line = format!("| {} | {n} | {:.0} | {:.3} | {:.1} |\n", format.name(), n as f64 / secs, 1e3 * secs / n as f64, bytes as f64 / 1e6);
        if !quiet {
            print!("{line}");
        }
        table.push_str(&line);
    }
    if quiet {
        print!("{table}");
    }
    if let Some(path) = markdown {
        sandswim_ingest::atomic_file::write_bytes_atomic(path, table.as_bytes())?;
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
    let motion = sandswim_sim::simulate::motion(&scene);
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
