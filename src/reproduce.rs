//! `sandswim reproduce --tier rft|dem --out DIR`: the thesis' swimming results from one tier.
//! Runs the tier's scenes (`scenes/sandfish-T.toml`, `robot-T.toml`, the sweeps
//! `sweep-{frequency,amplitude,periods,segments,robot-amplitude}-T.toml`, for the DEM
//! `sweep-friction-dem` and `sandfish-flat-head-dem`, for the RFT `sandfish-flat-head-rft` and
//! `sandfish-limbs-rft`) into `DIR/runs`, processes every run (`DIR/processed`), and
//! writes `DIR/reproduction.csv` (each run's simulated numbers, and what `process` measured on
//! its render), one SVG per thesis figure, and `DIR/reproduction.md`. Scenes missing from the
//! folder are skipped and said so. `--earlier CSV` brings in an earlier reproduction's runs of the
//! scenes and points not run this time, so a sweep longer than one sitting is reproduced in parts.

use anyhow::Context;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One simulated run: its scene, sweep label, truth and what processing its render gave.
struct Run {
    /// Where an earlier reproduction's run came from (its `reproduction.csv`); None for a run of
    /// this one.
    earlier: Option<String>,
    scene: String,
    label: String,
    body: String,
    medium: String,
    truth: serde_json::Value,
    segments: usize,
    mu: (Option<f64>, Option<f64>),
    /// The robot's head (the block unless a head scene sets one).
    head: sandswim_sim::dem_tier::head_shape::HeadShape,
    measured_eta: Option<f64>,
    measured_a_l: Option<f64>,
}

/// A free DEM body's vertical number `k` (`truth.json`'s `model_vertical`; NaN when held).
fn vertical(r: &Run, k: &str) -> f64 {
    r.truth["model_vertical"][k].as_f64().unwrap_or(f64::NAN)
}

/// The thesis' head angle α of a run's wedge head, and its group II edge h/H (NaN otherwise).
fn head_alpha(r: &Run) -> f64 {
    match r.head {
        sandswim_sim::dem_tier::head_shape::HeadShape::Wedge { alpha_deg } => alpha_deg,
        _ => f64::NAN,
    }
}
fn head_edge(r: &Run) -> f64 {
    match r.head {
        sandswim_sim::dem_tier::head_shape::HeadShape::TwoFaced { edge } => edge,
        _ => f64::NAN,
    }
}

fn num(v: &serde_json::Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or(f64::NAN)
}

/// How long a DEM run crushed grains against its body (s; `truth.json`'s `model_health`), when
/// known: such a run's forces and η are not sound, and it is left out of the figures.
fn crushed_s(r: &Run) -> Option<f64> {
    r.truth["model_health"]["crushed_s"].as_f64()
}

fn crushed(r: &Run) -> bool {
    crushed_s(r).is_some_and(|c| c > 0.0)
}

/// The truth columns every `reproduction.csv` holds (read back from an earlier one).
const TRUTH_COLUMNS: [&str; 6] =
    ["amplitude_to_wavelength", "periods_on_body", "frequency_hz", "wave_efficiency", "forward_speed_mm_s", "forward_speed_bl_per_cycle"];

