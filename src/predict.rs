//! `sandswim predict MEASURED_OUT --out OUT`: each accepted run of a `process` output simulated
//! at its own kinematics — the thesis' test of a model: driven with the animal's measured A/λ,
//! ξ and f (and its body length), does it swim with the animal's η?
//!
//! Per run: a scene (`OUT/scenes/RUN.toml`, so any run can be repeated with `simulate`, at DEM
//! fidelity by changing its `tier`), run in the chosen tier (`auto`: the tier-agreement table's
//! choice, printed with its reason). In the cheap tiers the run is simulated again at the
//! measured A/λ and ξ ± their standard errors, and the prediction's band is the spread this
//! gives (the half-differences added in quadrature); the DEM's band is not computed and the
//! table says what it would cost. Written: `OUT/predict.csv` (last), groups by `--group-by`
//! (`OUT/predict-groups.csv`), the figures and `OUT/report.html`.

use crate::cli_values::PredictTierArg;
use crate::progress::Progress;
use sandswim_reports::charts::xy_errors::{xy_errors_svg, Reference, XyPoint};
use sandswim_reports::{RunStatus, SummaryRow};
use sandswim_sim::scene::Tier;
use sandswim_sim::{BodyKind, Gait, Scene};
use std::path::{Path, PathBuf};

/// What `predict` is asked.
pub struct PredictOptions {
    pub tier: PredictTierArg,
    pub body: Option<BodyKind>,
    pub medium: Option<String>,
    /// The folder of the media's force laws and the tier-agreement table (`media/`).
    pub media: PathBuf,
    pub group_by: Vec<String>,
    pub cycles: f64,
    pub force: bool,
    pub yes: bool,
    pub quiet: bool,
}

/// A DEM workload past this many estimated seconds needs `--yes`.
const CONFIRM_ABOVE_S: f64 = 3600.0;

/// A measured quantity and its standard error (NaN where the run has none).
#[derive(Clone, Copy, Debug)]
pub struct Measure {
    pub value: f64,
    pub se: f64,
}

impl Measure {
    fn of(v: &sandswim_reports::Value) -> Option<Measure> {
        v.value.filter(|x| x.is_finite()).map(|value| Measure { value, se: v.se.unwrap_or(f64::NAN) })
    }
}

/// One accepted run, read for prediction.
#[derive(Clone, Debug)]
pub struct MeasuredRun {
    pub run: String,
    pub body: BodyKind,
    pub medium: String,
    pub length_mm: Option<f64>,
    pub amplitude_to_wavelength: Measure,
    pub periods_on_body: Measure,
    pub frequency_hz: Measure,
    pub forward_speed_mm_s: Option<Measure>,
    pub wave_efficiency: Option<Measure>,
    pub metadata: std::collections::BTreeMap<String, String>,
}

/// The body a run's metadata names: its `body` key, or its `subject` (a render's `sim:robot`,
/// or a name holding "robot", "flat-head" or "sandfish").
pub fn body_of_metadata(meta: &std::collections::BTreeMap<String, String>) -> Option<BodyKind> {
    if let Some(b) = meta.get("body").and_then(|b| BodyKind::parse(b.trim())) {
        return Some(b);
    }
    let subject = meta.get("subject")?.to_ascii_lowercase();
    let subject = subject.strip_prefix("sim:").unwrap_or(&subject);
    if let Some(b) = BodyKind::parse(subject) {
        return Some(b);
    }
    [
        ("robot", BodyKind::Robot),
        ("flat-head", BodyKind::SandfishFlatHead),
        ("sandfish", BodyKind::Sandfish),
        ("scincus", BodyKind::Sandfish),
    ]
    .into_iter()
    .find(|(word, _)| subject.contains(word))
    .map(|(_, b)| b)
}

/// Runs left out, each with why: (run, reason).
pub type Skipped = Vec<(String, String)>;

