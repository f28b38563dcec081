//! The run-level driver: segment every frame, extract its mid-line, keep head and tail, flag
//! what cannot be trusted, and stream `midlines.csv` (or `markers.csv` for marker-only runs)
//! — memory bounded by the frames buffered to settle orientation, not by the video's length.

use crate::flags::Flags;
use crate::gray::{Gray, Rect};
use crate::head_tail::{align, decide, taper_score};
use crate::markers::{associate, find_markers};
use crate::midline::{Method, Midline, MidlineExtractor};
use crate::segmentation::{Continuity, Segmenter};
use sandswim_ingest::atomic_file::write_atomic;
use sandswim_ingest::{Calibration, Frame, RunFolder, View};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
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
        TrackOptions { method: Method::Model, stations: 41, overlay_frames: 6, overlay_video: false }
    }
}

/// What tracking found, for `summary.csv` and `tracking.json`.
#[derive(Clone, Debug, Serialize, Default)]
pub struct TrackSummary {
    pub method: String,
    pub mode: String,
    pub frames: usize,
    /// Frames whose mid-line (or every marker) is usable for fits.
    pub frames_tracked: usize,
    pub flag_counts: BTreeMap<String, usize>,
    pub polarity: String,
    pub threshold: f32,
    pub noise_sigma: f32,
    pub contrast: f32,
    pub median_length_px: f64,
    pub head_certain: bool,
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
/// Frames buffered before head and tail are settled: at least the first, and up to the second
/// while neither the taper nor the motion has told them apart (a slow swimmer — the robot at
/// 100 fps moves under 0.05 body lengths in 32 frames).
const ORIENTATION_FRAMES: usize = 32;
const ORIENTATION_MAX_FRAMES: usize = 256;

/// One frame's result, waiting to be written.
pub struct Tracked {
    pub index: usize,
    pub t_s: f64,
    pub line: Option<Midline>,
    pub flags: Flags,
    centroid: Option<(f64, f64)>,
    /// Taper cue of the frame's line, while head and tail are being settled.
    taper: Option<f64>,
    image: Option<Gray>,
}

/// Output writers of one run (CSV streamed to a temporary file, renamed when complete).
struct Sink {
    csv: csv::Writer<std::io::BufWriter<tempfile::NamedTempFile>>,
    path: PathBuf,
    video: Option<opencv::videoio::VideoWriter>,
    overlay_dir: PathBuf,
    overlay_at: Vec<usize>,
    mm_per_px: f64,
    stations: usize,
    written: Vec<PathBuf>,
}

impl Sink {
    fn row(&mut self, t: &Tracked) -> Result<(), String> {
        let k = self.stations;
        let flags = t.flags.names();
        let err = |e: csv::Error| e.to_string();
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
                            format!("{:.4}", l.quality),
                            flags.clone(),
                        ])
                        .map_err(err)?;
                }
            }
            None => {
                for i in 0..k {
                    self.csv.write_record(&[t.index.to_string(), format!("{:.6}", t.t_s), i.to_string(), String::new(), String::new(), String::new(), String::new(), String::new(), "0".into(), flags.clone()]).map_err(err)?;
                }
            }
        }
        if let Some(img) = &t.image {
            let drawn = crate::track::draw_overlay(img, t);
            if self.overlay_at.contains(&t.index) {
                let path = self.overlay_dir.join(format!("frame_{:06}.png", t.index));
                let mut buf = opencv::core::Vector::<u8>::new();
                opencv::imgcodecs::imencode(".png", &drawn, &mut buf, &opencv::core::Vector::new()).map_err(|e| e.message)?;
                sandswim_ingest::atomic_file::write_bytes_atomic(&path, buf.as_slice()).map_err(|e| e.to_string())?;
                self.written.push(path);
            }
            if let Some(v) = &mut self.video {
                use opencv::prelude::*;
                v.write(&drawn).map_err(|e| e.message)?;
            }
        }
        Ok(())
    }
}

