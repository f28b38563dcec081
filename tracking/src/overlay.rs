//! The overlay images: a frame in colour with its mid-line, stations, head and flags drawn,
//! and where asked the segmentation's outline.

use crate::gray::Gray;
use crate::segmentation::Segmenter;
use crate::tracked::Tracked;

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
