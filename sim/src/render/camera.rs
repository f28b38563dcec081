//! Orthographic camera: world millimetres to pixel coordinates (origin top-left, x right, y
//! down, pixel centres at integers).

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub width: u32,
    pub height: u32,
    pub mm_per_px: f64,
    /// World point (mm) seen at the image centre.
    pub centre_mm: [f64; 2],
}

impl Camera {
    pub fn to_px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (self.width as f64 - 1.0) / 2.0 + (p[0] - self.centre_mm[0]) / self.mm_per_px,
            (self.height as f64 - 1.0) / 2.0 + (p[1] - self.centre_mm[1]) / self.mm_per_px,
        ]
    }

    pub fn len_px(&self, mm: f64) -> f64 {
        mm / self.mm_per_px
    }
}
