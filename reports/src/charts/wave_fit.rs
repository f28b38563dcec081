//! The fitted wave against the data: each of a few stations' lateral displacement over time
//! with the sinusoid at the run's fitted frequency over it, the residuals below; and the
//! amplitude along the body (each station's sinusoid) against the run's fitted A.

use super::{drawn, padded, PALETTE};
use plotters::prelude::*;
use std::f64::consts::TAU;

/// One station's sinusoid at angular frequency ω, fitted by least squares to its found samples:
/// y ≈ a sin ωt + b cos ωt + c. Returns (a, b, c), or `None` under four samples.
pub fn station_sinusoid(t: &[f64], y: &[f64], omega: f64) -> Option<[f64; 3]> {
    let mut m = [[0.0f64; 3]; 3];
    let mut v = [0.0f64; 3];
    let mut n = 0;
    for (&ti, &yi) in t.iter().zip(y) {
        if !yi.is_finite() {
            continue;
        }
        let row = [(omega * ti).sin(), (omega * ti).cos(), 1.0];
        for i in 0..3 {
            v[i] += row[i] * yi;
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
        }
        n += 1;
    }
    if n < 4 {
        return None;
    }
    // Gaussian elimination with partial pivoting on the 3 × 3 normal equations.
    for col in 0..3 {
        let piv = (col..3).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, piv);
        v.swap(col, piv);
        for r in 0..3 {
            if r != col {
                let k = m[r][col] / m[col][col];
                for c in col..3 {
                    m[r][c] -= k * m[col][c];
                }
                v[r] -= k * v[col];
            }
        }
    }
    Some([v[0] / m[0][0], v[1] / m[1][1], v[2] / m[2][2]])
}

/// The SVG: lateral displacement (mm) against time (s) at `picked` stations (indices into the
/// `stations` columns of `lateral`, frames × stations), with each one's sinusoid at `frequency_hz`
/// and the residuals.
pub fn wave_fit_svg(
    title: &str,
    lateral: &[f64],
    stations: usize,
    t_s: &[f64],
    frequency_hz: f64,
    picked: &[(usize, String)],
) -> Result<String, crate::ReportError> {
    let omega = TAU * frequency_hz;
    let column = |s: usize| -> Vec<f64> { (0..t_s.len()).map(|f| lateral[f * stations + s]).collect() };
    let fits: Vec<Option<[f64; 3]>> = picked.iter().map(|(s, _)| station_sinusoid(t_s, &column(*s), omega)).collect();
    let all: Vec<f64> = picked.iter().flat_map(|(s, _)| column(*s)).filter(|v| v.is_finite()).collect();
    let (lo, hi) = padded(all.iter().copied().fold(f64::MAX, f64::min), all.iter().copied().fold(f64::MIN, f64::max));
    let (t0, t1) = (t_s[0], t_s[t_s.len() - 1]);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 560)).into_drawing_area();
        drawn("wave fit", root.fill(&WHITE))?;
        let (top, bottom) = root.split_vertically(380);
        let mut chart = drawn(
            "wave fit",
            ChartBuilder::on(&top)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(30)
                .y_label_area_size(62)
                .build_cartesian_2d(t0..t1, lo..hi),
        )?;
        drawn("wave fit", chart.configure_mesh().light_line_style(WHITE.mix(0.0)).y_desc("lateral displacement (mm)").draw())?;
        let mut residuals: Vec<Vec<(f64, f64)>> = Vec::new();
        for (i, ((s, label), fit)) in picked.iter().zip(&fits).enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let y = column(*s);
            drawn(
                "wave fit",
                chart.draw_series(t_s.iter().zip(&y).filter(|(_, v)| v.is_finite()).map(|(&t, &v)| Circle::new((t, v), 2, c.filled()))),
            )?;
            if let Some([a, b, k]) = fit {
                let curve: Vec<(f64, f64)> = (0..=400)
                    .map(|j| {
                        let t = t0 + (t1 - t0) * j as f64 / 400.0;
                        (t, a * (omega * t).sin() + b * (omega * t).cos() + k)
                    })
                    .collect();
                drawn("wave fit", chart.draw_series(LineSeries::new(curve, c.stroke_width(2))))?
                    .label(format!("{label}: amplitude {:.2} mm", a.hypot(*b)))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
                residuals.push(
                    t_s.iter()
                        .zip(&y)
                        .filter(|(_, v)| v.is_finite())
                        .map(|(&t, &v)| (t, v - (a * (omega * t).sin() + b * (omega * t).cos() + k)))
                        .collect(),
                );
            } else {
                residuals.push(Vec::new());
            }
        }
        drawn(
            "wave fit",
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperRight)
                .draw(),
        )?;
        let r_max = residuals.iter().flatten().map(|p| p.1.abs()).fold(0.0, f64::max).max(1e-9) * 1.1;
        let mut res = drawn(
            "wave fit",
            ChartBuilder::on(&bottom).margin(12).x_label_area_size(44).y_label_area_size(62).build_cartesian_2d(t0..t1, -r_max..r_max),
        )?;
        drawn("wave fit", res.configure_mesh().light_line_style(WHITE.mix(0.0)).x_desc("time (s)").y_desc("residual (mm)").draw())?;
        for (i, r) in residuals.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            drawn("wave fit", res.draw_series(r.iter().map(|&p| Circle::new(p, 2, c.filled()))))?;
        }
        drawn("wave fit", root.present())?;
    }
    Ok(svg)
}

