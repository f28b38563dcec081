//! The kymograph: each body-fixed station's lateral displacement (colour, mm) against its arc
//! position from the snout (mm) and time (s), with a colour bar — the thesis' view of the wave
//! running down the body.

use super::drawn;
use plotters::prelude::*;

/// Diverging blue–white–red for v in [−1, 1].
pub fn diverging(v: f64) -> RGBColor {
    let v = v.clamp(-1.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    if v < 0.0 {
        let u = -v;
        RGBColor(lerp(255.0, 33.0, u), lerp(255.0, 102.0, u), lerp(255.0, 172.0, u))
    } else {
        RGBColor(lerp(255.0, 178.0, v), lerp(255.0, 24.0, v), lerp(255.0, 43.0, v))
    }
}

/// The SVG of `lateral` (frames × stations, row-major, mm; NaN where untracked, drawn grey) at
/// times `t_s`, the stations spread over `length_mm`. At most `max_rows` rows are drawn (every
/// n-th frame).
pub fn kymograph_svg(
    title: &str,
    lateral: &[f64],
    stations: usize,
    t_s: &[f64],
    length_mm: f64,
    max_rows: usize,
) -> Result<String, crate::ReportError> {
    let frames = lateral.len() / stations.max(1);
    if frames < 2 || stations < 2 || t_s.len() != frames {
        return Err(crate::ReportError::Chart {
            chart: "kymograph".into(),
            message: format!("needs two frames and two stations or more (got {frames} × {stations})"),
        });
    }
    let max = lateral.iter().filter(|v| v.is_finite()).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-9);
    let step = frames.div_ceil(max_rows.max(1));
    let ds = length_mm / (stations - 1) as f64;
    let (t0, t1) = (t_s[0], t_s[frames - 1]);
    let dt = (t1 - t0) / (frames - 1) as f64 * step as f64;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 520)).into_drawing_area();
        drawn("kymograph", root.fill(&WHITE))?;
        let (main, bar) = root.split_horizontally(660);
        let mut chart = drawn(
            "kymograph",
            ChartBuilder::on(&main)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d(-0.5 * ds..length_mm + 0.5 * ds, t1 + 0.5 * dt..t0 - 0.5 * dt),
        )?;
        drawn("kymograph", chart.configure_mesh().disable_mesh().x_desc("arc position from the snout (mm)").y_desc("time (s)").draw())?;
        let cells = (0..frames).step_by(step).flat_map(|f| (0..stations).map(move |s| (f, s))).map(|(f, s)| {
            let v = lateral[f * stations + s];
            let colour = if v.is_finite() { diverging(v / max) } else { RGBColor(150, 150, 150) };
            let (x, t) = (s as f64 * ds, t_s[f]);
            Rectangle::new([(x - 0.5 * ds, t - 0.5 * dt), (x + 0.5 * ds, t + 0.5 * dt)], colour.filled())
        });
        drawn("kymograph", chart.draw_series(cells))?;
        // The colour bar.
        let mut scale = drawn(
            "kymograph",
            ChartBuilder::on(&bar)
                .margin_top(50)
                .margin_bottom(56)
                .margin_right(8)
                .y_label_area_size(40)
                .build_cartesian_2d(0.0..1.0, -max..max),
        )?;
        drawn("kymograph", scale.configure_mesh().disable_mesh().disable_x_axis().y_desc("lateral (mm)").draw())?;
        let n = 64;
        drawn(
            "kymograph",
            scale.draw_series((0..n).map(|i| {
                let (a, b) = (-max + 2.0 * max * i as f64 / n as f64, -max + 2.0 * max * (i + 1) as f64 / n as f64);
                Rectangle::new([(0.0, a), (1.0, b)], diverging((a + b) / (2.0 * max)).filled())
            })),
        )?;
        drawn("kymograph", root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_cells_axes_and_a_colour_bar() {
        let (frames, stations) = (300, 11);
        let lateral: Vec<f64> = (0..frames).flat_map(|t| (0..stations).map(move |s| (0.3 * s as f64 - 0.05 * t as f64).sin())).collect();
        let t: Vec<f64> = (0..frames).map(|i| i as f64 / 100.0).collect();
        let svg = kymograph_svg("kymograph", &lateral, stations, &t, 120.0, 100).unwrap();
        // 100 rows of 11 cells, and the bar's 64.
        assert_eq!(svg.matches("<rect").count() - 1, 100 * 11 + 64, "cells, bar and the background");
        assert!(svg.contains("arc position from the snout (mm)") && svg.contains("time (s)") && svg.contains("lateral (mm)"));
        assert!(kymograph_svg("k", &lateral[..11], 11, &t[..1], 120.0, 100).is_err());
    }
}
