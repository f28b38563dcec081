//! X-ray renderers: dorsal (top-down through the bed) and sagittal (side view).
//!
//! Beer–Lambert attenuation: a pixel's intensity is exp(−Σ μ t) over what the beam crosses. A
//! buried body displaces sand of higher attenuation (μ_body < φ μ_grain), so it appears lighter;
//! above the surface it only adds attenuation and appears darker. Then the image intensifier:
//! static grain texture of the bed at the grain size, Gaussian blur, vignetting, a circular field
//! of view, optional pincushion distortion, and quantum (Poisson) noise at a chosen dose.

use super::blur::{blur, gaussian_kernel};
use super::camera::Camera;
use super::noise::{expose_to_pixels, frame_rng};
use super::texture::value_noise;
use super::tube_raster::{Profile, Raster, Roi};
use crate::body::{Body, CrossSection};
use crate::centre_line::CentreLine;
use crate::kinematic::Pose;
use sandswim_frames::{Frame, Pixels};

/// Settings shared by both x-ray views (defaults: a 90 kV c-arm through a 10 cm bed of glass;
/// μ of solid glass ≈ 0.2 cm²/g × 2.5 g/cm³, of the body ≈ 0.15 cm²/g × 1 g/cm³).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct XraySettings {
    pub bit_depth: u8,
    /// Mean photons per pixel reaching the detector through the bed (sets the quantum noise;
    /// 0 renders noiseless).
    pub photons_per_px: f64,
    /// Grey level of the sand background (8-bit scale; ×257 at 16 bits).
    pub background_grey: f64,
    /// Intensifier blur, standard deviation in px.
    pub blur_px: f64,
    /// Relative darkening at the edge of the field of view.
    pub vignetting: f64,
    /// Radius of the circular field of view over half the smaller image side (0: no circle).
    pub field_of_view: f64,
    /// Radial distortion k1 (OpenCV's model, normalised by max(width, height)); 0: none.
    pub pincushion_k1: f64,
    /// Sand crossed by the beam: the bed's depth (dorsal) or the container's width (sagittal).
    pub path_mm: f64,
    /// Relative standard deviation of the sand column thickness (static grain texture).
    pub grain_texture: f64,
    pub mu_grain_per_mm: f64,
    pub mu_body_per_mm: f64,
    pub mu_marker_per_mm: f64,
    /// Sagittal only: the sand surface's row as a fraction of the image height.
    pub surface_row: f64,
}

impl Default for XraySettings {
    fn default() -> Self {
        XraySettings {
            bit_depth: 8,
            photons_per_px: 800.0,
            background_grey: 100.0,
            blur_px: 1.0,
            vignetting: 0.35,
            field_of_view: 0.97,
            pincushion_k1: 0.0,
            path_mm: 100.0,
            grain_texture: 0.012,
            mu_grain_per_mm: 0.05,
            mu_body_per_mm: 0.015,
            mu_marker_per_mm: 1.0,
            surface_row: 0.3,
        }
    }
}

/// What a renderer needs of the granular medium.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MediumLook {
    pub grain_mm: f64,
    pub packing_fraction: f64,
}

/// Per-run precomputed images shared by the views.
struct Intensifier {
    w: usize,
    h: usize,
    /// Static intensity of the bed, relative to the mean background.
    bed: Vec<f32>,
    /// Blurred bed times vignetting and field-of-view mask: the frame without a body.
    base: Vec<f32>,
    /// Vignetting × field of view.
    vf: Vec<f32>,
    kernel: Vec<f32>,
    /// Pincushion: for each output pixel, where to sample the ideal image.
    distortion: Option<Vec<[f32; 2]>>,
}

