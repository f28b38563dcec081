//! Overhead visible video of the robot: a lit sand surface with grain-scale relief, and the two
//! mast balls standing above it (the robot itself is buried and unseen).

use super::blur::{blur, gaussian_kernel};
use super::camera::Camera;
use super::noise::{expose_to_pixels, frame_rng};
use super::texture::value_noise;
use super::tube_raster::{pixel_average, Profile};
use crate::body::Body;
use crate::kinematic::Pose;
use crate::render::xray::point_at_arc;
use sandswim_frames::{Frame, Pixels};

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct OverheadSettings {
    /// Light direction: azimuth from +x (image right) towards +y, and elevation, in degrees.
    pub light_azimuth_deg: f64,
    pub light_elevation_deg: f64,
    pub sand_albedo: f64,
    pub ball_albedo: f64,
    pub ambient: f64,
    /// Height of the surface relief over the grain size.
    pub relief: f64,
    pub blur_px: f64,
    /// Mean photons per pixel for a white surface (shot noise; 0: noiseless).
    pub photons_per_px: f64,
}

impl Default for OverheadSettings {
    fn default() -> Self {
        OverheadSettings {
            light_azimuth_deg: 225.0,
            light_elevation_deg: 50.0,
            sand_albedo: 0.55,
            ball_albedo: 0.95,
            ambient: 0.12,
            relief: 0.15,
            blur_px: 0.6,
            photons_per_px: 2000.0,
        }
    }
}

pub struct Overhead {
    pub camera: Camera,
    pub settings: OverheadSettings,
    light: [f64; 3],
    surface: Vec<f32>,
    kernel: Vec<f32>,
    seed: u64,
}

impl Overhead {
    pub fn new(camera: Camera, settings: OverheadSettings, grain_mm: f64, seed: u64) -> Overhead {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let (az, el) = (settings.light_azimuth_deg.to_radians(), settings.light_elevation_deg.to_radians());
        let light = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        // Relief: two octaves of value noise at the grain size and three grains, in pixels of height.
        let g = camera.len_px(grain_mm);
        let fine = value_noise(w, h, g, seed ^ 0x0E1);
        let coarse = value_noise(w, h, 3.0 * g, seed ^ 0x0E2);
        let amp = settings.relief * g;
        let height: Vec<f64> = fine.iter().zip(&coarse).map(|(a, b)| amp * (0.7 * *a as f64 + 0.5 * *b as f64)).collect();
        let at = |x: usize, y: usize| height[y.min(h - 1) * w + x.min(w - 1)];
        let mut surface = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                let gx = (at(x + 1, y) - at(x.saturating_sub(1), y)) / 2.0;
                let gy = (at(x, y + 1) - at(x, y.saturating_sub(1))) / 2.0;
                let n = [-gx, -gy, 1.0];
                let len = (n[0] * n[0] + n[1] * n[1] + 1.0).sqrt();
                let lambert = ((n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / len).max(0.0);
                surface.push((settings.sand_albedo * (settings.ambient + lambert)) as f32);
            }
        }
        let kernel = gaussian_kernel(settings.blur_px);
        Overhead { camera, settings, light, surface, kernel, seed }
    }

    /// Image positions (px) of the mast balls of a placed body, in the body's marker order.
    pub fn marker_px(&self, body: &Body, pose: &Pose) -> Vec<[f64; 2]> {
        body.markers.iter().filter(|m| m.height_mm > body.height_mm).map(|m| self.camera.to_px(point_at_arc(body, pose, m.s_mm))).collect()
    }

    pub fn render(&self, index: usize, body: &Body, pose: &Pose) -> Frame {
        let cam = &self.camera;
        let (w, h) = (cam.width as usize, cam.height as usize);
        let mut img = self.surface.clone();
        let s = &self.settings;
        let balls: Vec<(&crate::body::Marker, [f64; 2])> = body
            .markers
            .iter()
            .filter(|m| m.height_mm > body.height_mm)
            .map(|m| (m, cam.to_px(point_at_arc(body, pose, m.s_mm))))
            .collect();
        for (m, c) in &balls {
            let r = cam.len_px(m.radius_mm);
            let (x0, x1) = ((c[0] - r - 1.0).floor().max(0.0) as usize, ((c[0] + r + 1.0).ceil() as usize).min(w - 1));
            let (y0, y1) = ((c[1] - r - 1.0).floor().max(0.0) as usize, ((c[1] + r + 1.0).ceil() as usize).min(h - 1));
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (dx, dy) = (x as f64 - c[0], y as f64 - c[1]);
                    let d = (dx * dx + dy * dy).sqrt();
                    let cover = pixel_average(Profile::Box, d, r).clamp(0.0, 1.0);
                    if cover <= 0.0 {
                        continue;
                    }
                    // Shade the sphere at the nearest point inside its outline.
                    let k = if d > r * 0.999 { r * 0.999 / d } else { 1.0 };
                    let (nx, ny) = (dx * k / r, dy * k / r);
                    let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
                    let lambert = (nx * self.light[0] + ny * self.light[1] + nz * self.light[2]).max(0.0);
                    let ball = s.ball_albedo * (s.ambient + lambert);
                    let i = y * w + x;
                    img[i] = ((1.0 - cover) * img[i] as f64 + cover * ball) as f32;
                }
            }
        }
        blur(&mut img, w, h, &self.kernel);
        let mut rng = frame_rng(self.seed, index, 2);
        let px = expose_to_pixels(&img, s.photons_per_px, 255.0, 255.0, &mut rng, |v| v as u8);
        Frame { index, t_s: pose.t_s, width: cam.width, height: cam.height, pixels: Pixels::Gray8(px) }
    }
}
