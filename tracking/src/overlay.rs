//! The overlay images: a frame in colour with its mid-line, stations, head and flags drawn,
//! and where asked the segmentation's outline.

use crate::error::TrackError;
use crate::gray::Gray;
use crate::segmentation::Segmenter;
use crate::tracked::Tracked;

/// An overlay (8-bit BGR, as drawn) as PNG bytes, compressed by `png`'s fast mode (fdeflate):
/// OpenCV's encoder, at its fastest zlib level, took 70 M instructions a 512² frame — several
/// times what tracking the frame takes — for files 9 % smaller.
pub fn encode_png(drawn: &opencv::core::Mat) -> Result<Vec<u8>, TrackError> {
    use opencv::prelude::*;
    let (w, h) = (drawn.cols() as u32, drawn.rows() as u32);
    let bgr = drawn.data_bytes().map_err(TrackError::opencv("reading an overlay frame"))?;
    let rgb: Vec<u8> = bgr.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]).collect();
    let png_err = |e: png::EncodingError| TrackError::Png(e.to_string());
    let mut out = Vec::with_capacity(rgb.len() / 2);
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(png_err)?;
    writer.write_image_data(&rgb).map_err(png_err)?;
    writer.finish().map_err(png_err)?;
    Ok(out)
}

/// The frame in colour with the mid-line (green), every 5th station, the head (red) and flags.
pub fn draw_overlay(img: &Gray, t: &Tracked) -> opencv::core::Mat {
    draw_overlay_marked(img, t, None, true)
}

/// As [`draw_overlay`], with the segmentation's outline in blue.
pub fn draw_overlay_with_mask(img: &Gray, t: &Tracked, seg: Option<&crate::segmentation::Segmentation>) -> opencv::core::Mat {
    draw_overlay_marked(img, t, seg, true)
}

/// The overlay, the head marked in red where `head_known` (else both tips alike, in yellow).
pub(crate) fn draw_overlay_marked(
    img: &Gray,
    t: &Tracked,
    seg: Option<&crate::segmentation::Segmentation>,
    head_known: bool,
) -> opencv::core::Mat {
    use opencv::core::{Mat, Point, Scalar, Vec3b, Vector};
    use opencv::imgproc;
    use opencv::prelude::*;
    let mut px: Vec<Vec3b> = img
        .data
        .iter()
        .map(|v| {
            let g = v.round().clamp(0.0, 255.0) as u8;
            Vec3b::from([g, g, g])
        })
        .collect();
    if let Some(seg) = seg {
        let outline = Segmenter::outline(seg);
        for y in 0..seg.h() {
            for x in 0..seg.w() {
                if outline[y * seg.w() + x] == 1 {
                    px[(seg.roi.y0 + y) * img.w + seg.roi.x0 + x] = Vec3b::from([255, 128, 0]);
                }
            }
        }
    }
    let mut bgr = Mat::new_rows_cols_with_data(img.h as i32, img.w as i32, &px).and_then(|m| m.try_clone()).unwrap_or_default();
    let shift = 4;
    let sp = |p: [f64; 2]| Point::new((p[0] * 16.0).round() as i32, (p[1] * 16.0).round() as i32);
    if let Some(l) = &t.line {
        let pts: Vector<Point> = l.points.iter().map(|&p| sp(p)).collect();
        let mut polys = Vector::<Vector<Point>>::new();
        polys.push(pts);
        let _ = imgproc::polylines(&mut bgr, &polys, false, Scalar::new(0.0, 220.0, 0.0, 0.0), 1, imgproc::LINE_AA, shift);
        for p in l.points.iter().step_by(5) {
            let _ = imgproc::circle(&mut bgr, sp(*p), 2 * 16, Scalar::new(0.0, 255.0, 255.0, 0.0), 1, imgproc::LINE_AA, shift);
        }
        if head_known {
            let _ = imgproc::circle(&mut bgr, sp(l.points[0]), 5 * 16, Scalar::new(0.0, 0.0, 255.0, 0.0), 2, imgproc::LINE_AA, shift);
        } else {
            for tip in [l.points[0], l.points[l.points.len() - 1]] {
                let _ = imgproc::circle(&mut bgr, sp(tip), 4 * 16, Scalar::new(0.0, 255.0, 255.0, 0.0), 2, imgproc::LINE_AA, shift);
            }
        }
    }
    let text = format!("frame {}  {}", t.index, if t.flags.is_empty() { "ok".to_string() } else { t.flags.names() });
    let _ = imgproc::put_text(
        &mut bgr,
        &text,
        Point::new(8, 20),
        imgproc::FONT_HERSHEY_SIMPLEX,
        0.5,
        Scalar::new(0.0, 255.0, 255.0, 0.0),
        1,
        imgproc::LINE_AA,
        false,
    );
    bgr
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An overlay's PNG decodes to the drawn pixels, its blue, green and red where they were.
    #[test]
    fn an_overlay_png_holds_the_drawn_pixels() {
        use opencv::core::{Mat, Vec3b};
        use opencv::prelude::*;
        let (w, h) = (7usize, 5usize);
        let px: Vec<Vec3b> = (0..w * h).map(|i| Vec3b::from([i as u8, (3 * i) as u8, 255 - i as u8])).collect();
        let mat = Mat::new_rows_cols_with_data(h as i32, w as i32, &px).unwrap().try_clone().unwrap();
        let png = encode_png(&mat).unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().unwrap();
        let mut rgb = vec![0u8; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!((info.width as usize, info.height as usize, info.color_type), (w, h, png::ColorType::Rgb));
        for (i, p) in px.iter().enumerate() {
            assert_eq!(&rgb[3 * i..3 * i + 3], &[p[2], p[1], p[0]], "pixel {i}");
        }
    }
}
