//! A run's kinematics from its mid-lines: travel axis, per-frame fits, the joint traveling-wave
//! fit over whole cycles, forward speed, η, ξ — each with its standard error — per-window fits
//! for long runs, and the thesis' acceptance rules.

use crate::centroid_path::{forward_speed, mean_path, turn_deg};
use crate::error::FitError;
use crate::midline_series::{anchored_centroid, found_stations, MidlineSeries};
use crate::sinusoid::{fit_frame, FrameWave};
use crate::traveling_wave::{fit_traveling_wave, FramePoints, WaveFit};
use sandswim_core::median::median;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// Acceptance thresholds (thesis ch. II); `run.toml` may override `max_turn_deg`.
#[derive(Clone, Copy, Debug)]
pub struct Acceptance {
    pub min_cycles: f64,
    pub max_turn_deg: f64,
    pub min_r2: f64,
}

impl Default for Acceptance {
    fn default() -> Self {
        Acceptance { min_cycles: 1.5, max_turn_deg: 20.0, min_r2: 0.9 }
    }
}

/// A value with its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub se: f64,
}

impl Estimate {
    pub fn new(value: f64, se: f64) -> Estimate {
        Estimate { value, se }
    }
}

/// One window's fit (runs of more than 2.5 cycles: one-cycle windows, half a cycle apart).
#[derive(Clone, Debug, Serialize)]
pub struct WindowFit {
    pub t_start_s: f64,
    pub t_end_s: f64,
    pub amplitude_mm: f64,
    pub wavelength_mm: f64,
    pub frequency_hz: f64,
    pub forward_speed_mm_s: f64,
    pub wave_efficiency: f64,
    pub r2: f64,
}

/// Everything `fit.json` says about a run's kinematics.
#[derive(Clone, Debug, Serialize)]
pub struct RunFit {
    pub cycles: f64,
    pub amplitude_mm: Estimate,
    pub wavelength_mm: Estimate,
    pub amplitude_to_wavelength: Estimate,
    pub frequency_hz: Estimate,
    pub wave_speed_mm_s: Estimate,
    pub forward_speed_mm_s: Estimate,
    pub wave_efficiency: Estimate,
    pub periods_on_body: Estimate,
    pub r2: f64,
    /// Median mid-line arc length (mm).
    pub midline_length_mm: f64,
    /// Travel direction in image axes (degrees from +x towards +y).
    pub heading_deg: f64,
    pub turn_deg: f64,
    pub window_s: (f64, f64),
    pub frames_used: usize,
    pub frames_usable: usize,
    /// Per-frame fits: medians, and how many had R² > the acceptance threshold.
    pub per_frame_median_amplitude_mm: f64,
    pub per_frame_median_wavelength_mm: f64,
    pub per_frame_median_r2: f64,
    /// Lag-one residual correlations of the joint fit (along the body, in time) used to
    /// inflate its standard errors.
    pub residual_rho_s: f64,
    pub residual_rho_t: f64,
    pub residual_rms_mm: f64,
    /// How the joint fit's iteration ended (`converged`, `no-descent`, `singular` or
    /// `iteration-cap`) and its steps; a fit stopped by the cap is noted.
    pub joint_fit_stop: crate::traveling_wave::LmStop,
    pub joint_fit_iterations: usize,
    pub windows: Vec<WindowFit>,
    pub notes: Vec<String>,
    /// The body moved under a tenth of its length over the fitted cycles, at under 3 % of the
    /// wave speed: it holds station (a
    /// flow tank, a treadmill, a head-fixed preparation). Its path has no direction to turn.
    pub holds_station: bool,
    /// The medium's speed past the frame (flow or belt, mm/s), added to the body's own speed in
    /// the frame to give `forward_speed_mm_s`.
    pub medium_speed_mm_s: Option<f64>,
    /// Why η (and the forward speed) is left empty, where it is: a body holding station with no
    /// medium speed given.
    pub eta_missing: Option<String>,
    /// The bouts of undulation found (first and last frame's time, s); where there is more than
    /// one, or the one leaves out over a tenth of the frames, only the one with the most motion
    /// is fitted.
    pub bouts: Vec<(f64, f64)>,
    /// The C-bends found (first and last frame's time, s): frames whose line turns by over
    /// [`crate::c_bend::C_BEND_DEG`], split out of the bouts.
    pub c_bends: Vec<(f64, f64)>,
    /// `Some(rule)` when the run fails an acceptance rule.
    pub rejected: Option<String>,
}

/// Net travel over the fitted cycles, as a fraction of the body's length, under which the body
/// holds station (a slow swimmer at η 0.05 travels 0.13 of its length in 2 cycles).
const STATION_HOLDING: f64 = 0.1;
/// ... and its speed in the frame under this fraction of the wave speed.
const STATION_HOLDING_ETA: f64 = 0.03;

fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

fn rotate(p: [f64; 2], angle: f64) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Arc length of one wavelength of y = A sin(2πx/λ), as a multiple of λ (a fine polyline).
pub fn arc_per_wavelength(a_over_lambda: f64) -> f64 {
    let n = 4096;
    let y = |u: f64| a_over_lambda * (TAU * u).sin();
    (0..n)
        .map(|i| {
            let (u0, u1) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            (u1 - u0).hypot(y(u1) - y(u0))
        })
        .sum()
}

/// Unwrapped phases, each step taken to (−π, π].
fn unwrap(phases: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(phases.len());
    let mut offset = 0.0;
    for (i, &p) in phases.iter().enumerate() {
        if i > 0 {
            let prev = phases[i - 1];
            let mut d = p - prev;
            while d > PI {
                d -= TAU;
                offset -= TAU;
            }
            while d <= -PI {
                d += TAU;
                offset += TAU;
            }
        }
        out.push(p + offset);
    }
    out
}