/// Frames spread evenly over a run for its background (one pass over the run).
pub fn background_samples(folder: &RunFolder, calibration: Option<&Calibration>) -> Result<Vec<Frame>, String> {
    let n = folder.open_source().map_err(|e| e.to_string())?.len_hint().unwrap_or(0);
    let stride = (n / BACKGROUND_SAMPLES).max(1);
    let mut out: Vec<Frame> = folder.frames(calibration).map_err(|e| e.to_string())?.enumerate().filter(|(i, _)| i % stride == 0).map(|(_, f)| f).collect();
    // Unknown length: thin to the wanted count.
    if out.len() > 2 * BACKGROUND_SAMPLES {
        let keep = crate::background::sample_indices(out.len(), BACKGROUND_SAMPLES);
        out = keep.into_iter().map(|i| out[i].clone()).collect();
    }
    Ok(out)
}

/// Tracks one run: `samples` are frames spread over it (for the background; `process` gathers
/// them while it checks the run's frames), `out` the run's output folder.
pub fn track_run(folder: &RunFolder, calibration: Option<&Calibration>, mm_per_px: f64, samples: &[Frame], out: &Path, opts: &TrackOptions, tick: &(dyn Fn() + Sync)) -> Result<TrackSummary, String> {
    let setup = std::time::Instant::now();
    let grays: Vec<Gray> = samples.iter().map(Gray::from_frame).collect();
    let segmenter = Segmenter::from_samples(&grays, folder.config.polarity, folder.config.view)?;
    let setup_s = setup.elapsed().as_secs_f64();
    let streaming = std::time::Instant::now();
    let mut summary = TrackSummary {
        setup_s,
        method: opts.method.name().into(),
        polarity: segmenter.polarity_note.clone(),
        threshold: segmenter.threshold,
        noise_sigma: segmenter.noise_sigma,
        contrast: segmenter.peak,
        ..Default::default()
    };
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let marker_names = marker_names(folder);
    if folder.config.view == View::Overhead || !marker_names.is_empty() && folder.config.view != View::XrayDorsal {
        return track_markers(folder, calibration, mm_per_px, &segmenter, &marker_names, out, summary, tick);
    }
    summary.mode = "midline".into();
    let n_hint = folder.open_source().ok().and_then(|s| s.len_hint());
    let overlay_at: Vec<usize> = match n_hint {
        Some(n) if opts.overlay_frames > 0 => (0..opts.overlay_frames).map(|i| (i * n.saturating_sub(1)) / (opts.overlay_frames - 1).max(1)).collect(),
        _ => (0..opts.overlay_frames).map(|i| i * 50).collect(),
    };
    let overlay_dir = out.join("overlay");
    if opts.overlay_frames > 0 {
        std::fs::create_dir_all(&overlay_dir).map_err(|e| format!("{}: {e}", overlay_dir.display()))?;
    }
    let csv_path = out.join("midlines.csv");
    let tmp = tempfile::Builder::new().prefix(".partial-").tempfile_in(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut csv = csv::Writer::from_writer(std::io::BufWriter::new(tmp));
    csv.write_record(["frame", "t_s", "station", "s_mm", "x_px", "y_px", "x_mm", "y_mm", "quality", "flags"]).map_err(|e| e.to_string())?;
    let video = if opts.overlay_video {
        let p = out.join("overlay.avi");
        let fourcc = opencv::videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').map_err(|e| e.message)?;
        let size = opencv::core::Size::new(segmenter.w as i32, segmenter.h as i32);
        Some(opencv::videoio::VideoWriter::new_with_backend(p.to_str().unwrap_or("overlay.avi"), opencv::videoio::CAP_FFMPEG, fourcc, folder.config.fps.min(60.0), size, true).map_err(|e| e.message)?)
    } else {
        None
    };
    let mut sink = Sink { csv, path: csv_path.clone(), video, overlay_dir, overlay_at: overlay_at.clone(), mm_per_px, stations: opts.stations, written: Vec::new() };

    let (w, h) = (segmenter.w, segmenter.h);
    let sagittal = folder.config.view == View::XraySagittal;
    let mut frames = folder.frames(calibration).map_err(|e| e.to_string())?;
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
    let mut emitter = Emitter { pending: Vec::new(), decided: None, last_line: None, all_lengths: Vec::new(), summary: &mut summary, sink: &mut sink };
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
                        .map(|c| {
                            let mut f = Follower::new(&segmenter, opts, sagittal, &overlay_at);
                            c.iter().map(|fr| f.step(fr)).collect()
                        })
                        .collect()
                },
                || {
                    let emitted = done.take().map(|d| emitter.take(d)).transpose();
                    (read_batch(&mut frames, &mut read), emitted)
                },
            )
        } else {
            let tracked: Vec<Vec<Tracked>> = vec![batch.iter().map(|fr| single.step(fr)).collect()];
            if emitter.take(tracked)? {
                single.prev = single.prev.take().map(|p| p.reversed());
            }
            (Vec::new(), (read_batch(&mut frames, &mut read), Ok(None)))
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
    let all_lengths = emitter.finish()?;
    summary.frames = read;
    summary.median_length_px = median(&all_lengths);
    // Close the outputs: the CSV appears under its name only now.
    let Sink { csv, path, video, written, .. } = sink;
    let tmp = csv.into_inner().map_err(|e| e.to_string())?.into_inner().map_err(|e| e.to_string())?;
    sandswim_ingest::atomic_file::publish(tmp, &path).map_err(|e| e.to_string())?;
    if let Some(mut v) = video {
        use opencv::prelude::*;
        v.release().map_err(|e| e.message)?;
        summary.outputs.push(out.join("overlay.avi"));
    }
    summary.outputs.push(path);
    summary.outputs.extend(written);
    summary.problem = diagnose(&summary, &segmenter);
    summary.track_s = streaming.elapsed().as_secs_f64();
    Ok(summary)
}