/// Splits a `process` output's rows into the runs to predict and those skipped (run, why); a
/// run with no body or medium is an error naming it, as is a study with no accepted run.
pub fn measured_runs(
    rows: &[SummaryRow],
    body: Option<BodyKind>,
    medium: Option<&str>,
    dir: &Path,
) -> anyhow::Result<(Vec<MeasuredRun>, Skipped)> {
    let (mut runs, mut skipped, mut missing) = (Vec::new(), Vec::new(), Vec::new());
    for r in rows {
        let name = r.run.clone();
        if r.status != RunStatus::Ok {
            skipped.push((name, format!("{} by process: {}", r.status.name(), r.reason)));
            continue;
        }
        let k = &r.kinematics;
        let (Some(al), Some(xi), Some(f)) =
            (Measure::of(&k.amplitude_to_wavelength), Measure::of(&k.periods_on_body), Measure::of(&k.frequency_hz))
        else {
            skipped.push((name, "no fitted A/λ, ξ and f (a marker or sagittal run)".into()));
            continue;
        };
        let b = body.or_else(|| body_of_metadata(&r.metadata));
        let m = medium.map(str::to_string).or_else(|| r.metadata.get("medium").cloned());
        let (Some(b), Some(m)) = (b, m) else {
            missing.push(format!(
                "{name}: {} (run.toml's `subject`/`body` and `medium`, or --body and --medium)",
                match (b, r.metadata.get("medium")) {
                    (None, None) => "no body and no medium".to_string(),
                    (None, _) => format!("no body (subject `{}`)", r.metadata.get("subject").map(String::as_str).unwrap_or("")),
                    _ => "no medium".to_string(),
                }
            ));
            continue;
        };
        runs.push(MeasuredRun {
            run: name,
            body: b,
            medium: m,
            length_mm: r.body_length_mm.filter(|l| l.is_finite() && *l > 0.0),
            amplitude_to_wavelength: al,
            periods_on_body: xi,
            frequency_hz: f,
            forward_speed_mm_s: Measure::of(&k.forward_speed_mm_s),
            wave_efficiency: Measure::of(&k.wave_efficiency),
            metadata: r.metadata.clone(),
        });
    }
    anyhow::ensure!(missing.is_empty(), "{}: runs that say no body or medium to simulate:\n  {}", dir.display(), missing.join("\n  "));
    if runs.is_empty() {
        let listed: Vec<String> = skipped.iter().map(|(r, why)| format!("{r}: {why}")).collect();
        anyhow::bail!("{}: no accepted run with fitted kinematics to predict ({} runs: {})", dir.display(), rows.len(), listed.join("; "));
    }
    Ok((runs, skipped))
}