impl Intensifier {
    fn new(cam: &Camera, s: &XraySettings, bed: Vec<f32>) -> Intensifier {
        let (w, h) = (cam.width as usize, cam.height as usize);
        let kernel = gaussian_kernel(s.blur_px);
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let radius = s.field_of_view * w.min(h) as f64 / 2.0;
        let mut vf = vec![1f32; w * h];
        if s.field_of_view > 0.0 {
            for y in 0..h {
                for x in 0..w {
                    let r = ((x as f64 - cx).powi(2) + (y as f64 - cy).powi(2)).sqrt();
                    let inside = (radius - r + 0.5).clamp(0.0, 1.0);
                    vf[y * w + x] = (inside * (1.0 - s.vignetting * (r / radius).powi(2)).max(0.0)) as f32;
                }
            }
        }
        let mut blurred = bed.clone();
        blur(&mut blurred, w, h, &kernel);
        let base = blurred.iter().zip(&vf).map(|(b, v)| b * v).collect();
        let distortion = (s.pincushion_k1 != 0.0).then(|| distortion_map(w, h, s.pincushion_k1));
        Intensifier { w, h, bed, base, vf, kernel, distortion }
    }

    /// Frame intensity given the body's attenuation change `att` (relative to the empty bed).
    fn expose(&self, att: &Raster) -> Vec<f32> {
        let roi = att.roi;
        let mut out = self.base.clone();
        if roi.w > 0 && roi.h > 0 {
            // I = bed · exp(−Δ) = bed + bed · (exp(−Δ) − 1): only the second term changes.
            let mut d: Vec<f32> = Vec::with_capacity(roi.w * roi.h);
            for y in 0..roi.h {
                let row = (roi.y0 + y) * self.w + roi.x0;
                for x in 0..roi.w {
                    let a = att.value[y * roi.w + x];
                    d.push(if a == 0.0 { 0.0 } else { self.bed[row + x] * ((-a).exp() - 1.0) });
                }
            }
            blur(&mut d, roi.w, roi.h, &self.kernel);
            for y in 0..roi.h {
                let row = (roi.y0 + y) * self.w + roi.x0;
                for x in 0..roi.w {
                    out[row + x] += d[y * roi.w + x] * self.vf[row + x];
                }
            }
        }
        match &self.distortion {
            None => out,
            Some(map) => map.iter().map(|&[sx, sy]| bilinear(&out, self.w, self.h, sx, sy)).collect(),
        }
    }
}

/// For each distorted output pixel, the ideal pixel it shows: p_d = c + (p_u − c)(1 + k1 r_u²),
/// r_u normalised by max(w, h), inverted by fixed-point iteration.
pub fn distortion_map(w: usize, h: usize, k1: f64) -> Vec<[f32; 2]> {
    let f = w.max(h) as f64;
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let mut map = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let (xd, yd) = ((x as f64 - cx) / f, (y as f64 - cy) / f);
            let (mut xu, mut yu) = (xd, yd);
            for _ in 0..20 {
                let s = 1.0 + k1 * (xu * xu + yu * yu);
                xu = xd / s;
                yu = yd / s;
            }
            map.push([(cx + xu * f) as f32, (cy + yu * f) as f32]);
        }
    }
    map
}

/// Forward distortion of an ideal pixel position (the inverse of [`distortion_map`]).
pub fn distort_point(p: [f64; 2], w: usize, h: usize, k1: f64) -> [f64; 2] {
    let f = w.max(h) as f64;
    let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
    let (x, y) = ((p[0] - cx) / f, (p[1] - cy) / f);
    let s = 1.0 + k1 * (x * x + y * y);
    [cx + x * s * f, cy + y * s * f]
}

fn bilinear(img: &[f32], w: usize, h: usize, x: f32, y: f32) -> f32 {
    if x < 0.0 || y < 0.0 || x > (w - 1) as f32 || y > (h - 1) as f32 {
        return 0.0;
    }
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - x0 as f32, y - y0 as f32);
    let top = img[y0 * w + x0] * (1.0 - fx) + img[y0 * w + x1] * fx;
    let bottom = img[y1 * w + x0] * (1.0 - fx) + img[y1 * w + x1] * fx;
    top * (1.0 - fy) + bottom * fy
}

