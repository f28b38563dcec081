//! The run-level driver: segment every frame, extract its mid-line, keep head and tail, flag
//! what cannot be trusted, and stream `midlines.csv` (or `markers.csv` for marker-only runs)
//! — memory bounded by the frames buffered to settle orientation, not by the video's length.

use crate::error::TrackError;
use crate::gray::{Gray, Rect};
use crate::head_identity::{FrameCue, SegmentVotes};
use crate::head_tail::{align, taper_score};
use crate::markers::{associate, find_markers};
use crate::midline::{Method, Midline, MidlineExtractor};
use crate::segmentation::{Continuity, Segmenter};
use sandswim_core::atomic_file::write_atomic;
use sandswim_core::Flags;
use sandswim_ingest::{Calibration, Frame, RunFolder, View};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct TrackOptions {
    pub method: Method,
    pub stations: usize,
    /// Frames written with their mid-line drawn, spread over the run.
    pub overlay_frames: usize,
    pub overlay_video: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions { method: Method::Auto, stations: 41, overlay_frames: 6, overlay_video: false }
    }
}

/// What tracking found, for `summary.csv` and `tracking.json`.
#[derive(Clone, Debug, Serialize, Default)]
pub struct TrackSummary {
    pub method: String,
    /// How the method was chosen (`--method auto`), or that it was given.
    pub method_why: String,
    pub mode: String,
    pub frames: usize,
    /// Frames whose mid-line (or every marker) is usable for fits.
    pub frames_tracked: usize,
    /// Of those, the frames whose body runs out of view (`cut`).
    pub frames_cut: usize,
    pub flag_counts: BTreeMap<String, usize>,
    pub polarity: String,
    /// The polarity survey's scores, where polarity was detected.
    pub polarity_evidence: Option<crate::polarity::PolarityEvidence>,
    /// The background used, and why.
    pub background: crate::background_choice::BackgroundPlan,
    pub threshold: f32,
    /// The mask's lower level (hysteresis), where the bodies have faint parts; else the threshold.
    pub low_threshold: f32,
    pub noise_sigma: f32,
    pub contrast: f32,
    pub median_length_px: f64,
    /// Every segment's head decided with agreeing cues.
    pub head_certain: bool,
    /// Head and tail: each segment's cues, votes and verdict.
    pub head: Vec<SegmentVotes>,
    /// Why tracking could not follow the body, where it could not: the stage, the cause, what to try.
    pub problem: Option<String>,
    /// The problem makes the tracks unfit to measure from (a marker that is not one): the run
    /// is rejected, not fitted.
    pub unusable: bool,
    pub outputs: Vec<PathBuf>,
    /// Seconds building the background, polarity and threshold from the samples.
    pub setup_s: f64,
    /// Seconds streaming the frames (decode, segmentation, mid-lines, outputs).
    pub track_s: f64,
}

/// How many frames to sample for the background.
pub const BACKGROUND_SAMPLES: usize = 31;

/// One frame's result, waiting to be written.
pub struct Tracked {
    pub index: usize,
    pub t_s: f64,
    pub line: Option<Midline>,
    pub flags: Flags,
    centroid: Option<(f64, f64)>,
    /// Taper cue of the frame's line, while head and tail are being settled.
    taper: Option<f64>,
    /// How sure each station is, 0–1, in the line's order: the body's contrast there over the
    /// segmentation's threshold (a faint tail's stations fall below 1 as it fades).
    station_quality: Vec<f64>,
    image: Option<Gray>,
}

impl Tracked {
    /// A copy without the frame's image (the image is not copied).
    fn without_image(&self) -> Tracked {
        Tracked {
            index: self.index,
            t_s: self.t_s,
            line: self.line.clone(),
            flags: self.flags,
            centroid: self.centroid,
            taper: self.taper,
            station_quality: self.station_quality.clone(),
            image: None,
        }
    }
}

