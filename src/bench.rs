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