fn quantise(index: usize, t_s: f64, cam: &Camera, s: &XraySettings, intensity: &[f32], seed: u64) -> Frame {
    let mut rng = frame_rng(seed, index, 1);
    let pixels = if s.bit_depth == 16 {
        Pixels::Gray16(expose_to_pixels(intensity, s.photons_per_px, s.background_grey * 257.0, 65535.0, &mut rng, |v| v as u16))
    } else {
        Pixels::Gray8(expose_to_pixels(intensity, s.photons_per_px, s.background_grey, 255.0, &mut rng, |v| v as u8))
    };
    Frame { index, t_s, width: cam.width, height: cam.height, pixels }
}

/// The body's attenuation change per mm of thickness: displacing sand when buried, adding to
/// it above the surface.
fn delta_mu(s: &XraySettings, m: &MediumLook, depth_mm: f64) -> f64 {
    if depth_mm > 0.0 {
        s.mu_body_per_mm - m.packing_fraction * s.mu_grain_per_mm
    } else {
        s.mu_body_per_mm
    }
}

fn profile_of(body: &Body) -> Profile {
    match body.cross_section {
        CrossSection::Ellipse => Profile::Ellipse,
        CrossSection::Box => Profile::Box,
    }
}

/// Values given per joint (n + 1 of them), spread over `m` points of the refined centre line
/// (linear in the point index: the refinement is uniform per segment).
pub fn resample(per_joint: &[f64], m: usize) -> Vec<f64> {
    let n = per_joint.len();
    if n == m || n < 2 {
        return per_joint.to_vec();
    }
    (0..m)
        .map(|i| {
            let x = i as f64 * (n - 1) as f64 / (m - 1) as f64;
            let j = (x.floor() as usize).min(n - 2);
            let u = x - j as f64;
            per_joint[j] * (1.0 - u) + per_joint[j + 1] * u
        })
        .collect()
}

/// Dorsal x-ray view: the beam runs vertically through the bed.
pub struct XrayDorsal {
    pub camera: Camera,
    pub settings: XraySettings,
    pub medium: MediumLook,
    intensifier: Intensifier,
    seed: u64,
}

impl XrayDorsal {
    pub fn new(camera: Camera, settings: XraySettings, medium: MediumLook, seed: u64) -> XrayDorsal {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let texture = value_noise(w, h, camera.len_px(medium.grain_mm), seed ^ 0x5A17);
        let a0 = medium.packing_fraction * settings.mu_grain_per_mm * settings.path_mm;
        let bed = texture.iter().map(|n| (-(a0 * settings.grain_texture) * *n as f64).exp() as f32).collect();
        let intensifier = Intensifier::new(&camera, &settings, bed);
        XrayDorsal { camera, settings, medium, intensifier, seed }
    }

    /// The body's attenuation raster (pixels of the ideal, undistorted image).
    pub fn attenuation(&self, body: &Body, pose: &Pose, depth_mm: &[f64]) -> Raster {
        let cam = &self.camera;
        let (pts, radius) = body_outline_px(cam, body, pose);
        let depth = resample(depth_mm, pts.len());
        let peak: Vec<f64> = depth.iter().map(|&z| delta_mu(&self.settings, &self.medium, z) * body.height_mm).collect();
        let pad = cam.len_px(body.max_width_mm) + self.intensifier.kernel.len() as f64 + 4.0;
        let mut extra = Vec::new();
        let limbs = limb_tubes(body, pose);
        for l in &limbs {
            extra.push(cam.to_px(l.1));
        }
        let mut roi_pts = pts.clone();
        roi_pts.extend(extra);
        let mut raster = Raster::new(Roi::around(&roi_pts, pad, cam.width as usize, cam.height as usize));
        raster.draw_tube_ends(&pts, &radius, &peak, profile_of(body), true);
        for (from, to, width) in limbs {
            let r = cam.len_px(width) / 2.0;
            let z = depth_mm[0];
            let p = delta_mu(&self.settings, &self.medium, z) * width;
            raster.draw_tube(&[cam.to_px(from), cam.to_px(to)], &[r, r], &[p, p], Profile::Ellipse);
        }
        for m in body.markers.iter().filter(|m| m.height_mm <= body.height_mm) {
            let c = cam.to_px(point_at_arc(body, pose, m.s_mm));
            let r = cam.len_px(m.radius_mm);
            raster.add_disc(
                c,
                r,
                (self.settings.mu_marker_per_mm - self.medium.packing_fraction * self.settings.mu_grain_per_mm) * 2.0 * m.radius_mm,
                Profile::Ellipse,
            );
        }
        raster
    }