/// Output writers of one run (CSV streamed to a temporary file in the lines' as-tracked
/// orientation, turned head first and renamed when the run is complete).
struct Sink {
    csv: csv::Writer<std::io::BufWriter<tempfile::NamedTempFile>>,
    path: PathBuf,
    video: Option<opencv::videoio::VideoWriter>,
    overlay_dir: PathBuf,
    overlay_at: Vec<usize>,
    /// The overlay frames, drawn once head and tail are decided, with their line's segment.
    overlays: Vec<(Tracked, Option<u32>)>,
    mm_per_px: f64,
    stations: usize,
    written: Vec<PathBuf>,
}

impl Sink {
    fn row(&mut self, t: Tracked, segment: Option<u32>) -> Result<(), TrackError> {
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
    fn draw_overlays(&mut self, verdicts: &[SegmentVotes]) -> Result<(), TrackError> {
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
            let mut buf = opencv::core::Vector::<u8>::new();
            opencv::imgcodecs::imencode(".png", &drawn, &mut buf, &opencv::core::Vector::new())
                .map_err(TrackError::opencv("encoding an overlay frame"))?;
            sandswim_core::atomic_file::write_bytes_atomic(&path, buf.as_slice())?;
            self.written.push(path);
        }
        Ok(())
    }
}

/// Frames spread evenly over a run for its background (one pass over the run).
pub fn background_samples(folder: &RunFolder, calibration: Option<&Calibration>) -> Result<Vec<Frame>, TrackError> {
    let n = folder.open_source()?.len_hint().unwrap_or(0);
    let stride = (n / BACKGROUND_SAMPLES).max(1);
    let mut out: Vec<Frame> = folder.frames(calibration)?.enumerate().filter(|(i, _)| i % stride == 0).map(|(_, f)| f).collect();
    // Unknown length: thin to the wanted count.
    if out.len() > 2 * BACKGROUND_SAMPLES {
        let keep = crate::background::sample_indices(out.len(), BACKGROUND_SAMPLES);
        out = keep.into_iter().map(|i| out[i].clone()).collect();
    }
    Ok(out)
}

/// The run's segmenter from its sampled frames, with the background `run.toml` asks for (the
/// empty field's image read, and undistorted as the frames are, where it names one).
pub fn segmenter_for(folder: &RunFolder, calibration: Option<&Calibration>, grays: &[Gray]) -> Result<Segmenter, TrackError> {
    let empty = match &folder.config.background {
        sandswim_ingest::run_config::BackgroundChoice::File(path) => {
            let (w, h, pixels) = sandswim_ingest::image_sequence::decode_image_file(path)
                .map_err(|e| TrackError::table(path, format!("background: {e} (expected an image of the empty field)")))?;
            let mut frame = Frame { index: 0, t_s: 0.0, width: w, height: h, pixels };
            if let Some(c) = calibration {
                c.undistort(&mut frame).map_err(|e| TrackError::table(path, format!("background: {e}")))?;
            }
            Some(Gray::from_frame(&frame))
        }
        _ => None,
    };
    Segmenter::from_samples(grays, folder.config.polarity, folder.config.view, &folder.config.background, empty.as_ref()).map_err(
        |e| match (&folder.config.background, e) {
            (sandswim_ingest::run_config::BackgroundChoice::File(p), TrackError::Segmentation(e)) => {
                TrackError::Segmentation(format!("{e} ({})", p.display()))
            }
            (_, e) => e,
        },
    )
}

