//! Charts a paper could use, drawn with `plotters` as SVG (labels escaped, ticks at round
//! numbers, units on every axis): η as the slope of v_x/λ against f ([`eta_slope`]), the
//! kymograph of lateral displacement ([`kymograph`]), the wave fitted against the data at a few
//! stations and the amplitude along the body ([`wave_fit`]), each group's runs side by side
//! ([`strip`]), a run's flags over time ([`flags`]), line charts and a log-x scatter
//! ([`lines`]), and points with error bars in x and y against a reference line ([`xy_errors`]).

pub mod eta_slope;
pub mod flags;
pub mod kymograph;
pub mod lines;
pub mod png;
pub mod strip;
pub mod wave_fit;
pub mod xy_errors;

use plotters::style::RGBColor;

/// Colour-blind-safe qualitative palette (Okabe–Ito).
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// A plotters error as a chart error naming the chart.
pub(crate) fn drawn<T, E: std::fmt::Debug>(chart: &str, r: Result<T, E>) -> Result<T, crate::ReportError> {
    r.map_err(|e| crate::ReportError::Chart { chart: chart.to_string(), message: format!("drawing it: {e:?}") })
}

/// [lo, hi] padded by a twentieth of its span (a flat range by ±1 or ±a tenth of its value).
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(1.0) {
        let d = (0.1 * lo.abs()).max(1.0);
        return (lo - d, hi + d);
    }
    let d = 0.05 * (hi - lo);
    (lo - d, hi + d)
}