/// The runs of an earlier reproduction (its `reproduction.csv`) of `tier`, to stand beside this
/// one's where it did not run the same scene and point: a DEM sweep longer than one sitting is
/// reproduced in parts.
fn earlier_runs(path: &Path, tier: &str) -> anyhow::Result<Vec<Run>> {
    let need: Vec<&str> = ["scene", "label", "tier", "segments", "particles", "model_wall_s"].into_iter().chain(TRUTH_COLUMNS).collect();
    let mut runs = Vec::new();
    for row in crate::reproduction_csv::read(path, &need)? {
        let at = || format!("{} line {}", path.display(), row.line);
        let number = |name: &str| -> anyhow::Result<Option<f64>> {
            let v = row.get(name);
            if v.is_empty() {
                return Ok(None);
            }
            v.parse::<f64>().map(Some).map_err(|_| anyhow::anyhow!("{}: {name} is {v:?}, not a number", at()))
        };
        anyhow::ensure!(row.get("tier") == tier, "{}: a {} run, where this reproduction is of the {tier} tier", at(), row.get("tier"));
        let mut truth = serde_json::Map::new();
        truth.insert("tier".into(), tier.into());
        for name in TRUTH_COLUMNS.iter().chain(
            ["active_particles", "model_wall_s", "wavelength_mm", "cycles", "tightest_bend_to_half_width", "wave_efficiency_over_run"]
                .iter(),
        ) {
            if let Some(v) = number(name)? {
                truth.insert(name.to_string(), v.into());
            }
        }
        if let Some(v) = number("crushed_s")? {
            truth.insert("model_health".into(), serde_json::json!({ "crushed_s": v }));
        }
        if let Some(rise) = number("rise_per_cycle_mm")? {
            truth.insert(
                "model_vertical".into(),
                serde_json::json!({
                    "rise_per_cycle_mm": rise,
                    "pitch_deg": number("pitch_deg")?,
                    "pitch_change_per_cycle_deg": number("pitch_change_per_cycle_deg")?,
                }),
            );
        }
        use sandswim_sim::dem_tier::head_shape::HeadShape;
        let head = match (number("head_angle_deg")?, number("head_edge")?) {
            (Some(alpha_deg), _) => HeadShape::Wedge { alpha_deg },
            (None, Some(edge)) => HeadShape::TwoFaced { edge },
            (None, None) => HeadShape::Block,
        };
        truth.insert(
            "particles".into(),
            row.get("particles").parse::<u64>().map(serde_json::Value::from).unwrap_or(serde_json::Value::Null),
        );
        runs.push(Run {
            earlier: Some(path.display().to_string()),
            scene: row.get("scene").to_string(),
            label: row.get("label").to_string(),
            body: row.get("body").to_string(),
            medium: row.get("medium").to_string(),
            truth: serde_json::Value::Object(truth),
            segments: row.get("segments").parse().with_context(|| format!("{}: segments", at()))?,
            mu: (number("mu_pb")?, number("mu_pp")?),
            head,
            measured_eta: number("processed_wave_efficiency")?,
            measured_a_l: number("processed_amplitude_to_wavelength")?,
        });
    }
    Ok(runs)
}

/// The tier's scene names: the thesis' scenes and sweeps, and the tier's own variants.
fn scene_names(tier: &str) -> Vec<String> {
    let mut names: Vec<String> =
        ["sandfish", "robot", "sweep-frequency", "sweep-amplitude", "sweep-periods", "sweep-segments", "sweep-robot-amplitude"]
            .iter()
            .map(|s| format!("{s}-{tier}"))
            .collect();
    if tier == "dem" {
        names.extend(
            [
                "sweep-friction-dem",
                "sandfish-flat-head-dem",
                "robot-rise-dem",
                "robot-standing-wave-dem",
                "robot-surface-dem",
                "robot-heads-dem",
                "robot-heads-ii-dem",
            ]
            .map(String::from),
        );
    } else {
        names.extend(["sandfish-flat-head-rft".to_string(), "sandfish-limbs-rft".to_string()]);
    }
    names
}

/// Simulates each scene of `names` found in `scenes_dir` into `runs_dir`: (name, file, wall s).
fn simulate_scenes(
    names: &[String],
    scenes_dir: &Path,
    runs_dir: &Path,
    quiet: bool,
    force: bool,
) -> anyhow::Result<Vec<(String, PathBuf, f64)>> {
    let mut ran = Vec::new();
    for name in names {
        let path = scenes_dir.join(format!("{name}.toml"));
        if !path.is_file() {
            eprintln!("reproduce: {} is missing; skipped", path.display());
            continue;
        }
        if !quiet {
            println!("reproduce: {}", path.display());
        }
        let started = std::time::Instant::now();
        crate::simulate::simulate_logged(&path, runs_dir, quiet, false, force).with_context(|| format!("simulating {}", path.display()))?;
        ran.push((name.clone(), path, started.elapsed().as_secs_f64()));
    }
    Ok(ran)
}

