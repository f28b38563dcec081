//! Follows the body from frame to frame: segments each frame in a region around where the body
//! was, extracts its mid-line seeded by the last one, flags length jumps and repeated frames.

use crate::gray::{Gray, Rect};
use crate::head_tail::{align, taper_score};
use crate::midline::{Midline, MidlineExtractor};
use crate::segmentation::{Continuity, Segmenter};
use crate::track_options::TrackOptions;
use crate::tracked::Tracked;
use sandswim_core::Flags;
use sandswim_ingest::Frame;

pub(crate) struct Follower<'a> {
    segmenter: &'a Segmenter,
    extractor: Box<dyn MidlineExtractor>,
    stations: usize,
    sagittal: bool,
    overlay_at: &'a [usize],
    overlay_video: bool,
    roi: Rect,
    cont: Continuity,
    prev: Option<Midline>,
    /// The last frame's result (its image dropped), for a repeat of that frame.
    last: Option<Tracked>,
    lengths: Vec<f64>,
    work: Gray,
}

impl<'a> Follower<'a> {
    pub(crate) fn new(segmenter: &'a Segmenter, opts: &TrackOptions, sagittal: bool, overlay_at: &'a [usize]) -> Follower<'a> {
        Follower {
            segmenter,
            extractor: opts.method.extractor(),
            stations: opts.stations,
            sagittal,
            overlay_at,
            overlay_video: opts.overlay_video,
            roi: Rect::full(segmenter.w, segmenter.h),
            cont: Continuity::default(),
            prev: None,
            last: None,
            lengths: Vec::new(),
            work: Gray::new(segmenter.w, segmenter.h),
        }
    }

    /// Tracks `frame`; `before` is the frame before it, where the batch holds it.
    pub(crate) fn step(&mut self, frame: &Frame, before: Option<&Frame>) -> Tracked {
        // A repeat of the frame before holds the body where that frame had it.
        if let (true, Some(last)) = (before.is_some_and(|b| same_pixels(b, frame)), &self.last) {
            let image = (self.overlay_video || self.overlay_at.contains(&frame.index)).then(|| Gray::from_frame(frame));
            return Tracked { index: frame.index, t_s: frame.t_s, image, flags: last.flags | Flags::DUPLICATE, ..last.without_image() };
        }
        let (w, h) = (self.segmenter.w, self.segmenter.h);
        let keep_image = self.overlay_video || self.overlay_at.contains(&frame.index);
        // Only the region being segmented is converted, unless the frame is drawn.
        let g = if keep_image {
            Gray::from_frame(frame)
        } else {
            Gray::from_frame_region(frame, self.roi, &mut self.work);
            std::mem::replace(&mut self.work, Gray { w: 0, h: 0, data: Vec::new() })
        };
        let mut seg = self.segmenter.segment(&g, self.roi, &self.cont);
        if seg.body.as_ref().is_some_and(|b| cut_by(b, self.roi, w, h)) {
            // The body reached the region's edge (a fast tail, a jump): segment the whole frame.
            let full = if keep_image { g.clone() } else { Gray::from_frame(frame) };
            seg = self.segmenter.segment(&full, Rect::full(w, h), &self.cont);
        }
        let mut flags = seg.flags;
        let mut line = None;
        if let Some(body) = &seg.body {
            line = self.extractor.extract(&seg, self.segmenter.threshold, self.prev.as_ref(), self.stations);
            match &mut line {
                None => flags.insert(Flags::MIDLINE_FAILED),
                Some(l) => {
                    if let Some(p) = &self.prev {
                        *l = align(l.clone(), p);
                    }
                    let mut len = l.length();
                    // In a side view the line is the body's projection, whose length changes
                    // as the body yaws and bends: no length rule there.
                    let med = if self.sagittal { 0.0 } else { median(&self.lengths) };
                    // A line seeded by the last frame can lose a fast-moving tip, or carry an
                    // end caught on a feature (a larva's eye) from frame to frame: over 5 % off
                    // the recent lengths, start afresh (the method's own seed) and keep the line
                    // nearer the usual length, before calling it a jump.
                    if let Some(prev) = self.prev.as_ref().filter(|_| med > 0.0 && (len / med - 1.0).abs() > 0.05) {
                        if let Some(fresh) = self.extractor.extract(&seg, self.segmenter.threshold, None, self.stations) {
                            let fresh = align(fresh, prev);
                            if (fresh.length() / med - 1.0).abs() < (len / med - 1.0).abs() {
                                *l = fresh;
                                len = l.length();
                            }
                        }
                    }
                    // A body with faint parts (hysteresis on) shows more or less of them from
                    // frame to frame: a jump is over a quarter off there, over 15 % elsewhere.
                    let jump = if self.segmenter.low_threshold < self.segmenter.threshold { 0.25 } else { 0.15 };
                    if med > 0.0 && (len / med - 1.0).abs() > jump {
                        flags.insert(Flags::LENGTH_JUMP);
                    }
                    // Every line's length enters the recent ones, jumps too: a lasting change (a
                    // faint tail that comes into view, the first frames' line cut short) becomes
                    // the reference within eight frames instead of flagging the rest of the run.
                    self.lengths.push(len);
                    if self.lengths.len() > 15 {
                        self.lengths.remove(0);
                    }
                }
            }
            self.cont = Continuity { centroid: Some((body.cx, body.cy)), area: Some(body.area as f64) };
            // The body moves a few pixels a frame: a margin of 4 % of its extent and 8 px (a
            // body that reaches the margin's edge is segmented again in the whole frame).
            let grow = ((body.x1 - body.x0).max(body.y1 - body.y0) as f64 * 0.04) as usize + 8;
            self.roi = Rect { x0: body.x0, y0: body.y0, x1: body.x1 + 1, y1: body.y1 + 1 }.grow(grow, w, h);
        } else {
            self.roi = Rect::full(w, h);
            self.cont = Continuity::default();
        }
        if line.is_some() && flags.usable() {
            self.prev = line.clone();
        }
        let taper = line.as_ref().map(|l| taper_score(&seg, l));
        let image = if keep_image {
            Some(g)
        } else {
            self.work = g;
            None
        };
        let station_quality = line.as_ref().map(|l| station_quality(&seg, l, self.segmenter.low_threshold)).unwrap_or_default();
        let t = Tracked {
            index: frame.index,
            t_s: frame.t_s,
            line,
            flags,
            centroid: seg.body.as_ref().map(|b| (b.cx, b.cy)),
            taper,
            station_quality,
            image,
        };
        self.last = Some(t.without_image());
        t
    }
}