/// Tracks one run: `samples` are frames spread over it (for the background; `process` gathers
/// them while it checks the run's frames), `out` the run's output folder.
pub fn track_run(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    mm_per_px: f64,
    samples: &[Frame],
    out: &Path,
    opts: &TrackOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<TrackSummary, TrackError> {
    let setup = std::time::Instant::now();
    let grays: Vec<Gray> = samples.iter().map(Gray::from_frame).collect();
    let segmenter = segmenter_for(folder, calibration, &grays)?;
    let (method, method_why) = match opts.method {
        Method::Auto => crate::method_choice::choose(&segmenter, &grays, opts.stations),
        m => (m, "--method".to_string()),
    };
    let opts = &TrackOptions { method, ..opts.clone() };
    let setup_s = setup.elapsed().as_secs_f64();
    tracing::info!(
        run = %folder.dir.display(),
        method = method.name(),
        why = %method_why,
        polarity = %segmenter.polarity_note,
        threshold = segmenter.threshold,
        "tracking set up in {setup_s:.2} s"
    );
    let streaming = std::time::Instant::now();
    let mut summary = TrackSummary {
        setup_s,
        method: opts.method.name().into(),
        method_why,
        polarity: segmenter.polarity_note.clone(),
        polarity_evidence: segmenter.polarity.clone(),
        background: segmenter.plan.clone(),
        threshold: segmenter.threshold,
        low_threshold: segmenter.low_threshold,
        noise_sigma: segmenter.noise_sigma,
        contrast: segmenter.peak,
        ..Default::default()
    };
    std::fs::create_dir_all(out).map_err(|e| TrackError::io(out, e))?;
    let marker_names = marker_names(folder);
    if folder.config.view == View::Overhead || !marker_names.is_empty() && folder.config.view != View::XrayDorsal {
        return track_markers(folder, calibration, mm_per_px, &segmenter, &marker_names, out, summary, tick);
    }
    summary.mode = "midline".into();
    let n_hint = folder.open_source().ok().and_then(|s| s.len_hint());
    let overlay_at: Vec<usize> = match n_hint {
        Some(n) if opts.overlay_frames > 0 => {
            (0..opts.overlay_frames).map(|i| (i * n.saturating_sub(1)) / (opts.overlay_frames - 1).max(1)).collect()
        }
        _ => (0..opts.overlay_frames).map(|i| i * 50).collect(),
    };
    let overlay_dir = out.join("overlay");
    if opts.overlay_frames > 0 {
        std::fs::create_dir_all(&overlay_dir).map_err(|e| TrackError::io(&overlay_dir, e))?;
    }
    let csv_path = out.join("midlines.csv");
    let tmp = tempfile::Builder::new().prefix(".partial-").tempfile_in(out).map_err(|e| TrackError::io(out, e))?;
    let mut csv = csv::Writer::from_writer(std::io::BufWriter::new(tmp));
    csv.write_record(["frame", "t_s", "station", "s_mm", "x_px", "y_px", "x_mm", "y_mm", "quality", "flags"])
        .map_err(|e| TrackError::table(&csv_path, e))?;
    let video = if opts.overlay_video {
        let p = out.join("overlay.avi");
        let fourcc = opencv::videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').map_err(TrackError::opencv("opening the overlay video"))?;
        let size = opencv::core::Size::new(segmenter.w as i32, segmenter.h as i32);
        Some(
            opencv::videoio::VideoWriter::new_with_backend(
                p.to_str().unwrap_or("overlay.avi"),
                opencv::videoio::CAP_FFMPEG,
                fourcc,
                folder.config.fps.min(60.0),
                size,
                true,
            )
            .map_err(TrackError::opencv("opening the overlay video"))?,
        )
    } else {
        None
    };
    let mut sink = Sink {
        csv,
        path: csv_path.clone(),
        video,
        overlay_dir,
        overlay_at: overlay_at.clone(),
        overlays: Vec::new(),
        mm_per_px,
        stations: opts.stations,
        written: Vec::new(),
    };

    let (w, h) = (segmenter.w, segmenter.h);
    let sagittal = folder.config.view == View::XraySagittal;
    let mut frames = folder.frames(calibration)?;
    // Frames are tracked in batches: with several threads, each chunk of a batch by its own
    // follower (continuity within the chunk, stitched to the last chunk's orientation after);
    // with one, a single follower keeps continuity throughout. Memory: two batches of frames.
    // With several threads a batch holds one chunk more than there are threads: while the
    // chunks are tracked, one thread also decodes the next batch and writes out the last one,
    // and the extra chunk keeps the other threads busy meanwhile.
    let threads = rayon::current_num_threads();
    const CHUNK: usize = 64;
    let batch_len = if threads > 1 { (threads + 1) * CHUNK } else { CHUNK };
    let mut single = Follower::new(&segmenter, opts, sagittal, &overlay_at);
    // Reads the next batch of frames (the frames of the right size), counting them.
    let read_batch = |frames: &mut sandswim_ingest::run_folder::RunFrames, count: &mut usize| -> Vec<Frame> {
        let mut batch = Vec::with_capacity(batch_len);
        for frame in frames.by_ref() {
            tick();
            *count += 1;
            if frame.width as usize == w && frame.height as usize == h {
                batch.push(frame);
            }
            if batch.len() == batch_len {
                break;
            }
        }
        batch
    };
    let mut emitter = Emitter {
        last_line: None,
        gap: 0,
        all_lengths: Vec::new(),
        cues: Vec::new(),
        line_segments: Vec::new(),
        links: Vec::new(),
        segment: 0,
        sink: &mut sink,
    };
    let mut read = 0usize;
    let mut batch = read_batch(&mut frames, &mut read);
    let mut done: Option<Vec<Vec<Tracked>>> = None;
    while !batch.is_empty() {
        let (chunks, (next, emitted)) = if threads > 1 {
            use rayon::prelude::*;
            rayon::join(
                || {
                    batch
                        .par_chunks(CHUNK)
                        .enumerate()
                        .map(|(ci, c)| {
                            let mut f = Follower::new(&segmenter, opts, sagittal, &overlay_at);
                            c.iter().enumerate().map(|(i, fr)| f.step(fr, (ci * CHUNK + i).checked_sub(1).map(|j| &batch[j]))).collect()
                        })
                        .collect()
                },
                || {
                    let emitted = done.take().map_or(Ok(()), |d| emitter.take(d));
                    (read_batch(&mut frames, &mut read), emitted)
                },
            )
        } else {
            let tracked: Vec<Vec<Tracked>> =
                vec![batch.iter().enumerate().map(|(i, fr)| single.step(fr, i.checked_sub(1).map(|j| &batch[j]))).collect()];
            emitter.take(tracked)?;
            (Vec::new(), (read_batch(&mut frames, &mut read), Ok(())))
        };
        emitted?;
        if !chunks.is_empty() {
            done = Some(chunks);
        }
        batch = next;
    }
    if let Some(d) = done.take() {
        emitter.take(d)?;
    }
    let segments = if emitter.line_segments.is_empty() { 0 } else { emitter.segment + 1 };
    let Emitter { all_lengths, cues, line_segments, links, .. } = emitter;
    summary.frames = read;
    summary.median_length_px = median(&all_lengths);
    // Head and tail, once for the run: each segment's verdict from all its frames.
    let verdicts = crate::head_identity::decide(&cues, &links, segments);
    summary.head_certain = !verdicts.is_empty() && verdicts.iter().all(|v| v.certain);
    sink.draw_overlays(&verdicts)?;
    // Close the outputs: the CSV, turned head first, appears under its name only now.
    let Sink { csv, path, video, written, .. } = sink;
    let tmp =
        csv.into_inner().map_err(|e| TrackError::table(&csv_path, e))?.into_inner().map_err(|e| TrackError::table(&csv_path, e.error()))?;
    let oriented = orient_rows(tmp.path(), out, &line_segments, &verdicts, &mut summary)?;
    summary.head = verdicts;
    sandswim_core::atomic_file::publish(oriented, &path)?;
    if let Some(mut v) = video {
        use opencv::prelude::*;
        v.release().map_err(TrackError::opencv("closing the overlay video"))?;
        summary.outputs.push(out.join("overlay.avi"));
    }
    summary.outputs.push(path);
    summary.outputs.extend(written);
    summary.problem = diagnose(&mut summary, &segmenter);
    summary.track_s = streaming.elapsed().as_secs_f64();
    Ok(summary)
}

/// Writes tracked frames out in order, each line turned to continue the last good one (chunks
/// start afresh), and gathers what decides head and tail: each usable line's cues, and the
/// segments continuity links (a new one where a line could continue the last either way round).
struct Emitter<'s> {
    last_line: Option<Midline>,
    /// Frames since the last usable line.
    gap: usize,
    all_lengths: Vec<f64>,
    cues: Vec<FrameCue>,
    /// The segment of every frame with a line, in order.
    line_segments: Vec<u32>,
    /// Between segment s and s + 1: 1 weakly linked, 0 not (see [`continue_line`]).
    links: Vec<i8>,
    segment: usize,
    sink: &'s mut Sink,
}

