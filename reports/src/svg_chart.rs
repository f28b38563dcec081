//! A small SVG scatter chart with logarithmic x, for speed–accuracy figures.

/// Points labelled `label`, at (x, y); x on a log scale. The label's part before " @ " picks
/// the colour, so a method's points share one.
pub fn scatter(title: &str, xlabel: &str, ylabel: &str, points: &[(String, f64, f64)]) -> String {
    let (w, h, l, r, t, b) = (720.0, 460.0, 80.0, 200.0, 40.0, 60.0);
    let finite: Vec<&(String, f64, f64)> = points.iter().filter(|p| p.1 > 0.0 && p.2.is_finite()).collect();
    let (xmin, xmax) = finite.iter().fold((f64::MAX, f64::MIN), |(a, c), p| (a.min(p.1.log10()), c.max(p.1.log10())));
    let ymax = finite.iter().map(|p| p.2).fold(0.0, f64::max).max(1e-6) * 1.1;
    let (xmin, xmax) = (xmin.floor(), xmax.ceil().max(xmin.floor() + 1.0));
    let px = |x: f64| l + (x.log10() - xmin) / (xmax - xmin) * (w - l - r);
    let py = |y: f64| h - b - y / ymax * (h - t - b);
    let palette = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e"];
    let mut groups: Vec<String> = Vec::new();
    for p in &finite {
        let g = p.0.split(" @ ").next().unwrap_or("").to_string();
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    s.push_str(&format!("<text x=\"{}\" y=\"22\" font-size=\"15\">{title}</text>\n", l));
    s.push_str(&format!("<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n", h - b, w - r, h - b, h - b));
    let mut e = xmin;
    while e <= xmax + 1e-9 {
        let x = px(10f64.powf(e));
        s.push_str(&format!("<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\" stroke=\"black\"/><text x=\"{x}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", h - b, h - b + 5.0, h - b + 20.0, 10f64.powf(e)));
        e += 1.0;
    }
    for k in 0..=5 {
        let y = ymax * k as f64 / 5.0;
        s.push_str(&format!("<line x1=\"{}\" y1=\"{}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{:.2}</text>\n", l - 5.0, py(y), py(y), l - 8.0, py(y) + 4.0, y));
    }
    s.push_str(&format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{xlabel}</text>\n", (l + w - r) / 2.0, h - 15.0));
    s.push_str(&format!("<text transform=\"translate(20,{}) rotate(-90)\" text-anchor=\"middle\">{ylabel}</text>\n", (t + h - b) / 2.0));
    for p in &finite {
        let g = groups.iter().position(|g| p.0.starts_with(g.as_str())).unwrap_or(0);
        let c = palette[g % palette.len()];
        s.push_str(&format!("<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"{c}\"><title>{}: {:.3} ms, {:.3} px</title></circle>\n", px(p.1), py(p.2), p.0, p.1, p.2));
        s.push_str(&format!("<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" fill=\"{c}\">{}</text>\n", px(p.1) + 7.0, py(p.2) + 3.0, p.0.split(" @ ").nth(1).unwrap_or("")));
    }
    for (i, g) in groups.iter().enumerate() {
        let y = t + 20.0 + 20.0 * i as f64;
        s.push_str(&format!("<circle cx=\"{}\" cy=\"{y}\" r=\"5\" fill=\"{}\"/><text x=\"{}\" y=\"{}\">{g}</text>\n", w - r + 20.0, palette[i % palette.len()], w - r + 32.0, y + 4.0));
    }
    s.push_str("</svg>\n");
    s
}

/// "Nice" tick values covering [lo, hi]: about five, at 1, 2 or 5 × a power of ten.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p);
    let mut t = (lo / step).floor() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(t);
        t += step;
    }
    out
}