/// Follows the body from frame to frame: region of interest, continuity, the last good line,
/// recent lengths.
/// Writes tracked frames out in order: each line turned to continue the last good one (chunks
/// start afresh), held back until head and tail are settled over the first frames.
struct Emitter<'s> {
    pending: Vec<Tracked>,
    decided: Option<bool>,
    last_line: Option<Midline>,
    all_lengths: Vec<f64>,
    summary: &'s mut TrackSummary,
    sink: &'s mut Sink,
}

impl Emitter<'_> {
    /// Emits a batch's chunks; true when head and tail were settled reversed just now.
    fn take(&mut self, chunks: Vec<Vec<Tracked>>) -> Result<bool, String> {
        let mut reversed_now = false;
        for chunk in chunks {
            for mut t in chunk {
                if let Some(last) = &self.last_line {
                    t.line = t.line.take().map(|l| align(l, last));
                }
                if let Some(l) = t.line.as_ref().filter(|_| t.flags.usable()) {
                    self.last_line = Some(l.clone());
                }
                match self.decided {
                    // Settled: continuity (each line aligned to the last) keeps the orientation.
                    Some(_) => emit(t, self.summary, self.sink, &mut self.all_lengths)?,
                    None => {
                        self.pending.push(t);
                        let lines = self.pending.iter().filter(|p| p.line.is_some()).count();
                        if lines >= ORIENTATION_MAX_FRAMES || (lines >= ORIENTATION_FRAMES && orientation(&self.pending).1) {
                            let reverse = settle(&mut self.pending, self.summary);
                            self.decided = Some(reverse);
                            if reverse {
                                reversed_now = true;
                                self.last_line = self.last_line.take().map(|p| p.reversed());
                            }
                            for t in self.pending.drain(..) {
                                emit(t, self.summary, self.sink, &mut self.all_lengths)?;
                            }
                        }
                    }
                }
            }
        }
        Ok(reversed_now)
    }

    /// Writes out what is still held back (a run too short to settle head and tail the usual
    /// way is settled on what it has); returns the lengths of the lines written.
    fn finish(mut self) -> Result<Vec<f64>, String> {
        if self.decided.is_none() {
            let _ = settle(&mut self.pending, self.summary);
            for t in self.pending.drain(..) {
                emit(t, self.summary, self.sink, &mut self.all_lengths)?;
            }
        }
        Ok(self.all_lengths)
    }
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
            lengths: Vec::new(),
            work: Gray::new(segmenter.w, segmenter.h),
        }
    }

    fn step(&mut self, frame: &Frame) -> Tracked {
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
                    // A line seeded by the last frame can lose a fast-moving tip: start afresh
                    // (the method's own seed) before calling the length a jump.
                    if med > 0.0 && (len / med - 1.0).abs() > 0.15 && self.prev.is_some() {
                        if let Some(fresh) = self.extractor.extract(&seg, self.segmenter.threshold, None, self.stations) {
                            let fresh = align(fresh, self.prev.as_ref().unwrap());
                            if (fresh.length() / med - 1.0).abs() < (len / med - 1.0).abs() {
                                *l = fresh;
                                len = l.length();
                            }
                        }
                    }
                    if med > 0.0 && (len / med - 1.0).abs() > 0.15 {
                        flags.insert(Flags::LENGTH_JUMP);
                    } else {
                        self.lengths.push(len);
                        if self.lengths.len() > 15 {
                            self.lengths.remove(0);
                        }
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
        Tracked { index: frame.index, t_s: frame.t_s, line, flags, centroid: seg.body.as_ref().map(|b| (b.cx, b.cy)), taper, image }
    }
}