impl Emitter<'_> {
    /// Emits a batch's chunks.
    fn take(&mut self, chunks: Vec<Vec<Tracked>>) -> Result<(), TrackError> {
        for chunk in chunks {
            for mut t in chunk {
                let mut segment = None;
                if let Some(line) = t.line.take() {
                    let line = match &self.last_line {
                        Some(last) => {
                            let (line, link, reversed) = continue_line(line, last, self.gap);
                            if reversed {
                                t.station_quality.reverse();
                            }
                            if link != Link::Sure {
                                self.segment += 1;
                                self.links.push((link == Link::Weak) as i8);
                            }
                            line
                        }
                        None => line,
                    };
                    segment = Some(self.segment as u32);
                    self.line_segments.push(self.segment as u32);
                    self.all_lengths.push(line.length());
                    if t.flags.usable() {
                        let c = t.centroid.map(|c| [c.0, c.1]).unwrap_or_else(|| centre(&line.points));
                        self.cues.push(FrameCue::of(&line.points, c, t.taper, self.segment));
                        self.last_line = Some(line.clone());
                        self.gap = 0;
                    }
                    t.line = Some(line);
                }
                if (segment.is_none() || !t.flags.usable()) && !t.flags.contains(Flags::DUPLICATE) {
                    self.gap += 1;
                }
                self.sink.row(t, segment)?;
            }
        }
        Ok(())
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

/// How surely a line continues the last good one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Link {
    /// One way round matches far better.
    Sure,
    /// Better one way, not by much: a new segment, weakly linked.
    Weak,
    /// Either way round (or after a long gap): a new segment, unlinked.
    None,
}