/// A tick's value as it is labelled: rounded to a millionth, so that steps of 0.05 read 0.15,
/// not 0.15000000000000002.
fn tick_label(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// A line chart on linear axes: each series a labelled polyline with its points marked (zero
/// drawn when the range spans it).
pub fn lines(title: &str, xlabel: &str, ylabel: &str, series: &[(String, Vec<(f64, f64)>)]) -> String {
    let (w, h, l, r, t, b) = (760.0, 460.0, 80.0, 170.0, 40.0, 60.0);
    let pts = series.iter().flat_map(|s| s.1.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in pts {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let y0 = y0.min(0.0);
    let pad = 0.05 * (y1 - y0).max(1e-12);
    let (y0, y1) = (y0 - if y0 < 0.0 { pad } else { 0.0 }, y1 + pad);
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let px = |x: f64| l + (x - x0) / (x1 - x0) * (w - l - r);
    let py = |y: f64| h - b - (y - y0) / (y1 - y0) * (h - t - b);
    let palette = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666"];
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    s.push_str(&format!("<text x=\"{l}\" y=\"22\" font-size=\"14\">{title}</text>\n"));
    s.push_str(&format!("<line x1=\"{l}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{l}\" y1=\"{t}\" x2=\"{l}\" y2=\"{}\" stroke=\"black\"/>\n", h - b, w - r, h - b, h - b));
    for x in ticks(x0, x1) {
        if x < x0 - 1e-12 {
            continue;
        }
        s.push_str(&format!("<line x1=\"{0:.1}\" y1=\"{1}\" x2=\"{0:.1}\" y2=\"{2}\" stroke=\"black\"/><text x=\"{0:.1}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n", px(x), h - b, h - b + 5.0, h - b + 20.0, tick_label(x)));
    }
    for y in ticks(y0, y1) {
        if y < y0 - 1e-12 {
            continue;
        }
        s.push_str(&format!("<line x1=\"{}\" y1=\"{1:.1}\" x2=\"{l}\" y2=\"{1:.1}\" stroke=\"black\"/><text x=\"{2}\" y=\"{3:.1}\" text-anchor=\"end\">{4}</text>\n", l - 5.0, py(y), l - 8.0, py(y) + 4.0, tick_label(y)));
    }
    if y0 < 0.0 && y1 > 0.0 {
        s.push_str(&format!("<line x1=\"{l}\" y1=\"{0:.1}\" x2=\"{1}\" y2=\"{0:.1}\" stroke=\"#999\" stroke-dasharray=\"4 3\"/>\n", py(0.0), w - r));
    }
    s.push_str(&format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{xlabel}</text>\n", (l + w - r) / 2.0, h - 15.0));
    s.push_str(&format!("<text transform=\"translate(20,{}) rotate(-90)\" text-anchor=\"middle\">{ylabel}</text>\n", (t + h - b) / 2.0));
    for (k, (label, points)) in series.iter().enumerate() {
        let c = palette[k % palette.len()];
        let path: Vec<String> = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(|p| format!("{:.1},{:.1}", px(p.0), py(p.1))).collect();
        s.push_str(&format!("<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1.5\" points=\"{}\"/>\n", path.join(" ")));
        if points.len() <= 40 {
            for p in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
                s.push_str(&format!("<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3.5\" fill=\"{c}\"><title>{label}: {}, {:.4}</title></circle>\n", px(p.0), py(p.1), p.0, p.1));
            }
        }
        let y = t + 20.0 + 20.0 * k as f64;
        s.push_str(&format!("<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{c}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{label}</text>\n", w - r + 15.0, w - r + 35.0, w - r + 40.0, y + 4.0));
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn scatter_draws_every_point() {
        let pts = vec![("a @ 1".to_string(), 0.5, 0.2), ("b @ 1".to_string(), 2.0, 0.7), ("a @ 2".to_string(), 0.7, 0.3)];
        let svg = super::scatter("t", "x", "y", &pts);
        assert_eq!(svg.matches("<circle cx").count(), 3 + 2);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn tick_labels_carry_no_rounding_error() {
        let s = vec![("eta".to_string(), vec![(0.1, 0.35), (0.15, 0.52), (0.25, 0.61)])];
        let svg = super::lines("t", "x", "y", &s);
        assert!(svg.contains(">0.15</text>"), "{svg}");
        assert!(!svg.contains("0000000"), "{svg}");
    }

    #[test]
    fn lines_draw_each_series_with_zero_when_spanned() {
        let s = vec![("drag".to_string(), vec![(0.0, 1.0), (45.0, 2.0), (90.0, 3.0)]), ("lift".to_string(), vec![(0.0, 0.5), (90.0, -0.4)])];
        let svg = super::lines("t", "x", "y", &s);
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(svg.matches("<circle").count(), 5);
        assert!(svg.contains("stroke-dasharray"), "zero line drawn");
        assert_eq!(super::ticks(0.0, 90.0), vec![0.0, 20.0, 40.0, 60.0, 80.0]);
    }
}