    /// Renders frame `index`; `depth_mm` is the depth of each joint below the surface.
    pub fn render(&self, index: usize, body: &Body, pose: &Pose, depth_mm: &[f64]) -> Frame {
        let att = self.attenuation(body, pose, depth_mm);
        let intensity = self.intensifier.expose(&att);
        quantise(index, pose.t_s, &self.camera, &self.settings, &intensity, self.seed)
    }

    /// An image of a chessboard lying in the bed, through the same intensifier distortion, for
    /// calibration: `columns × rows` inner corners, `pitch_mm` squares.
    pub fn calibration_image(&self, columns: u32, rows: u32, pitch_mm: f64) -> Frame {
        let cam = &self.camera;
        let (w, h) = (cam.width as usize, cam.height as usize);
        let pitch = cam.len_px(pitch_mm);
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let (x0, y0) = (cx - (columns as f64 + 1.0) / 2.0 * pitch, cy - (rows as f64 + 1.0) / 2.0 * pitch);
        let map = self.intensifier.distortion.clone().unwrap_or_else(|| distortion_map(w, h, 0.0));
        let mut px = Vec::with_capacity(w * h);
        for (i, &[ux, uy]) in map.iter().enumerate() {
            let _ = i;
            let mut acc = 0.0;
            for sy in 0..4 {
                for sx in 0..4 {
                    let bx = (ux as f64 + (sx as f64 + 0.5) / 4.0 - 0.5 - x0) / pitch;
                    let by = (uy as f64 + (sy as f64 + 0.5) / 4.0 - 0.5 - y0) / pitch;
                    let inside = (0.0..(columns + 1) as f64).contains(&bx) && (0.0..(rows + 1) as f64).contains(&by);
                    acc += if inside && (bx.floor() as i64 + by.floor() as i64) % 2 == 0 { 0.15 } else { 1.0 };
                }
            }
            px.push((self.settings.background_grey * 2.0 * acc / 16.0).round().clamp(0.0, 255.0) as u8);
        }
        Frame { index: 0, t_s: 0.0, width: cam.width, height: cam.height, pixels: Pixels::Gray8(px) }
    }
}

/// Sagittal x-ray view: the beam runs horizontally across the container; image x is the travel
/// axis, image y the depth (the sand surface a horizontal line).
pub struct XraySagittal {
    pub camera: Camera,
    pub settings: XraySettings,
    pub medium: MediumLook,
    pub heading_rad: f64,
    intensifier: Intensifier,
    seed: u64,
}

impl XraySagittal {
    pub fn new(camera: Camera, settings: XraySettings, medium: MediumLook, heading_rad: f64, seed: u64) -> XraySagittal {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let texture = value_noise(w, h, camera.len_px(medium.grain_mm), seed ^ 0x5A18);
        let a0 = medium.packing_fraction * settings.mu_grain_per_mm * settings.path_mm;
        let surface = settings.surface_row * h as f64;
        let bed = (0..w * h)
            .map(|i| {
                let y = (i / w) as f64;
                // Fraction of the pixel row below the surface (anti-aliased surface line).
                let sand = (y + 0.5 - surface).clamp(0.0, 1.0);
                let a = sand * a0 * (1.0 + settings.grain_texture * texture[i] as f64);
                ((a0 - a).exp()) as f32
            })
            .collect();
        let intensifier = Intensifier::new(&camera, &settings, bed);
        XraySagittal { camera, settings, medium, heading_rad, intensifier, seed }
    }