fn slope(t: &[f64], y: &[f64]) -> f64 {
    let n = t.len() as f64;
    let (mt, my) = (t.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = t.iter().zip(y).map(|(a, b)| (a - mt) * (b - my)).sum();
    let sxx: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    sxy / sxx
}

/// Each usable frame's stations in its body frame (travel axis, centroid origin) and its fit.
struct Framed {
    t: f64,
    centroid: [f64; 2],
    /// The centroid in travel-axis coordinates.
    centroid_travel: [f64; 2],
    body: Vec<[f64; 2]>,
    wave: FrameWave,
    /// The tail-to-head chord's angle to the travel axis (rad; 0 when steeper than 1.2).
    chord: f64,
    length: f64,
}

/// Fits a run. Errors are runs that cannot be fitted at all (too few frames); runs that can
/// but fail a rule come back with `rejected` set.
pub fn fit_run(series: &MidlineSeries, rules: &Acceptance) -> Result<RunFit, FitError> {
    fit_run_in_medium(series, rules, None)
}

/// As [`fit_run`], in a medium moving past the frame at `medium_speed_mm_s` (a flow tank's
/// water, a treadmill's belt): the body's speed through the medium is its speed in the frame
/// plus the medium's, so v_x and η mean what they mean for a free swimmer.
///
/// The steps: the frames whose mid-line is whole, the C-bends, each frame's centroid and the
/// travel axis, each frame's own fit in its body frame, the bout of undulation to fit, the whole
/// cycles to fit over, the joint traveling-wave fit, the body's speed through the medium, and
/// the estimates with their standard errors; then the acceptance rules.
pub fn fit_run_in_medium(series: &MidlineSeries, rules: &Acceptance, medium_speed_mm_s: Option<f64>) -> Result<RunFit, FitError> {
    let mut notes = Vec::new();
    let all_usable = series.usable_frames();
    at_least_8(all_usable.len(), "frames with a usable mid-line")?;
    let Whole { usable, lengths, midline_length } = whole_lines(series, &all_usable, &mut notes);
    let bends = CBends::find(series, &all_usable, &mut notes);
    at_least_8(usable.len(), "frames with a whole mid-line")?;
    let cents = centroids(series, &usable, midline_length);
    let first = cents[0];
    let heading = travel_axis(series, &usable, &cents, midline_length, &mut notes);
    let framed = frames_in_body_frame(series, &usable, &cents, &lengths, heading);
    if framed.len() < 8 {
        return Err(FitError::too_few(framed.len(), format!("only {} frames could be fitted with a sinusoid", framed.len())));
    }
    let (framed, bouts) = fitted_bout(framed, &bends.times, &mut notes)?;
    note_if_tail_leads(&framed, &mut notes);
    let cw = CycleWindow::of(&framed, &mut notes);
    let in_window: Vec<&Framed> = cw.frames.iter().map(|&i| &framed[i]).collect();
    let (joint, settled) = joint_fit(&in_window, cw.omega0, cw.dt, rules, &mut notes)?;
    // The settled yaws start the per-window fits; frames outside the window keep their own.
    let mut yaw_of: Vec<f64> = framed.iter().map(|f| f.wave.yaw).collect();
    for (&i, &yaw) in cw.frames.iter().zip(&settled) {
        yaw_of[i] = yaw;
    }
    let travel = Travel::of(&in_window, first, heading, &joint, &cw, midline_length, medium_speed_mm_s, &mut notes)?;
    let est = Estimates::of(&joint, &travel, &in_window);
    let windows = if cw.span / cw.period > 2.5 { window_fits(&framed, &yaw_of, cw.period, first, heading) } else { Vec::new() };
    let cycles = est.frequency_hz.value * cw.tracked_s;
    let converged = joint.stop != crate::traveling_wave::LmStop::IterationCap;
    let beat = beat_in_bout(&framed, est.frequency_hz.value, &mut notes);
    let rejected = rejection(rules, cycles, &bouts, bends.spans.len(), travel.turn, beat, converged, joint.r2);
    let mut pa: Vec<f64> = framed.iter().map(|f| f.wave.amplitude).collect();
    let mut pl: Vec<f64> = framed.iter().map(|f| f.wave.wavelength()).collect();
    let mut pr: Vec<f64> = framed.iter().map(|f| f.wave.r2).collect();
    Ok(RunFit {
        cycles,
        amplitude_mm: est.amplitude_mm,
        wavelength_mm: est.wavelength_mm,
        amplitude_to_wavelength: est.amplitude_to_wavelength,
        frequency_hz: est.frequency_hz,
        wave_speed_mm_s: est.wave_speed_mm_s,
        forward_speed_mm_s: Estimate::new(travel.vx, travel.vx_se),
        wave_efficiency: est.wave_efficiency,
        periods_on_body: est.periods_on_body,
        r2: joint.r2,
        midline_length_mm: midline_length,
        heading_deg: heading.to_degrees(),
        turn_deg: travel.turn,
        window_s: (cw.w0, cw.w1),
        frames_used: in_window.len(),
        frames_usable: usable.len(),
        per_frame_median_amplitude_mm: median(&mut pa),
        per_frame_median_wavelength_mm: median(&mut pl),
        per_frame_median_r2: median(&mut pr),
        residual_rho_s: joint.rho_s,
        residual_rho_t: joint.rho_t,
        residual_rms_mm: joint.rms,
        joint_fit_stop: joint.stop,
        joint_fit_iterations: joint.iterations,
        windows,
        notes,
        holds_station: travel.holds_station,
        medium_speed_mm_s,
        eta_missing: travel.eta_missing,
        bouts: bouts.spans,
        c_bends: bends.spans,
        rejected,
    })
}

/// An error unless there are 8 `what` (the fewest a run is fitted from).
fn at_least_8(n: usize, what: &str) -> Result<(), FitError> {
    if n < 8 {
        return Err(FitError::too_few(n, format!("only {n} {what} (at least 8 needed to fit)")));
    }
    Ok(())
}

/// The frames whose mid-line is whole, with their lengths, and the median length of all usable
/// frames' lines (mm).
struct Whole {
    usable: Vec<usize>,
    lengths: Vec<f64>,
    midline_length: f64,
}

/// Frames whose line is over 15 % short of the run's median are cut (by the frame's border, the
/// field's edge, a faint part lost): the fit uses the whole ones. (Where an end station is
/// missing — a body part another tracker lost — the line is short by a known part, not cut at
/// an unknown place: the frame keeps its other stations.)
fn whole_lines(series: &MidlineSeries, usable: &[usize], notes: &mut Vec<String>) -> Whole {
    let lengths: Vec<f64> = usable.iter().map(|&i| polyline_length(&found_stations(series.stations(i)))).collect();
    let midline_length = median(&mut lengths.clone());
    let ends_found = |j: usize| {
        let st = series.stations(usable[j]);
        [st[0], st[st.len() - 1]].iter().all(crate::midline_series::is_found)
    };
    let whole: Vec<usize> = (0..usable.len()).filter(|&j| lengths[j] >= 0.85 * midline_length || !ends_found(j)).collect();
    if whole.len() < usable.len() {
        notes.push(format!(
            "{} of {} usable frames left out: their mid-line is over 15 % short of the median {:.2} mm (cut by the frame or faint)",
            usable.len() - whole.len(),
            usable.len(),
            midline_length
        ));
    }
    Whole { usable: whole.iter().map(|&j| usable[j]).collect(), lengths: whole.iter().map(|&j| lengths[j]).collect(), midline_length }
}

/// C-bends (a C-start's curl) are not a steady wave: the frames bent past
/// [`crate::c_bend::C_BEND_DEG`] (their times) and the spans they form, noted; the bouts are
/// split at them.
struct CBends {
    times: Vec<f64>,
    spans: Vec<(f64, f64)>,
}

impl CBends {
    fn find(series: &MidlineSeries, usable: &[usize], notes: &mut Vec<String>) -> CBends {
        let c_bend_frames: Vec<(f64, f64)> = usable
            .iter()
            .map(|&i| (series.t_s[i], crate::c_bend::bend_deg(&found_stations(series.stations(i)))))
            .filter(|(_, b)| b.abs() > crate::c_bend::C_BEND_DEG)
            .collect();
        let times: Vec<f64> = c_bend_frames.iter().map(|c| c.0).collect();
        let spans: Vec<(f64, f64)> = {
            let all_t: Vec<f64> = usable.iter().map(|&i| series.t_s[i]).collect();
            let bent: Vec<bool> = all_t.iter().map(|t| times.contains(t)).collect();
            crate::c_bend::spans(&bent).into_iter().map(|(a, b)| (all_t[a], all_t[b])).collect()
        };
        if !spans.is_empty() {
            let worst = c_bend_frames.iter().map(|c| c.1.abs()).fold(0.0, f64::max);
            let at: Vec<String> = spans.iter().map(|(a, b)| format!("{a:.4}–{b:.4} s")).collect();
            notes.push(format!(
                "C-bend{} at {} (the body curls through up to {worst:.0}°, over the {:.0}° no traveling wave reaches: a \
                C-start, not a steady wave): left out of the bouts",
                if spans.len() == 1 { "" } else { "s" },
                at.join(", "),
                crate::c_bend::C_BEND_DEG
            ));
        }
        CBends { times, spans }
    }
}

/// The body's position in each frame: the centroid of its median length from the snout (see
/// `anchored_centroid`: the tail tip a tracker finds comes and goes). A point lost in a frame
/// (another tracker's) is filled in for the centroid alone, between the frames either side at
/// its station: the centroid must stay a body-fixed point, and a line drawn across the lost
/// point (or from the next part when the snout is lost) moves it.
fn centroids(series: &MidlineSeries, usable: &[usize], midline_length: f64) -> Vec<[f64; 2]> {
    let k = series.k;
    let column = |s: usize, c: usize| filled_in_time(usable.iter().map(|&i| series.stations(i)[s][c]).collect());
    let cols: Vec<Option<(Vec<f64>, Vec<f64>)>> = (0..k).map(|s| column(s, 0).zip(column(s, 1))).collect();
    (0..usable.len())
        .map(|j| {
            let st = series.stations(usable[j]);
            let filled: Vec<[f64; 2]> =
                (0..k).map(|s| if st[s][0].is_finite() { st[s] } else { cols[s].as_ref().map_or(st[s], |(x, y)| [x[j], y[j]]) }).collect();
            anchored_centroid(&found_stations(&filled), midline_length)
        })
        .collect()
}

/// The travel axis (rad, image axes): from the first centroid to the last, or, where the body
/// barely moves, its mean tail-to-head direction over the frames (noted).
fn travel_axis(series: &MidlineSeries, usable: &[usize], cents: &[[f64; 2]], midline_length: f64, notes: &mut Vec<String>) -> f64 {
    let (first, last) = (cents[0], cents[cents.len() - 1]);
    let d = [last[0] - first[0], last[1] - first[1]];
    if d[0].hypot(d[1]) > 0.05 * midline_length {
        return d[1].atan2(d[0]);
    }
    notes.push(format!("the centroid moved only {:.2} mm; the travel axis is the body's mean tail-to-head direction", d[0].hypot(d[1])));
    let (mut ux, mut uy) = (0.0, 0.0);
    for &i in usable {
        let s = found_stations(series.stations(i));
        let (dx, dy) = (s[0][0] - s[s.len() - 1][0], s[0][1] - s[s.len() - 1][1]);
        let l = dx.hypot(dy).max(1e-12);
        (ux, uy) = (ux + dx / l, uy + dy / l);
    }
    uy.atan2(ux)
}

/// Each frame's stations in its body frame (travel axis, centroid origin) with its own fit:
/// fitted in the frame of the tail-to-head chord (parallel to the wave's axis for a whole number
/// of periods, whatever the body's yaw); the yaw is the chord's angle plus the fit's residual
/// tilt. Frames no sinusoid fits are left out.
fn frames_in_body_frame(series: &MidlineSeries, usable: &[usize], cents: &[[f64; 2]], lengths: &[f64], heading: f64) -> Vec<Framed> {
    use rayon::prelude::*;
    usable
        .par_iter()
        .zip(cents.par_iter())
        .zip(lengths.par_iter())
        .filter_map(|((&i, &c), &length)| {
            let body: Vec<[f64; 2]> = series.stations(i).iter().map(|p| rotate([p[0] - c[0], p[1] - c[1]], -heading)).collect();
            let shown = found_stations(&body);
            let (&head, &tail) = (shown.first()?, shown.last()?);
            let chord = (head[1] - tail[1]).atan2(head[0] - tail[0]);
            let chord = if chord.abs() < 1.2 { chord } else { 0.0 };
            let turned: Vec<[f64; 2]> = shown.iter().map(|p| rotate(*p, -chord)).collect();
            fit_frame(&turned).map(|mut wave| {
                wave.yaw += chord;
                Framed { t: series.t_s[i], centroid: c, centroid_travel: rotate(c, -heading), body, wave, chord, length }
            })
        })
        .collect()
}

/// The bouts of undulation found, and whether the run is in bouts (more than one, or one that
/// leaves out over a tenth of the frames).
struct Bouts {
    spans: Vec<(f64, f64)>,
    in_bouts: bool,
}

/// Bouts: where the body rests between them, only the one with the most motion is fitted (the
/// frames cut to it, noted).
fn fitted_bout(mut framed: Vec<Framed>, c_bend_times: &[f64], notes: &mut Vec<String>) -> Result<(Vec<Framed>, Bouts), FitError> {
    let placed: Vec<Vec<[f64; 2]>> =
        framed.iter().map(|f| f.body.iter().map(|p| [p[0] + f.centroid_travel[0], p[1] + f.centroid_travel[1]]).collect()).collect();
    let ft: Vec<f64> = framed.iter().map(|f| f.t).collect();
    let half_beat = half_beat_frames(&framed, &ft);
    let activity = crate::bouts::activity(&placed.iter().map(|b| b.as_slice()).collect::<Vec<_>>(), &ft);
    let found = crate::bouts::bouts(&activity, half_beat);
    let found = crate::c_bend::split_bouts(&found, &ft, c_bend_times);
    let spans: Vec<(f64, f64)> = found.iter().map(|b| (framed[b.0].t, framed[b.1 - 1].t)).collect();
    let in_bouts = found.len() > 1 || found.first().is_some_and(|b| (b.1 - b.0) * 10 < framed.len() * 9);
    if in_bouts {
        // The bout with the most motion (its summed activity): a long stretch of a still body's
        // tracking jitter, joined across its stiller frames, is not the swim.
        let motion = |b: &(usize, usize)| activity[b.0..b.1].iter().sum::<f64>();
        let &(a, b) = found.iter().max_by(|x, y| motion(x).total_cmp(&motion(y))).expect("bouts were found");
        notes.push(format!(
            "{} bout{} of undulation between rests; the one with the most motion, {:.4}–{:.4} s ({} frames), is fitted",
            found.len(),
            if found.len() == 1 { "" } else { "s" },
            framed[a].t,
            framed[b - 1].t,
            b - a
        ));
        framed.truncate(b);
        framed.drain(..a);
        if framed.len() < 8 {
            return Err(FitError::too_few(
                framed.len(),
                format!("the bout of undulation with the most motion holds {} frames (at least 8 needed to fit)", framed.len()),
            ));
        }
    }
    Ok((framed, Bouts { spans, in_bouts }))
}

/// Half a beat, in frames, from the dominant frequency of the rear half's lateral velocity (its
/// frame-to-frame steps: a swimmer's slow turns, which dominate its positions, weigh little in
/// them); 2 when there is none.
fn half_beat_frames(framed: &[Framed], ft: &[f64]) -> usize {
    let mut fdt: Vec<f64> = ft.windows(2).map(|w| w[1] - w[0]).collect();
    let frame_dt = median(&mut fdt);
    let k = framed[0].body.len();
    let series: Vec<Vec<f64>> = (k / 2..k)
        .filter_map(|s| filled_in_time(framed.iter().map(|f| f.body[s][1]).collect()))
        .map(|y| y.windows(2).map(|w| w[1] - w[0]).collect())
        .collect();
    let span = (ft[ft.len() - 1] - ft[0]).max(frame_dt);
    crate::periodogram::dominant_frequency(&ft[1..], &series, 2.0 / span, 0.95 * 0.5 / frame_dt.max(1e-12))
        .map_or(2, |f| (0.5 / (f * frame_dt)).ceil() as usize)
}

/// Head first means the head leads along the travel axis: noted when station 0 trails in most
/// frames.
fn note_if_tail_leads(framed: &[Framed], notes: &mut Vec<String>) {
    let leads = framed
        .iter()
        .filter(|f| {
            let b = found_stations(&f.body);
            b[0][0] > b[b.len() - 1][0]
        })
        .count();
    if leads * 2 < framed.len() {
        notes.push("station 0 trails the motion in most frames: the animal backs up, or head and tail are swapped".into());
    }
}

/// The whole cycles a run is fitted over, centred in the tracked span, from the per-frame
/// phases' rate.
struct CycleWindow {
    /// The phases' rate (rad/s, negative: the wave travels towards the head), the frame
    /// interval (s), the time tracked and the span of the frames (s), the period (s).
    omega0: f64,
    dt: f64,
    tracked_s: f64,
    span: f64,
    period: f64,
    /// The window (s) and the frames in it (indices into the frames).
    w0: f64,
    w1: f64,
    frames: Vec<usize>,
}

impl CycleWindow {
    fn of(framed: &[Framed], notes: &mut Vec<String>) -> CycleWindow {
        let times: Vec<f64> = framed.iter().map(|f| f.t).collect();
        let phases = unwrap(&framed.iter().map(|f| f.wave.phase).collect::<Vec<_>>());
        let omega0 = slope(&times, &phases);
        if omega0 < 0.0 {
            notes.push("the wave travels towards the head (ω < 0)".into());
        }
        let mut dts: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let dt = median(&mut dts);
        let f0 = omega0.abs() / TAU;
        let tracked_s = framed.len() as f64 * dt;
        let span = times[times.len() - 1] - times[0] + dt;
        let period = if f0 > 0.0 { 1.0 / f0 } else { span };
        // Whole cycles (a span a few per cent short of n cycles, from rounding to frames, counts as n).
        let whole = (span / period + 0.03).floor().max(1.0);
        let (w0, w1) = if span >= period {
            let mid = 0.5 * (times[0] + times[times.len() - 1]);
            (mid - 0.5 * whole * period, mid + 0.5 * whole * period)
        } else {
            (times[0], times[times.len() - 1] + dt)
        };
        let frames: Vec<usize> = (0..framed.len()).filter(|&i| framed[i].t >= w0 - 1e-9 && framed[i].t < w1 - 1e-9).collect();
        CycleWindow { omega0, dt, tracked_s, span, period, w0, w1, frames }
    }
}

/// The joint traveling-wave fit over the window's frames, and the yaws it settled on. A poor
/// fit may have started from a misleading frequency (per-frame phases at a few frames a cycle):
/// it starts again from the periodogram's peak of the rear half's lateral motion, both ways
/// round, and keeps the best (noted). A fit stopped by its iteration cap is noted.
fn joint_fit(
    in_window: &[&Framed],
    omega0: f64,
    dt: f64,
    rules: &Acceptance,
    notes: &mut Vec<String>,
) -> Result<(WaveFit, Vec<f64>), FitError> {
    let k0 = median(&mut in_window.iter().map(|f| f.wave.k).collect::<Vec<_>>());
    let start: Vec<f64> = in_window.iter().map(|f| f.wave.yaw).collect();
    let (mut joint, mut settled) = fit_window(in_window, k0, omega0, &start).ok_or(FitError::JointFitDiverged)?;
    if joint.r2 <= rules.min_r2 {
        let ts: Vec<f64> = in_window.iter().map(|f| f.t).collect();
        let k = in_window[0].body.len();
        let series: Vec<Vec<f64>> =
            (k / 2..k - tail_left_out(k)).filter_map(|s| filled_in_time(in_window.iter().map(|f| f.body[s][1]).collect())).collect();
        let nyquist = 0.5 / dt.max(1e-12);
        if let Some(fd) = crate::periodogram::dominant_frequency(&ts, &series, 1.0 / (ts[ts.len() - 1] - ts[0]).max(dt), 0.95 * nyquist) {
            for sign in [1.0, -1.0] {
                if let Some((fit, yaws)) = fit_window(in_window, k0, sign * TAU * fd, &start) {
                    if fit.r2 > joint.r2 + 1e-3 {
                        notes.push(format!(
                            "the joint fit started again from the lateral motion's dominant frequency, {fd:.2} Hz (R² {:.3} → {:.3})",
                            joint.r2, fit.r2
                        ));
                        (joint, settled) = (fit, yaws);
                    }
                }
            }
        }
    }
    if joint.stop == crate::traveling_wave::LmStop::IterationCap {
        notes.push(format!(
            "the joint traveling-wave fit stopped on its cap of {} iterations before converging: its numbers may not be at the \
             residuals' minimum",
            crate::traveling_wave::LM_MAX_ITERATIONS
        ));
    }
    Ok((joint, settled))
}

/// How the body travels over the window: its speed through the medium (its own in the frame
/// plus the medium's) with its SE, whether it holds station, how far its path turns (NaN when
/// it holds station), and why η is left empty where it is.
struct Travel {
    vx: f64,
    vx_se: f64,
    holds_station: bool,
    turn: f64,
    eta_missing: Option<String>,
}

impl Travel {
    #[allow(clippy::too_many_arguments)]
    fn of(
        in_window: &[&Framed],
        first: [f64; 2],
        heading: f64,
        joint: &WaveFit,
        cw: &CycleWindow,
        midline_length: f64,
        medium_speed_mm_s: Option<f64>,
        notes: &mut Vec<String>,
    ) -> Result<Travel, FitError> {
        let wt: Vec<f64> = in_window.iter().map(|f| f.t).collect();
        let wx: Vec<f64> =
            in_window.iter().map(|f| (f.centroid[0] - first[0]) * heading.cos() + (f.centroid[1] - first[1]) * heading.sin()).collect();
        let wxy: Vec<[f64; 2]> = in_window.iter().map(|f| f.centroid).collect();
        let (own_vx, vx_se) = forward_speed(&wt, &wx, joint.omega.abs()).ok_or(FitError::NoForwardSpeed)?;
        // Holding station: little travel, and little against the wave (a slow swimmer at η 0.05
        // travels 0.1 of its length in two cycles, and swims).
        let (w0, w1) = (cw.w0, cw.w1);
        let wave_speed = joint.frequency().abs() * joint.wavelength();
        let holds_station =
            (own_vx * (w1 - w0)).abs() < STATION_HOLDING * midline_length && own_vx.abs() < STATION_HOLDING_ETA * wave_speed;
        let turn = if holds_station {
            notes.push(format!(
                "the body holds station (it travels {:.2} mm, under a tenth of its length and 3 % of the wave's speed, over the \
                fitted cycles): its path has no direction to turn",
                (own_vx * (w1 - w0)).abs()
            ));
            f64::NAN
        } else {
            turn_deg(&wt, &wxy, joint.omega.abs()).unwrap_or(f64::NAN)
        };
        let mut eta_missing = None;
        let vx = match medium_speed_mm_s {
            Some(u) => {
                notes.push(format!("forward speed {own_vx:.2} mm/s in the frame plus the medium's {u:.2} mm/s"));
                own_vx + u
            }
            None if holds_station => {
                eta_missing = Some(
                    "η left empty: the body holds station and run.toml gives no flow_speed_mm_s or belt_speed_mm_s to add to \
                    its speed in the frame"
                        .to_string(),
                );
                f64::NAN
            }
            None => own_vx,
        };
        Ok(Travel { vx, vx_se, holds_station, turn, eta_missing })
    }
}

/// The run's wave and its efficiency with their standard errors.
struct Estimates {
    amplitude_mm: Estimate,
    wavelength_mm: Estimate,
    amplitude_to_wavelength: Estimate,
    frequency_hz: Estimate,
    wave_speed_mm_s: Estimate,
    wave_efficiency: Estimate,
    periods_on_body: Estimate,
}

impl Estimates {
    fn of(joint: &WaveFit, travel: &Travel, in_window: &[&Framed]) -> Estimates {
        let (vx, vx_se) = (travel.vx, travel.vx_se);
        let (a, a_se) = (joint.amplitude, joint.amplitude_se);
        let (lambda, lambda_se) = (joint.wavelength(), joint.wavelength_se());
        // The wave's phase is read in a frame moving at the body's mean speed, itself estimated:
        // an error u in that speed turns the phase by k·u per second, so ω carries k·SE(v_x) on
        // top of its own fit's SE — and the same u is v_x's error, which η = v_x / (f λ) partly
        // cancels.
        let f_fit_se = joint.frequency_se();
        let f_frame_se = joint.k * vx_se / TAU;
        let (f, f_se) = (joint.frequency().abs(), f_fit_se.hypot(f_frame_se));
        let vw = f * lambda;
        let vw_se = vw * ((f_se / f).powi(2) + (lambda_se / lambda).powi(2)).sqrt();
        let eta = vx / vw;
        // ∂η/∂u = η/v_x − (η/f)(k/2π) = (η/v_x)(1 − η).
        let eta_se = eta.abs() * (((1.0 - eta) * vx_se / vx).powi(2) + (f_fit_se / f).powi(2) + (lambda_se / lambda).powi(2)).sqrt();
        let aol = a / lambda;
        let aol_se = joint.amplitude_to_wavelength_se;
        let lengths_in: Vec<f64> = in_window.iter().map(|f| f.length).collect();
        let length_in = median(&mut lengths_in.clone());
        let length_se = {
            let m = lengths_in.iter().sum::<f64>() / lengths_in.len() as f64;
            let sd = (lengths_in.iter().map(|l| (l - m).powi(2)).sum::<f64>() / (lengths_in.len() - 1).max(1) as f64).sqrt();
            sd / (lengths_in.len() as f64).sqrt()
        };
        let xi = length_in / (lambda * arc_per_wavelength(aol));
        // ξ's SE from λ and A/λ by the delta method (numerical derivative of the arc factor).
        let h = 1e-4;
        let darc = (arc_per_wavelength(aol + h) - arc_per_wavelength(aol - h)) / (2.0 * h) / arc_per_wavelength(aol);
        let xi_se = xi * ((lambda_se / lambda).powi(2) + (darc * aol_se).powi(2) + (length_se / length_in).powi(2)).sqrt();
        Estimates {
            amplitude_mm: Estimate::new(a, a_se),
            wavelength_mm: Estimate::new(lambda, lambda_se),
            amplitude_to_wavelength: Estimate::new(aol, aol_se),
            frequency_hz: Estimate::new(f, f_se),
            wave_speed_mm_s: Estimate::new(vw, vw_se),
            wave_efficiency: Estimate::new(eta, eta_se),
            periods_on_body: Estimate::new(xi, xi_se),
        }
    }
}

/// The crossings over the fitted bout at [`crate::beat::STATION`] of the body (its lateral
/// offset in the travel axes), noted as half-beats; why the beat is not steady at the fit's
/// `f_hz`, when it is not.
fn beat_in_bout(framed: &[Framed], f_hz: f64, notes: &mut Vec<String>) -> Option<String> {
    let t: Vec<f64> = framed.iter().map(|f| f.t).collect();
    let y: Vec<f64> = framed
        .iter()
        .map(|f| f.body.get(((f.body.len().saturating_sub(1)) as f64 * crate::beat::STATION).round() as usize).map_or(f64::NAN, |p| p[1]))
        .collect();
    let crossings = crate::beat::crossings(&t, &y);
    if crossings.len() >= 2 {
        let ms: Vec<String> = crossings.windows(2).map(|w| format!("{:.1}", (w[1] - w[0]) * 1e3)).collect();
        notes.push(format!("half-beats at {:.0} % of the body: {} ms", crate::beat::STATION * 100.0, ms.join(", ")));
    }
    crate::beat::unsteady(&crossings, f_hz)
}

/// The first acceptance rule the run fails (thesis ch. II), if any: too few steady cycles (in
/// bouts or not), a path that turns too far, a joint fit's R² too low, a beat that is not
/// steady (the larval escape's burst: one beat of 11 and 12 ms fitted at 33 Hz), a joint fit
/// that did not converge.
#[allow(clippy::too_many_arguments)]
fn rejection(
    rules: &Acceptance,
    cycles: f64,
    bouts: &Bouts,
    c_bends: usize,
    turn: f64,
    unsteady: Option<String>,
    converged: bool,
    r2: f64,
) -> Option<String> {
    let c_bend_said =
        if c_bends == 0 { String::new() } else { format!("; {c_bends} C-bend{} left out", if c_bends == 1 { "" } else { "s" }) };
    if cycles < rules.min_cycles && bouts.in_bouts {
        Some(format!(
            "no window of {} steady cycles: bouts of {cycles:.2} cycles at most ({} bouts{c_bend_said})",
            rules.min_cycles,
            bouts.spans.len()
        ))
    } else if cycles < rules.min_cycles {
        Some(format!("{cycles:.2} tracked cycles, fewer than the {} required", rules.min_cycles))
    } else if turn > rules.max_turn_deg {
        Some(format!("path not straight: it turns {turn:.0}° over the fitted cycles (max_turn_deg = {})", rules.max_turn_deg))
    } else if r2 <= rules.min_r2 {
        Some(format!("traveling-wave fit R² = {r2:.3}, not above {}", rules.min_r2))
    } else if unsteady.is_some() {
        unsteady
    } else if !converged {
        Some(format!(
            "the joint traveling-wave fit did not converge (it stopped on its cap of {} iterations): no steady wave fits the \
             fitted cycles",
            crate::traveling_wave::LM_MAX_ITERATIONS
        ))
    } else {
        None
    }
}

/// One station's series over frames with its lost values (NaN) filled in linearly between the
/// frames either side (held at the ends), for the periodograms, which need every frame; `None`
/// when it was lost in over half the frames.
fn filled_in_time(mut v: Vec<f64>) -> Option<Vec<f64>> {
    let known: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite()).collect();
    if known.len() * 2 < v.len() || known.is_empty() {
        return None;
    }
    for i in 0..v.len() {
        if v[i].is_finite() {
            continue;
        }
        let after = known.partition_point(|&j| j < i);
        v[i] = match (after.checked_sub(1).map(|a| known[a]), known.get(after)) {
            (Some(a), Some(&b)) => v[a] + (v[b] - v[a]) * (i - a) as f64 / (b - a) as f64,
            (Some(a), None) => v[a],
            (None, Some(&b)) => v[b],
            (None, None) => unreachable!("some are known"),
        };
    }
    Some(v)
}