/// One run per scene × sweep point: its first view's truth, and what `process` measured on its
/// render (`measured`, by run name).
fn runs_of(
    ran: &[(String, PathBuf, f64)],
    runs_dir: &Path,
    measured: &BTreeMap<String, &sandswim_reports::SummaryRow>,
) -> anyhow::Result<Vec<Run>> {
    let mut runs = Vec::new();
    for (name, path, _) in ran {
        let scenes = sandswim_sim::Scene::load(path)?;
        for s in scenes {
            let base: PathBuf = if s.label.is_empty() { runs_dir.join(&s.name) } else { runs_dir.join(&s.name).join(&s.label) };
            let view = s.views[0].view.name();
            let dir = base.join(view);
            let truth: serde_json::Value =
                serde_json::from_slice(&std::fs::read(dir.join("truth.json")).with_context(|| format!("{}", dir.display()))?)?;
            let run_name = dir.strip_prefix(runs_dir).unwrap_or(&dir).to_string_lossy().into_owned();
            let m = measured.get(&run_name).filter(|r| r.status == sandswim_reports::RunStatus::Ok);
            runs.push(Run {
                earlier: None,
                scene: name.clone(),
                label: s.label.clone(),
                body: s.body.kind.name().to_string(),
                medium: s.medium.name.clone(),
                truth,
                segments: s.body.segments(),
                mu: (s.dem.mu_pb, s.dem.mu_pp),
                head: s.dem.head,
                measured_eta: m.and_then(|r| r.kinematics.wave_efficiency.value),
                measured_a_l: m.and_then(|r| r.kinematics.amplitude_to_wavelength.value),
            });
        }
    }
    Ok(runs)
}

/// Adds an earlier reproduction's runs of the scenes and points this one did not run; returns
/// how many.
fn carry_earlier(runs: &mut Vec<Run>, earlier: &[PathBuf], tier: &str) -> anyhow::Result<usize> {
    let mut carried = 0;
    for path in earlier {
        for r in earlier_runs(path, tier)? {
            if !runs.iter().any(|o| o.scene == r.scene && o.label == r.label) {
                runs.push(r);
                carried += 1;
            }
        }
    }
    Ok(carried)
}

/// A number to 5 decimals, or empty.
fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.5}")).unwrap_or_default()
}

/// `reproduction.csv`: each run's simulated numbers and what `process` measured on its render.
fn write_reproduction_csv(path: &Path, runs: &[Run]) -> anyhow::Result<()> {
    const COLUMNS: [&str; 29] = [
        "scene",
        "label",
        "tier",
        "segments",
        "amplitude_to_wavelength",
        "periods_on_body",
        "frequency_hz",
        "mu_pb",
        "mu_pp",
        "wave_efficiency",
        "forward_speed_mm_s",
        "forward_speed_bl_per_cycle",
        "particles",
        "active_particles",
        "model_wall_s",
        "processed_wave_efficiency",
        "processed_amplitude_to_wavelength",
        "body",
        "medium",
        "wavelength_mm",
        "cycles",
        "tightest_bend_to_half_width",
        "crushed_s",
        "wave_efficiency_over_run",
        "head_angle_deg",
        "head_edge",
        "rise_per_cycle_mm",
        "pitch_deg",
        "pitch_change_per_cycle_deg",
    ];
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(COLUMNS)?;
    for r in runs {
        let t = &r.truth;
        let finite = |v: f64| v.is_finite().then_some(v);
        let cells: [String; 29] = [
            r.scene.to_string(),
            r.label.to_string(),
            t["tier"].as_str().unwrap_or("").to_string(),
            r.segments.to_string(),
            format!("{:.4}", num(t, "amplitude_to_wavelength")),
            format!("{:.4}", num(t, "periods_on_body")),
            format!("{:.4}", num(t, "frequency_hz")),
            opt(r.mu.0).to_string(),
            opt(r.mu.1).to_string(),
            format!("{:.5}", num(t, "wave_efficiency")),
            format!("{:.3}", num(t, "forward_speed_mm_s")),
            format!("{:.5}", num(t, "forward_speed_bl_per_cycle")),
            t["particles"].to_string(),
            format!("{:.0}", num(t, "active_particles")),
            format!("{:.5}", num(t, "model_wall_s")),
            opt(r.measured_eta).to_string(),
            opt(r.measured_a_l).to_string(),
            r.body.to_string(),
            r.medium.to_string(),
            format!("{:.3}", num(t, "wavelength_mm")),
            opt(t["cycles"].as_f64()).to_string(),
            opt(t["tightest_bend_to_half_width"].as_f64()).to_string(),
            opt(crushed_s(r)).to_string(),
            opt(t["wave_efficiency_over_run"].as_f64()).to_string(),
            opt(finite(head_alpha(r))).to_string(),
            opt(finite(head_edge(r))).to_string(),
            opt(finite(vertical(r, "rise_per_cycle_mm"))).to_string(),
            opt(finite(vertical(r, "pitch_deg"))).to_string(),
            opt(finite(vertical(r, "pitch_change_per_cycle_deg"))).to_string(),
        ];
        csv.write_record(&cells)?;
    }
    sandswim_core::atomic_file::write_bytes_atomic(path, &csv.into_inner()?)?;
    Ok(())
}