    /// Image position of a world point at depth z (mm below the surface).
    pub fn to_px(&self, p: [f64; 2], depth_mm: f64) -> [f64; 2] {
        let (s, c) = self.heading_rad.sin_cos();
        let along = p[0] * c + p[1] * s;
        let centre_along = self.camera.centre_mm[0] * c + self.camera.centre_mm[1] * s;
        [
            (self.camera.width as f64 - 1.0) / 2.0 + (along - centre_along) / self.camera.mm_per_px,
            self.settings.surface_row * self.camera.height as f64 - 0.5 + depth_mm / self.camera.mm_per_px,
        ]
    }

    pub fn render(&self, index: usize, body: &Body, pose: &Pose, depth_mm: &[f64]) -> Frame {
        let cam = &self.camera;
        let line = CentreLine::of(body, &pose.joints);
        let depth = resample(depth_mm, line.points.len());
        let pts: Vec<[f64; 2]> = line.points.iter().zip(&depth).map(|(&p, &z)| self.to_px(p, z)).collect();
        let radius = vec![cam.len_px(body.height_mm) / 2.0; pts.len()];
        let peak: Vec<f64> =
            line.s_mm.iter().zip(&depth).map(|(&s, &z)| delta_mu(&self.settings, &self.medium, z) * body.width_at(s)).collect();
        let pad = cam.len_px(body.height_mm) + self.intensifier.kernel.len() as f64 + 4.0;
        let mut raster = Raster::new(Roi::around(&pts, pad, cam.width as usize, cam.height as usize));
        raster.draw_tube_ends(&pts, &radius, &peak, Profile::Ellipse, true);
        let intensity = self.intensifier.expose(&raster);
        quantise(index, pose.t_s, cam, &self.settings, &intensity, self.seed)
    }
}

/// The body's centre line and half-width along it, in pixels.
pub fn body_outline_px(cam: &Camera, body: &Body, pose: &Pose) -> (Vec<[f64; 2]>, Vec<f64>) {
    let line = CentreLine::of(body, &pose.joints);
    let pts = line.points.iter().map(|&p| cam.to_px(p)).collect();
    let radius = line.s_mm.iter().map(|&s| cam.len_px(body.width_at(s)) / 2.0).collect();
    (pts, radius)
}

/// The body's silhouette as area coverage (0–1 per pixel), drawn as the renderers draw it.
pub fn body_coverage(cam: &Camera, body: &Body, pose: &Pose) -> Raster {
    let (pts, radius) = body_outline_px(cam, body, pose);
    let mut raster = Raster::new(Roi::around(&pts, cam.len_px(body.max_width_mm) + 2.0, cam.width as usize, cam.height as usize));
    raster.draw_tube_ends(&pts, &radius, &vec![1.0; pts.len()], Profile::Box, true);
    raster
}

/// A point on the placed body at arc length `s_mm` from the snout.
pub fn point_at_arc(body: &Body, pose: &Pose, s_mm: f64) -> [f64; 2] {
    let mut s0 = 0.0;
    for (i, &l) in body.segment_length_mm.iter().enumerate() {
        if s_mm <= s0 + l || i + 1 == body.segments() {
            let u = ((s_mm - s0) / l).clamp(0.0, 1.0);
            let (a, b) = (pose.joints[i], pose.joints[i + 1]);
            return [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])];
        }
        s0 += l;
    }
    pose.joints[0]
}