/// Settles head and tail over the buffered frames: reverses them if needed, marks certainty.
fn settle(pending: &mut [Tracked], summary: &mut TrackSummary) -> bool {
    let (reverse, certain) = orientation(pending);
    summary.head_certain = certain;
    if reverse {
        for t in pending.iter_mut() {
            t.line = t.line.take().map(|l| l.reversed());
        }
    }
    reverse
}

/// Whether the buffered frames' lines run tail first, and whether that is certain: by their
/// taper and by the motion of the centroid along the line ([`crate::head_tail::decide`]).
fn orientation(pending: &[Tracked]) -> (bool, bool) {
    let taper: Vec<f64> = pending.iter().filter_map(|p| p.taper).collect();
    let with: Vec<&Tracked> = pending.iter().filter(|p| p.line.is_some() && p.centroid.is_some()).collect();
    let motion = match (with.first(), with.last()) {
        (Some(a), Some(b)) if with.len() >= 2 => {
            let (ca, cb) = (a.centroid.unwrap(), b.centroid.unwrap());
            let l = a.line.as_ref().unwrap();
            let head = l.points[0];
            let (dx, dy) = (cb.0 - ca.0, cb.1 - ca.1);
            let (hx, hy) = (head[0] - ca.0, head[1] - ca.1);
            let hl = (hx * hx + hy * hy).sqrt().max(1e-9);
            (dx * hx + dy * hy) / hl / l.length().max(1.0)
        }
        _ => 0.0,
    };
    decide(&taper, motion)
}

/// Writes a settled frame: its last flags, its counts, its rows.
fn emit(mut t: Tracked, summary: &mut TrackSummary, sink: &mut Sink, lengths: &mut Vec<f64>) -> Result<(), String> {
    if let Some(l) = &t.line {
        lengths.push(l.length());
    }
    finish_flags(&mut t, summary.head_certain);
    count(summary, &t);
    sink.row(&t)
}

fn finish_flags(t: &mut Tracked, head_certain: bool) {
    if !head_certain && t.line.is_some() {
        t.flags.insert(Flags::HEAD_UNCERTAIN);
    }
}

