//! Strip plots: each group's runs' A/λ, f and η side by side, each run a point with its SE bar,
//! so the spread within a group shows beside the difference between groups.

use super::{drawn, padded, PALETTE};
use plotters::prelude::*;

/// One group's runs: (value, SE) per run, for each quantity in the chart's order.
pub struct StripGroup {
    pub label: String,
    pub values: Vec<Vec<(f64, f64)>>,
}

/// The SVG: one panel per quantity (`quantities`: axis labels), the groups along x.
pub fn strip_svg(title: &str, quantities: &[&str], groups: &[StripGroup]) -> Result<String, crate::ReportError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (300 * quantities.len().max(1) as u32, 420)).into_drawing_area();
        drawn("strip", root.fill(&WHITE))?;
        let root = drawn("strip", root.titled(title, ("sans-serif", 18)))?;
        let panels = root.split_evenly((1, quantities.len().max(1)));
        let n = groups.len().max(1) as f64;
        for (q, (panel, name)) in panels.iter().zip(quantities).enumerate() {
            let vals: Vec<(f64, f64)> =
                groups.iter().flat_map(|g| g.values.get(q).into_iter().flatten().copied()).filter(|v| v.0.is_finite()).collect();
            let lo = vals.iter().map(|v| v.0 - if v.1.is_finite() { v.1 } else { 0.0 }).fold(f64::MAX, f64::min);
            let hi = vals.iter().map(|v| v.0 + if v.1.is_finite() { v.1 } else { 0.0 }).fold(f64::MIN, f64::max);
            let (lo, hi) = padded(lo, hi);
            let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
            let mut chart = drawn(
                "strip",
                ChartBuilder::on(panel).margin(10).x_label_area_size(36).y_label_area_size(56).build_cartesian_2d(-0.5..n - 0.5, lo..hi),
            )?;
            drawn(
                "strip",
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .x_labels(groups.len().max(1))
                    .x_label_formatter(&|x| {
                        labels.get(x.round() as usize).filter(|_| (x - x.round()).abs() < 1e-6).cloned().unwrap_or_default()
                    })
                    .y_desc(*name)
                    .draw(),
            )?;
            for (i, g) in groups.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                let runs: Vec<(f64, f64)> = g.values.get(q).cloned().unwrap_or_default().into_iter().filter(|v| v.0.is_finite()).collect();
                let m = runs.len().max(1) as f64;
                // Spread sideways within a fifth of the slot, in order, so no two points overlap.
                let x = |j: usize| i as f64 + if runs.len() > 1 { -0.2 + 0.4 * j as f64 / (m - 1.0) } else { 0.0 };
                drawn(
                    "strip",
                    chart.draw_series(
                        runs.iter()
                            .enumerate()
                            .filter(|(_, v)| v.1.is_finite())
                            .map(|(j, v)| ErrorBar::new_vertical(x(j), v.0 - v.1, v.0, v.0 + v.1, c.stroke_width(1), 6)),
                    ),
                )?;
                drawn("strip", chart.draw_series(runs.iter().enumerate().map(|(j, v)| Circle::new((x(j), v.0), 4, c.filled()))))?;
            }
        }
        drawn("strip", root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_panel_per_quantity_and_a_point_per_run() {
        let g = |label: &str, base: f64| StripGroup {
            label: label.into(),
            values: vec![vec![(0.2, 0.01), (0.21, 0.01)], vec![(base, 0.02), (base + 0.1, 0.02)], vec![(0.5, 0.01), (0.52, 0.01)]],
        };
        let svg = strip_svg("per group", &["A/λ", "f (Hz)", "η"], &[g("loose", 2.0), g("close <wet>", 2.5)]).unwrap();
        assert!(svg.contains("close &lt;wet&gt;") && svg.contains("f (Hz)"));
        // 3 panels × 2 groups × 2 runs: a marker and an error bar's centre each.
        assert_eq!(svg.matches("<circle").count(), 3 * 2 * 2 * 2);
    }
}
