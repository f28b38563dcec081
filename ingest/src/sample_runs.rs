//! Small sample runs for demos, tests and benchmarks: an undulating bright band on a noisy dark
//! field, written in every format, plus runs broken in each way ingest must report.
//!
//! These are not physical renders (the `sim` crate makes those); they exercise ingest only.

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use crate::run_writer::{FrameFormat, RunWriter};
use std::path::{Path, PathBuf};

/// A deterministic x-ray-like frame: dark grainy field, a light undulating body moving right.
pub fn sample_frame(index: usize, t_s: f64, width: u32, height: u32, sixteen_bit: bool, seed: u64) -> Frame {
    let (w, h) = (width as usize, height as usize);
    let mut state = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    let mut next = || {
        // xorshift64*: cheap, deterministic noise.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f64 / (1u64 << 24) as f64
    };
    // A tapered light body, 44 % of the width long, swimming right 1.2 % of the width a frame
    // with a wave running back along it: enough to be tracked, not a physical render.
    let (wf, hf) = (w as f64, h as f64);
    let cx = wf * (0.3 + 0.012 * index as f64);
    let half_len = 0.22 * wf;
    let sigma = 0.035 * hf;
    let _ = t_s;
    let mut values = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let xf = x as f64;
            let along = (xf - cx) / half_len;
            let centre = hf / 2.0 + 0.07 * hf * (2.0 * std::f64::consts::PI * (xf / (0.4 * wf)) + 1.0 * index as f64).sin();
            // Like the sandfish: a short taper to the snout (in front), a long one to the tail.
            let taper = if along > 0.0 { ((1.0 - along) / 0.2).clamp(0.0, 1.0) } else { ((1.0 + along) / 0.8).clamp(0.0, 1.0) };
            let body = if along.abs() < 1.0 { taper * (-((y as f64 - centre) / sigma).powi(2) / 2.0).exp() } else { 0.0 };
            let v = 0.25 + 0.4 * body + 0.06 * (next() - 0.5);
            values.push(v.clamp(0.0, 1.0));
        }
    }
    let pixels = if sixteen_bit {
        Pixels::Gray16(values.iter().map(|v| (v * 65535.0).round() as u16).collect())
    } else {
        Pixels::Gray8(values.iter().map(|v| (v * 255.0).round() as u8).collect())
    };
    Frame { index, t_s, width, height, pixels }
}

/// Writes one sample run of `frames` frames.
pub fn write_sample_run(
    dir: &Path,
    format: FrameFormat,
    frames: usize,
    size: u32,
    sixteen_bit: bool,
    run_toml: &str,
    fps: f64,
) -> Result<PathBuf, IngestError> {
    let mut w = RunWriter::create(dir, format, fps, run_toml)?.with_video(Some(&crate::OpenCvVideo));
    for i in 0..frames {
        w.write(&sample_frame(i, i as f64 / fps, size, size, sixteen_bit, 7))?;
    }
    w.finish()
}

/// A mixed study: good runs in every format (one calibrated) and broken runs, each broken in
/// one way: no `fps`, no frames, a corrupt frame among good ones, a truncated MCAP, a video
/// that is not one.
pub fn write_mixed_study(root: &Path, frames: usize, size: u32) -> Result<Vec<PathBuf>, IngestError> {
    let fps = 250.0;
    let toml = |extra: &str| format!("fps = {fps}\nmm_per_px = 0.1\nview = \"xray-dorsal\"\nmedium = \"glass-3mm\"\n{extra}");
    let mut out = vec![
        write_sample_run(&root.join("good/png"), FrameFormat::Png, frames, size, false, &toml("packing = \"loose\"\n"), fps)?,
        write_sample_run(&root.join("good/tiff16"), FrameFormat::Tiff, frames, size, true, &toml("packing = \"close\"\n"), fps)?,
        write_sample_run(&root.join("good/avi"), FrameFormat::AviRaw, frames, size, false, &toml("packing = \"loose\"\n"), fps)?,
        write_sample_run(&root.join("good/mcap"), FrameFormat::McapRaw, frames, size, false, &toml("packing = \"close\"\n"), fps)?,
    ];

    // A frame corrupted among good ones: skipped and listed, the run goes on.
    let dir = write_sample_run(&root.join("damaged/one-bad-frame"), FrameFormat::Png, frames, size, false, &toml(""), fps)?;
    let victim = dir.join("frames/frame_000002.png");
    let bytes = std::fs::read(&victim).map_err(|e| IngestError::io(&victim, e))?;
    std::fs::write(&victim, &bytes[..bytes.len() / 3]).map_err(|e| IngestError::io(&victim, e))?;
    out.push(dir);

    // A truncated MCAP: frames before the cut are read, and the cut is reported.
    let dir = write_sample_run(&root.join("damaged/truncated-mcap"), FrameFormat::McapRaw, frames, size, false, &toml(""), fps)?;
    let mcap = dir.join("frames.mcap");
    let bytes = std::fs::read(&mcap).map_err(|e| IngestError::io(&mcap, e))?;
    std::fs::write(&mcap, &bytes[..bytes.len() * 2 / 3]).map_err(|e| IngestError::io(&mcap, e))?;
    out.push(dir);

    // Runs that cannot be read at all.
    let dir =
        write_sample_run(&root.join("broken/no-fps"), FrameFormat::Png, 3, size, false, "mm_per_px = 0.1\nview = \"xray-dorsal\"\n", fps)?;
    out.push(dir);
    let dir = root.join("broken/empty");
    std::fs::create_dir_all(dir.join("frames")).map_err(|e| IngestError::io(&dir, e))?;
    std::fs::write(dir.join("run.toml"), toml("")).map_err(|e| IngestError::io(&dir, e))?;
    out.push(dir);
    let dir = root.join("broken/not-a-video");
    std::fs::create_dir_all(&dir).map_err(|e| IngestError::io(&dir, e))?;
    std::fs::write(dir.join("clip.avi"), b"this is not an AVI file").map_err(|e| IngestError::io(&dir, e))?;
    std::fs::write(dir.join("run.toml"), toml("")).map_err(|e| IngestError::io(&dir, e))?;
    out.push(dir);
    Ok(out)
}
