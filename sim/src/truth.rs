//! Ground truth: the summary quantities a perfect tracker and fitter would report, and the
//! true mid-line of every frame, written as `truth.json` beside the rendered frames.

use crate::body::Body;
use crate::gait::Gait;
use crate::shape::shape_at;
use serde::Serialize;
use std::collections::BTreeMap;

/// Wave geometry of a jointed chain over one cycle, as a tracker and fitter would report it:
/// at each of 32 instants the best sinusoid y = A sin(kx + φ) + c through the centre line's
/// stations (the last 2 of 41, the tail's tip, left out as the fitter leaves them), its axis
/// (yaw) and k searched and A, φ, c solved for; A and λ = 2π/k averaged over the instants.
/// `tests/simulate_cli.rs` checks it against the fitter on a run's true mid-lines (within 1 %).
/// A chain's corners are not a sinusoid, so this is not [`extent_wave`] (for the 7-segment
/// robot at an extent A/λ of 0.2 it is 0.234, its λ 13 % shorter); it is what `process`
/// measures, so it is what a run's truth reports.
pub fn fitted_wave(body: &Body, gait: &Gait) -> (f64, f64) {
    over_cycle(body, gait, |joints| {
        let line = crate::centre_line::CentreLine::of(body, joints).stations(FIT_STATIONS);
        best_sinusoid(&line[..FIT_STATIONS - 2], gait.periods_on_body())
    })
}

/// Wave geometry of a chain over one cycle from its extent: each instant's joints are put in
/// their principal-axis frame; λ is the extent along the axis over ξ, A half the lateral range;
/// both are averaged over 32 instants of the cycle. What a scene's A/λ sets β0 by
/// ([`serpenoid_beta0_for`]): it grows with β0 for every chain of 4–48 segments up to the
/// amplitudes the sweeps ask, where a fitted sinusoid cannot reach A/λ 0.2 on 4 or 5 segments.
pub fn extent_wave(body: &Body, gait: &Gait) -> (f64, f64) {
    over_cycle(body, gait, |joints| {
        let (mean, angle) = principal_axis(joints);
        let (along, lateral) = ranges(in_axes(joints, mean, angle));
        ((lateral[1] - lateral[0]) / 2.0, (along[1] - along[0]) / gait.periods_on_body())
    })
}

/// The means of `per_instant`'s (A, λ) over the chain's joints at 32 instants of a cycle.
fn over_cycle(body: &Body, gait: &Gait, per_instant: impl Fn(&[[f64; 2]]) -> (f64, f64)) -> (f64, f64) {
    let n = 32;
    let period = 1.0 / gait.frequency_hz();
    let (mut amp, mut lambda) = (0.0, 0.0);
    for q in 0..n {
        let (a, l) = per_instant(&shape_at(body, gait, period * q as f64 / n as f64).joints);
        amp += a;
        lambda += l;
    }
    (amp / n as f64, lambda / n as f64)
}