/// The scene of a run at (A/λ, ξ): its text, for `OUT/scenes/RUN.toml` and to run.
pub fn scene_text(
    m: &MeasuredRun,
    tier: Tier,
    reason: &str,
    law: &Path,
    amplitude_to_wavelength: f64,
    periods_on_body: f64,
    cycles: f64,
) -> anyhow::Result<String> {
    let name = m.run.replace('/', "_");
    let mut t = format!(
        "# Made by `sandswim predict` from the measured run {}: A/λ {:.4}, ξ {:.3}, f {:.3} Hz.\n",
        m.run, m.amplitude_to_wavelength.value, m.periods_on_body.value, m.frequency_hz.value
    );
    if !reason.is_empty() {
        t.push_str(&format!("# tier: {reason}\n"));
    }
    t.push_str(&format!("name = {}\nbody = \"{}\"\n", toml_string(&name), m.body.name()));
    if let Some(l) = m.length_mm {
        t.push_str(&format!("length_mm = {l}\n"));
    }
    t.push_str(&format!("tier = \"{}\"\ncycles = {cycles}\nfps = 50\nseed = 1\n\n[gait]\n", tier.name()));
    match m.body {
        BodyKind::Robot => {
            let (beta0, xi) = serpenoid_for_fitted(m, amplitude_to_wavelength, periods_on_body)?;
            t.push_str(&format!(
                "kind = \"serpenoid\"\n# β0 and the joints' periods give the chain's fitted sinusoid the measured A/λ \
                {amplitude_to_wavelength:.4} and ξ {periods_on_body:.3}\nbeta0_deg = {}\nperiods_on_body = {xi}\n",
                beta0.to_degrees()
            ));
        }
        _ => t.push_str(&format!(
            "kind = \"traveling-wave\"\namplitude_to_wavelength = {amplitude_to_wavelength}\nperiods_on_body = {periods_on_body}\n"
        )),
    }
    t.push_str(&format!("frequency_hz = {}\n\n[medium]\nname = {}\n", m.frequency_hz.value, toml_string(&m.medium)));
    if let Some(p) = m.metadata.get("packing").filter(|p| ["loose", "close", "as-poured"].contains(&p.as_str())) {
        t.push_str(&format!("packing = \"{p}\"\n"));
    }
    t.push_str(&format!("rft_law = {}\n\n", toml_string(&law.display().to_string())));
    if tier == Tier::Rft {
        // The RFT's head: the run's own (a render's `head`), else the robot's block head.
        let head = match m.metadata.get("head").map(String::as_str) {
            Some(h @ ("flat" | "tapered")) => h,
            _ if m.body == BodyKind::Robot => "flat",
            _ => "tapered",
        };
        t.push_str(&format!("[rft]\nhead = \"{head}\"\n\n"));
    }
    // A view, so `simulate` of the scene renders what the run would look like: the body and
    // its path (a body length or two) across the frame.
    let length = m.length_mm.unwrap_or(if m.body == BodyKind::Robot { 480.0 } else { 120.0 });
    t.push_str(&format!("[[view]]\nkind = \"xray-dorsal\"\nwidth = 512\nheight = 512\nmm_per_px = {:.3}\n", length / 200.0));
    Ok(t)
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// The serpenoid gait (β0 in rad, the joints' periods on the body) whose chain's fitted
/// sinusoid has the measured A/λ and ξ as `process` measures them (ξ: the body's arc over the
/// fitted sinusoid's arc per period). A 7-segment chain's fitted λ is not its joints' period, so
/// both are solved: β0 by bisection for the A/λ (it grows with β0 over the gaits a robot swims
/// with, found by regula falsi) inside a fixed-point iteration on the joints' periods for ξ.
fn serpenoid_for_fitted(m: &MeasuredRun, target_al: f64, target_xi: f64) -> anyhow::Result<(f64, f64)> {
    let body = sandswim_sim::body::robot(7);
    let wave = |b: f64, xi: f64| {
        let (a, l) = sandswim_sim::truth::wave_geometry(&body, &Gait::Serpenoid { beta0_rad: b, periods_on_body: xi, frequency_hz: 1.0 });
        (a / l, body.length_mm / (l * sandswim_fitting::run_fit::arc_per_wavelength(a / l)))
    };
    let beta0_at = |xi: f64| -> anyhow::Result<f64> {
        let (mut lo, mut hi) = (1e-3, 1.2);
        let (r_lo, r_hi) = (wave(lo, xi).0, wave(hi, xi).0);
        anyhow::ensure!(
            r_lo <= target_al && target_al <= r_hi,
            "{}: A/λ {target_al:.3} is outside what the 7-segment robot's serpenoid gait reaches at ξ {xi:.2} ({r_lo:.3}–{r_hi:.3})",
            m.run
        );
        // Regula falsi with the Illinois step: a handful of chain fits, not forty.
        let (mut f_lo, mut f_hi) = (r_lo - target_al, r_hi - target_al);
        let mut side = 0;
        for _ in 0..60 {
            let mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
            let f_mid = wave(mid, xi).0 - target_al;
            if f_mid.abs() < 1e-9 * target_al || hi - lo < 1e-12 {
                return Ok(mid);
            }
            if (f_mid < 0.0) == (f_lo < 0.0) {
                (lo, f_lo) = (mid, f_mid);
                if side == -1 {
                    f_hi *= 0.5;
                }
                side = -1;
            } else {
                (hi, f_hi) = (mid, f_mid);
                if side == 1 {
                    f_lo *= 0.5;
                }
                side = 1;
            }
        }
        Ok(0.5 * (lo + hi))
    };
    let mut xi = target_xi;
    let mut beta0 = beta0_at(xi)?;
    for _ in 0..8 {
        let fitted_xi = wave(beta0, xi).1;
        if (fitted_xi / target_xi - 1.0).abs() < 1e-4 {
            break;
        }
        xi *= target_xi / fitted_xi;
        beta0 = beta0_at(xi)?;
    }
    Ok((beta0, xi))
}

/// A simulated run: η, v_x, bl/cycle, the scene's own A/λ (its truth's) and the wall time.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Simulated {
    pub wave_efficiency: f64,
    pub forward_speed_mm_s: f64,
    pub bl_per_cycle: f64,
    pub amplitude_to_wavelength: f64,
    pub wall_s: f64,
}

