//! Where a run's mid-lines go: `midlines.csv` streamed to a temporary file as tracked, the
//! overlay frames and video, and at the end the rows rewritten head first (`orient_rows`).

use crate::error::TrackError;
use crate::head_identity::SegmentVotes;
use crate::overlay::{draw_overlay, draw_overlay_marked};
use crate::track_summary::TrackSummary;
use crate::tracked::Tracked;
use sandswim_core::Flags;
use std::path::{Path, PathBuf};

/// Output writers of one run (CSV streamed to a temporary file in the lines' as-tracked
/// orientation, turned head first and renamed when the run is complete).
pub(crate) struct Sink {
    pub(crate) csv: csv::Writer<std::io::BufWriter<tempfile::NamedTempFile>>,
    pub(crate) path: PathBuf,
    pub(crate) video: Option<opencv::videoio::VideoWriter>,
    pub(crate) overlay_dir: PathBuf,
    pub(crate) overlay_at: Vec<usize>,
    /// The overlay frames, drawn once head and tail are decided, with their line's segment.
    pub(crate) overlays: Vec<(Tracked, Option<u32>)>,
    pub(crate) mm_per_px: f64,
    pub(crate) stations: usize,
    pub(crate) written: Vec<PathBuf>,
}

impl Sink {
    pub(crate) fn row(&mut self, t: Tracked, segment: Option<u32>) -> Result<(), TrackError> {
        let k = self.stations;
        let flags = t.flags.names();
        let err = |e: csv::Error| TrackError::table(&self.path, e);
        match &t.line {
            Some(l) => {
                let len_mm = l.length() * self.mm_per_px;
                for (i, p) in l.points.iter().enumerate() {
                    self.csv
                        .write_record(&[
                            t.index.to_string(),
                            format!("{:.6}", t.t_s),
                            i.to_string(),
                            format!("{:.4}", len_mm * i as f64 / (k - 1) as f64),
                            format!("{:.4}", p[0]),
                            format!("{:.4}", p[1]),
                            format!("{:.5}", p[0] * self.mm_per_px),
                            format!("{:.5}", p[1] * self.mm_per_px),
                            format!("{:.4}", l.quality * t.station_quality.get(i).copied().unwrap_or(1.0)),
                            flags.clone(),
                        ])
                        .map_err(err)?;
                }
            }
            None => {
                for i in 0..k {
                    self.csv
                        .write_record(&[
                            t.index.to_string(),
                            format!("{:.6}", t.t_s),
                            i.to_string(),
                            String::new(),
                            String::new(),
                            String::new(),
                            String::new(),
                            String::new(),
                            "0".into(),
                            flags.clone(),
                        ])
                        .map_err(err)?;
                }
            }
        }
        if let Some(img) = &t.image {
            if let Some(v) = &mut self.video {
                // Drawn as the frame streams by, before head and tail are decided: both tips
                // alike.
                use opencv::prelude::*;
                v.write(&draw_overlay_marked(img, &t, None, false)).map_err(TrackError::opencv("writing the overlay video"))?;
            }
            if self.overlay_at.contains(&t.index) {
                self.overlays.push((t, segment));
            }
        }
        Ok(())
    }

    /// Draws the held overlay frames, each line turned as its segment's verdict says.
    pub(crate) fn draw_overlays(&mut self, verdicts: &[SegmentVotes]) -> Result<(), TrackError> {
        for (mut t, segment) in std::mem::take(&mut self.overlays) {
            if let Some(v) = segment.and_then(|s| verdicts.get(s as usize)) {
                if v.flip {
                    t.line = t.line.take().map(|l| l.reversed());
                }
                if !v.certain {
                    t.flags.insert(Flags::HEAD_UNCERTAIN);
                }
            }
            let img = t.image.as_ref().expect("an overlay frame keeps its image");
            let drawn = draw_overlay(img, &t);
            let path = self.overlay_dir.join(format!("frame_{:06}.png", t.index));
            let buf = crate::overlay::encode_png(&drawn)?;
            sandswim_core::atomic_file::write_bytes_atomic(&path, &buf)?;
            self.written.push(path);
        }
        Ok(())
    }
}

/// Rewrites the as-tracked rows at `tmp` head first: the frames of a segment whose verdict
/// flips have their stations' coordinates reversed, those of an uncertain one the
/// `head-uncertain` flag; counts the frames into `summary`. Returns the new file (in `out`).
pub(crate) fn orient_rows(
    tmp: &Path,
    out: &Path,
    line_segments: &[u32],
    verdicts: &[SegmentVotes],
    summary: &mut TrackSummary,
) -> Result<tempfile::NamedTempFile, TrackError> {
    let err = |e: csv::Error| TrackError::table(tmp, e);
    let mut reader = csv::Reader::from_path(tmp).map_err(err)?;
    let header = reader.headers().map_err(err)?.clone();
    let dest = tempfile::Builder::new().prefix(".partial-").tempfile_in(out).map_err(|e| TrackError::io(out, e))?;
    let mut writer = csv::Writer::from_writer(std::io::BufWriter::new(dest));
    writer.write_record(&header).map_err(err)?;
    let mut frame: Vec<csv::StringRecord> = Vec::new();
    let mut next_line = 0usize;
    let mut flush = |frame: &mut Vec<csv::StringRecord>, next_line: &mut usize, summary: &mut TrackSummary| -> Result<(), TrackError> {
        if frame.is_empty() {
            return Ok(());
        }
        let has_line = !frame[0][4].is_empty();
        let mut flags = Flags::parse(&frame[0][9]);
        let mut flip = false;
        if has_line {
            let v = line_segments.get(*next_line).and_then(|&s| verdicts.get(s as usize));
            *next_line += 1;
            flip = v.is_some_and(|v| v.flip);
            if v.is_none_or(|v| !v.certain) {
                flags.insert(Flags::HEAD_UNCERTAIN);
            }
        }
        let names = flags.names();
        let k = frame.len();
        for i in 0..k {
            let (own, src) = (&frame[i], &frame[if flip { k - 1 - i } else { i }]);
            writer
                .write_record([&own[0], &own[1], &own[2], &own[3], &src[4], &src[5], &src[6], &src[7], &src[8], names.as_str()])
                .map_err(err)?;
        }
        // A repeated frame counts as tracked where the frame it repeats was (it is left out of
        // fits: it holds no new capture).
        if has_line && Flags(flags.0 & !Flags::DUPLICATE.0).usable() {
            summary.frames_tracked += 1;
            summary.frames_cut += flags.contains(Flags::CUT) as usize;
        }
        for name in names.split('|').filter(|s| !s.is_empty()) {
            *summary.flag_counts.entry(name.to_string()).or_default() += 1;
        }
        frame.clear();
        Ok(())
    };
    for rec in reader.records() {
        let rec = rec.map_err(err)?;
        if frame.first().is_some_and(|f| f[0] != rec[0]) {
            flush(&mut frame, &mut next_line, summary)?;
        }
        frame.push(rec);
    }
    flush(&mut frame, &mut next_line, summary)?;
    writer.into_inner().map_err(|e| TrackError::table(tmp, e))?.into_inner().map_err(|e| TrackError::table(tmp, e.error()))
}
