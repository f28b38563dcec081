//! Marker-only runs (the overhead robot's mast balls): f from the markers' lateral oscillation
//! (they ride on the body, so they undulate at the body's own f), v_x from their forward
//! motion, and η with the λ the run declares (`wavelength_mm`; the wave is not visible).

use crate::centroid_path::{forward_speed, regress, turn_deg};
use crate::error::FitError;
use crate::run_fit::{Acceptance, Estimate};
use serde::Serialize;
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

/// Each named marker's position in one frame, where found.
type MarkersAt = BTreeMap<String, Option<[f64; 2]>>;

/// Frames in which every marker was found: time and positions (mm), markers in a fixed order.
#[derive(Clone, Debug, Default)]
pub struct MarkerSeries {
    pub names: Vec<String>,
    pub t_s: Vec<f64>,
    pub xy_mm: Vec<Vec<[f64; 2]>>,
}

impl MarkerSeries {
    /// Reads `markers.csv` (`frame, t_s, name, x_px, y_px, x_mm, y_mm, flags`).
    pub fn read_csv(path: &Path) -> Result<MarkerSeries, FitError> {
        let mut reader = csv::Reader::from_path(path).map_err(|e| FitError::table(path, None, e.to_string()))?;
        let header = reader.headers().map_err(|e| FitError::table(path, None, e.to_string()))?.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| FitError::table(path, None, format!("no `{name}` column (expected a sandswim markers.csv)")))
        };
        let (cf, ct, cn, cx, cy) = (col("frame")?, col("t_s")?, col("name")?, col("x_mm")?, col("y_mm")?);
        let mut by_frame: BTreeMap<usize, (f64, MarkersAt)> = BTreeMap::new();
        let mut names: Vec<String> = Vec::new();
        for (i, rec) in reader.records().enumerate() {
            let rec = rec.map_err(|e| FitError::table(path, None, e.to_string()))?;
            let bad = |what: &str| FitError::table(path, Some(i as u64 + 2), what);
            let frame: usize = rec.get(cf).unwrap_or("").parse().map_err(|_| bad("`frame` is not a whole number"))?;
            let t: f64 = rec.get(ct).unwrap_or("").parse().map_err(|_| bad("`t_s` is not a number"))?;
            let name = rec.get(cn).unwrap_or("").to_string();
            if !names.contains(&name) {
                names.push(name.clone());
            }
            let (x, y) = (rec.get(cx).unwrap_or(""), rec.get(cy).unwrap_or(""));
            let p = if x.is_empty() || y.is_empty() {
                None
            } else {
                Some([x.parse().map_err(|_| bad("`x_mm` is not a number"))?, y.parse().map_err(|_| bad("`y_mm` is not a number"))?])
            };
            by_frame.entry(frame).or_insert((t, BTreeMap::new())).1.insert(name, p);
        }
        let mut s = MarkerSeries { names: names.clone(), ..Default::default() };
        for (_, (t, got)) in by_frame {
            let all: Option<Vec<[f64; 2]>> = names.iter().map(|n| got.get(n).copied().flatten()).collect();
            if let Some(all) = all {
                s.t_s.push(t);
                s.xy_mm.push(all);
            }
        }
        Ok(s)
    }
}

/// What a marker-only run gives.
#[derive(Clone, Debug, Serialize)]
pub struct MarkerFit {
    pub cycles: f64,
    pub frequency_hz: Estimate,
    pub forward_speed_mm_s: Estimate,
    pub wavelength_mm: Option<f64>,
    pub wave_speed_mm_s: Option<Estimate>,
    pub wave_efficiency: Option<Estimate>,
    /// R² of the markers' lateral oscillation fit.
    pub r2: f64,
    pub lateral_amplitude_mm: Vec<(String, f64)>,
    pub heading_deg: f64,
    pub turn_deg: f64,
    pub frames_used: usize,
    pub rejected: Option<String>,
}