/// Whether two frames hold the same pixels: every 61st first (frames that differ, by noise if
/// nothing else, differ there at once), then all.
fn same_pixels(a: &Frame, b: &Frame) -> bool {
    use sandswim_ingest::Pixels;
    match (&a.pixels, &b.pixels) {
        (Pixels::Gray8(p), Pixels::Gray8(q)) => p.len() == q.len() && p.iter().step_by(61).eq(q.iter().step_by(61)) && p == q,
        (Pixels::Gray16(p), Pixels::Gray16(q)) => p.len() == q.len() && p.iter().step_by(61).eq(q.iter().step_by(61)) && p == q,
        _ => false,
    }
}

/// Each station's sureness: the strongest contrast within a pixel of it across the line, over
/// `level` (the mask's own level), capped at 1.
fn station_quality(seg: &crate::segmentation::Segmentation, line: &Midline, level: f32) -> Vec<f64> {
    let p = &line.points;
    let k = p.len();
    (0..k)
        .map(|i| {
            let (a, b) = (p[i.saturating_sub(1)], p[(i + 1).min(k - 1)]);
            let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
            let l = tx.hypot(ty).max(1e-9);
            let n = [-ty / l, tx / l];
            let top = [-1.0, 0.0, 1.0].iter().map(|u| seg.diff_at(p[i][0] + u * n[0], p[i][1] + u * n[1])).fold(f64::MIN, f64::max);
            (top / level.max(1e-3) as f64).clamp(0.0, 1.0)
        })
        .collect()
}

/// Whether a body found in `roi` touches one of its sides that is not the frame's own border.
fn cut_by(body: &crate::components::Component, roi: Rect, w: usize, h: usize) -> bool {
    (body.x0 == roi.x0 && roi.x0 > 0)
        || (body.y0 == roi.y0 && roi.y0 > 0)
        || (body.x1 + 1 == roi.x1 && roi.x1 < w)
        || (body.y1 + 1 == roi.y1 && roi.y1 < h)
}

/// The median of `v` (the upper one of an even count; 0 when empty).
pub(crate) fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    s[s.len() / 2]
}
