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
    /// point, linear between points; round caps at both ends.
    pub fn draw_tube(&mut self, points: &[[f64; 2]], radius: &[f64], peak: &[f64], profile: Profile) {
        self.draw_tube_ends(points, radius, peak, profile, false)
    }

    /// As [`Raster::draw_tube`], with `flat_ends` cutting the tube square at its first and last
    /// point (anti-aliased along the axis too), so the drawn body ends where its centre line does.
    pub fn draw_tube_ends(&mut self, points: &[[f64; 2]], radius: &[f64], peak: &[f64], profile: Profile, flat_ends: bool) {
        let n = points.len();
        if n == 1 {
            let e = radius[0] + 1.0;
            self.draw_segment(points[0], points[0], [radius[0]; 2], [peak[0]; 2], profile, [e, e], [false, false]);
        }
        // How far a segment's rectangle reaches past each joint: enough to cover the joint's
        // disc where it sticks out of both neighbours — the wedge a bend opens on the outside,
        // and the bulge where the radius grows along the body.
        let slope = |j: usize| {
            let l = ((points[j + 1][0] - points[j][0]).powi(2) + (points[j + 1][1] - points[j][1]).powi(2)).sqrt();
            if l > 0.0 {
                (radius[j + 1] - radius[j]).abs() / l
            } else {
                1.0
            }
        };
        let reach = |j: usize| {
            let big = radius[j] + 1.0;
            if j == 0 || j + 1 >= n {
                return big;
            }
            let (u, v) = (
                [points[j][0] - points[j - 1][0], points[j][1] - points[j - 1][1]],
                [points[j + 1][0] - points[j][0], points[j + 1][1] - points[j][1]],
            );
            let bend = (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1]).abs();
            (1.5 + big * (bend + slope(j - 1).max(slope(j)))).min(big)
        };
        for j in 0..n.saturating_sub(1) {
            let flat = [flat_ends && j == 0, flat_ends && j + 2 == n];
            self.draw_segment(
                points[j],
                points[j + 1],
                [radius[j], radius[j + 1]],
                [peak[j], peak[j + 1]],
                profile,
                [reach(j), reach(j + 1)],
                flat,
            );
        }
    }

    /// One segment of a tube. Only pixels of the segment's oriented rectangle are visited: its
    /// length plus `reach` past each end. Scanning the axis-aligned box instead visits ~10×
    /// more pixels on a finely divided, diagonal body.
    // A segment is its two ends with their radii, peaks and end shapes: seven plain values.
    #[allow(clippy::too_many_arguments)]
    fn draw_segment(&mut self, a: [f64; 2], b: [f64; 2], r: [f64; 2], peak: [f64; 2], profile: Profile, reach: [f64; 2], flat: [bool; 2]) {
        let roi = self.roi;
        let rmax = r[0].max(r[1]) + 1.0;
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let len = len2.sqrt();
        let inv = if len2 > 0.0 { 1.0 / len2 } else { 0.0 };
        let t = if len > 0.0 { [ab[0] / len, ab[1] / len] } else { [1.0, 0.0] };
        let nrm = [-t[1], t[0]];
        let (e0, e1) = if len == 0.0 { (rmax, rmax) } else { (reach[0], reach[1]) };
        let p0 = [a[0] - e0 * t[0], a[1] - e0 * t[1]];
        let p1 = [b[0] + e1 * t[0], b[1] + e1 * t[1]];
        let quad = [
            [p0[0] + rmax * nrm[0], p0[1] + rmax * nrm[1]],
            [p1[0] + rmax * nrm[0], p1[1] + rmax * nrm[1]],
            [p1[0] - rmax * nrm[0], p1[1] - rmax * nrm[1]],
            [p0[0] - rmax * nrm[0], p0[1] - rmax * nrm[1]],
        ];
        let ymin = quad.iter().map(|q| q[1]).fold(f64::MAX, f64::min).ceil().max(roi.y0 as f64);
        let ymax = quad.iter().map(|q| q[1]).fold(f64::MIN, f64::max).floor().min((roi.y0 + roi.h) as f64 - 1.0);
        let mut y = ymin;
        while y <= ymax {
            // The row's span inside the (convex) quadrilateral.
            let (mut xl, mut xr) = (f64::MAX, f64::MIN);
            for k in 0..4 {
                let (p, q) = (quad[k], quad[(k + 1) % 4]);
                if (p[1] <= y && y <= q[1]) || (q[1] <= y && y <= p[1]) {
                    let x = if (q[1] - p[1]).abs() < 1e-12 { p[0].min(q[0]) } else { p[0] + (y - p[1]) * (q[0] - p[0]) / (q[1] - p[1]) };
                    let x2 = if (q[1] - p[1]).abs() < 1e-12 { p[0].max(q[0]) } else { x };
                    xl = xl.min(x);
                    xr = xr.max(x2);
                }
            }
            let x0 = xl.ceil().max(roi.x0 as f64);
            let x1 = xr.floor().min((roi.x0 + roi.w) as f64 - 1.0);
            if x0 <= x1 {
                let yi = y as usize;
                let py = y - a[1];
                let row = (yi - roi.y0) * roi.w;
                for xi in x0 as usize..=x1 as usize {
                    let px = xi as f64 - a[0];
                    let raw = (px * ab[0] + py * ab[1]) * inv;
                    // A flat end: beyond it the distance is the perpendicular one, and the
                    // value fades over the pixel that straddles the cut.
                    let mut end_cover = 1.0;
                    if flat[0] {
                        end_cover = (0.5 + raw * len).clamp(0.0, 1.0);
                    }
                    if flat[1] {
                        end_cover *= (0.5 + (1.0 - raw) * len).clamp(0.0, 1.0);
                    }
                    let u = if (flat[0] && raw < 0.0) || (flat[1] && raw > 1.0) { raw } else { raw.clamp(0.0, 1.0) };
                    if end_cover <= 0.0 {
                        continue;
                    }
                    let (dx, dy) = (px - u * ab[0], py - u * ab[1]);
                    let d = (dx * dx + dy * dy).sqrt();
                    let u = u.clamp(0.0, 1.0);
                    let rr = r[0] + u * (r[1] - r[0]);
                    let sd = (d - rr) as f32;
                    let i = row + xi - roi.x0;
                    if d - 0.5 >= rr || sd >= self.owner[i] {
                        continue;
                    }
                    self.owner[i] = sd;
                    let pk = peak[0] + u * (peak[1] - peak[0]);
                    self.value[i] = (pk * end_cover * pixel_average(profile, d, rr.max(1e-6))) as f32;
                }
            }
            y += 1.0;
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

#[cfg(test)]
mod oriented_tests {
    use super::*;

    /// The oriented scan gives the same raster as visiting every pixel of the image.
    #[test]
    fn oriented_scan_matches_full_scan() {
        let pts: Vec<[f64; 2]> = (0..60)
            .map(|i| {
                let s = i as f64 * 1.3;
                [20.0 + s * 0.8, 40.0 + 12.0 * (s / 9.0).sin() + s * 0.4]
            })
            .collect();
        let radius: Vec<f64> = (0..60).map(|i| 1.0 + 6.0 * (i as f64 / 59.0 * 3.1).sin().abs()).collect();
        let peak = vec![1.0; 60];
        let mut fast = Raster::new(Roi::full(110, 100));
        fast.draw_tube(&pts, &radius, &peak, Profile::Ellipse);
        // Brute force: every pixel against every segment, capsule semantics.
        for y in 0..100 {
            for x in 0..110 {
                let mut best = (f64::MAX, 0.0);
                for j in 0..59 {
                    let (a, b) = (pts[j], pts[j + 1]);
                    let ab = [b[0] - a[0], b[1] - a[1]];
                    let u = (((x as f64 - a[0]) * ab[0] + (y as f64 - a[1]) * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
                    let d = ((x as f64 - a[0] - u * ab[0]).powi(2) + (y as f64 - a[1] - u * ab[1]).powi(2)).sqrt();
                    let rr = radius[j] + u * (radius[j + 1] - radius[j]);
                    if d - 0.5 < rr && d - rr < best.0 {
                        best = (d - rr, pixel_average(Profile::Ellipse, d, rr));
                    }
                }
                let got = fast.at(x, y) as f64;
                assert!((got - best.1).abs() < 1e-5, "pixel ({x}, {y}): {got} vs {}", best.1);
            }
        }
    }
}