/// The points' mean and the angle of their principal (long) axis.
fn principal_axis(points: &[[f64; 2]]) -> ([f64; 2], f64) {
    let m = points.len() as f64;
    let mean = [points.iter().map(|p| p[0]).sum::<f64>() / m, points.iter().map(|p| p[1]).sum::<f64>() / m];
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - mean[0], p[1] - mean[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    (mean, 0.5 * (2.0 * sxy).atan2(sxx - syy))
}

/// The points about `mean` in axes turned by `angle`: (along, lateral).
fn in_axes(points: &[[f64; 2]], mean: [f64; 2], angle: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
    let (sn, cs) = angle.sin_cos();
    points.iter().map(move |p| ((p[0] - mean[0]) * cs + (p[1] - mean[1]) * sn, -(p[0] - mean[0]) * sn + (p[1] - mean[1]) * cs))
}

/// The ranges [lo, hi] of both coordinates.
fn ranges(points: impl Iterator<Item = (f64, f64)>) -> ([f64; 2], [f64; 2]) {
    points.fold(([f64::MAX, f64::MIN], [f64::MAX, f64::MIN]), |(a, l), (x, y)| ([a[0].min(x), a[1].max(x)], [l[0].min(y), l[1].max(y)]))
}

/// Stations along the centre line for [`fitted_wave`]'s fits (as many as a scene's truth).
const FIT_STATIONS: usize = 41;

/// The least-squares sinusoid through `points` (a centre line holding about `periods` waves):
/// (A, λ). The axis angle θ and wavenumber k are searched (Nelder–Mead from the principal axis
/// and the extent along it); for each, y = a sin kx + b cos kx + c is linear and solved.
pub fn best_sinusoid(points: &[[f64; 2]], periods: f64) -> (f64, f64) {
    let (mean, axis) = principal_axis(points);
    let along = |theta: f64| in_axes(points, mean, theta);
    let (range, _) = ranges(along(axis));
    let k0 = std::f64::consts::TAU * periods / (range[1] - range[0]);
    // For an axis and wavenumber: the linear coefficients and the squared residual.
    let solve = |theta: f64, k: f64| -> ([f64; 3], f64) {
        let mut ata = [[0.0; 3]; 3];
        let mut aty = [0.0; 3];
        for (x, y) in along(theta) {
            let row = [(k * x).sin(), (k * x).cos(), 1.0];
            for r in 0..3 {
                aty[r] += row[r] * y;
                for c in 0..3 {
                    ata[r][c] += row[r] * row[c];
                }
            }
        }
        let coef = crate::rft::swimmer::solve3(ata, aty).unwrap_or([0.0; 3]);
        let sse = along(theta).map(|(x, y)| (y - coef[0] * (k * x).sin() - coef[1] * (k * x).cos() - coef[2]).powi(2)).sum();
        (coef, sse)
    };
    let cost = |v: [f64; 2]| if v[1] > 0.0 { solve(v[0], v[1]).1 } else { f64::MAX };
    let best = nelder_mead(cost, [axis, k0], [0.1, 0.1 * k0], 400);
    let (coef, _) = solve(best[0], best[1]);
    (coef[0].hypot(coef[1]), std::f64::consts::TAU / best[1])
}

/// A closure of a parameter `P` as argmin's cost function.
struct Cost<P, F>(F, std::marker::PhantomData<P>);

impl<P: Copy, F: Fn(P) -> f64> Cost<P, F> {
    fn new(f: F) -> Self {
        Cost(f, std::marker::PhantomData)
    }
}

impl<P: Copy, F: Fn(P) -> f64> argmin::core::CostFunction for Cost<P, F> {
    type Param = P;
    type Output = f64;
    fn cost(&self, p: &P) -> Result<f64, argmin::core::Error> {
        Ok((self.0)(*p))
    }
}

/// Nelder–Mead (argmin's, on nalgebra vectors) in two dimensions from `start` with initial steps
/// `step`, for at most `iterations`, until the simplex's costs spread by 10⁻¹⁴ of the start's.
fn nelder_mead(f: impl Fn([f64; 2]) -> f64, start: [f64; 2], step: [f64; 2], iterations: u64) -> [f64; 2] {
    use argmin::core::{Executor, State};
    use nalgebra::Vector2;
    let simplex =
        vec![Vector2::new(start[0], start[1]), Vector2::new(start[0] + step[0], start[1]), Vector2::new(start[0], start[1] + step[1])];
    let scale = f(start).abs().max(1e-300);
    let solver = argmin::solver::neldermead::NelderMead::new(simplex).with_sd_tolerance(1e-14 * scale).expect("a positive tolerance");
    let result = Executor::new(Cost::new(|v: Vector2<f64>| f([v[0], v[1]])), solver)
        .configure(|state| state.max_iters(iterations))
        .run()
        .expect("a cost that cannot fail gives a run that cannot fail");
    let best = result.state().get_best_param().copied().unwrap_or(Vector2::new(start[0], start[1]));
    [best[0], best[1]]
}

/// Amplitude and wavelength of a run: prescribed for eq. 3, the chain's fitted sinusoid for
/// eq. 5/6.
pub fn wave_geometry(body: &Body, gait: &Gait) -> (f64, f64) {
    match gait.traveling_wave_geometry(body.length_mm) {
        Some((lambda, amp)) => (amp, lambda),
        None => fitted_wave(body, gait),
    }
}

/// The serpenoid amplitude β0 that gives the chain an extent A/λ ([`extent_wave`]) of
/// `target`.
pub fn serpenoid_beta0_for(body: &Body, target: f64, periods_on_body: f64) -> Result<f64, crate::SimError> {
    let ratio = |b: f64| {
        let g = Gait::Serpenoid { beta0_rad: b, periods_on_body, frequency_hz: 1.0 };
        let (a, l) = extent_wave(body, &g);
        a / l
    };
    let (lo, hi) = (1e-4, 1.5);
    if ratio(hi) < target {
        return Err(crate::SimError::Gait(format!(
            "A/λ = {target} is beyond what {} segments reach with a serpenoid gait (max {:.3})",
            body.segments(),
            ratio(hi)
        )));
    }
    // The extent's A/λ grows with β0 (see above): one root in the bracket, found by Brent's
    // method (argmin's `BrentRoot`) to 10⁻¹⁴ relative.
    use argmin::core::State;
    let solver = argmin::solver::brent::BrentRoot::new(lo, hi, 1e-14);
    let result = argmin::core::Executor::new(Cost::new(|b: f64| ratio(b) - target), solver)
        .configure(|state| state.max_iters(200))
        .run()
        .map_err(|e| crate::SimError::Gait(format!("A/λ = {target}: no serpenoid amplitude found ({e})")))?;
    result.state().get_best_param().copied().ok_or_else(|| crate::SimError::Gait(format!("A/λ = {target}: no serpenoid amplitude found")))
}

/// True mid-lines in the `midlines.csv` columns, as arrays.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MidlineColumns {
    pub frame: Vec<usize>,
    pub t_s: Vec<f64>,
    pub station: Vec<usize>,
    pub s_mm: Vec<f64>,
    pub x_px: Vec<f64>,
    pub y_px: Vec<f64>,
    pub x_mm: Vec<f64>,
    pub y_mm: Vec<f64>,
    pub quality: Vec<f64>,
}