/// Stations at the tail's tip the joint fit leaves out: the last 5 % of the body (2 of 41). A
/// tapered tail fades into noise and every tracker finds it worst (0.4–0.6 px RMS there against
/// 0.1–0.15 px along the trunk in docs/tracking.md's renders), and its error does not average
/// out over a run: with it the fitted λ came out 0.04 % long, a bias of 1.2 SEs in every run.
/// The fit is exact on partial bodies (the true mid-lines give the same A and λ either way).
fn tail_left_out(stations: usize) -> usize {
    ((stations as f64 * 0.05).round() as usize).min(stations.saturating_sub(8) / 2)
}

/// The joint fit of a window's frames. Each frame is placed relative to the centroid's mean path
/// (constant velocity: a frame moving with the body at its mean speed, in which the wave is
/// y = A sin(kx + ωt + φ) + c) and turned about its centroid by its own yaw, fitted with the
/// wave from `start_yaws`, its tail tip left out ([`tail_left_out`]). Returns the fit and the
/// yaws.
fn fit_window(frames: &[&Framed], k0: f64, omega0: f64, start_yaws: &[f64]) -> Option<(WaveFit, Vec<f64>)> {
    let t: Vec<f64> = frames.iter().map(|f| f.t).collect();
    let t0 = t.iter().sum::<f64>() / t.len() as f64;
    let path = |c: usize| {
        let v: Vec<f64> = frames.iter().map(|f| f.centroid_travel[c]).collect();
        mean_path(&t, &v, omega0.abs()).map(|(m, rate, _)| (m, rate))
    };
    let (px, py) = (path(0)?, path(1)?);
    let pts: Vec<FramePoints> = frames
        .iter()
        .zip(start_yaws)
        .map(|(f, &yaw)| FramePoints {
            t_s: f.t,
            xy: f.body[..f.body.len() - tail_left_out(f.body.len())].to_vec(),
            offset: [f.centroid_travel[0] - (px.0 + px.1 * (f.t - t0)), f.centroid_travel[1] - (py.0 + py.1 * (f.t - t0))],
            yaw,
        })
        .collect();
    // Two starts, the better kept: each frame turned by its own fit's yaw, and by its chord's
    // alone. One frame cannot tell a turned body from a longer wave, so at high A/λ its own
    // yaw can start the fit far off: at A/λ 0.5 the true mid-lines less 1 mm at the snout and
    // 2 mm at the tail give per-frame fits of λ 62 mm for 52 and tilts to match, from which the
    // joint fit settled on another minimum (R² 0.08); from the chords, A/λ 0.498.
    let chords: Vec<FramePoints> = pts.iter().zip(frames).map(|(p, f)| FramePoints { yaw: f.chord, ..p.clone() }).collect();
    [fit_traveling_wave(&pts, k0, omega0, true), fit_traveling_wave(&chords, k0, omega0, true)]
        .into_iter()
        .flatten()
        .max_by(|a, b| a.0.r2.total_cmp(&b.0.r2))
}

