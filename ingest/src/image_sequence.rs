//! Image-sequence source: `frames/*.png|*.tif|*.tiff|*.bmp|*.jpg|*.jpeg`, in natural order.

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use crate::frame_source::{FrameFault, FrameSource};
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

pub const IMAGE_EXTENSIONS: &[&str] = &["png", "tif", "tiff", "bmp", "jpg", "jpeg"];

pub fn is_image_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Image files of `dir` in natural order (`frame_2` before `frame_10`).
pub fn list_images(dir: &Path) -> Result<Vec<PathBuf>, IngestError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| IngestError::io(dir, e))? {
        let path = entry.map_err(|e| IngestError::io(dir, e))?.path();
        if path.is_file() && is_image_file(&path) {
            files.push(path);
        }
    }
    files.sort_by(|a, b| {
        natural_cmp(&a.file_name().unwrap_or_default().to_string_lossy(), &b.file_name().unwrap_or_default().to_string_lossy())
    });
    Ok(files)
}

/// Compares strings with runs of digits compared as numbers.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, _) => return Ordering::Less,
            (_, None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let na = a.iter().take_while(|c| c.is_ascii_digit()).count();
                let nb = b.iter().take_while(|c| c.is_ascii_digit()).count();
                let (da, db) = (trim_zeros(&a[..na]), trim_zeros(&b[..nb]));
                let ord = da.len().cmp(&db.len()).then(da.cmp(db)).then(na.cmp(&nb));
                if ord != Ordering::Equal {
                    return ord;
                }
                a = &a[na..];
                b = &b[nb..];
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                a = &a[1..];
                b = &b[1..];
            }
        }
    }
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let n = d.iter().take_while(|&&c| c == b'0').count();
    &d[n..]
}

/// Decodes one image file to grayscale (RGB converted; 8 and 16 bit kept).
pub fn decode_image_file(path: &Path) -> Result<(u32, u32, Pixels), crate::FrameError> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    decode_image_bytes(&bytes)
}

/// Decodes PNG/TIFF/BMP/JPEG bytes to grayscale.
pub fn decode_image_bytes(bytes: &[u8]) -> Result<(u32, u32, Pixels), crate::FrameError> {
    let format = image::guess_format(bytes).map_err(|e| format!("not a readable image: {e}"))?;
    if matches!(format, image::ImageFormat::Bmp | image::ImageFormat::Jpeg) {
        // OpenCV reads gray-palette BMPs straight to gray, ~6x faster than the image crate's
        // palette-to-RGB-to-gray path, and its libjpeg-turbo beats the pure-Rust JPEG decoder
        // (measured by `sandswim bench ingest`). PNG and TIFF are faster in the image crate.
        if format == image::ImageFormat::Bmp {
            // The header's file size tells a cut-off BMP (OpenCV would print to stderr instead).
            let declared = bytes.get(2..6).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize).unwrap_or(usize::MAX);
            if declared > bytes.len() {
                return Err(format!("truncated BMP ({} of the {declared} bytes its header declares)", bytes.len()).into());
            }
        }
        if format == image::ImageFormat::Jpeg && !ends_with_jpeg_eoi(bytes) {
            // libjpeg fills a cut-off JPEG with gray and calls it a success: catch it here.
            return Err("truncated JPEG (no end-of-image marker)".into());
        }
        return decode_opencv(bytes, format);
    }
    let img = image::load_from_memory_with_format(bytes, format).map_err(|e| format!("cannot decode {format:?}: {e}"))?;
    let (w, h) = (img.width(), img.height());
    let pixels = match img {
        image::DynamicImage::ImageLuma8(b) => Pixels::Gray8(b.into_raw()),
        image::DynamicImage::ImageLuma16(b) => Pixels::Gray16(b.into_raw()),
        // The image crate's own to-gray uses Rec. 709 weights; sandswim uses Rec. 601 throughout.
        other if is_sixteen_bit(other.color()) => {
            let rgb = other.into_rgb16();
            Pixels::Gray16(rgb.pixels().map(|p| crate::frame::luma601_u16(p[0], p[1], p[2])).collect())
        }
        other => {
            let rgb = other.into_rgb8();
            Pixels::Gray8(rgb.pixels().map(|p| crate::frame::luma601_u8(p[0], p[1], p[2])).collect())
        }
    };
    Ok((w, h, pixels))
}

