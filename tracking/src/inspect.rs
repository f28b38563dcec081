//! `sandswim inspect`: what `process` would do to a run, shown on a few frames.

use crate::error::TrackError;
use crate::gray::{Gray, Rect};
use crate::midline::Method;
use crate::overlay::draw_overlay_with_mask;
use crate::segmentation::Continuity;
use crate::track::segmenter_for;
use crate::tracked::Tracked;
use sandswim_core::Flags;
use sandswim_ingest::{Calibration, Frame, RunFolder};
use std::path::Path;

/// `sandswim inspect`: segmentation and mid-line on `n` frames spread over the run, written as
/// images to `out`; returns a short report (the parameters `process` would use, and a row per
/// frame).
pub fn inspect(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    samples: &[Frame],
    out: &Path,
    n: usize,
    method: Method,
) -> Result<String, TrackError> {
    let grays: Vec<Gray> = samples.iter().map(Gray::from_frame).collect();
    let seg = segmenter_for(folder, calibration, &grays)?;
    let (method, method_why) = match method {
        Method::Auto => crate::method_choice::choose(&seg, &grays, 41),
        m => (m, "--method".to_string()),
    };
    std::fs::create_dir_all(out).map_err(|e| TrackError::io(out, e))?;
    let _ = calibration;
    let mut report = format!(
        "{}: background {} ({}); lamp {} ({}); polarity {}; threshold {:.1} grey levels (noise σ {:.2}, body contrast {:.1}); method {} ({})\n",
        folder.dir.display(),
        seg.plan.kind,
        seg.plan.why,
        if seg.flicker.corrected { "flickers" } else { "steady" },
        seg.flicker.why,
        seg.polarity_note,
        seg.threshold,
        seg.noise_sigma,
        seg.peak,
        method.name(),
        method_why
    );
    report.push_str(&format!("{:>7} {:>9} {:>8} {:>10} {:>9}  flags\n", "frame", "t_s", "body_px", "length_px", "quality"));
    let mut extractor = method.extractor();
    for i in crate::background::sample_indices(samples.len(), n) {
        let (f, g) = (&samples[i], &grays[i]);
        let s = seg.segment(g, Rect::full(seg.w, seg.h), &Continuity::default());
        let line = s.body.as_ref().and_then(|_| extractor.extract(&s, seg.threshold, None, 41));
        let mut flags = s.flags;
        if s.body.is_some() && line.is_none() {
            flags.insert(Flags::MIDLINE_FAILED);
        }
        let t = Tracked {
            index: f.index,
            t_s: f.t_s,
            line: line.clone(),
            flags,
            centroid: None,
            taper: None,
            station_quality: Vec::new(),
            image: None,
        };
        let drawn = draw_overlay_with_mask(g, &t, Some(&s));
        let buf = crate::overlay::encode_png(&drawn)?;
        sandswim_core::atomic_file::write_bytes_atomic(&out.join(format!("frame_{:06}.png", f.index)), &buf)?;
        report.push_str(&format!(
            "{:>7} {:>9.4} {:>8} {:>10} {:>9}  {}\n",
            f.index,
            f.t_s,
            s.body.as_ref().map(|b| b.area.to_string()).unwrap_or_else(|| "-".into()),
            line.as_ref().map(|l| format!("{:.1}", l.length())).unwrap_or_else(|| "-".into()),
            line.as_ref().map(|l| format!("{:.3}", l.quality)).unwrap_or_else(|| "-".into()),
            if flags.is_empty() { "ok".to_string() } else { flags.names() }
        ));
    }
    Ok(report)
}
