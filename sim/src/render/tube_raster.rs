//! Anti-aliased rasterisation of a tube (a centre polyline with a radius at each point) and of
//! discs, into a region of interest.
//!
//! A pixel's value is the box-filter average of the cross-section profile over the pixel's
//! extent across the centre line, [d − ½, d + ½] at distance d: in closed form, so an edge at a
//! sub-pixel position gives the grey level it would on a sensor. Where segments overlap (at
//! joints) the pixel belongs to the segment whose surface is nearest (least d − r), so values
//! stay continuous along the body.

/// How a value falls off across the tube at lateral offset x from the centre line, radius r.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    /// peak · √(1 − (x/r)²): the chord through an elliptical cross-section.
    Ellipse,
    /// peak for |x| < r: a box cross-section, or plain coverage with peak 1.
    Box,
}

/// A rectangle of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Roi {
    pub x0: usize,
    pub y0: usize,
    pub w: usize,
    pub h: usize,
}

impl Roi {
    /// The bounding box of `points` grown by `pad` px, clipped to a `width × height` image.
    pub fn around(points: &[[f64; 2]], pad: f64, width: usize, height: usize) -> Roi {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in points {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        let clip = |v: f64, hi: usize| v.clamp(0.0, hi as f64) as usize;
        let (ax, ay) = (clip((x0 - pad).floor(), width), clip((y0 - pad).floor(), height));
        let (bx, by) = (clip((x1 + pad).ceil() + 1.0, width), clip((y1 + pad).ceil() + 1.0, height));
        Roi { x0: ax, y0: ay, w: bx.saturating_sub(ax), h: by.saturating_sub(ay) }
    }

    pub fn full(width: usize, height: usize) -> Roi {
        Roi { x0: 0, y0: 0, w: width, h: height }
    }
}

/// F(u) = ∫₀ᵘ √(1 − v²) dv = (u√(1 − u²) + asin u) / 2.
#[inline]
fn half_disc_area(u: f64) -> f64 {
    let u = u.clamp(-1.0, 1.0);
    0.5 * (u * (1.0 - u * u).sqrt() + u.asin())
}

/// Mean of the profile over [d − ½, d + ½] (d ≥ 0, r > 0), for peak 1.
#[inline]
pub fn pixel_average(profile: Profile, d: f64, r: f64) -> f64 {
    let (lo, hi) = (d - 0.5, d + 0.5);
    if lo >= r {
        return 0.0;
    }
    match profile {
        Profile::Box => hi.min(r) - lo.max(-r),
        Profile::Ellipse => {
            // Where the profile is nearly straight over the pixel, its centre value is the
            // average: the error is |f''|/24 = 1/(24 r² q^1.5) with q = 1 − (hi/r)². Taking this
            // branch below 5e-4 skips the asin for most pixels of a body.
            let q = 1.0 - (hi / r) * (hi / r);
            if hi < r && 24.0 * r * r * q * q.sqrt() > 2000.0 {
                (1.0 - (d / r) * (d / r)).sqrt()
            } else {
                r * (half_disc_area(hi / r) - half_disc_area(lo / r))
            }
        }
    }
}

/// Values over a region of interest.
#[derive(Clone, Debug)]
pub struct Raster {
    pub roi: Roi,
    pub value: Vec<f32>,
    owner: Vec<f32>,
}

impl Raster {
    pub fn new(roi: Roi) -> Raster {
        Raster { roi, value: vec![0.0; roi.w * roi.h], owner: vec![f32::MAX; roi.w * roi.h] }
    }

    /// Draws a tube through `points` (px) with `radius` (px) and centre value `peak` at each
    /// point, linear between points.
    pub fn draw_tube(&mut self, points: &[[f64; 2]], radius: &[f64], peak: &[f64], profile: Profile) {
        for j in 0..points.len().saturating_sub(1) {
            self.draw_segment(points[j], points[j + 1], [radius[j], radius[j + 1]], [peak[j], peak[j + 1]], profile);
        }
        if points.len() == 1 {
            self.draw_segment(points[0], points[0], [radius[0]; 2], [peak[0]; 2], profile);
        }
    }