fn window_fits(framed: &[Framed], yaws: &[f64], period: f64, origin: [f64; 2], heading: f64) -> Vec<WindowFit> {
    let (t0, t1) = (framed[0].t, framed[framed.len() - 1].t);
    let mut out = Vec::new();
    let mut start = t0;
    while start + period <= t1 + 1e-9 {
        let picked: Vec<usize> =
            (0..framed.len()).filter(|&i| framed[i].t >= start - 1e-9 && framed[i].t < start + period - 1e-9).collect();
        let w: Vec<&Framed> = picked.iter().map(|&i| &framed[i]).collect();
        let start_yaws: Vec<f64> = picked.iter().map(|&i| yaws[i]).collect();
        if w.len() >= 6 {
            let k0 = median(&mut w.iter().map(|f| f.wave.k).collect::<Vec<_>>());
            let phases = unwrap(&w.iter().map(|f| f.wave.phase).collect::<Vec<_>>());
            let times: Vec<f64> = w.iter().map(|f| f.t).collect();
            if let Some((fit, _)) = fit_window(&w, k0, slope(&times, &phases), &start_yaws) {
                let x: Vec<f64> =
                    w.iter().map(|f| (f.centroid[0] - origin[0]) * heading.cos() + (f.centroid[1] - origin[1]) * heading.sin()).collect();
                let v = forward_speed(&times, &x, fit.omega.abs()).map_or(f64::NAN, |v| v.0);
                let (lambda, f) = (fit.wavelength(), fit.frequency().abs());
                out.push(WindowFit {
                    t_start_s: start,
                    t_end_s: start + period,
                    amplitude_mm: fit.amplitude,
                    wavelength_mm: lambda,
                    frequency_hz: f,
                    forward_speed_mm_s: v,
                    wave_efficiency: v / (f * lambda),
                    r2: fit.r2,
                });
            }
        }
        start += 0.5 * period;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of an ideal traveling wave along an arc-length-parameterised sinusoid, moving at
    /// η f λ along `heading`.
    fn ideal_run(a_over_l: f64, xi: f64, f: f64, eta: f64, fps: f64, cycles: f64, heading: f64) -> (MidlineSeries, f64, f64) {
        trimmed_ideal_run(a_over_l, xi, f, eta, fps, cycles, heading, [0.0, 0.0])
    }

    /// [`ideal_run`] with its stations spread over the body less `trim` mm at the head and
    /// the tail (what a tracker that finds the tips short gives).
    #[allow(clippy::too_many_arguments)]
    fn trimmed_ideal_run(
        a_over_l: f64,
        xi: f64,
        f: f64,
        eta: f64,
        fps: f64,
        cycles: f64,
        heading: f64,
        trim: [f64; 2],
    ) -> (MidlineSeries, f64, f64) {
        let length = 120.0;
        let lambda = length / (xi * arc_per_wavelength(a_over_l));
        let (a, k, w) = (a_over_l * lambda, TAU / lambda, TAU * f);
        let n = (cycles / f * fps).round() as usize;
        let mut t_s = Vec::new();
        let mut frames = Vec::new();
        for i in 0..n {
            let t = i as f64 / fps;
            // Stations uniform in arc length on y = A sin(kx + ωt), head at +x.
            let fine: Vec<[f64; 2]> = (0..=4000)
                .map(|j| {
                    let x = 60.0 - 2.0 * 60.0 * j as f64 / 4000.0 * (lambda * xi / 120.0);
                    [x, a * (k * x + w * t).sin()]
                })
                .collect();
            let mut cum = vec![0.0];
            for q in fine.windows(2) {
                cum.push(cum.last().unwrap() + (q[1][0] - q[0][0]).hypot(q[1][1] - q[0][1]));
            }
            let stations: Vec<[f64; 2]> = (0..41)
                .map(|s| {
                    let target = trim[0] + (length - trim[0] - trim[1]) * s as f64 / 40.0;
                    let j = cum.partition_point(|&c| c < target).min(fine.len() - 1);
                    let p = fine[j];
                    let shifted = [p[0] + eta * f * lambda * t, p[1]];
                    rotate(shifted, heading)
                })
                .collect();
            t_s.push(t);
            frames.push(stations);
        }
        (MidlineSeries::from_frames(t_s, frames), a, lambda)
    }

    #[test]
    fn ideal_wave_is_recovered() {
        let (series, a, lambda) = ideal_run(0.2, 1.0, 2.0, 0.55, 250.0, 2.2, 0.4);
        let fit = fit_run(&series, &Acceptance::default()).unwrap();
        assert!((fit.amplitude_mm.value / a - 1.0).abs() < 0.005, "A {} vs {a}", fit.amplitude_mm.value);
        assert!((fit.wavelength_mm.value / lambda - 1.0).abs() < 0.005, "λ {} vs {lambda}", fit.wavelength_mm.value);
        assert!((fit.frequency_hz.value - 2.0).abs() < 0.002, "f {}", fit.frequency_hz.value);
        assert!((fit.wave_efficiency.value - 0.55).abs() < 0.005, "η {}", fit.wave_efficiency.value);
        assert!((fit.periods_on_body.value - 1.0).abs() < 0.02, "ξ {}", fit.periods_on_body.value);
        assert!(fit.rejected.is_none(), "{:?}", fit.rejected);
        assert!(fit.r2 > 0.99);
    }

    /// At A/λ 0.5 a line a little short of the body starts each frame's own fit far off (a
    /// turned body or a longer wave); the joint fit still finds the wave.
    #[test]
    fn a_steep_wave_short_of_its_tips_is_recovered() {
        let (series, a, lambda) = trimmed_ideal_run(0.5, 1.0, 2.0, 0.85, 250.0, 2.2, 0.2, [1.0, 2.0]);
        let fit = fit_run(&series, &Acceptance::default()).unwrap();
        assert!(fit.rejected.is_none() && fit.r2 > 0.99, "{:?}, R² {}", fit.rejected, fit.r2);
        assert!(
            (fit.amplitude_to_wavelength.value / 0.5 - 1.0).abs() < 0.01,
            "A/λ {} (A {} for {a}, λ {} for {lambda})",
            fit.amplitude_to_wavelength.value,
            fit.amplitude_mm.value,
            fit.wavelength_mm.value
        );
        assert!((fit.wave_efficiency.value - 0.85).abs() < 0.005, "η {}", fit.wave_efficiency.value);
    }

    /// A swimmer that curls into a C for 20 frames (a C-start) half-way through four steady
    /// cycles: the curl is flagged, and the fit takes one side of it, whole.
    #[test]
    fn a_c_bend_is_flagged_and_left_out() {
        let (mut series, _, _) = ideal_run(0.2, 1.0, 2.0, 0.6, 250.0, 4.0, 0.0);
        let k = series.k;
        for i in 240..260 {
            let c = series.stations(i)[k / 2];
            for s in 0..k {
                let a = (260.0f64 * s as f64 / (k - 1) as f64).to_radians();
                let r = 120.0 / 260f64.to_radians();
                series.xy_mm[i * k + s] = [c[0] + r * a.sin(), c[1] + r * (1.0 - a.cos())];
            }
        }
        let fit = fit_run(&series, &Acceptance::default()).unwrap();
        assert_eq!(fit.c_bends.len(), 1, "{:?}", fit.c_bends);
        let (a, b) = fit.c_bends[0];
        assert!((a - 0.96).abs() < 1e-6 && (b - 1.036).abs() < 1e-6, "{a} {b}");
        assert!(fit.window_s.1 <= a + 1e-9 || fit.window_s.0 >= b - 1e-9, "window {:?}", fit.window_s);
        assert!(fit.rejected.is_none(), "{:?}", fit.rejected);
        assert!((fit.wave_efficiency.value - 0.6).abs() < 0.01, "η {}", fit.wave_efficiency.value);
    }

    /// Another tracker's body points, one in eight lost at random (ends included): each frame
    /// keeps its others, and the fit is the complete run's within its standard errors.
    #[test]
    fn missing_stations_are_left_out_one_by_one() {
        let (full, _, _) = ideal_run(0.2, 1.0, 2.0, 0.6, 100.0, 3.0, 0.3);
        let mut holed = full.clone();
        let mut state: u64 = 0x2545_F491_4F6C_DD1D;
        let mut lost = 0;
        for p in holed.xy_mm.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            if state.is_multiple_of(8) {
                *p = [f64::NAN, f64::NAN];
                lost += 1;
            }
        }
        assert!(lost > holed.xy_mm.len() / 10, "{lost}");
        let (a, b) = (fit_run(&full, &Acceptance::default()).unwrap(), fit_run(&holed, &Acceptance::default()).unwrap());
        assert!(b.rejected.is_none(), "{:?}", b.rejected);
        assert_eq!(b.frames_usable, a.frames_usable);
        for (name, x, y) in [
            ("A", a.amplitude_mm, b.amplitude_mm),
            ("λ", a.wavelength_mm, b.wavelength_mm),
            ("f", a.frequency_hz, b.frequency_hz),
            ("η", a.wave_efficiency, b.wave_efficiency),
        ] {
            assert!(
                (x.value - y.value).abs() <= 2.0 * x.se.max(y.se).max(1e-9 * x.value.abs()),
                "{name}: {} ± {} complete, {} ± {} with points lost",
                x.value,
                x.se,
                y.value,
                y.se
            );
        }
    }

    #[test]
    fn short_runs_are_rejected() {
        let (series, _, _) = ideal_run(0.2, 1.0, 2.0, 0.55, 250.0, 1.2, 0.0);
        let fit = fit_run(&series, &Acceptance::default()).unwrap();
        assert!(fit.rejected.as_deref().unwrap_or("").contains("tracked cycles"), "{:?}", fit.rejected);
    }
}