fn count(summary: &mut TrackSummary, t: &Tracked) {
    if t.line.is_some() && t.flags.usable() {
        summary.frames_tracked += 1;
    }
    for name in t.flags.names().split('|').filter(|s| !s.is_empty()) {
        *summary.flag_counts.entry(name.to_string()).or_default() += 1;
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
fn diagnose(s: &TrackSummary, seg: &Segmenter) -> Option<String> {
    if s.frames == 0 {
        return Some("no frames reached tracking".into());
    }
    if s.frames_tracked * 2 >= s.frames {
        return None;
    }
    let c = |k: &str| s.flag_counts.get(k).copied().unwrap_or(0);
    let n = s.frames;
    let hint = if c("no-body") * 2 > n {
        format!(
            "segmentation: no body above the threshold {:.1} (noise σ {:.1}, contrast {:.1} grey levels) in {} of {n} frames; polarity {}. Try polarity = \"{}\" in run.toml, or check the animal is in view",
            seg.threshold,
            seg.noise_sigma,
            seg.peak,
            c("no-body"),
            seg.polarity_note,
            if seg.sign > 0.0 { "dark-on-light" } else { "light-on-dark" }
        )
    } else if c("at-edge") * 2 > n {
        format!("segmentation: the body touches the field of view's edge or the frame border in {} of {n} frames; use start_s/end_s to keep the window where it is fully in view", c("at-edge"))
    } else if c("several-bodies") * 2 > n {
        format!("body selection: several bodies of similar size in {} of {n} frames; crop or mask the others", c("several-bodies"))
    } else if c("low-contrast") * 2 > n {
        format!("segmentation: contrast {:.1} is under 6 noise σ ({:.1}); the body is barely above the noise", seg.peak, seg.noise_sigma)
    } else if c("midline-failed") * 2 > n {
        format!("mid-line: the {} method failed on {} of {n} frames; try another method (--method)", s.method, c("midline-failed"))
    } else if c("length-jump") * 2 > n {
        format!("mid-line: its length jumps by over 15 % in {} of {n} frames (a broken or merged mask); try another method or threshold", c("length-jump"))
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
fn track_markers(folder: &RunFolder, calibration: Option<&Calibration>, mm_per_px: f64, seg: &Segmenter, names: &[String], out: &Path, mut summary: TrackSummary, tick: &(dyn Fn() + Sync)) -> Result<TrackSummary, String> {
    summary.mode = "markers".into();
    summary.method = "markers".into();
    let names: Vec<String> = if names.is_empty() { vec!["head".into(), "tail".into()] } else { names.to_vec() };
    let n = names.len();
    let mut rows: Vec<(usize, f64, Vec<Option<[f64; 2]>>)> = Vec::new();
    let mut prev: Vec<Option<[f64; 2]>> = vec![None; n];
    let mut frames = folder.frames(calibration).map_err(|e| e.to_string())?;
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
        writeln!(w, "frame,t_s,name,x_px,y_px,x_mm,y_mm,flags")?;
        for (index, t, got) in &rows {
            let mut all = true;
            for (slot, &i) in order.iter().enumerate() {
                match got[i] {
                    Some(p) => writeln!(w, "{index},{t:.6},{},{:.4},{:.4},{:.5},{:.5},", names[slot], p[0], p[1], p[0] * mm_per_px, p[1] * mm_per_px)?,
                    None => {
                        all = false;
                        gaps += 1;
                        writeln!(w, "{index},{t:.6},{},,,,,missing", names[slot])?
                    }
                }
            }
            tracked += all as usize;
        }
        Ok(())
    })
    .map_err(|e| e.to_string())?;
    summary.frames_tracked = tracked;
    if gaps > 0 {
        summary.flag_counts.insert("missing-marker".into(), gaps);
    }
    summary.outputs.push(path);
    if tracked * 2 < summary.frames {
        summary.problem = Some(format!(
            "markers: all {n} markers found in only {tracked} of {} frames (threshold {:.1}, contrast {:.1}); check the markers are in view and brighter than the surface",
            summary.frames, seg.threshold, seg.peak
        ));
    } else if let Some((i, still, moving)) = still_marker(&rows) {
        summary.unusable = true;
        let name = &names[order.iter().position(|&o| o == i).unwrap_or(0)];
        summary.problem = Some(format!(
            "markers: `{name}` stood still in {still} of the {moving} frames in which another marker moved: markers on one body travel together, so it is not one of them (a still blob taken for a marker that left the view?); check the body stays in view"
        ));
    }
    Ok(summary)
}

/// A marker that stands still while another moves, in over half the frames where one moves
/// (over a pixel since the frame before, the still one under a fifth of that): markers on one
/// body travel together, so such a track is something else — a still blob taken for a marker
/// that left the view. Its index, the frames it stood still and those where one moved.
fn still_marker(rows: &[(usize, f64, Vec<Option<[f64; 2]>>)]) -> Option<(usize, usize, usize)> {
    let n = rows.first()?.2.len();
    let (mut still, mut moving) = (vec![0usize; n], 0usize);
    for w in rows.windows(2) {
        let step: Vec<Option<f64>> = (0..n).map(|i| match (w[0].2[i], w[1].2[i]) {
            (Some(a), Some(b)) => Some((b[0] - a[0]).hypot(b[1] - a[1])),
            _ => None,
        }).collect();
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
    draw_overlay_with_mask(img, t, None)
}

/// As [`draw_overlay`], with the segmentation's outline in blue.
pub fn draw_overlay_with_mask(img: &Gray, t: &Tracked, seg: Option<&crate::segmentation::Segmentation>) -> opencv::core::Mat {
    use opencv::core::{Mat, Point, Scalar, Vec3b, Vector};
    use opencv::imgproc;
    use opencv::prelude::*;
    let mut px: Vec<Vec3b> = img.data.iter().map(|v| {
        let g = v.round().clamp(0.0, 255.0) as u8;
        Vec3b::from([g, g, g])
    }).collect();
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
        let _ = imgproc::circle(&mut bgr, sp(l.points[0]), 5 * 16, Scalar::new(0.0, 0.0, 255.0, 0.0), 2, imgproc::LINE_AA, shift);
    }
    let text = format!("frame {}  {}", t.index, if t.flags.is_empty() { "ok".to_string() } else { t.flags.names() });
    let _ = imgproc::put_text(&mut bgr, &text, Point::new(8, 20), imgproc::FONT_HERSHEY_SIMPLEX, 0.5, Scalar::new(0.0, 255.0, 255.0, 0.0), 1, imgproc::LINE_AA, false);
    bgr
}

/// `sandswim inspect`: segmentation and mid-line on `n` frames spread over the run, written as
/// images to `out`; returns a short report (the parameters `process` would use, and a row per
/// frame).
pub fn inspect(folder: &RunFolder, calibration: Option<&Calibration>, samples: &[Frame], out: &Path, n: usize, method: Method) -> Result<String, String> {
    let grays: Vec<Gray> = samples.iter().map(Gray::from_frame).collect();
    let seg = Segmenter::from_samples(&grays, folder.config.polarity, folder.config.view)?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let _ = calibration;
    let mut report = format!(
        "{}: polarity {}; threshold {:.1} grey levels (noise σ {:.2}, body contrast {:.1}); method {}\n",
        folder.dir.display(),
        seg.polarity_note,
        seg.threshold,
        seg.noise_sigma,
        seg.peak,
        method.name()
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
        let t = Tracked { index: f.index, t_s: f.t_s, line: line.clone(), flags, centroid: None, taper: None, image: None };
        let drawn = draw_overlay_with_mask(g, &t, Some(&s));
        let mut buf = opencv::core::Vector::<u8>::new();
        opencv::imgcodecs::imencode(".png", &drawn, &mut buf, &opencv::core::Vector::new()).map_err(|e| e.message)?;
        sandswim_ingest::atomic_file::write_bytes_atomic(&out.join(format!("frame_{:06}.png", f.index)), buf.as_slice()).map_err(|e| e.to_string())?;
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
    (body.x0 == roi.x0 && roi.x0 > 0) || (body.y0 == roi.y0 && roi.y0 > 0) || (body.x1 + 1 == roi.x1 && roi.x1 < w) || (body.y1 + 1 == roi.y1 && roi.y1 < h)
}

#[cfg(test)]
mod tests {
    use super::still_marker;

    /// Two masts on one body travel together; a still blob beside a moving mast is found, and
    /// so is the marker it stood in for, whichever slot it has.
    #[test]
    fn a_still_blob_is_not_a_marker() {
        let rows = |still_tail: bool| -> Vec<(usize, f64, Vec<Option<[f64; 2]>>)> {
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
