//! A float grayscale image (row-major), the working type of every stage.

use sandswim_ingest::{Frame, Pixels};

#[derive(Clone, Debug, PartialEq)]
pub struct Gray {
    pub w: usize,
    pub h: usize,
    pub data: Vec<f32>,
}

impl Gray {
    pub fn new(w: usize, h: usize) -> Gray {
        Gray { w, h, data: vec![0.0; w * h] }
    }

    /// Grey levels of a frame on the 8-bit scale (16-bit frames divided by 257).
    pub fn from_frame(f: &Frame) -> Gray {
        let data = match &f.pixels {
            Pixels::Gray8(p) => p.iter().map(|&v| v as f32).collect(),
            Pixels::Gray16(p) => p.iter().map(|&v| v as f32 / 257.0).collect(),
        };
        Gray { w: f.width as usize, h: f.height as usize, data }
    }

    /// As [`Gray::from_frame`], converting only the pixels of `r` (the rest stay 0): tracking
    /// reads nothing else of a frame once it follows the body.
    pub fn from_frame_region(f: &Frame, r: Rect, reuse: &mut Gray) {
        let (w, h) = (f.width as usize, f.height as usize);
        if reuse.w != w || reuse.h != h {
            *reuse = Gray::new(w, h);
        }
        for y in r.y0..r.y1 {
            let dst = &mut reuse.data[y * w + r.x0..y * w + r.x1];
            match &f.pixels {
                Pixels::Gray8(p) => dst.iter_mut().zip(&p[y * w + r.x0..y * w + r.x1]).for_each(|(d, s)| *d = *s as f32),
                Pixels::Gray16(p) => dst.iter_mut().zip(&p[y * w + r.x0..y * w + r.x1]).for_each(|(d, s)| *d = *s as f32 / 257.0),
            }
        }
    }

    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.w + x]
    }

    /// Bilinear sample at a sub-pixel point (0 outside).
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        if !(x >= 0.0 && y >= 0.0 && x <= (self.w - 1) as f64 && y <= (self.h - 1) as f64) {
            return 0.0;
        }
        // Truncation is the floor here: both are ≥ 0.
        let (x0, y0) = (x as usize, y as usize);
        let (x1, y1) = ((x0 + 1).min(self.w - 1), (y0 + 1).min(self.h - 1));
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let top = self.at(x0, y0) * (1.0 - fx) + self.at(x1, y0) * fx;
        let bottom = self.at(x0, y1) * (1.0 - fx) + self.at(x1, y1) * fx;
        (top * (1.0 - fy) + bottom * fy) as f64
    }
}

/// A rectangle of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Rect {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Rect {
    pub fn full(w: usize, h: usize) -> Rect {
        Rect { x0: 0, y0: 0, x1: w, y1: h }
    }
    pub fn grow(self, by: usize, w: usize, h: usize) -> Rect {
        Rect { x0: self.x0.saturating_sub(by), y0: self.y0.saturating_sub(by), x1: (self.x1 + by).min(w), y1: (self.y1 + by).min(h) }
    }
    pub fn width(&self) -> usize {
        self.x1 - self.x0
    }
    pub fn height(&self) -> usize {
        self.y1 - self.y0
    }
}
