//! A visible-light camera looking down on the body: its silhouette (limbs included), dark on a
//! light backlit field or light on a dark one, over a field with the faults real footage has —
//! shading towards the corners, a fixed speckled texture, blur, read noise, debris of the body's
//! polarity and a dark corner. What users bring (a larva in a dish, a fish in a flow tank, a
//! lizard on black cloth), with exact truth, for the tracker's tests.

use super::blur::{blur, gaussian_kernel};
use super::camera::Camera;
use super::noise::frame_rng;
use super::texture::value_noise;
use super::tube_raster::{Profile, Raster, Roi};
use crate::body::Body;
use crate::kinematic::Pose;
use crate::render::xray::{body_outline_px, limb_tubes};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use sandswim_frames::{Frame, Pixels};

#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VisibleSettings {
    /// The field's grey level at the image centre.
    pub field_grey: f64,
    /// The body's grey level (below the field's: dark on light; above: light on dark).
    pub body_grey: f64,
    /// The field's fall-off to the corners, as a fraction of its level.
    pub shading: f64,
    /// Amplitude (grey levels) of the field's fixed texture, and its scale (px).
    pub speckle: f64,
    pub speckle_px: f64,
    pub blur_px: f64,
    /// Read noise σ (grey levels).
    pub noise_grey: f64,
    /// Fixed blobs of the body's grey scattered over the field (0.4–0.8 of the body's width
    /// across: sand grains, food, dirt on the glass).
    pub debris: u32,
    /// A region of the body's grey filling the top-left corner to this fraction of the width.
    pub dark_corner: f64,
}

impl Default for VisibleSettings {
    fn default() -> Self {
        VisibleSettings {
            field_grey: 200.0,
            body_grey: 70.0,
            shading: 0.15,
            speckle: 5.0,
            speckle_px: 3.0,
            blur_px: 1.0,
            noise_grey: 3.0,
            debris: 0,
            dark_corner: 0.0,
        }
    }
}

pub struct Visible {
    pub camera: Camera,
    pub settings: VisibleSettings,
    /// The empty field (shading, texture, debris, corner), before blur and noise.
    field: Vec<f32>,
    kernel: Vec<f32>,
    seed: u64,
}

impl Visible {
    pub fn new(camera: Camera, settings: VisibleSettings, body: &Body, seed: u64) -> Visible {
        let (w, h) = (camera.width as usize, camera.height as usize);
        let texture = value_noise(w, h, settings.speckle_px.max(1.0), seed ^ 0x71);
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let corner = (cx * cx + cy * cy).sqrt().max(1.0);
        let mut field: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f64, (i / w) as f64);
                let r = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() / corner;
                (settings.field_grey * (1.0 - settings.shading * r * r) + settings.speckle * texture[i] as f64) as f32
            })
            .collect();
        // Debris: discs of the body's grey, 0.4–0.8 of its width across, at fixed places.
        let width_px = camera.len_px(body.max_width_mm);
        let mut rng = frame_rng(seed, 0, 0xDEB);
        let mut uniform = || rng.random::<f64>();
        for _ in 0..settings.debris {
            let (x, y, r) = (uniform() * w as f64, uniform() * h as f64, width_px * (0.2 + 0.2 * uniform()));
            paint_disc(&mut field, w, h, [x, y], r, settings.body_grey as f32);
        }
        if settings.dark_corner > 0.0 {
            let reach = settings.dark_corner * w as f64;
            for y in 0..h {
                for x in 0..w {
                    // A quarter disc about the top-left corner: the tank's dark edge.
                    let d = ((x * x + y * y) as f64).sqrt();
                    let cover = (reach - d + 0.5).clamp(0.0, 1.0) as f32;
                    let i = y * w + x;
                    field[i] = field[i] * (1.0 - cover) + cover * settings.body_grey as f32;
                }
            }
        }
        let kernel = gaussian_kernel(settings.blur_px);
        Visible { camera, settings, field, kernel, seed }
    }

    /// The body's coverage (0–1 per pixel): its outline and its limbs.
    pub fn coverage(&self, body: &Body, pose: &Pose) -> Raster {
        let cam = &self.camera;
        let (pts, radius) = body_outline_px(cam, body, pose);
        let limbs = limb_tubes(body, pose);
        let mut roi_pts = pts.clone();
        roi_pts.extend(limbs.iter().map(|l| cam.to_px(l.1)));
        let mut raster = Raster::new(Roi::around(&roi_pts, cam.len_px(body.max_width_mm) + 4.0, cam.width as usize, cam.height as usize));
        raster.draw_tube_ends(&pts, &radius, &vec![1.0; pts.len()], Profile::Box, true);
        for (from, to, width) in limbs {
            let r = cam.len_px(width) / 2.0;
            raster.draw_tube(&[cam.to_px(from), cam.to_px(to)], &[r, r], &[1.0, 1.0], Profile::Box);
        }
        raster
    }

    pub fn render(&self, index: usize, body: &Body, pose: &Pose) -> Frame {
        let cam = &self.camera;
        let (w, h) = (cam.width as usize, cam.height as usize);
        let mut img = self.field.clone();
        let cover = self.coverage(body, pose);
        let grey = self.settings.body_grey as f32;
        for y in 0..h {
            for x in 0..w {
                let c = cover.at(x, y).clamp(0.0, 1.0);
                if c > 0.0 {
                    let i = y * w + x;
                    img[i] = img[i] * (1.0 - c) + c * grey;
                }
            }
        }
        blur(&mut img, w, h, &self.kernel);
        let mut rng = frame_rng(self.seed, index, 3);
        let sigma = self.settings.noise_grey as f32;
        let px: Vec<u8> = img
            .iter()
            .map(|&v| {
                let z: f32 = StandardNormal.sample(&mut rng);
                (v + sigma * z + 0.5).clamp(0.0, 255.0) as u8
            })
            .collect();
        Frame { index, t_s: pose.t_s, width: cam.width, height: cam.height, pixels: Pixels::Gray8(px) }
    }
}

fn paint_disc(img: &mut [f32], w: usize, h: usize, c: [f64; 2], r: f64, grey: f32) {
    let (x0, x1) = ((c[0] - r - 1.0).floor().max(0.0) as usize, ((c[0] + r + 1.0).ceil().max(0.0) as usize).min(w.saturating_sub(1)));
    let (y0, y1) = ((c[1] - r - 1.0).floor().max(0.0) as usize, ((c[1] + r + 1.0).ceil().max(0.0) as usize).min(h.saturating_sub(1)));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let d = ((x as f64 - c[0]).powi(2) + (y as f64 - c[1]).powi(2)).sqrt();
            let cover = (r - d + 0.5).clamp(0.0, 1.0) as f32;
            let i = y * w + x;
            img[i] = img[i] * (1.0 - cover) + cover * grey;
        }
    }
}
