//! `sandswim bench fitting`: the fitter's accuracy on rendered runs with known truth (the whole
//! pipeline: render → track → fit), the calibration of its standard errors (how often the 95 %
//! interval covers the truth over seeded renders), and where it breaks as noise, frames per
//! cycle, cycles observed, A/λ and ξ vary.

use crate::progress::Progress;
use rayon::prelude::*;
use sandswim_reports::{RunStatus, SummaryRow};
use std::fmt::Write as _;
use std::path::Path;

/// A scene's free parameters; the rest is the default sandfish scene at default noise.
#[derive(Clone, Copy)]
struct Params {
    photons: f64,
    fps: f64,
    cycles: f64,
    a_over_l: f64,
    xi: f64,
    eta: f64,
}

const DEFAULT: Params = Params { photons: 800.0, fps: 250.0, cycles: 2.0, a_over_l: 0.2, xi: 1.0, eta: 0.5 };
const FREQUENCY_HZ: f64 = 3.0;

fn scene_text(name: &str, seed: u64, p: Params) -> String {
    // The heading varies with the seed, so the renders differ in pixel geometry as well as noise.
    let heading = (seed * 37 % 41) as f64 - 20.0;
    format!(
        "name = \"{name}\"\nbody = \"sandfish\"\ncycles = {}\nfps = {}\nseed = {seed}\nheading_deg = {heading}\nrecoil = \"free\"\n\
         [gait]\nkind = \"traveling-wave\"\namplitude_to_wavelength = {}\nperiods_on_body = {}\nfrequency_hz = {FREQUENCY_HZ}\nwave_efficiency = {}\n\
         [[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = 0.5\nphotons_per_px = {}\nformat = \"tiff\"\n",
        p.cycles, p.fps, p.a_over_l, p.xi, p.eta, p.photons
    )
}

/// The quantities compared with the truth: (summary column, relative error or absolute).
const QUANTITIES: [(&str, bool); 6] = [
    ("amplitude_mm", true),
    ("wavelength_mm", true),
    ("amplitude_to_wavelength", true),
    ("frequency_hz", true),
    ("forward_speed_mm_s", true),
    ("wave_efficiency", false),
];

fn estimate(row: &SummaryRow, key: &str) -> (Option<f64>, Option<f64>) {
    let k = &row.kinematics;
    let v = match key {
        "amplitude_mm" => k.amplitude_mm,
        "wavelength_mm" => k.wavelength_mm,
        "amplitude_to_wavelength" => k.amplitude_to_wavelength,
        "frequency_hz" => k.frequency_hz,
        "forward_speed_mm_s" => k.forward_speed_mm_s,
        "wave_efficiency" => k.wave_efficiency,
        _ => unreachable!("a listed quantity"),
    };
    (v.value, v.se)
}

struct Outcome {
    ok: bool,
    status: String,
    /// (error, se) per quantity; error relative for relative quantities.
    errors: Vec<Option<(f64, f64)>>,
}

fn compare(row: &SummaryRow, truth: &serde_json::Value) -> Outcome {
    let errors = QUANTITIES
        .iter()
        .map(|&(key, relative)| {
            let t = truth[key].as_f64()?;
            let (v, se) = estimate(row, key);
            let (v, se) = (v?, se.unwrap_or(f64::NAN));
            Some(if relative { ((v - t) / t, se / t.abs()) } else { (v - t, se) })
        })
        .collect();
    Outcome {
        ok: row.status == RunStatus::Ok,
        status: if row.status == RunStatus::Ok { "ok".into() } else { format!("{}: {}", row.status.name(), row.reason) },
        errors,
    }
}