/// `line` turned to continue `last` (station by station the nearer way round), and how surely:
/// sure where the other way is over four times as far (in summed squared distance), weak to
/// 1.7 times; unlinked otherwise or after more than 50 frames without a usable line.
fn continue_line(line: Midline, last: &Midline, gap: usize) -> (Midline, Link, bool) {
    let d = |l: &Midline| l.points.iter().zip(&last.points).map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sum::<f64>();
    let r = line.reversed();
    let (dl, dr) = (d(&line), d(&r));
    let reversed = dr < dl;
    let (best, near, far) = if reversed { (r, dr, dl) } else { (line, dl, dr) };
    let link = if gap > 50 {
        Link::None
    } else if near * 4.0 < far {
        Link::Sure
    } else if near * 1.7 < far {
        Link::Weak
    } else {
        Link::None
    };
    (best, link, reversed)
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

fn centre(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len().max(1) as f64;
    [p.iter().map(|q| q[0]).sum::<f64>() / n, p.iter().map(|q| q[1]).sum::<f64>() / n]
}

/// Rewrites the as-tracked rows at `tmp` head first: the frames of a segment whose verdict
/// flips have their stations' coordinates reversed, those of an uncertain one the
/// `head-uncertain` flag; counts the frames into `summary`. Returns the new file (in `out`).
fn orient_rows(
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

struct Follower<'a> {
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
    fn new(segmenter: &'a Segmenter, opts: &TrackOptions, sagittal: bool, overlay_at: &'a [usize]) -> Follower<'a> {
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
    fn step(&mut self, frame: &Frame, before: Option<&Frame>) -> Tracked {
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

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    s[s.len() / 2]
}

/// Why the body was lost, at which stage, and what to try.
fn diagnose(s: &mut TrackSummary, seg: &Segmenter) -> Option<String> {
    if s.frames == 0 {
        return Some("no frames reached tracking".into());
    }
    if s.frames_tracked > 0 && s.frames_cut == s.frames_tracked {
        // Every tracked line runs out of the frame: lengths, λ and ξ would all come out short.
        s.unusable = true;
        return Some(format!(
            "the animal never fully appears: its body runs out of the frame's border or the field's edge in every one of \
            the {} frames tracked; use a recording where it is whole in view for part of the run",
            s.frames_tracked
        ));
    }
    if s.frames_tracked * 2 >= s.frames {
        return None;
    }
    let c = |k: &str| s.flag_counts.get(k).copied().unwrap_or(0);
    let n = s.frames;
    let hint = if c("no-body") * 2 > n && seg.peak <= 1e-3 && seg.noise_sigma <= 1e-3 {
        format!(
            "segmentation: the frames hold no image — every sampled pixel is the same grey level ({:.0}): a black or blank video, or \
            the camera's cap on",
            seg.background.data.first().copied().unwrap_or(0.0)
        )
    } else if c("no-body") * 2 > n {
        format!(
            "segmentation: no body above the threshold {:.1} (noise σ {:.1}, contrast {:.1} grey levels) in {} of {n} frames; polarity {}. \
                Try polarity = \"{}\" in run.toml, or check the animal is in view",
            seg.threshold,
            seg.noise_sigma,
            seg.peak,
            c("no-body"),
            seg.polarity_note,
            if seg.sign > 0.0 { "dark-on-light" } else { "light-on-dark" }
        )
    } else if c("several-bodies") * 2 > n {
        format!("body selection: several bodies of similar size in {} of {n} frames; crop or mask the others", c("several-bodies"))
    } else if c("midline-failed") * 2 > n {
        format!("mid-line: the {} method failed on {} of {n} frames; try another method (--method)", s.method, c("midline-failed"))
    } else if c("length-jump") * 2 > n && c("at-edge") * 2 > n {
        format!(
            "segmentation: the body touches the frame's border or the field of view's edge in {} of {n} frames and its mid-line is cut \
            short or broken (over 15 % off its usual length) in {}; use start_s/end_s to keep the window where it is in view",
            c("at-edge"),
            c("length-jump")
        )
    } else if c("length-jump") * 2 > n {
        format!(
            "mid-line: its length jumps by over 15 % in {} of {n} frames (a broken or merged mask{}); try another method or threshold",
            c("length-jump"),
            if c("low-contrast") * 2 > n {
                format!(", at a contrast of {:.1} grey levels, under 6 noise σ ({:.1})", seg.peak, seg.noise_sigma)
            } else {
                String::new()
            }
        )
    } else if c("head-uncertain") * 2 > n {
        "head and tail: the cues (wave, motion, taper) disagree or are missing in most frames (see `head` in tracking.json)".to_string()
    } else {
        format!("only {} of {n} frames tracked without flags ({:?})", s.frames_tracked, s.flag_counts)
    };
    Some(hint)
}

fn marker_names(folder: &RunFolder) -> Vec<String> {
    match &folder.config.markers {
        Some(toml::Value::Array(a)) => a.iter().filter_map(|v| v.as_str().map(str::to_owned)).collect(),
        Some(toml::Value::Integer(n)) => (0..*n).map(|i| format!("m{i}")).collect(),
        _ => Vec::new(),
    }
}

#[allow(clippy::too_many_arguments)]
fn track_markers(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    mm_per_px: f64,
    seg: &Segmenter,
    names: &[String],
    out: &Path,
    mut summary: TrackSummary,
    tick: &(dyn Fn() + Sync),
) -> Result<TrackSummary, TrackError> {
    summary.mode = "markers".into();
    summary.method = "markers".into();
    let names: Vec<String> = if names.is_empty() { vec!["head".into(), "tail".into()] } else { names.to_vec() };
    let n = names.len();
    let mut rows: Vec<MarkerRow> = Vec::new();
    let mut prev: Vec<Option<[f64; 2]>> = vec![None; n];
    let mut frames = folder.frames(calibration)?;
    for frame in frames.by_ref() {
        tick();
        summary.frames += 1;
        let g = Gray::from_frame(&frame);
        let hits = find_markers(seg, &g, 2 * n + 2);
        let got = associate(&prev, &hits[..hits.len().min(n + 2)]);
        for (p, g) in prev.iter_mut().zip(&got) {
            if g.is_some() {
                *p = *g;
            }
        }
        rows.push((frame.index, frame.t_s, got));
    }
    // Names by motion: the marker that leads along the net displacement is the first name.
    let first_full = rows.iter().find(|r| r.2.iter().all(|p| p.is_some()));
    let last_full = rows.iter().rev().find(|r| r.2.iter().all(|p| p.is_some()));
    let mut order: Vec<usize> = (0..n).collect();
    if let (Some(a), Some(b)) = (first_full, last_full) {
        let centre = |r: &Vec<Option<[f64; 2]>>| {
            let m = r.len() as f64;
            [r.iter().map(|p| p.unwrap()[0]).sum::<f64>() / m, r.iter().map(|p| p.unwrap()[1]).sum::<f64>() / m]
        };
        let (ca, cb) = (centre(&a.2), centre(&b.2));
        let d = [cb[0] - ca[0], cb[1] - ca[1]];
        let lead = |i: usize| (a.2[i].unwrap()[0] - ca[0]) * d[0] + (a.2[i].unwrap()[1] - ca[1]) * d[1];
        order.sort_by(|&i, &j| lead(j).total_cmp(&lead(i)));
        summary.head_certain = (d[0] * d[0] + d[1] * d[1]).sqrt() > 2.0;
    }
    let path = out.join("markers.csv");
    let mut tracked = 0;
    let mut gaps = 0;
    write_atomic(&path, |w| {
        let mut w = csv::Writer::from_writer(w);
        w.write_record(["frame", "t_s", "name", "x_px", "y_px", "x_mm", "y_mm", "flags"])?;
        for (index, t, got) in &rows {
            let mut all = true;
            for (slot, &i) in order.iter().enumerate() {
                let (index, t, name) = (index.to_string(), format!("{t:.6}"), names[slot].as_str());
                match got[i] {
                    Some(p) => {
                        let (x, y) = (format!("{:.4}", p[0]), format!("{:.4}", p[1]));
                        let (x_mm, y_mm) = (format!("{:.5}", p[0] * mm_per_px), format!("{:.5}", p[1] * mm_per_px));
                        w.write_record([index.as_str(), &t, name, &x, &y, &x_mm, &y_mm, ""])?
                    }
                    None => {
                        all = false;
                        gaps += 1;
                        w.write_record([index.as_str(), &t, name, "", "", "", "", "missing"])?
                    }
                }
            }
            tracked += all as usize;
        }
        w.flush()
    })?;
    summary.frames_tracked = tracked;
    if gaps > 0 {
        summary.flag_counts.insert("missing-marker".into(), gaps);
    }
    summary.outputs.push(path);
    if tracked * 2 < summary.frames {
        summary.problem = Some(format!(
            "markers: all {n} markers found in only {tracked} of {} frames (threshold {:.1}, contrast {:.1}); check the markers are in \
                view and brighter than the surface",
            summary.frames, seg.threshold, seg.peak
        ));
    } else if let Some((i, still, moving)) = still_marker(&rows) {
        summary.unusable = true;
        let name = &names[order.iter().position(|&o| o == i).unwrap_or(0)];
        summary.problem = Some(format!(
            "markers: `{name}` stood still in {still} of the {moving} frames in which another marker moved: markers on one body travel \
                together, so it is not one of them (a still blob taken for a marker that left the view?); check the body stays in view"
        ));
    }
    Ok(summary)
}

/// One frame of marker positions: frame index, time (s), each marker where found.
type MarkerRow = (usize, f64, Vec<Option<[f64; 2]>>);

/// A marker that stands still while another moves, in over half the frames where one moves
/// (over a pixel since the frame before, the still one under a fifth of that): markers on one
/// body travel together, so such a track is something else — a still blob taken for a marker
/// that left the view. Its index, the frames it stood still and those where one moved.
fn still_marker(rows: &[MarkerRow]) -> Option<(usize, usize, usize)> {
    let n = rows.first()?.2.len();
    let (mut still, mut moving) = (vec![0usize; n], 0usize);
    for w in rows.windows(2) {
        let step: Vec<Option<f64>> = (0..n)
            .map(|i| match (w[0].2[i], w[1].2[i]) {
                (Some(a), Some(b)) => Some((b[0] - a[0]).hypot(b[1] - a[1])),
                _ => None,
            })
            .collect();
        let fastest = step.iter().flatten().cloned().fold(0.0, f64::max);
        if fastest <= 1.0 {
            continue;
        }
        moving += 1;
        for (i, d) in step.iter().enumerate() {
            if d.is_some_and(|d| d < 0.2 * fastest) {
                still[i] += 1;
            }
        }
    }
    let (i, &most) = still.iter().enumerate().max_by_key(|(_, &c)| c)?;
    (n > 1 && moving >= 10 && most * 2 > moving).then_some((i, most, moving))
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
fn draw_overlay_marked(img: &Gray, t: &Tracked, seg: Option<&crate::segmentation::Segmentation>, head_known: bool) -> opencv::core::Mat {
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
        "{}: background {} ({}); polarity {}; threshold {:.1} grey levels (noise σ {:.2}, body contrast {:.1}); method {} ({})\n",
        folder.dir.display(),
        seg.plan.kind,
        seg.plan.why,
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
        let mut buf = opencv::core::Vector::<u8>::new();
        opencv::imgcodecs::imencode(".png", &drawn, &mut buf, &opencv::core::Vector::new())
            .map_err(TrackError::opencv("encoding an overlay frame"))?;
        sandswim_core::atomic_file::write_bytes_atomic(&out.join(format!("frame_{:06}.png", f.index)), buf.as_slice())?;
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

/// Whether a body found in `roi` touches one of its sides that is not the frame's own border.
fn cut_by(body: &crate::components::Component, roi: Rect, w: usize, h: usize) -> bool {
    (body.x0 == roi.x0 && roi.x0 > 0)
        || (body.y0 == roi.y0 && roi.y0 > 0)
        || (body.x1 + 1 == roi.x1 && roi.x1 < w)
        || (body.y1 + 1 == roi.y1 && roi.y1 < h)
}

#[cfg(test)]
mod tests {
    use super::still_marker;

    /// Two masts on one body travel together; a still blob beside a moving mast is found, and
    /// so is the marker it stood in for, whichever slot it has.
    #[test]
    fn a_still_blob_is_not_a_marker() {
        let rows = |still_tail: bool| -> Vec<super::MarkerRow> {
            (0..40)
                .map(|k| {
                    let x = 100.0 + 2.0 * k as f64;
                    let sway = 3.0 * (0.3 * k as f64).sin();
                    let tail = if still_tail { [60.0, 40.0] } else { [x - 80.0, 50.0 - sway] };
                    (k, k as f64 * 0.01, vec![Some(tail), Some([x, 50.0 + sway])])
                })
                .collect()
        };
        assert_eq!(still_marker(&rows(false)), None);
        let (i, still, moving) = still_marker(&rows(true)).unwrap();
        assert_eq!((i, still, moving), (0, 39, 39));
        // A body at rest: nothing moves, nothing is judged.
        let rest: Vec<_> = (0..40).map(|k| (k, k as f64, vec![Some([10.0, 10.0]), Some([50.0, 10.0])])).collect();
        assert_eq!(still_marker(&rest), None);
    }
}