/// The SVG of each station's amplitude (its sinusoid at `frequency_hz`) against its arc position
/// (mm from the snout), with the run's fitted amplitude as a line.
pub fn amplitude_envelope_svg(
    title: &str,
    lateral: &[f64],
    stations: usize,
    t_s: &[f64],
    length_mm: f64,
    frequency_hz: f64,
    fitted_amplitude_mm: f64,
) -> Result<String, crate::ReportError> {
    let omega = TAU * frequency_hz;
    let ds = length_mm / (stations.max(2) - 1) as f64;
    let amp: Vec<(f64, f64)> = (0..stations)
        .filter_map(|s| {
            station_sinusoid(t_s, &(0..t_s.len()).map(|f| lateral[f * stations + s]).collect::<Vec<_>>(), omega)
                .map(|[a, b, _]| (s as f64 * ds, a.hypot(b)))
        })
        .collect();
    let top = amp.iter().map(|p| p.1).fold(fitted_amplitude_mm.max(0.0), f64::max).max(1e-9) * 1.15;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 400)).into_drawing_area();
        drawn("amplitude", root.fill(&WHITE))?;
        let mut chart = drawn(
            "amplitude",
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d(0.0..length_mm, 0.0..top),
        )?;
        drawn(
            "amplitude",
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_desc("arc position from the snout (mm)")
                .y_desc("lateral amplitude (mm)")
                .draw(),
        )?;
        let c = PALETTE[0];
        drawn("amplitude", chart.draw_series(LineSeries::new(amp.clone(), c.stroke_width(2))))?
            .label("each station's sinusoid")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        drawn("amplitude", chart.draw_series(amp.iter().map(|&p| Circle::new(p, 3, c.filled()))))?;
        if fitted_amplitude_mm.is_finite() {
            let k = PALETTE[1];
            drawn(
                "amplitude",
                chart.draw_series(LineSeries::new(vec![(0.0, fitted_amplitude_mm), (length_mm, fitted_amplitude_mm)], k.stroke_width(2))),
            )?
            .label(format!("the joint fit's A = {fitted_amplitude_mm:.2} mm"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], k.stroke_width(2)));
        }
        drawn(
            "amplitude",
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::LowerRight)
                .draw(),
        )?;
        drawn("amplitude", root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_station_sinusoid_is_recovered_through_lost_samples() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 / 100.0).collect();
        let omega = TAU * 2.0;
        let mut y: Vec<f64> = t.iter().map(|&t| 1.5 * (omega * t + 0.4).sin() + 0.2).collect();
        y[10] = f64::NAN;
        let [a, b, c] = station_sinusoid(&t, &y, omega).unwrap();
        assert!((a.hypot(b) - 1.5).abs() < 1e-9 && (c - 0.2).abs() < 1e-9 && (b.atan2(a) - 0.4).abs() < 1e-9);
    }

    #[test]
    fn draws_the_fit_its_residuals_and_the_envelope() {
        let (frames, stations) = (120, 9);
        let t: Vec<f64> = (0..frames).map(|i| i as f64 / 60.0).collect();
        let lateral: Vec<f64> =
            t.iter().flat_map(|&t| (0..stations).map(move |s| (1.0 + 0.1 * s as f64) * (TAU * 2.0 * t - 0.7 * s as f64).sin())).collect();
        let svg = wave_fit_svg("fit", &lateral, stations, &t, 2.0, &[(2, "25 %".into()), (4, "50 %".into())]).unwrap();
        assert!(svg.contains("25 %: amplitude 1.20 mm") && svg.contains("residual (mm)") && svg.contains("time (s)"));
        let env = amplitude_envelope_svg("A", &lateral, stations, &t, 80.0, 2.0, 1.4).unwrap();
        assert!(
            env.contains("the joint fit&apos;s A = 1.40 mm") || env.contains("the joint fit's A = 1.40 mm"),
            "{}",
            &env[env.len().saturating_sub(2000)..]
        );
    }
}