impl MidlineColumns {
    /// Appends one frame's stations (pixel coordinates, snout first).
    pub fn push_frame(&mut self, frame: usize, t_s: f64, stations_px: &[[f64; 2]], length_mm: f64, mm_per_px: f64, in_view: bool) {
        let k = stations_px.len();
        for (i, p) in stations_px.iter().enumerate() {
            self.frame.push(frame);
            self.t_s.push(t_s);
            self.station.push(i);
            self.s_mm.push(length_mm * i as f64 / (k - 1) as f64);
            self.x_px.push(p[0]);
            self.y_px.push(p[1]);
            self.x_mm.push(p[0] * mm_per_px);
            self.y_mm.push(p[1] * mm_per_px);
            self.quality.push(if in_view { 1.0 } else { 0.0 });
        }
    }
}

/// Marker positions per frame (px), by marker name.
#[derive(Clone, Debug, Default, Serialize)]
pub struct MarkerTracks {
    pub frame: Vec<usize>,
    pub name: Vec<String>,
    pub x_px: Vec<f64>,
    pub y_px: Vec<f64>,
}

/// Where a DEM run's wall time went: preparing its bed (0 when it was kept from an earlier
/// run; within `model_wall_s`), and the swim's engine time in neighbour search, contact forces
/// and integration (s), with how many times the neighbour lists were built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DemCost {
    pub bed_s: f64,
    pub neighbours_s: f64,
    pub forces_s: f64,
    pub integration_s: f64,
    pub neighbour_builds: usize,
}

