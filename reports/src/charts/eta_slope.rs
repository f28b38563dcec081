//! The thesis' η figure: v_x/λ against f for each group, each run with its standard-error bars,
//! and each group's η as the slope of a line through the origin with its 95 % band.

use super::{drawn, padded, PALETTE};
use plotters::prelude::*;

/// One run: f and v_x/λ with their standard errors.
#[derive(Clone, Copy, Debug)]
pub struct EtaPoint {
    pub f: f64,
    pub f_se: f64,
    pub v_over_lambda: f64,
    pub v_over_lambda_se: f64,
}

/// One group: its label, runs, fitted slope and the slope's standard error.
#[derive(Clone, Debug)]
pub struct EtaGroup {
    pub label: String,
    pub points: Vec<EtaPoint>,
    pub slope: f64,
    pub slope_se: f64,
}

/// The SVG.
pub fn eta_slope_svg(title: &str, groups: &[EtaGroup]) -> Result<String, crate::ReportError> {
    let pts = || groups.iter().flat_map(|g| g.points.iter()).filter(|p| p.f.is_finite() && p.v_over_lambda.is_finite());
    let fmax = pts().map(|p| p.f + p.f_se.max(0.0)).fold(0.0, f64::max).max(1e-9) * 1.1;
    let ymax = pts().map(|p| p.v_over_lambda + p.v_over_lambda_se.max(0.0)).fold(0.0, f64::max).max(1e-9) * 1.1;
    let ymin = pts().map(|p| p.v_over_lambda - p.v_over_lambda_se.max(0.0)).fold(0.0, f64::min);
    let (ylo, yhi) = padded(ymin.min(0.0), ymax);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 500)).into_drawing_area();
        drawn("η", root.fill(&WHITE))?;
        let mut chart = drawn(
            "η",
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d(0.0..fmax, ylo..yhi),
        )?;
        drawn("η", chart.configure_mesh().x_desc("frequency f (Hz)").y_desc("v_x / λ (1/s)").light_line_style(WHITE.mix(0.0)).draw())?;
        for (i, g) in groups.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            if g.slope.is_finite() {
                // The 95 % band of the slope through the origin, then the line.
                let band = 1.96 * g.slope_se.max(0.0);
                if band.is_finite() && band > 0.0 {
                    drawn(
                        "η",
                        chart.draw_series(std::iter::once(Polygon::new(
                            vec![(0.0, 0.0), (fmax, (g.slope + band) * fmax), (fmax, (g.slope - band) * fmax)],
                            c.mix(0.15).filled(),
                        ))),
                    )?;
                }
                let se = if g.slope_se.is_finite() { format!(" ± {:.3}", g.slope_se) } else { String::new() };
                drawn("η", chart.draw_series(LineSeries::new(vec![(0.0, 0.0), (fmax, g.slope * fmax)], c.stroke_width(2))))?
                    .label(format!("{} (N = {}, η = {:.3}{se})", g.label, g.points.len(), g.slope))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            }
            let ok: Vec<&EtaPoint> = g.points.iter().filter(|p| p.f.is_finite() && p.v_over_lambda.is_finite()).collect();
            drawn(
                "η",
                chart.draw_series(ok.iter().filter(|p| p.v_over_lambda_se.is_finite()).map(|p| {
                    ErrorBar::new_vertical(
                        p.f,
                        p.v_over_lambda - p.v_over_lambda_se,
                        p.v_over_lambda,
                        p.v_over_lambda + p.v_over_lambda_se,
                        c.stroke_width(1),
                        6,
                    )
                })),
            )?;
            drawn(
                "η",
                chart.draw_series(
                    ok.iter()
                        .filter(|p| p.f_se.is_finite())
                        .map(|p| ErrorBar::new_horizontal(p.v_over_lambda, p.f - p.f_se, p.f, p.f + p.f_se, c.stroke_width(1), 6)),
                ),
            )?;
            drawn("η", chart.draw_series(ok.iter().map(|p| Circle::new((p.f, p.v_over_lambda), 4, c.filled()))))?;
        }
        drawn(
            "η",
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperLeft)
                .draw(),
        )?;
        drawn("η", root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_each_group_with_its_bars_and_an_escaped_legend() {
        let g = |label: &str, slope: f64| EtaGroup {
            label: label.into(),
            points: (1..4).map(|f| EtaPoint { f: f as f64, f_se: 0.01, v_over_lambda: slope * f as f64, v_over_lambda_se: 0.02 }).collect(),
            slope,
            slope_se: 0.01,
        };
        let svg = eta_slope_svg("v_x/λ against f", &[g("packing <loose>", 0.5), g("close & wet", 0.4)]).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..100]);
        assert!(svg.contains("packing &lt;loose&gt;") && svg.contains("close &amp; wet"), "labels escaped");
        assert!(svg.contains("η = 0.500 ± 0.010") && svg.contains("frequency f (Hz)") && svg.contains("v_x / λ (1/s)"));
        // Two bands; six runs, each a marker and the centres of its two error bars.
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert_eq!(svg.matches("<circle").count(), 6 * 3);
    }
}
