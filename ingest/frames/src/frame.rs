//! One decoded grayscale frame with its time stamp.

/// Grayscale pixels, row-major, `width * height` long.
#[derive(Clone, Debug, PartialEq)]
pub enum Pixels {
    Gray8(Vec<u8>),
    Gray16(Vec<u16>),
}

impl Pixels {
    pub fn bit_depth(&self) -> u8 {
        match self {
            Pixels::Gray8(_) => 8,
            Pixels::Gray16(_) => 16,
        }
    }
    pub fn len(&self) -> usize {
        match self {
            Pixels::Gray8(p) => p.len(),
            Pixels::Gray16(p) => p.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Position of the frame in its source (0-based), counted over all frames, readable or not.
    pub index: usize,
    /// Seconds from the source's first frame.
    pub t_s: f64,
    pub width: u32,
    pub height: u32,
    pub pixels: Pixels,
}

impl Frame {
    pub fn new_gray8(index: usize, t_s: f64, width: u32, height: u32, pixels: Vec<u8>) -> Self {
        debug_assert_eq!(pixels.len(), width as usize * height as usize);
        Frame { index, t_s, width, height, pixels: Pixels::Gray8(pixels) }
    }
    pub fn new_gray16(index: usize, t_s: f64, width: u32, height: u32, pixels: Vec<u16>) -> Self {
        debug_assert_eq!(pixels.len(), width as usize * height as usize);
        Frame { index, t_s, width, height, pixels: Pixels::Gray16(pixels) }
    }
}

/// Rec. 601 luma of an 8-bit RGB pixel, rounded (the weights OpenCV uses, so every source
/// converts colour the same way).
#[inline]
pub fn luma601_u8(r: u8, g: u8, b: u8) -> u8 {
    ((299 * r as u32 + 587 * g as u32 + 114 * b as u32 + 500) / 1000) as u8
}

/// Rec. 601 luma of a 16-bit RGB pixel, rounded.
#[inline]
pub fn luma601_u16(r: u16, g: u16, b: u16) -> u16 {
    ((299 * r as u64 + 587 * g as u64 + 114 * b as u64 + 500) / 1000) as u16
}