/// One row per coverage run: its status, then each quantity's error and SE (relative for the
/// relative quantities).
fn write_per_run(path: &Path, cov: &[Outcome]) -> anyhow::Result<()> {
    let mut out = String::from("run,status");
    for (key, _) in QUANTITIES {
        write!(out, ",{key}_error,{key}_se")?;
    }
    out.push('\n');
    for (i, o) in cov.iter().enumerate() {
        write!(out, "cov-{},\"{}\"", i + 1, o.status.replace('"', "'"))?;
        for e in &o.errors {
            match e {
                Some((e, s)) => write!(out, ",{e:.6e},{s:.6e}")?,
                None => out.push_str(",,"),
            }
        }
        out.push('\n');
    }
    sandswim_core::atomic_file::write_bytes_atomic(path, out.as_bytes()).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(())
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

pub fn fitting(runs: usize, sweep_seeds: u64, markdown: Option<&Path>, per_run: Option<&Path>, quiet: bool) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let tmp = tempfile::tempdir()?;
    let sim = tmp.path().join("sim");
    // (axis, value label, params) for the sweeps.
    let mut sweeps: Vec<(&str, String, Params)> = Vec::new();
    for photons in [800.0, 200.0, 50.0, 20.0, 8.0] {
        sweeps.push(("dose (photons/px)", format!("{photons}"), Params { photons, ..DEFAULT }));
    }
    for fps in [250.0, 60.0, 24.0, 12.0, 8.0] {
        sweeps.push(("frames per cycle", format!("{:.1}", fps / FREQUENCY_HZ), Params { fps, ..DEFAULT }));
    }
    for cycles in [1.2, 1.5, 2.0, 3.0, 4.0] {
        sweeps.push(("cycles observed", format!("{cycles}"), Params { cycles, eta: 0.35, ..DEFAULT }));
    }
    for a_over_l in [0.05, 0.1, 0.2, 0.3, 0.4, 0.5] {
        sweeps.push(("A/λ", format!("{a_over_l}"), Params { a_over_l, ..DEFAULT }));
    }
    for xi in [0.5, 0.75, 1.0, 1.5, 2.0] {
        sweeps.push(("ξ (periods on body)", format!("{xi}"), Params { xi, eta: 0.3, ..DEFAULT }));
    }
    let mut scenes: Vec<(String, String)> =
        (1..=runs as u64).map(|seed| (format!("cov-{seed}"), scene_text(&format!("cov-{seed}"), seed, DEFAULT))).collect();
    for (i, (_, _, p)) in sweeps.iter().enumerate() {
        for seed in 0..sweep_seeds {
            let name = format!("sweep{i}-{seed}");
            scenes.push((name.clone(), scene_text(&name, 1000 + 17 * i as u64 + seed, *p)));
        }
    }
    let progress = Progress::new(quiet);
    let bar = progress.overall(scenes.len(), "runs rendered");
    scenes.par_iter().try_for_each(|(_, text)| -> anyhow::Result<()> {
        let s = sandswim_sim::Scene::parse(text, Path::new("bench-fitting.toml"))?.remove(0);
        sandswim_sim::simulate::simulate(&s, &sim, Some(&sandswim_ingest::OpenCvVideo), &|| {})?;
        bar.inc(1);
        Ok(())
    })?;
    bar.finish_and_clear();
    let render_s = started.elapsed().as_secs_f64();
    // The model method named, not `auto`: the fitter's figures stay comparable from run to run
    // whichever method auto would pick at each dose.
    let opts = sandswim_tracking::TrackOptions { method: sandswim_tracking::Method::Model, overlay_frames: 0, ..Default::default() };
    let (_, rows) = crate::process::process(std::slice::from_ref(&sim), &tmp.path().join("out"), true, &opts, &[], true)?;
    let outcome = |name: &str| -> Option<Outcome> {
        let run = format!("{name}/xray-dorsal");
        let row = rows.iter().find(|r| r.run == run)?;
        let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(sim.join(&run).join("truth.json")).ok()?).ok()?;
        Some(compare(row, &truth))
    };

    let mut md = String::new();
    writeln!(
        md,
        "Rendered sandfish (dorsal x-ray 512×512 8-bit, 0.5 mm/px, free recoil, f = {FREQUENCY_HZ} Hz), tracked with the `model` \
        method and fitted; errors against each run's `truth.json`.\n"
    )?;
    // Coverage.
    let cov: Vec<Outcome> = (1..=runs).filter_map(|s| outcome(&format!("cov-{s}"))).collect();
    let accepted = cov.iter().filter(|o| o.ok).count();
    if let Some(path) = per_run {
        write_per_run(path, &cov)?;
    }
    writeln!(md, "### Accuracy and interval coverage at default settings ({} seeded renders, {accepted} accepted)\n", cov.len())?;
    writeln!(
        md,
        "Defaults: {} photons/px, {:.0} frames per cycle, {} cycles, A/λ = {}, ξ = {}, η = {}; the heading varies with the seed \
        (−20° to 20°).\n",
        DEFAULT.photons,
        DEFAULT.fps / FREQUENCY_HZ,
        DEFAULT.cycles,
        DEFAULT.a_over_l,
        DEFAULT.xi,
        DEFAULT.eta
    )?;
    writeln!(md, "| quantity | median error | 95th pct. |error| | median SE | 95 % interval covers truth |\n|---|---|---|---|---|")?;
    for (qi, (key, relative)) in QUANTITIES.iter().enumerate() {
        let e: Vec<(f64, f64)> = cov.iter().filter(|o| o.ok).filter_map(|o| o.errors[qi]).collect();
        let covered = e.iter().filter(|(err, se)| err.abs() <= 1.96 * se).count();
        let mut err: Vec<f64> = e.iter().map(|x| x.0).collect();
        let mut abs: Vec<f64> = e.iter().map(|x| x.0.abs()).collect();
        let mut se: Vec<f64> = e.iter().map(|x| x.1).collect();
        let fmt = |v: f64| if *relative { format!("{:+.3} %", 100.0 * v) } else { format!("{v:+.4}") };
        let fmt_abs = |v: f64| if *relative { format!("{:.3} %", 100.0 * v) } else { format!("{v:.4}") };
        writeln!(
            md,
            "| {key} | {} | {} | {} | {} of {} ({:.0} %) |",
            fmt(percentile(&mut err, 0.5)),
            fmt_abs(percentile(&mut abs, 0.95)),
            fmt_abs(percentile(&mut se, 0.5)),
            covered,
            e.len(),
            100.0 * covered as f64 / e.len().max(1) as f64
        )?;
    }
    // Sweeps.
    writeln!(
        md,
        "\n### Where it breaks\n\nOne condition varied at a time ({sweep_seeds} seeds each); errors are the worst over the seeds. \
        A condition fails where a run is not accepted or an error exceeds 5 % (η: 0.05).\n"
    )?;
    writeln!(md, "| condition | value | accepted | A | λ | f | v_x | η (abs.) | verdict |\n|---|---|---|---|---|---|---|---|---|")?;
    for (i, (axis, label, _)) in sweeps.iter().enumerate() {
        let os: Vec<Outcome> = (0..sweep_seeds).filter_map(|s| outcome(&format!("sweep{i}-{s}"))).collect();
        let ok = os.iter().filter(|o| o.ok).count();
        let worst = |qi: usize| {
            os.iter()
                .filter(|o| o.ok)
                .filter_map(|o| o.errors[qi].map(|e| e.0))
                .fold(None, |m: Option<f64>, e| Some(if m.is_none_or(|m| e.abs() > m.abs()) { e } else { m.unwrap() }))
        };
        let cell = |qi: usize, relative: bool| {
            worst(qi).map(|e| if relative { format!("{:+.2} %", 100.0 * e) } else { format!("{e:+.4}") }).unwrap_or_else(|| "—".into())
        };
        let breaks = ok < os.len()
            || [0, 1, 3, 4].iter().any(|&q| worst(q).is_some_and(|e| e.abs() > 0.05))
            || worst(5).is_some_and(|e| e.abs() > 0.05);
        let why = os.iter().find(|o| !o.ok).map(|o| format!(" ({})", o.status.chars().take(70).collect::<String>())).unwrap_or_default();
        writeln!(
            md,
            "| {axis} | {label} | {ok}/{} | {} | {} | {} | {} | {} | {}{why} |",
            os.len(),
            cell(0, true),
            cell(1, true),
            cell(3, true),
            cell(4, true),
            cell(5, false),
            if breaks { "**fails**" } else { "ok" }
        )?;
    }
    writeln!(
        md,
        "\n{} runs rendered in {render_s:.0} s, tracked and fitted in {:.0} s ({} threads).",
        scenes.len(),
        started.elapsed().as_secs_f64() - render_s,
        rayon::current_num_threads()
    )?;
    print!("{md}");
    if let Some(p) = markdown {
        sandswim_core::atomic_file::write_bytes_atomic(p, md.as_bytes())?;
        println!("written: {}", p.display());
    }
    Ok(())
}