    fn draw_segment(&mut self, a: [f64; 2], b: [f64; 2], r: [f64; 2], peak: [f64; 2], profile: Profile) {
        let roi = self.roi;
        let rmax = r[0].max(r[1]) + 1.0;
        let lo_x = ((a[0].min(b[0]) - rmax).floor().max(roi.x0 as f64)) as usize;
        let hi_x = ((a[0].max(b[0]) + rmax).ceil().min((roi.x0 + roi.w) as f64 - 1.0)) as isize;
        let lo_y = ((a[1].min(b[1]) - rmax).floor().max(roi.y0 as f64)) as usize;
        let hi_y = ((a[1].max(b[1]) + rmax).ceil().min((roi.y0 + roi.h) as f64 - 1.0)) as isize;
        if hi_x < lo_x as isize || hi_y < lo_y as isize {
            return;
        }
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let inv = if len2 > 0.0 { 1.0 / len2 } else { 0.0 };
        for y in lo_y..=hi_y as usize {
            let py = y as f64 - a[1];
            let row = (y - roi.y0) * roi.w;
            for x in lo_x..=hi_x as usize {
                let px = x as f64 - a[0];
                let u = ((px * ab[0] + py * ab[1]) * inv).clamp(0.0, 1.0);
                let (dx, dy) = (px - u * ab[0], py - u * ab[1]);
                let d = (dx * dx + dy * dy).sqrt();
                let rr = r[0] + u * (r[1] - r[0]);
                let sd = (d - rr) as f32;
                let i = row + x - roi.x0;
                if d - 0.5 >= rr || sd >= self.owner[i] {
                    continue;
                }
                self.owner[i] = sd;
                let p = peak[0] + u * (peak[1] - peak[0]);
                self.value[i] = (p * pixel_average(profile, d, rr.max(1e-6))) as f32;
            }
        }
    }

    /// Adds a disc of `radius` px at `centre` with the radial profile (a sphere's chord for
    /// `Ellipse`), on top of what is drawn.
    pub fn add_disc(&mut self, centre: [f64; 2], radius: f64, peak: f64, profile: Profile) {
        let roi = self.roi;
        let lo_x = ((centre[0] - radius - 1.0).floor().max(roi.x0 as f64)) as usize;
        let hi_x = ((centre[0] + radius + 1.0).ceil().min((roi.x0 + roi.w) as f64 - 1.0)) as isize;
        let lo_y = ((centre[1] - radius - 1.0).floor().max(roi.y0 as f64)) as usize;
        let hi_y = ((centre[1] + radius + 1.0).ceil().min((roi.y0 + roi.h) as f64 - 1.0)) as isize;
        for y in lo_y..(hi_y + 1).max(lo_y as isize) as usize {
            for x in lo_x..(hi_x + 1).max(lo_x as isize) as usize {
                let d = ((x as f64 - centre[0]).powi(2) + (y as f64 - centre[1]).powi(2)).sqrt();
                let v = pixel_average(profile, d, radius);
                if v > 0.0 {
                    self.value[(y - roi.y0) * roi.w + x - roi.x0] += (peak * v) as f32;
                }
            }
        }
    }

    /// The value at image pixel (x, y), 0 outside the region.
    pub fn at(&self, x: usize, y: usize) -> f32 {
        let r = self.roi;
        if x < r.x0 || y < r.y0 || x >= r.x0 + r.w || y >= r.y0 + r.h {
            0.0
        } else {
            self.value[(y - r.y0) * r.w + x - r.x0]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: supersampled average of the profile across a 1-px window.
    fn brute(profile: Profile, d: f64, r: f64) -> f64 {
        let n = 20_000;
        (0..n)
            .map(|k| {
                let x = d - 0.5 + (k as f64 + 0.5) / n as f64;
                if x.abs() >= r {
                    0.0
                } else {
                    match profile {
                        Profile::Box => 1.0,
                        Profile::Ellipse => (1.0 - (x / r).powi(2)).sqrt(),
                    }
                }
            })
            .sum::<f64>()
            / n as f64
    }

    #[test]
    fn pixel_average_matches_brute_force() {
        for profile in [Profile::Box, Profile::Ellipse] {
            for r in [0.3, 1.0, 4.7, 17.2] {
                for k in 0..60 {
                    let d = k as f64 * (r + 1.0) / 50.0;
                    let tol = if profile == Profile::Ellipse { 6e-4 } else { 1e-4 };
                    let (a, b) = (pixel_average(profile, d, r), brute(profile, d, r));
                    assert!((a - b).abs() < tol, "{profile:?} r {r} d {d}: {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn coverage_of_a_straight_tube_has_exact_area() {
        // A horizontal bar of half-width 3.3 px between x = 10.25 and 40.25: the coverage
        // summed over a column is its width, 6.6, at any sub-pixel centre height.
        for cy in [20.0, 20.3, 20.5, 20.77] {
            let mut r = Raster::new(Roi::full(60, 40));
            r.draw_tube(&[[10.25, cy], [40.25, cy]], &[3.3, 3.3], &[1.0, 1.0], Profile::Box);
            let col: f32 = (0..40).map(|y| r.at(25, y)).sum();
            assert!((col - 6.6).abs() < 1e-5, "{col}");
            // The edge from the first partly covered pixel: its uncovered part lies outside.
            let first = (0..40).find(|&y| r.at(25, y) > 0.0).unwrap();
            let top = first as f64 - 0.5 + (1.0 - r.at(25, first) as f64);
            assert!((top + 3.3 - cy).abs() < 1e-5, "centre {} vs {cy}", top + 3.3);
        }
    }
}
