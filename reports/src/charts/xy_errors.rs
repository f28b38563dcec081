//! A scatter of points with error bars in both coordinates, optionally with the identity line:
//! `predict`'s simulated against measured η (the line y = x is agreement) and its residuals
//! against A/λ and f (the line y = 0).

use super::{drawn, padded, PALETTE};
use plotters::prelude::*;

/// One point: x and y with their standard errors (NaN: no bar).
#[derive(Clone, Copy, Debug)]
pub struct XyPoint {
    pub x: f64,
    pub x_se: f64,
    pub y: f64,
    pub y_se: f64,
}

/// The reference line drawn behind the points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reference {
    /// y = x: agreement.
    Identity,
    /// y = 0: no residual.
    Zero,
}

/// The SVG: each series (label, points) in its own colour, with its bars, and the reference.
pub fn xy_errors_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<XyPoint>)],
    reference: Reference,
) -> Result<String, crate::ReportError> {
    let pts = || series.iter().flat_map(|s| s.1.iter()).filter(|p| p.x.is_finite() && p.y.is_finite());
    let bar = |se: f64| if se.is_finite() { se.max(0.0) } else { 0.0 };
    let xs = (
        pts().map(|p| p.x - bar(p.x_se)).fold(f64::INFINITY, f64::min),
        pts().map(|p| p.x + bar(p.x_se)).fold(f64::NEG_INFINITY, f64::max),
    );
    let ys = (
        pts().map(|p| p.y - bar(p.y_se)).fold(f64::INFINITY, f64::min),
        pts().map(|p| p.y + bar(p.y_se)).fold(f64::NEG_INFINITY, f64::max),
    );
    let ((xlo, xhi), (ylo, yhi)) = match reference {
        // Agreement reads best on square axes that share one range.
        Reference::Identity => {
            let r = padded(xs.0.min(ys.0).min(0.0), xs.1.max(ys.1));
            (r, r)
        }
        Reference::Zero => (padded(xs.0, xs.1), padded(ys.0.min(0.0), ys.1.max(0.0))),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 520)).into_drawing_area();
        drawn(title, root.fill(&WHITE))?;
        let mut chart = drawn(
            title,
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 17))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d(xlo..xhi, ylo..yhi),
        )?;
        drawn(title, chart.configure_mesh().x_desc(x_label).y_desc(y_label).light_line_style(WHITE.mix(0.0)).draw())?;
        let line = match reference {
            Reference::Identity => vec![(xlo, xlo), (xhi, xhi)],
            Reference::Zero => vec![(xlo, 0.0), (xhi, 0.0)],
        };
        drawn(title, chart.draw_series(LineSeries::new(line, BLACK.mix(0.5).stroke_width(1))))?;
        for (i, (label, points)) in series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let ok: Vec<&XyPoint> = points.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).collect();
            drawn(
                title,
                chart.draw_series(
                    ok.iter()
                        .filter(|p| p.y_se.is_finite())
                        .map(|p| ErrorBar::new_vertical(p.x, p.y - p.y_se, p.y, p.y + p.y_se, c.stroke_width(1), 6)),
                ),
            )?;
            drawn(
                title,
                chart.draw_series(
                    ok.iter()
                        .filter(|p| p.x_se.is_finite())
                        .map(|p| ErrorBar::new_horizontal(p.y, p.x - p.x_se, p.x, p.x + p.x_se, c.stroke_width(1), 6)),
                ),
            )?;
            drawn(title, chart.draw_series(ok.iter().map(|p| Circle::new((p.x, p.y), 4, c.filled()))))?
                .label(format!("{label} (N = {})", ok.len()))
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
        drawn(
            title,
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .position(SeriesLabelPosition::UpperLeft)
                .draw(),
        )?;
        drawn(title, root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_points_bars_and_the_reference() {
        let p = |x: f64, y: f64| XyPoint { x, x_se: 0.01, y, y_se: f64::NAN };
        let svg = xy_errors_svg(
            "predicted <η>",
            "measured η",
            "simulated η",
            &[("rft & co".into(), vec![p(0.5, 0.52), p(0.4, 0.38), p(f64::NAN, 0.3)])],
            Reference::Identity,
        )
        .unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("predicted &lt;η&gt;") && svg.contains("rft &amp; co (N = 2)"));
        // Two points (marker and the horizontal bar's centre each), the legend's marker; no
        // vertical bars (no y SE).
        assert_eq!(svg.matches("<circle").count(), 2 * 2 + 1, "{svg}");
    }
}