/// Runs the scene `text` (as if at `path`), the DEM's beds and records under `runs`. A DEM
/// run's result is kept beside its records (`runs/SCENE/predicted.json`, with the scene's
/// digest) and read back for the same scene unless `force`: a study stopped part-way goes on.
pub fn run_scene(text: &str, path: &Path, runs: &Path, force: bool, progress: &mut sandswim_core::Progress) -> anyhow::Result<Simulated> {
    let started = std::time::Instant::now();
    let scenes = Scene::parse(text, path)?;
    let scene = scenes.first().ok_or_else(|| anyhow::anyhow!("{}: the scene made no run", path.display()))?;
    let kept = (scene.tier == Tier::Dem).then(|| runs.join(&scene.name).join("predicted.json"));
    let digest = sandswim_sim::simulate::scene_digest(scene);
    if let (Some(file), false) = (&kept, force) {
        let earlier = std::fs::read_to_string(file).ok().and_then(|t| serde_json::from_str::<(String, Simulated)>(&t).ok());
        if let Some((_, sim)) = earlier.filter(|(d, _)| *d == digest) {
            progress(&format!("kept from an earlier run of the same scene ({}; --force runs it again)", file.display()));
            return Ok(sim);
        }
    }
    let m = sandswim_sim::simulate::motion_in(scene, Some(runs), progress)?;
    let f = scene.gait.frequency_hz();
    let sim = Simulated {
        wave_efficiency: m.speed_mm_s / (f * m.wavelength_mm),
        forward_speed_mm_s: m.speed_mm_s,
        bl_per_cycle: m.speed_mm_s / (f * scene.body.length_mm),
        amplitude_to_wavelength: m.amplitude_mm / m.wavelength_mm,
        wall_s: started.elapsed().as_secs_f64(),
    };
    if let Some(file) = kept {
        sandswim_core::atomic_file::write_bytes_atomic(&file, serde_json::to_string(&(digest, sim))?.as_bytes())?;
    }
    Ok(sim)
}

/// The prediction's band from the runs at A/λ ± SE and ξ ± SE: the half-differences of η in
/// quadrature (NaN when the run has no SEs).
pub fn band(eta_at: &[(f64, f64); 2]) -> f64 {
    eta_at.iter().map(|(lo, hi)| (0.5 * (hi - lo)).powi(2)).sum::<f64>().sqrt()
}

/// One line of `predict.csv`.
struct Line {
    m: MeasuredRun,
    tier: Tier,
    reason: String,
    sim: Simulated,
    band_se: Option<f64>,
    band_note: String,
    scene: String,
}

const COLUMNS: [&str; 27] = [
    "run",
    "body",
    "medium",
    "body_length_mm",
    "amplitude_to_wavelength",
    "amplitude_to_wavelength_se",
    "periods_on_body",
    "periods_on_body_se",
    "frequency_hz",
    "frequency_hz_se",
    "forward_speed_mm_s",
    "forward_speed_mm_s_se",
    "wave_efficiency",
    "wave_efficiency_se",
    "sim_amplitude_to_wavelength",
    "sim_forward_speed_mm_s",
    "sim_wave_efficiency",
    "sim_bl_per_cycle",
    "sim_wave_efficiency_band_se",
    "eta_difference",
    "eta_difference_in_se",
    "tier",
    "tier_reason",
    "wall_s",
    "band",
    "scene",
    "group",
];

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        String::new()
    }
}

