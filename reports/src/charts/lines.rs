//! Line charts: each series a labelled line with its points marked (zero drawn where the range
//! spans it), on linear axes; and a log-x scatter of labelled points (speed–accuracy figures).

use super::{drawn, padded, PALETTE};
use plotters::prelude::*;

/// Each series a line, its points marked when there are 40 or fewer.
pub fn lines_svg(title: &str, xlabel: &str, ylabel: &str, series: &[(String, Vec<(f64, f64)>)]) -> Result<String, crate::ReportError> {
    let pts = || series.iter().flat_map(|s| s.1.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (x0, x1) = padded(pts().map(|p| p.0).fold(f64::MAX, f64::min), pts().map(|p| p.0).fold(f64::MIN, f64::max));
    let (y0, y1) = padded(pts().map(|p| p.1).fold(0.0, f64::min), pts().map(|p| p.1).fold(f64::MIN, f64::max));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 460)).into_drawing_area();
        drawn("line", root.fill(&WHITE))?;
        let mut chart = drawn(
            "line",
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d(x0..x1, y0..y1),
        )?;
        drawn("line", chart.configure_mesh().light_line_style(WHITE.mix(0.0)).x_desc(xlabel).y_desc(ylabel).draw())?;
        if y0 < 0.0 && y1 > 0.0 {
            drawn("line", chart.draw_series(std::iter::once(PathElement::new(vec![(x0, 0.0), (x1, 0.0)], BLACK.mix(0.4)))))?;
        }
        for (k, (label, points)) in series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let ok: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
            drawn("line", chart.draw_series(LineSeries::new(ok.clone(), c.stroke_width(2))))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
            if ok.len() <= 40 {
                drawn("line", chart.draw_series(ok.iter().map(|&p| Circle::new(p, 3, c.filled()))))?;
            }
        }
        if !series.is_empty() {
            drawn(
                "line",
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.3))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw(),
            )?;
        }
        drawn("line", root.present())?;
    }
    Ok(svg)
}

/// Points labelled `label` at (x, y), x on a log scale. The label's part before " @ " picks the
/// colour (a method's points share one), the part after is written beside the point.
pub fn log_scatter_svg(title: &str, xlabel: &str, ylabel: &str, points: &[(String, f64, f64)]) -> Result<String, crate::ReportError> {
    let ok: Vec<&(String, f64, f64)> = points.iter().filter(|p| p.1 > 0.0 && p.1.is_finite() && p.2.is_finite()).collect();
    let (lx0, lx1) = (ok.iter().map(|p| p.1.log10()).fold(f64::MAX, f64::min), ok.iter().map(|p| p.1.log10()).fold(f64::MIN, f64::max));
    let (lx0, lx1) = if lx0 <= lx1 { (lx0.floor(), lx1.ceil().max(lx0.floor() + 1.0)) } else { (-1.0, 1.0) };
    let ymax = ok.iter().map(|p| p.2).fold(0.0, f64::max).max(1e-9) * 1.1;
    let mut groups: Vec<String> = Vec::new();
    for p in &ok {
        let g = p.0.split(" @ ").next().unwrap_or("").to_string();
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (760, 460)).into_drawing_area();
        drawn("scatter", root.fill(&WHITE))?;
        let mut chart = drawn(
            "scatter",
            ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(62)
                .build_cartesian_2d((10f64.powf(lx0)..10f64.powf(lx1)).log_scale(), 0.0..ymax),
        )?;
        drawn("scatter", chart.configure_mesh().light_line_style(WHITE.mix(0.0)).x_desc(xlabel).y_desc(ylabel).draw())?;
        for (i, g) in groups.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            let mine: Vec<&&(String, f64, f64)> = ok.iter().filter(|p| p.0.split(" @ ").next() == Some(g.as_str())).collect();
            drawn("scatter", chart.draw_series(mine.iter().map(|p| Circle::new((p.1, p.2), 5, c.filled()))))?
                .label(g.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
            drawn(
                "scatter",
                chart.draw_series(mine.iter().map(|p| {
                    Text::new(
                        p.0.split(" @ ").nth(1).unwrap_or("").to_string(),
                        (p.1 * 1.06, p.2),
                        ("sans-serif", 11).into_font().color(&c),
                    )
                })),
            )?;
        }
        if !groups.is_empty() {
            drawn(
                "scatter",
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK.mix(0.3))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw(),
            )?;
        }
        drawn("scatter", root.present())?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_draw_each_series_with_zero_when_spanned() {
        let s = vec![
            ("drag <N>".to_string(), vec![(0.0, 1.0), (45.0, 2.0), (90.0, 3.0)]),
            ("lift".to_string(), vec![(0.0, 0.5), (90.0, -0.4)]),
        ];
        let svg = lines_svg("t", "ψ (degrees)", "force (N/m)", &s).unwrap();
        assert_eq!(svg.matches("<circle").count(), 5);
        assert!(svg.contains("drag &lt;N&gt;") && svg.contains("ψ (degrees)"));
        // Round ticks: no long decimals from a step of 0.05.
        let svg = lines_svg("t", "x", "y", &[("eta".to_string(), vec![(0.1, 0.35), (0.15, 0.52), (0.25, 0.61)])]).unwrap();
        assert!(!svg.contains("0000000"), "long tick labels");
    }

    #[test]
    fn scatter_draws_every_point_with_its_note() {
        let pts = vec![("a @ 1".to_string(), 0.5, 0.2), ("b @ 1".to_string(), 2.0, 0.7), ("a @ 2".to_string(), 0.7, 0.3)];
        let svg = log_scatter_svg("t", "ms", "px", &pts).unwrap();
        assert_eq!(svg.matches("<circle").count(), 3 + 2, "points and the legend's");
        assert!(svg.contains(">\n2\n</text>") || svg.contains(">2</text>"), "the note beside point `a @ 2`");
    }
}