/// Lateral series: for ω, the least squares of each marker's y on [sin, cos, 1, t]; total RSS.
fn lateral_rss(t: &[f64], ys: &[Vec<f64>], omega: f64) -> f64 {
    ys.iter()
        .map(|y| {
            let d: Vec<f64> = t
                .iter()
                .flat_map(|&ti| {
                    let (s, c) = (omega * ti).sin_cos();
                    [s, c, 1.0, ti]
                })
                .collect();
            regress(&d, 4, y).map_or(f64::MAX, |r| r.residual_rms.powi(2) * y.len() as f64)
        })
        .sum()
}

pub fn fit_markers(series: &MarkerSeries, wavelength_mm: Option<f64>, rules: &Acceptance) -> Result<MarkerFit, FitError> {
    let n = series.t_s.len();
    if n < 8 {
        return Err(FitError::too_few(n, format!("every marker found in only {n} frames (at least 8 needed to fit)")));
    }
    let t0 = series.t_s[0];
    let t: Vec<f64> = series.t_s.iter().map(|v| v - t0).collect();
    let mean: Vec<[f64; 2]> = series
        .xy_mm
        .iter()
        .map(|m| {
            let k = m.len() as f64;
            [m.iter().map(|p| p[0]).sum::<f64>() / k, m.iter().map(|p| p[1]).sum::<f64>() / k]
        })
        .collect();
    let d = [mean[n - 1][0] - mean[0][0], mean[n - 1][1] - mean[0][1]];
    let heading = d[1].atan2(d[0]);
    let (sn, cs) = heading.sin_cos();
    let along = |p: [f64; 2]| (p[0] - mean[0][0]) * cs + (p[1] - mean[0][1]) * sn;
    let across = |p: [f64; 2]| -(p[0] - mean[0][0]) * sn + (p[1] - mean[0][1]) * cs;
    let ys: Vec<Vec<f64>> = (0..series.names.len()).map(|m| series.xy_mm.iter().map(|f| across(f[m])).collect()).collect();
    // Periodogram over 0.3 cycles per run up to the Nyquist rate, then Brent's refinement.
    let span = t[n - 1].max(1e-9);
    let mut dts: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts[dts.len() / 2];
    let (f_lo, f_hi) = (0.3 / span, 0.5 / dt);
    let steps = 2000;
    let mut best = (f64::MAX, f_lo);
    for i in 0..=steps {
        let f = f_lo * (f_hi / f_lo).powf(i as f64 / steps as f64);
        let rss = lateral_rss(&t, &ys, TAU * f);
        if rss < best.0 {
            best = (rss, f);
        }
    }
    let ratio = (f_hi / f_lo).powf(1.0 / steps as f64);
    let omega = crate::refine::minimum_in(|w| lateral_rss(&t, &ys, w), TAU * best.1 / ratio, TAU * best.1 * ratio).x;
    // SE of ω: Gauss–Newton at the optimum, the derivative column t (a cos ωt − b sin ωt) added
    // to each marker's design; the markers' estimates combined by inverse variance.
    let (mut wsum, mut tss, mut rss) = (0.0, 0.0, 0.0);
    let mut amplitudes = Vec::new();
    for (m, y) in ys.iter().enumerate() {
        let d: Vec<f64> = t
            .iter()
            .flat_map(|&ti| {
                let (s, c) = (omega * ti).sin_cos();
                [s, c, 1.0, ti]
            })
            .collect();
        let r = regress(&d, 4, y).ok_or(FitError::LateralFit)?;
        let (ca, cb) = (r.coef[0], r.coef[1]);
        amplitudes.push((series.names[m].clone(), ca.hypot(cb)));
        let d5: Vec<f64> = t
            .iter()
            .flat_map(|&ti| {
                let (s, c) = (omega * ti).sin_cos();
                [s, c, 1.0, ti, ti * (ca * c - cb * s)]
            })
            .collect();
        if let Some(r5) = regress(&d5, 5, y) {
            if r5.se[4] > 0.0 {
                wsum += 1.0 / r5.se[4].powi(2);
            }
        }
        let my = y.iter().sum::<f64>() / y.len() as f64;
        tss += y.iter().map(|v| (v - my).powi(2)).sum::<f64>();
        rss += r.residual_rms.powi(2) * y.len() as f64;
    }
    let omega_se = if wsum > 0.0 { wsum.powf(-0.5) } else { f64::NAN };
    let f = omega / TAU;
    let x: Vec<f64> = mean.iter().map(|p| along(*p)).collect();
    let (vx, vx_se) = forward_speed(&t, &x, omega).ok_or(FitError::NoForwardSpeed)?;
    let turn = turn_deg(&t, &mean, omega).unwrap_or(f64::NAN);
    let cycles = f * n as f64 * dt;
    let r2 = if tss > 0.0 { 1.0 - rss / tss } else { 0.0 };
    let f_est = Estimate::new(f, omega_se / TAU);
    let (vw, eta) = match wavelength_mm {
        Some(l) => {
            let vw = Estimate::new(f * l, l * f_est.se);
            let eta = vx / vw.value;
            (Some(vw), Some(Estimate::new(eta, eta.abs() * ((vx_se / vx).powi(2) + (f_est.se / f).powi(2)).sqrt())))
        }
        None => (None, None),
    };
    let rejected = if cycles < rules.min_cycles {
        Some(format!("{cycles:.2} tracked cycles, fewer than the {} required", rules.min_cycles))
    } else if turn > rules.max_turn_deg {
        Some(format!("path not straight: it turns {turn:.0}° (max_turn_deg = {})", rules.max_turn_deg))
    } else if r2 <= rules.min_r2 {
        Some(format!("markers' lateral oscillation fit R² = {r2:.3}, not above {}", rules.min_r2))
    } else if wavelength_mm.is_none() {
        Some("marker-only run without `wavelength_mm` in run.toml: f and v_x measured, η needs the wavelength".into())
    } else {
        None
    };
    Ok(MarkerFit {
        cycles,
        frequency_hz: f_est,
        forward_speed_mm_s: Estimate::new(vx, vx_se),
        wavelength_mm,
        wave_speed_mm_s: vw,
        wave_efficiency: eta,
        r2,
        lateral_amplitude_mm: amplitudes,
        heading_deg: heading.to_degrees(),
        turn_deg: turn,
        frames_used: n,
        rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masts_give_frequency_speed_and_eta() {
        let (f, v, lambda) = (0.5, 40.0, 400.0);
        let t: Vec<f64> = (0..600).map(|i| i as f64 / 100.0).collect();
        let xy = t
            .iter()
            .map(|&t| {
                vec![
                    [v * t + 3.0 * (2.0 * TAU * f * t).sin(), 30.0 * (TAU * f * t).sin()],
                    [v * t - 480.0, 25.0 * (TAU * f * t + 2.5).sin()],
                ]
            })
            .collect();
        let s = MarkerSeries { names: vec!["head".into(), "tail".into()], t_s: t, xy_mm: xy };
        let fit = fit_markers(&s, Some(lambda), &Acceptance::default()).unwrap();
        assert!((fit.frequency_hz.value - f).abs() < 1e-4, "{fit:?}");
        assert!((fit.forward_speed_mm_s.value - v).abs() < 0.5, "{fit:?}");
        assert!((fit.wave_efficiency.unwrap().value - v / (f * lambda)).abs() < 0.01);
        assert!(fit.rejected.is_none(), "{:?}", fit.rejected);
        let no_lambda = fit_markers(&s, None, &Acceptance::default()).unwrap();
        assert!(no_lambda.rejected.unwrap().contains("wavelength_mm"));
    }
}