/// Limb rods of a placed body, both sides: (root, tip, width) in world mm.
pub fn limb_tubes(body: &Body, pose: &Pose) -> Vec<([f64; 2], [f64; 2], f64)> {
    let mut out = Vec::new();
    for limb in &body.limbs {
        let p = point_at_arc(body, pose, limb.s_mm);
        let q = point_at_arc(body, pose, (limb.s_mm + 1.0).min(body.length_mm));
        let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt().max(1e-9);
        let back = [(q[0] - p[0]) / len, (q[1] - p[1]) / len];
        let half = body.width_at(limb.s_mm) / 2.0;
        for side in [-1.0, 1.0] {
            let n = [-back[1] * side, back[0] * side];
            let a = limb.angle_deg.to_radians();
            let dir = [back[0] * a.cos() + n[0] * a.sin(), back[1] * a.cos() + n[1] * a.sin()];
            let root = [p[0] + n[0] * half, p[1] + n[1] * half];
            out.push((root, [root[0] + dir[0] * limb.length_mm, root[1] + dir[1] * limb.length_mm], limb.width_mm));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::sandfish;
    use crate::gait::Gait;
    use crate::kinematic::{place, Recoil};

    fn mean_on_body(depth: f64, limbs: bool) -> (f64, f64, usize) {
        let mut body = sandfish(50);
        if limbs {
            body.markers.push(crate::body::Marker { name: "snout".into(), s_mm: 5.0, radius_mm: 1.5, height_mm: 0.0 });
        }
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.2, periods_on_body: 1.0, frequency_hz: 2.0 };
        let pose = place(&body, &gait, Recoil::None, 0.0, 0.0, [0.0, 0.0], &[0.0]).remove(0);
        let cam = Camera { width: 300, height: 200, mm_per_px: 0.5, centre_mm: [0.0, 0.0] };
        let quiet =
            XraySettings { photons_per_px: 0.0, field_of_view: 0.0, vignetting: 0.0, grain_texture: 0.0, ..XraySettings::default() };
        let r = XrayDorsal::new(cam, quiet, MediumLook { grain_mm: 3.0, packing_fraction: 0.6 }, 1);
        let f = r.render(0, &body, &pose, &vec![depth; 51]);
        let Pixels::Gray8(px) = f.pixels else { panic!() };
        let cov = body_coverage(&cam, &body, &pose);
        let (mut on, mut n, mut dark) = (0.0, 0, 0);
        for y in 0..200 {
            for x in 0..300 {
                if cov.at(x, y) > 0.99 {
                    on += px[y * 300 + x] as f64;
                    n += 1;
                }
                dark += (px[y * 300 + x] < 40) as usize;
            }
        }
        (on / n as f64, px[5] as f64, dark)
    }

    #[test]
    fn limbs_widen_the_body() {
        let mut body = sandfish(50);
        let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.2, periods_on_body: 1.0, frequency_hz: 2.0 };
        let pose = place(&body, &gait, Recoil::None, 0.0, 0.0, [0.0, 0.0], &[0.0]).remove(0);
        let cam = Camera { width: 300, height: 200, mm_per_px: 0.5, centre_mm: [0.0, 0.0] };
        let r = XrayDorsal::new(cam, XraySettings::default(), MediumLook { grain_mm: 3.0, packing_fraction: 0.6 }, 1);
        let area = |b: &Body| r.attenuation(b, &pose, &vec![20.0; 51]).value.iter().filter(|v| **v != 0.0).count();
        let bare = area(&body);
        body.limbs.push(crate::body::Limb { s_mm: 30.0, length_mm: 12.0, width_mm: 2.5, angle_deg: 15.0 });
        body.limbs.push(crate::body::Limb { s_mm: 70.0, length_mm: 14.0, width_mm: 2.5, angle_deg: 15.0 });
        let with = area(&body);
        // Four limb rods of ~12 x 2.5 mm (24 x 5 px), partly over the body.
        assert!(with > bare + 150, "{bare} px without limbs, {with} with");
    }

    #[test]
    fn buried_body_is_lighter_above_surface_darker() {
        let (buried, bg, _) = mean_on_body(20.0, false);
        let (above, bg2, _) = mean_on_body(-20.0, false);
        assert_eq!(bg, bg2);
        assert!(buried > bg + 5.0, "buried {buried} vs background {bg}");
        assert!(above < bg - 5.0, "above {above} vs background {bg}");
        // An opaque bead shows as a dark spot.
        let (_, _, dark_none) = mean_on_body(20.0, false);
        let (_, _, dark_bead) = mean_on_body(20.0, true);
        assert!(dark_bead > dark_none + 5, "bead pixels {dark_bead} vs {dark_none}");
    }
}