impl Line {
    fn eta_difference(&self) -> f64 {
        self.sim.wave_efficiency - self.m.wave_efficiency.map_or(f64::NAN, |e| e.value)
    }
    fn eta_difference_in_se(&self) -> f64 {
        self.eta_difference() / self.m.wave_efficiency.map_or(f64::NAN, |e| e.se)
    }
    fn cells(&self, keys: &[String]) -> Vec<String> {
        let m = &self.m;
        let pair = |x: Option<Measure>| x.map_or([String::new(), String::new()], |x| [num(x.value), num(x.se)]);
        let mut c = vec![m.run.clone(), m.body.name().to_string(), m.medium.clone(), m.length_mm.map_or(String::new(), num)];
        for x in [Some(m.amplitude_to_wavelength), Some(m.periods_on_body), Some(m.frequency_hz), m.forward_speed_mm_s, m.wave_efficiency] {
            c.extend(pair(x));
        }
        c.extend([
            num(self.sim.amplitude_to_wavelength),
            num(self.sim.forward_speed_mm_s),
            num(self.sim.wave_efficiency),
            num(self.sim.bl_per_cycle),
            self.band_se.map_or(String::new(), num),
            num(self.eta_difference()),
            num(self.eta_difference_in_se()),
            self.tier.name().to_string(),
            self.reason.clone(),
            format!("{:.3}", self.sim.wall_s),
            self.band_note.clone(),
            self.scene.clone(),
            group_key(m, keys),
        ]);
        c
    }
}

fn group_key(m: &MeasuredRun, keys: &[String]) -> String {
    keys.iter().map(|k| m.metadata.get(k).cloned().unwrap_or_default()).collect::<Vec<_>>().join(" / ")
}

/// The tier for a run and why.
fn tier_for(m: &MeasuredRun, opts: &PredictOptions, table: Option<&[sandswim_sim::tier_choice::AgreementRow]>) -> (Tier, String) {
    match opts.tier {
        PredictTierArg::Rft => (Tier::Rft, "asked for (--tier rft)".into()),
        PredictTierArg::Dem => (Tier::Dem, "asked for (--tier dem)".into()),
        PredictTierArg::Auto => sandswim_sim::tier_choice::choose(
            table.unwrap_or(&[]),
            m.body.name(),
            m.body.default_segments(),
            &m.medium,
            m.amplitude_to_wavelength.value,
            m.periods_on_body.value,
        ),
    }
}

/// Estimated DEM wall time of one run (s): the median of the tier table's DEM runs of the body
/// in the medium (at their own lengths), scaled by the cycles asked over theirs (2).
fn dem_estimate_s(m: &MeasuredRun, table: &[sandswim_sim::tier_choice::AgreementRow], cycles: f64) -> Option<f64> {
    let mut w: Vec<f64> = table
        .iter()
        .filter(|r| r.body == m.body.name() && r.medium == m.medium && r.wall_dem_s.is_finite())
        .map(|r| r.wall_dem_s)
        .collect();
    if w.is_empty() {
        return None;
    }
    w.sort_by(f64::total_cmp);
    Some(w[w.len() / 2] * cycles / 2.0)
}