/// The sections on η from the frequency sweep's slope and on the sandfish's head and limbs.
fn write_body_sections(md: &mut String, runs: &[Run], tier: &str) {
    // η as the slope of v_x/λ against f over the frequency sweep (the thesis' definition).
    let sweep: Vec<&Run> = runs.iter().filter(|r| r.scene == format!("sweep-frequency-{tier}")).collect();
    if sweep.len() >= 2 {
        let (sxy, sxx): (f64, f64) = sweep
            .iter()
            .map(|r| {
                (
                    num(&r.truth, "frequency_hz") * num(&r.truth, "forward_speed_mm_s") / num(&r.truth, "wavelength_mm"),
                    num(&r.truth, "frequency_hz").powi(2),
                )
            })
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let _ = writeln!(md, "η from the slope of v_x/λ against f over the frequency sweep: **{:.3}**\n", sxy / sxx);
    }
    // The body's variations (thesis §3.3.1: a flat head η ≈ 0.45 against 0.57 tapered; limbs out
    // ≈ 15 % lower).
    let plain = runs.iter().find(|r| r.scene == format!("sandfish-{tier}")).map(|r| num(&r.truth, "wave_efficiency"));
    let variants: Vec<(&str, f64)> = [("flat head", format!("sandfish-flat-head-{tier}")), ("limbs out", format!("sandfish-limbs-{tier}"))]
        .iter()
        .filter_map(|(what, scene)| runs.iter().find(|r| &r.scene == scene).map(|r| (*what, num(&r.truth, "wave_efficiency"))))
        .collect();
    if let (Some(eta0), false) = (plain, variants.is_empty()) {
        let _ = writeln!(
            md,
            "## The sandfish's head and limbs (§3.3.1)\n\n| body | η | against the tapered body |\n|---|---|---|\n| tapered, limbs along \
                the sides | {eta0:.3} | |"
        );
        for (what, eta) in variants {
            let _ = writeln!(md, "| {what} | {eta:.3} | {:+.0} % |", 100.0 * (eta / eta0 - 1.0));
        }
        md.push('\n');
    }
    write_vertical_section(md, runs, tier);
}

