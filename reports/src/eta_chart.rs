//! The thesis' η figure: v_x/λ against f for each group, with the group's η as the slope of a
//! line through the origin (SVG, linear axes).

/// One group: its label, its runs' (f, v_x/λ) and its fitted slope.
pub struct EtaSeries {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub slope: f64,
}

pub fn eta_chart(title: &str, series: &[EtaSeries]) -> String {
    let (w, h, l, r, t, b) = (720.0, 460.0, 80.0, 220.0, 40.0, 60.0);
    let all = series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (xmax, ymax) = all.fold((0.0f64, 0.0f64), |(a, c), p| (a.max(p.0), c.max(p.1)));
    let (xmax, ymax) = ((xmax * 1.15).max(1e-6), (ymax * 1.15).max(1e-6));
    let px = |x: f64| l + x / xmax * (w - l - r);
    let py = |y: f64| h - b - y / ymax * (h - t - b);
    let palette = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e"];
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    s.push_str(&format!("<text x=\"{l}\" y=\"22\" font-size=\"15\">{title}</text>\n"));
    s.push_str(&format!("<line x1=\"{l}\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{0}\" stroke=\"black\"/>\n", h - b, w - r));
    for k in 0..=5 {
        let (x, y) = (xmax * k as f64 / 5.0, ymax * k as f64 / 5.0);
        s.push_str(&format!("<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{x:.2}</text>\n", px(x), h - b + 18.0));
        s.push_str(&format!("<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{y:.2}</text>\n", l - 8.0, py(y) + 4.0));
    }
    s.push_str(&format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">frequency f (Hz)</text>\n", (l + w - r) / 2.0, h - 15.0));
    s.push_str(&format!("<text transform=\"translate(22,{}) rotate(-90)\" text-anchor=\"middle\">v_x / λ (1/s)</text>\n", (t + h - b) / 2.0));
    for (i, g) in series.iter().enumerate() {
        let c = palette[i % palette.len()];
        if g.slope.is_finite() {
            let x1 = xmax.min(ymax / g.slope.max(1e-9));
            s.push_str(&format!("<line x1=\"{l}\" y1=\"{}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{c}\" stroke-dasharray=\"6,4\"/>\n", h - b, px(x1), py(g.slope * x1)));
        }
        for p in &g.points {
            s.push_str(&format!("<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"{c}\"><title>{}: f = {:.3} Hz, v_x/λ = {:.3}</title></circle>\n", px(p.0), py(p.1), g.label, p.0, p.1));
        }
        let y = t + 20.0 + 20.0 * i as f64;
        s.push_str(&format!("<circle cx=\"{}\" cy=\"{y}\" r=\"5\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{} (η = {:.3})</text>\n", w - r + 20.0, w - r + 32.0, y + 4.0, g.label, g.slope));
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_line_and_marker_per_group() {
        let g = |label: &str, slope: f64| super::EtaSeries { label: label.into(), points: vec![(1.0, slope), (2.0, 2.0 * slope)], slope };
        let svg = super::eta_chart("η", &[g("loose", 0.5), g("close", 0.4)]);
        assert_eq!(svg.matches("stroke-dasharray").count(), 2);
        assert_eq!(svg.matches("<circle").count(), 4 + 2);
        assert!(svg.contains("η = 0.500") && svg.contains("η = 0.400"));
    }
}