/// How sound a DEM run's contacts were: the deepest grain–segment overlap (fraction of the
/// grain's radius), the overlap past which a grain of the run's medium counts as crushed
/// ([`crate::dem_tier::crush`]) and the simulated time (s) over which grains were crushed; a
/// run with crushed grains says so in its log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct DemHealth {
    pub peak_overlap_to_radius: f64,
    pub crushing_overlap_to_radius: f64,
    pub crushed_s: f64,
}

/// A DEM body free in the vertical plane (`[dem] free`): how its centre of mass's depth and its
/// pitch went, per cycle (what the thesis' Fig. 69–71 plot against head shape).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DemVertical {
    /// Depth of the centre of mass below the surface (mm) after each whole cycle, from t = 0.
    pub depth_per_cycle_mm: Vec<f64>,
    /// Rise (mm, positive up) and change of pitch (degrees, nose down) per cycle over the
    /// cycles after the first, and the mean pitch over them.
    pub rise_per_cycle_mm: f64,
    pub pitch_change_per_cycle_deg: f64,
    pub pitch_deg: f64,
}

/// `truth.json`: the summary columns' names with their true values, and the true mid-lines.
#[derive(Clone, Debug, Serialize)]
pub struct Truth {
    /// [`crate::simulate::scene_digest`] of the scene that made the run.
    pub scene_digest: String,
    pub run: String,
    pub view: String,
    pub frames: usize,
    pub frames_in_view: usize,
    pub duration_s: f64,
    pub cycles: f64,
    pub amplitude_mm: f64,
    pub wavelength_mm: f64,
    pub amplitude_to_wavelength: f64,
    pub frequency_hz: f64,
    pub wave_speed_mm_s: f64,
    pub forward_speed_mm_s: f64,
    /// Forward speed in body lengths per cycle.
    pub forward_speed_bl_per_cycle: f64,
    pub wave_efficiency: f64,
    /// Speed and η over every whole cycle from t = 0, the span the frames show: what `process`
    /// on them gives back. The same as the two above but for a DEM run, whose speed above
    /// leaves out the first cycle, the start from rest (robot N = 15: 257 mm/s over it, 274
    /// over the second).
    pub forward_speed_over_run_mm_s: f64,
    pub wave_efficiency_over_run: f64,
    pub periods_on_body: f64,
    pub body_length_mm: f64,
    pub segments: usize,
    /// The tier that moved the body (kinematic, rft, dem), the grains it simulated (0 without a
    /// granular medium) and the wall time (s) its motion took.
    pub tier: String,
    pub particles: usize,
    /// The grains simulated at a time, averaged over the run (the DEM's moving window holds
    /// the others fixed; equal to `particles` without it).
    pub active_particles: f64,
    pub model_wall_s: f64,
    /// The DEM's cost in parts (absent for the other tiers).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_cost: Option<DemCost>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_health: Option<DemHealth>,
    /// A free DEM body's depth and pitch by cycle (absent when held or not DEM).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_vertical: Option<DemVertical>,
    /// The tightest bend's radius of curvature over the body's half-width there
    /// ([`crate::bend`]; below 1 the body folds onto itself; absent for a straight body).
    pub tightest_bend_to_half_width: Option<f64>,
    pub mm_per_px: f64,
    pub heading_deg: f64,
    pub depth_mm: f64,
    /// The vertical plane as a side view shows it (`sandswim_fitting::side_view`: swimming
    /// depth, pitch, entry angle, time to bury, vertical speed), from the body's true stations;
    /// `process` of a sagittal view measures the same.
    pub side_view: sandswim_fitting::side_view::SideMeasures,
    pub gait: String,
    pub beta0_deg: Option<f64>,
    /// Pixel coordinates are those of the undistorted image (what ingest gives after its
    /// calibration), also when the frames carry pincushion distortion.
    pub coordinates: &'static str,
    pub settings: BTreeMap<String, serde_json::Value>,
    pub midlines: MidlineColumns,
    pub markers: MarkerTracks,
}
