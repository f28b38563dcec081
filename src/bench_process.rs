//! `sandswim bench process`: the whole `process` command timed as a user times it. Renders N
//! runs once (kept between calls under the system's temporary folder), then runs `sandswim
//! process` as a child process — start to exit — on one run (five times: the fastest and the
//! median) and on the batch of N, with the
//! default method and outputs, and splits the lone run's time by stage from its `timing.json`
//! (every run of the batch must have one too). The last line is `frames_per_s=<the batch's
//! frames over its wall time>`.

use anyhow::Context;
use sandswim_ingest::FrameFormat;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The frame formats the benchmark renders, by the names its `--format` takes (`avi` is
/// uncompressed gray AVI, `mcap` MCAP with PNG payloads).
pub fn bench_format(name: &str) -> Option<FrameFormat> {
    match name {
        "avi" => Some(FrameFormat::AviRaw),
        "mcap" => Some(FrameFormat::McapPng),
        other => FrameFormat::parse(other),
    }
}

/// Renders the runs (where not rendered already), times `process` on one and on all of them,
/// and prints the split by stage.
pub fn process(runs: usize, frames: usize, size: u32, format: FrameFormat, quiet: bool) -> anyhow::Result<()> {
    anyhow::ensure!(runs >= 1 && frames >= 20 && size >= 64, "--runs must be at least 1, --frames 20 and --size 64");
    let cache = std::env::temp_dir().join(format!("sandswim-bench-process-{}-{size}px-{frames}f", format.name()));
    let batch = cache.join("runs");
    let rendered = Instant::now();
    let dirs = render_runs(&batch, runs, frames, size, format)?;
    let render_s = rendered.elapsed().as_secs_f64();
    if !quiet {
        println!(
            "{runs} run{} of {frames} {size}×{size} 8-bit {} frames (dorsal x-ray, kinematic sandfish), ready in {render_s:.1} s: {}",
            if runs == 1 { "" } else { "s" },
            format.name(),
            batch.display()
        );
    }
    let out = tempfile::tempdir().context("cannot make a temporary output folder")?;
    // The lone run five times (a shared machine's speed wanders): the fastest, and the median.
    let mut ones: Vec<(f64, PathBuf)> = (0..LONE_RUNS)
        .map(|i| {
            let dir = out.path().join(format!("one-{i}"));
            timed_process(&[dirs[0].clone()], &dir).map(|s| (s, dir))
        })
        .collect::<anyhow::Result<_>>()?;
    ones.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (one, one_dir) = ones[0].clone();
    let one_median = ones[LONE_RUNS / 2].0;
    let all = timed_process(std::slice::from_ref(&batch), &out.path().join("batch"))?;
    let total_frames = (runs * frames) as f64;
    // The split is the fastest lone run's: in a batch each run's stage timers also count the
    // other runs' work their threads take on while they wait (rayon's work stealing), so they
    // do not add up.
    let times = stage_times(&one_dir, &dirs[..1])?;
    stage_times(&out.path().join("batch"), &dirs)?;
    let threads = rayon::current_num_threads();
    println!("sandswim process, default method and outputs, {threads} thread{}:", if threads == 1 { "" } else { "s" });
    println!(
        "  one run:  {:.2} s wall = {:.0} frames/s (fastest of {LONE_RUNS}; median {:.2} s = {:.0} frames/s)",
        one,
        frames as f64 / one,
        one_median,
        frames as f64 / one_median
    );
    println!("  {runs} runs: {:.2} s wall = {:.0} frames/s", all, total_frames / all);
    println!("  where the lone run's time went (s; the command's start, summary and report are the rest of its wall time):");
    let sum: f64 = times.iter().map(|t| t.1).sum();
    for (stage, s) in &times {
        println!("    {stage:<48} {s:8.2}  {:5.1} %", 100.0 * s / sum.max(1e-12));
    }
    println!("frames_per_s={:.0}", total_frames / all);
    Ok(())
}

/// How many times the lone run is timed.
const LONE_RUNS: usize = 5;

/// The scene of run `k`: the kinematic sandfish for one second (two cycles at 2 Hz, `frames`
/// frames), a `size`-px dorsal x-ray field 256 mm wide, its own seed.
fn scene_text(k: usize, frames: usize, size: u32, format: FrameFormat) -> String {
    format!(
        "name = \"run{k:03}\"\nbody = \"sandfish\"\nduration_s = 1.0\nfps = {frames}\nseed = {seed}\nheading_deg = 17\n\
        [gait]\nfrequency_hz = 2.0\nwave_efficiency = 0.54\namplitude_to_wavelength = 0.22\n\
        [[view]]\nkind = \"xray-dorsal\"\nwidth = {size}\nheight = {size}\nmm_per_px = {}\nformat = \"{}\"\n",
        256.0 / size as f64,
        format.name(),
        seed = k + 1,
    )
}

/// Each run's folder under `dir`, rendered unless its `run.toml` (written last) is there.
fn render_runs(dir: &Path, runs: usize, frames: usize, size: u32, format: FrameFormat) -> anyhow::Result<Vec<PathBuf>> {
    use rayon::prelude::*;
    (0..runs)
        .into_par_iter()
        .map(|k| {
            let run = dir.join(format!("run{k:03}")).join("xray-dorsal");
            if !run.join("run.toml").exists() {
                let scene = sandswim_sim::Scene::parse(&scene_text(k, frames, size, format), Path::new("bench.toml"))?.remove(0);
                sandswim_sim::simulate::simulate(&scene, dir, Some(&sandswim_ingest::OpenCvVideo), &|| {})?;
            }
            Ok(run)
        })
        .collect()
}

/// Wall time (s) of `sandswim --quiet process INPUTS --out OUT` as a child process, start to
/// exit.
fn timed_process(inputs: &[PathBuf], out: &Path) -> anyhow::Result<f64> {
    let exe = std::env::current_exe().context("cannot find the sandswim executable")?;
    let started = Instant::now();
    let status = std::process::Command::new(&exe)
        .arg("--quiet")
        .arg("process")
        .args(inputs)
        .arg("--out")
        .arg(out)
        .status()
        .with_context(|| format!("cannot run {}", exe.display()))?;
    let wall = started.elapsed().as_secs_f64();
    anyhow::ensure!(status.success(), "sandswim process {} ended with {status}", inputs[0].display());
    Ok(wall)
}

/// The stages' times summed over the runs' `timing.json` files under `out` (one per run).
fn stage_times(out: &Path, runs: &[PathBuf]) -> anyhow::Result<Vec<(&'static str, f64)>> {
    let mut sums = [0.0f64; 8];
    let mut found = 0;
    for entry in walk(out) {
        if entry.file_name().is_some_and(|n| n == "timing.json") {
            let text = std::fs::read_to_string(&entry).with_context(|| format!("cannot read {}", entry.display()))?;
            let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", entry.display()))?;
            let get = |k: &str| v.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
            let (check, setup, track, decode, close, parquet, fit, total) = (
                get("check_s"),
                get("setup_s"),
                get("track_s"),
                get("decode_s"),
                get("close_s"),
                get("parquet_s"),
                get("fit_s"),
                get("total_s"),
            );
            let s = [check, setup, decode, track - decode - close, close, parquet, fit, total - check - setup - track - parquet - fit];
            for (a, b) in sums.iter_mut().zip(s) {
                *a += b;
            }
            found += 1;
        }
    }
    anyhow::ensure!(found == runs.len(), "{}: {found} timing.json files for {} runs", out.display(), runs.len());
    let names = [
        "first pass: decode, checks, background samples",
        "tracking setup: background, polarity, threshold",
        "tracking: decode",
        "tracking: segmentation and mid-lines",
        "tracking: head decision, overlays, CSV rewrite",
        "Parquet copies",
        "fit (fit.json)",
        "the rest (ingest.json, tracking.json, ...)",
    ];
    Ok(names.into_iter().zip(sums).collect())
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}