/// The robot free in the vertical plane (thesis §4.4): the block head's rise with a traveling
/// wave and with a standing one (Fig. 63–64), on the surface (Fig. 76), and by head shape.
fn write_vertical_section(md: &mut String, runs: &[Run], tier: &str) {
    let rows: Vec<(String, &Run)> = runs
        .iter()
        .filter(|r| r.truth.get("model_vertical").is_some_and(|v| !v.is_null()))
        .map(|r| {
            let what = match r.scene.strip_suffix(&format!("-{tier}")).unwrap_or(&r.scene) {
                "robot-rise" => "block head, traveling wave (Fig. 63, 64 B)".to_string(),
                "robot-standing-wave" => "block head, standing wave (Fig. 64 A)".to_string(),
                "robot-surface" => "block head on the surface (Fig. 76)".to_string(),
                "robot-heads" => format!("wedge head, α = {:.0}° (Fig. 69)", head_alpha(r)),
                "robot-heads-ii" => format!("two-faced head, h/H = {:.2} (Fig. 70)", head_edge(r)),
                other => other.to_string(),
            };
            (what, r)
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## The robot in the vertical plane (§4.4)\n\nFree in heave and pitch (`[dem] free`); over the cycles after the first.\n\n\
         | run | rise (mm/cycle) | pitch (°, nose down) | pitch change (°/cycle) | η | bl/cycle |\n|---|---|---|---|---|---|"
    );
    for (what, r) in rows {
        let _ = writeln!(
            md,
            "| {what} | {:+.1} | {:+.1} | {:+.2} | {:.3} | {:.3} |",
            vertical(r, "rise_per_cycle_mm"),
            vertical(r, "pitch_deg"),
            vertical(r, "pitch_change_per_cycle_deg"),
            num(&r.truth, "wave_efficiency"),
            num(&r.truth, "forward_speed_bl_per_cycle")
        );
    }
    md.push('\n');
}

/// The table of every run, the runs left out as crushed, and the round trip's sentence; returns
/// the worst round trip (η, A/λ relative).
fn write_every_run(md: &mut String, runs: &[Run]) -> (f64, f64) {
    let _ = writeln!(
        md,
        "## Every run\n\n| scene | point | η | bl/cycle | grains (simulated at a time) | model wall (s) | wall per \
        simulated cycle (s) | η from its render (simulated over the whole run, the start included) | A/λ from its render (true) \
        |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut worst = (0.0f64, 0.0f64);
    for r in runs {
        let (eta, al) = (num(&r.truth, "wave_efficiency"), num(&r.truth, "amplitude_to_wavelength"));
        // The render shows the whole run, a DEM run's start from rest with it: its η is what
        // processing it should give back (older truths without it: the steady η).
        let eta_run = r.truth["wave_efficiency_over_run"].as_f64().unwrap_or(eta);
        if let Some(m) = r.measured_eta {
            worst.0 = worst.0.max((m - eta_run).abs());
        }
        if let Some(m) = r.measured_a_l {
            worst.1 = worst.1.max((m / al - 1.0).abs());
        }
        let per_cycle = num(&r.truth, "model_wall_s") / num(&r.truth, "cycles");
        let point = match &r.earlier {
            Some(from) => format!("{} (earlier: {from})", r.label),
            None => r.label.clone(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.3} | {} ({:.0}) | {:.2} | {:.4} | {} ({eta_run:.3}) | {} ({:.3}) |",
            r.scene,
            point,
            eta,
            num(&r.truth, "forward_speed_bl_per_cycle"),
            r.truth["particles"],
            num(&r.truth, "active_particles"),
            num(&r.truth, "model_wall_s"),
            per_cycle,
            opt(r.measured_eta),
            opt(r.measured_a_l),
            al
        );
    }
    let unsound: Vec<&Run> = runs.iter().filter(|r| crushed(r)).collect();
    if !unsound.is_empty() {
        let _ = writeln!(
            md,
            "\nLeft out of the figures, their grains crushed against the body (loads past the crush mark, {:.0} times a grain's weight, \
                that only surfaces closing on a grain make; their forces, paths and η are not sound):\n",
            sandswim_sim::dem_tier::crush::crushing_load_in_weights()
        );
        for r in unsound {
            let bend = r.truth["tightest_bend_to_half_width"]
                .as_f64()
                .map(|b| {
                    format!(
                        "; its tightest bend's radius is {b:.2} of its half-width{}",
                        if b < 1.0 { ": the body folds onto itself" } else { "" }
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(md, "- {} {}: crushed for {:.0} ms{bend}", r.scene, r.label, 1e3 * crushed_s(r).unwrap_or(0.0));
        }
    }
    let missing = runs.iter().filter(|r| r.measured_eta.is_none()).count();
    let _ = writeln!(
        md,
        "\nRound trip: `process` on the renders gives η within {:.4} of the simulated (over the whole run the render shows) and A/λ within \
            {:.2} % ({} of {} runs measured; the rest rejected by the fitter's acceptance rules).",
        worst.0,
        100.0 * worst.1,
        runs.len() - missing,
        runs.len()
    );
    worst
}

pub fn reproduce(tier: &str, scenes_dir: &Path, out: &Path, quiet: bool, force: bool, earlier: &[PathBuf]) -> anyhow::Result<i32> {
    anyhow::ensure!(tier == "rft" || tier == "dem", "--tier must be rft or dem");
    let runs_dir = out.join("runs");
    let ran = simulate_scenes(&scene_names(tier), scenes_dir, &runs_dir, quiet, force)?;
    anyhow::ensure!(!ran.is_empty(), "no {tier} scenes found in {}", scenes_dir.display());
    let opts = sandswim_tracking::TrackOptions::default();
    let (_, rows) = crate::process::process(std::slice::from_ref(&runs_dir), &out.join("processed"), false, &opts, &[], true)?;
    let measured: BTreeMap<String, &sandswim_reports::SummaryRow> = rows.iter().map(|r| (r.run.clone(), r)).collect();
    let mut runs = runs_of(&ran, &runs_dir, &measured)?;
    let carried = carry_earlier(&mut runs, earlier, tier)?;
    write_reproduction_csv(&out.join("reproduction.csv"), &runs)?;

    // The figures: (file, title, x label, y label, scene, x of a run, y of a run).
    type Pick = fn(&Run) -> f64;
    let figures: [(&str, &str, &str, &str, &str, Pick, Pick); 10] = [
        (
            "speed-frequency",
            "Forward speed against frequency (Fig. 39)",
            "f (Hz)",
            "v_x (mm/s)",
            "sweep-frequency",
            |r| num(&r.truth, "frequency_hz"),
            |r| num(&r.truth, "forward_speed_mm_s"),
        ),
        (
            "eta-amplitude",
            "Wave efficiency against A/λ (Fig. 40–42)",
            "A/λ",
            "η",
            "sweep-amplitude",
            |r| num(&r.truth, "amplitude_to_wavelength"),
            |r| num(&r.truth, "wave_efficiency"),
        ),
        (
            "blcycle-amplitude",
            "Body lengths per cycle against A/λ (Fig. 43)",
            "A/λ",
            "bl/cycle",
            "sweep-amplitude",
            |r| num(&r.truth, "amplitude_to_wavelength"),
            |r| num(&r.truth, "forward_speed_bl_per_cycle"),
        ),
        (
            "blcycle-periods",
            "Body lengths per cycle against ξ (Fig. 44)",
            "ξ (periods on the body)",
            "bl/cycle",
            "sweep-periods",
            |r| num(&r.truth, "periods_on_body"),
            |r| num(&r.truth, "forward_speed_bl_per_cycle"),
        ),
        (
            "eta-segments",
            "Robot: η against segment number (Fig. 58)",
            "segments N",
            "η",
            "sweep-segments",
            |r| r.segments as f64,
            |r| num(&r.truth, "wave_efficiency"),
        ),
        (
            "robot-blcycle-amplitude",
            "Robot: body lengths per cycle against A/λ (Fig. 60)",
            "A/λ",
            "bl/cycle",
            "sweep-robot-amplitude",
            |r| num(&r.truth, "amplitude_to_wavelength"),
            |r| num(&r.truth, "forward_speed_bl_per_cycle"),
        ),
        (
            "speed-friction",
            "Speed against μ_pb, one line per μ_pp (Fig. 45)",
            "μ_pb",
            "v_x (mm/s)",
            "sweep-friction",
            |r| r.mu.0.unwrap_or(f64::NAN),
            |r| num(&r.truth, "forward_speed_mm_s"),
        ),
        (
            "rise-head-angle",
            "Robot: rise of the centre of mass per cycle against head angle α (Fig. 69 B)",
            "α (degrees)",
            "rise (mm/cycle)",
            "robot-heads",
            head_alpha,
            |r| vertical(r, "rise_per_cycle_mm"),
        ),
        (
            "pitch-head-angle",
            "Robot: change of pitch per cycle against head angle α (Fig. 71 B; nose down positive)",
            "α (degrees)",
            "pitch change (degrees/cycle)",
            "robot-heads",
            head_alpha,
            |r| vertical(r, "pitch_change_per_cycle_deg"),
        ),
        (
            "rise-head-edge",
            "Robot: rise of the centre of mass per cycle against the leading edge's height h/H (Fig. 70)",
            "h/H",
            "rise (mm/cycle)",
            "robot-heads-ii",
            head_edge,
            |r| vertical(r, "rise_per_cycle_mm"),
        ),
    ];
    let mut md = format!(
        "# Reproduction, {tier} tier\n\nMade by `sandswim reproduce --tier {tier} --out DIR`: every run's numbers in `reproduction.csv`.\n\n"
    );
    if carried > 0 {
        let _ = writeln!(
            md,
            "{carried} of the {} runs below are an earlier reproduction's (`--earlier`; marked in the table of every run), the rest this one's.\n",
            runs.len()
        );
    }
    let mut drawn: Vec<(String, String)> = Vec::new();
    for (file, title, xl, yl, scene, fx, fy) in figures {
        let scene = format!("{scene}-{tier}");
        let mut by_line: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for r in runs.iter().filter(|r| r.scene == scene && !crushed(r)) {
            let line = if file == "speed-friction" { format!("μ_pp = {}", r.mu.1.unwrap_or(f64::NAN)) } else { tier.to_string() };
            by_line.entry(line).or_default().push((fx(r), fy(r)));
        }
        if by_line.is_empty() {
            continue;
        }
        let series: Vec<(String, Vec<(f64, f64)>)> = by_line
            .into_iter()
            .map(|(k, mut v)| {
                v.sort_by(|a, b| a.0.total_cmp(&b.0));
                (k, v)
            })
            .collect();
        let svg = sandswim_reports::charts::lines::lines_svg(&format!("{title}, {tier}"), xl, yl, &series).map_err(anyhow::Error::msg)?;
        sandswim_reports::charts::png::write_figure(&out.join(format!("{file}.svg")), &svg).map_err(anyhow::Error::msg)?;
        drawn.push((format!("{title}, {tier}"), format!("{file}.svg")));
        let _ = writeln!(md, "## {title}\n\n![{file}]({file}.svg)\n\n| {xl} | {yl} |\n|---|---|");
        for (_, pts) in &series {
            for p in pts {
                let _ = writeln!(md, "| {:.3} | {:.4} |", p.0, p.1);
            }
        }
        md.push('\n');
    }
    write_body_sections(&mut md, &runs, tier);
    let worst = write_every_run(&mut md, &runs);
    sandswim_core::atomic_file::write_bytes_atomic(&out.join("reproduction.md"), md.as_bytes())?;
    let links = [
        ("the numbers (reproduction.md)".to_string(), "reproduction.md".to_string()),
        ("every run (reproduction.csv)".to_string(), "reproduction.csv".to_string()),
        ("the renders, processed (processed/report.html)".to_string(), "processed/report.html".to_string()),
    ];
    sandswim_reports::html_report::write_figure_page(
        &out.join("report.html"),
        &format!("Reproduction, {tier} tier"),
        &format!("{} runs of the thesis' swimming results from the {tier} tier, beside their processed renders.", runs.len()),
        &links,
        &drawn,
    )
    .map_err(anyhow::Error::msg)?;
    if !quiet {
        for (name, _, s) in &ran {
            println!("  {name}: {s:.1} s");
        }
        println!(
            "reproduce ({tier}): {} runs; η round trip within {:.4}, A/λ within {:.2} %; {}",
            runs.len(),
            worst.0,
            100.0 * worst.1,
            out.join("reproduction.md").display()
        );
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sandswim_sim::dem_tier::head_shape::HeadShape;

    fn run(scene: &str, head: HeadShape, vertical: Option<(f64, f64, f64)>) -> Run {
        let mut truth = serde_json::json!({ "wave_efficiency": 0.4, "forward_speed_bl_per_cycle": 0.3 });
        if let Some((rise, pitch, change)) = vertical {
            truth["model_vertical"] =
                serde_json::json!({ "rise_per_cycle_mm": rise, "pitch_deg": pitch, "pitch_change_per_cycle_deg": change });
        }
        Run {
            earlier: None,
            scene: scene.into(),
            label: String::new(),
            body: "robot".into(),
            medium: "plastic-6mm".into(),
            truth,
            segments: 7,
            mu: (None, None),
            head,
            measured_eta: None,
            measured_a_l: None,
        }
    }

    /// The vertical plane's table lists the free runs by what they test, and leaves out the
    /// held ones; without a free run there is no section.
    #[test]
    fn the_vertical_section_names_each_free_run() {
        let runs = vec![
            run("robot-dem", HeadShape::Block, None),
            run("robot-rise-dem", HeadShape::Block, Some((12.5, -3.0, -1.25))),
            run("robot-heads-dem", HeadShape::Wedge { alpha_deg: 140.0 }, Some((-4.0, 2.0, 0.5))),
            run("robot-heads-ii-dem", HeadShape::TwoFaced { edge: 0.25 }, Some((0.1, 0.0, 0.0))),
        ];
        let mut md = String::new();
        write_vertical_section(&mut md, &runs, "dem");
        assert!(md.contains("| block head, traveling wave (Fig. 63, 64 B) | +12.5 | -3.0 | -1.25 | 0.400 | 0.300 |"), "{md}");
        assert!(
            md.contains("| wedge head, α = 140° (Fig. 69) | -4.0 |") && md.contains("| two-faced head, h/H = 0.25 (Fig. 70) |"),
            "{md}"
        );
        assert!(!md.contains("robot-dem"), "{md}");
        let mut none = String::new();
        write_vertical_section(&mut none, &runs[..1], "dem");
        assert!(none.is_empty());
    }
}