pub fn predict(measured: &Path, out: &Path, opts: &PredictOptions) -> anyhow::Result<i32> {
    let rows = crate::compare::read_rows(measured)?;
    let (runs, skipped) = measured_runs(&rows, opts.body, opts.medium.as_deref(), measured)?;
    let table_path = opts.media.join("tier-agreement.csv");
    let table = match opts.tier {
        PredictTierArg::Auto => Some(sandswim_sim::tier_choice::read_table(&table_path).map_err(|e| {
            anyhow::anyhow!("--tier auto chooses from {}: {e} (or give --tier rft|dem; --media names the folder)", table_path.display())
        })?),
        _ => sandswim_sim::tier_choice::read_table(&table_path).ok(),
    };
    // Every run's tier and force law first: a missing law is an error before anything runs.
    let mut plan = Vec::new();
    for m in &runs {
        let (tier, reason) = tier_for(m, opts, table.as_deref());
        let law = opts.media.join(format!("rft-{}.toml", m.medium));
        anyhow::ensure!(
            law.is_file(),
            "{}: medium `{}` has no force law at {} (the media with laws: {}; --medium sets one, --media their folder)",
            m.run,
            m.medium,
            law.display(),
            known_media(&opts.media).join(", ")
        );
        let law = std::fs::canonicalize(&law).unwrap_or(law);
        plan.push((m.clone(), tier, reason, law));
    }
    let dem: Vec<&MeasuredRun> = plan.iter().filter(|p| p.1 == Tier::Dem).map(|p| &p.0).collect();
    if !dem.is_empty() {
        let each: Vec<Option<f64>> = dem.iter().map(|m| dem_estimate_s(m, table.as_deref().unwrap_or(&[]), opts.cycles)).collect();
        let total: f64 = each.iter().map(|e| e.unwrap_or(f64::NAN)).sum();
        let said = if total.is_finite() {
            format!("about {:.1} h", total / 3600.0)
        } else {
            "unknown (no DEM run of the body in the medium in the tier table)".into()
        };
        println!("{} of {} runs go to the DEM: estimated {said} of work on this machine", dem.len(), plan.len());
        anyhow::ensure!(
            opts.yes || (total.is_finite() && total <= CONFIRM_ABOVE_S),
            "the DEM runs' estimated cost is {said}, over an hour or unknown: pass --yes to run them (or --tier rft)"
        );
    }
    let scenes_dir = out.join("scenes");
    let runs_dir = out.join("runs");
    std::fs::create_dir_all(&scenes_dir).map_err(|e| anyhow::anyhow!("{}: {e}", scenes_dir.display()))?;
    // A half-written table from an earlier run must not look complete while this one works.
    let csv_path = out.join("predict.csv");
    if csv_path.exists() {
        std::fs::remove_file(&csv_path).map_err(|e| anyhow::anyhow!("{}: {e}", csv_path.display()))?;
    }
    let progress = Progress::new(opts.quiet);
    let bar = progress.overall(plan.len(), "runs");
    let mut lines = Vec::new();
    let mut failed = Vec::new();
    for (m, tier, reason, law) in plan {
        let file = scenes_dir.join(format!("{}.toml", m.run.replace('/', "_")));
        let text = scene_text(&m, tier, &reason, &law, m.amplitude_to_wavelength.value, m.periods_on_body.value, opts.cycles)?;
        sandswim_core::atomic_file::write_bytes_atomic(&file, text.as_bytes())?;
        let mut tell = progress.teller(&bar, format!("{} ({})", m.run, tier.name()));
        let each = (tier == Tier::Dem).then(|| dem_estimate_s(&m, table.as_deref().unwrap_or(&[]), opts.cycles)).flatten();
        if tier == Tier::Dem {
            tell(&format!(
                "DEM, estimated {}; beds kept in {}",
                each.map_or("an unknown time".into(), |s| format!("{:.0} min", s / 60.0)),
                runs_dir.display()
            ));
        }
        let result = run_scene(&text, &file, &runs_dir, opts.force, &mut tell).and_then(|sim| {
            // The band, where a run costs milliseconds.
            let (band_se, band_note) = if tier == Tier::Dem {
                (
                    None,
                    format!(
                        "not computed: 4 more DEM runs, about {}",
                        each.map_or("an unknown time".into(), |s| format!("{:.0} min", 4.0 * s / 60.0))
                    ),
                )
            } else {
                let (al, xi) = (m.amplitude_to_wavelength, m.periods_on_body);
                if al.se.is_finite() && xi.se.is_finite() {
                    let eta = |a: f64, x: f64| -> anyhow::Result<f64> {
                        Ok(run_scene(&scene_text(&m, tier, "", &law, a, x, opts.cycles)?, &file, &runs_dir, opts.force, &mut |_| {})?
                            .wave_efficiency)
                    };
                    let at = [
                        (eta(al.value - al.se, xi.value)?, eta(al.value + al.se, xi.value)?),
                        (eta(al.value, xi.value - xi.se)?, eta(al.value, xi.value + xi.se)?),
                    ];
                    (Some(band(&at)), "A/λ ± SE and ξ ± SE, in quadrature".to_string())
                } else {
                    (None, "not computed: the run has no SE of A/λ or ξ".to_string())
                }
            };
            Ok((sim, band_se, band_note))
        });
        match result {
            Ok((sim, band_se, band_note)) => {
                let l = Line {
                    m,
                    tier,
                    reason,
                    sim,
                    band_se,
                    band_note,
                    scene: format!("scenes/{}", file.file_name().unwrap().to_string_lossy()),
                };
                if !opts.quiet {
                    progress.println(&summary_line(&l));
                }
                lines.push(l);
            }
            Err(e) => failed.push((m.run.clone(), format!("{e:#}"))),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if lines.is_empty() {
        let listed: Vec<String> = failed.iter().map(|(r, why)| format!("{r}: {why}")).collect();
        anyhow::bail!("no run could be simulated (nothing written but the scenes):\n  {}", listed.join("\n  "));
    }
    write_outputs(out, &lines, &skipped, &failed, opts)?;
    for (r, why) in &skipped {
        println!("  skipped {r}: {why}");
    }
    for (r, why) in &failed {
        eprintln!("error: {r}: {why}");
    }
    println!("predict: {} runs simulated, {} skipped, {} failed; table {}", lines.len(), skipped.len(), failed.len(), csv_path.display());
    Ok(if failed.is_empty() { 0 } else { 1 })
}

fn summary_line(l: &Line) -> String {
    let measured = l.m.wave_efficiency.map_or("—".to_string(), |e| format!("{:.3} ± {:.3}", e.value, e.se));
    let band = l.band_se.map_or(String::new(), |b| format!(" ± {b:.3}"));
    format!(
        "{}: A/λ {:.3}, ξ {:.2}, f {:.2} Hz — η {:.3}{band} ({}, {:.2} s) against measured {measured}",
        l.m.run,
        l.m.amplitude_to_wavelength.value,
        l.m.periods_on_body.value,
        l.m.frequency_hz.value,
        l.sim.wave_efficiency,
        l.tier.name(),
        l.sim.wall_s
    )
}

/// The media with a force law in `media` (for an error's hint).
fn known_media(media: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(media)
        .map(|d| {
            d.flatten()
                .filter_map(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n.strip_prefix("rft-").and_then(|n| n.strip_suffix(".toml")).map(str::to_string)
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    if v.is_empty() {
        v.push(format!("none in {}", media.display()));
    }
    v
}

/// The lines by their group's key (the values of `keys`), in key order.
fn by_group<'a>(lines: &'a [Line], keys: &[String]) -> std::collections::BTreeMap<String, Vec<&'a Line>> {
    let mut by: std::collections::BTreeMap<String, Vec<&Line>> = std::collections::BTreeMap::new();
    for l in lines {
        by.entry(group_key(&l.m, keys)).or_default().push(l);
    }
    by
}

/// The groups' table: per group the runs, the mean measured and simulated η, the mean
/// difference and the root mean square of the differences in SE units.
fn group_rows(lines: &[Line], keys: &[String]) -> Vec<Vec<String>> {
    by_group(lines, keys)
        .into_iter()
        .map(|(k, ls)| {
            let mean = |f: &dyn Fn(&Line) -> f64| {
                let v: Vec<f64> = ls.iter().map(|l| f(l)).filter(|v| v.is_finite()).collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            vec![
                k,
                ls.len().to_string(),
                num(mean(&|l| l.m.wave_efficiency.map_or(f64::NAN, |e| e.value))),
                num(mean(&|l| l.sim.wave_efficiency)),
                num(mean(&|l| l.eta_difference())),
                num(mean(&|l| l.eta_difference_in_se().powi(2)).sqrt()),
            ]
        })
        .collect()
}

fn csv_bytes(header: &[String], rows: &[Vec<String>]) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    Ok(w.into_inner()?)
}

fn write_outputs(
    out: &Path,
    lines: &[Line],
    skipped: &[(String, String)],
    failed: &[(String, String)],
    opts: &PredictOptions,
) -> anyhow::Result<()> {
    let keys = &opts.group_by;
    let header: Vec<String> = COLUMNS.iter().map(|c| c.to_string()).collect();
    let rows: Vec<Vec<String>> = lines.iter().map(|l| l.cells(keys)).collect();
    let group_header: Vec<String> =
        ["group", "runs", "wave_efficiency_mean", "sim_wave_efficiency_mean", "eta_difference_mean", "eta_difference_in_se_rms"]
            .map(String::from)
            .to_vec();
    let groups = group_rows(lines, keys);
    if !keys.is_empty() {
        sandswim_core::atomic_file::write_bytes_atomic(&out.join("predict-groups.csv"), &csv_bytes(&group_header, &groups)?)?;
    }
    // The figures: predicted against measured η, and the residual against A/λ and f, a series
    // per group.
    let by = by_group(lines, keys);
    let label = |k: &str| if k.is_empty() { "runs".to_string() } else { k.to_string() };
    let eta_se = |l: &Line| l.m.wave_efficiency.map_or(f64::NAN, |e| e.se);
    let eta_v = |l: &Line| l.m.wave_efficiency.map_or(f64::NAN, |e| e.value);
    let series = |x: &dyn Fn(&Line) -> (f64, f64), y: &dyn Fn(&Line) -> (f64, f64)| -> Vec<(String, Vec<XyPoint>)> {
        by.iter()
            .map(|(k, ls)| {
                (
                    label(k),
                    ls.iter()
                        .map(|l| {
                            let ((x, x_se), (y, y_se)) = (x(l), y(l));
                            XyPoint { x, x_se, y, y_se }
                        })
                        .collect(),
                )
            })
            .collect()
    };
    let band = |l: &Line| l.band_se.unwrap_or(f64::NAN);
    let figures = [
        (
            "predict-eta.svg",
            xy_errors_svg(
                "Simulated against measured η (bars: the measurement's SE, the prediction's band)",
                "measured η",
                "simulated η",
                &series(&|l| (eta_v(l), eta_se(l)), &|l| (l.sim.wave_efficiency, band(l))),
                Reference::Identity,
            )?,
        ),
        (
            "predict-residual-amplitude.svg",
            xy_errors_svg(
                "η simulated − measured against A/λ",
                "measured A/λ",
                "η difference",
                &series(&|l| (l.m.amplitude_to_wavelength.value, l.m.amplitude_to_wavelength.se), &|l| (l.eta_difference(), eta_se(l))),
                Reference::Zero,
            )?,
        ),
        (
            "predict-residual-frequency.svg",
            xy_errors_svg(
                "η simulated − measured against f",
                "measured f (Hz)",
                "η difference",
                &series(&|l| (l.m.frequency_hz.value, l.m.frequency_hz.se), &|l| (l.eta_difference(), eta_se(l))),
                Reference::Zero,
            )?,
        ),
    ];
    for (name, svg) in &figures {
        sandswim_reports::charts::png::write_figure(&out.join(name), svg)?;
    }
    let mut intro = format!(
        "{} runs simulated at their own measured A/λ, ξ, f and body length; η difference = simulated − measured, and in the measurement's SE units.",
        lines.len()
    );
    for (r, why) in skipped {
        intro.push_str(&format!(" Skipped {r}: {why}."));
    }
    for (r, why) in failed {
        intro.push_str(&format!(" Failed {r}: {why}."));
    }
    let mut page_rows = rows.clone();
    if !keys.is_empty() {
        page_rows.push(vec![]);
        page_rows.push(group_header.clone());
        page_rows.extend(groups);
    }
    let figs: Vec<(String, String)> = figures.iter().map(|(n, _)| (n.trim_end_matches(".svg").replace('-', " "), n.to_string())).collect();
    sandswim_reports::html_report::write_table_figures_page(
        &out.join("report.html"),
        "Predicted against measured",
        &intro,
        &header,
        &page_rows,
        &figs,
    )?;
    // The table last: its presence says the rest is written.
    sandswim_core::atomic_file::write_bytes_atomic(&out.join("predict.csv"), &csv_bytes(&header, &rows)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn body_from_metadata() {
        let meta = |pairs: &[(&str, &str)]| pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect::<BTreeMap<_, _>>();
        assert_eq!(body_of_metadata(&meta(&[("subject", "sim:robot")])), Some(BodyKind::Robot));
        assert_eq!(body_of_metadata(&meta(&[("subject", "Sandfish S3")])), Some(BodyKind::Sandfish));
        assert_eq!(body_of_metadata(&meta(&[("subject", "sim:sandfish-flat-head")])), Some(BodyKind::SandfishFlatHead));
        assert_eq!(body_of_metadata(&meta(&[("body", "robot"), ("subject", "S1")])), Some(BodyKind::Robot));
        assert_eq!(body_of_metadata(&meta(&[("subject", "S3")])), None);
        assert_eq!(body_of_metadata(&meta(&[])), None);
    }

    #[test]
    fn band_adds_half_differences_in_quadrature() {
        assert!((band(&[(0.5, 0.56), (0.52, 0.60)]) - (0.03f64.hypot(0.04))).abs() < 1e-12);
        assert_eq!(band(&[(0.5, 0.5), (0.5, 0.5)]), 0.0);
    }
}