fn is_sixteen_bit(c: image::ColorType) -> bool {
    use image::ColorType::*;
    matches!(c, La16 | Rgb16 | Rgba16 | Rgb32F | Rgba32F)
}

fn ends_with_jpeg_eoi(bytes: &[u8]) -> bool {
    let end = bytes.len() - bytes.iter().rev().take(64).take_while(|&&b| b == 0 || b == b'\n' || b == b'\r').count();
    end >= 2 && bytes[end - 2..end] == [0xFF, 0xD9]
}

fn decode_opencv(bytes: &[u8], format: image::ImageFormat) -> Result<(u32, u32, Pixels), crate::FrameError> {
    use opencv::prelude::*;
    crate::video_file::quiet_opencv_logging();
    let buf = opencv::core::Vector::<u8>::from_slice(bytes);
    let mat = opencv::imgcodecs::imdecode(&buf, opencv::imgcodecs::IMREAD_GRAYSCALE)
        .map_err(|e| format!("cannot decode {format:?}: {}", e.message))?;
    if mat.empty() {
        return Err(format!("cannot decode {format:?}: corrupt or truncated").into());
    }
    let data = mat.data_bytes().map_err(|e| e.message)?.to_vec();
    Ok((mat.cols() as u32, mat.rows() as u32, Pixels::Gray8(data)))
}

/// Streams the images of a folder; frame times are `index / fps`.
pub struct ImageSequence {
    files: Vec<PathBuf>,
    next: usize,
    fps: f64,
    size: Option<(u32, u32)>,
}

impl ImageSequence {
    pub fn open(dir: &Path, fps: f64) -> Result<ImageSequence, IngestError> {
        let files = list_images(dir)?;
        if files.is_empty() {
            return Err(IngestError::NoFrames {
                path: dir.to_owned(),
                message: format!("no frames: expected image files ({}) in this folder", IMAGE_EXTENSIONS.join(", ")),
            });
        }
        Ok(ImageSequence { files, next: 0, fps, size: None })
    }
}

impl FrameSource for ImageSequence {
    fn len_hint(&self) -> Option<usize> {
        Some(self.files.len())
    }

    fn next_frame(&mut self) -> Option<Result<Frame, FrameFault>> {
        let index = self.next;
        let file = self.files.get(index)?;
        self.next += 1;
        let fault = |message: String| FrameFault { file: file.clone(), index, message, fatal: false };
        let (width, height, pixels) = match decode_image_file(file) {
            Ok(d) => d,
            Err(m) => return Some(Err(fault(m.to_string()))),
        };
        match self.size {
            None => self.size = Some((width, height)),
            Some((w, h)) if (w, h) != (width, height) => {
                return Some(Err(fault(format!("size {width}x{height} differs from the first frame's {w}x{h}"))))
            }
            Some(_) => {}
        }
        Some(Ok(Frame { index, t_s: index as f64 / self.fps, width, height, pixels }))
    }
}

#[cfg(test)]
mod tests {
    use super::natural_cmp;
    use std::cmp::Ordering;

    #[test]
    fn natural_order() {
        assert_eq!(natural_cmp("f2.png", "f10.png"), Ordering::Less);
        assert_eq!(natural_cmp("f010.png", "f9.png"), Ordering::Greater);
        assert_eq!(natural_cmp("a", "b"), Ordering::Less);
        let mut v = vec!["img_10.tif", "img_1.tif", "img_2.tif", "img_0001.tif"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["img_1.tif", "img_0001.tif", "img_2.tif", "img_10.tif"]);
    }
}
