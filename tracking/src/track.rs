//! The run-level driver: segment every frame, extract its mid-line, keep head and tail, flag
//! what cannot be trusted, and stream `midlines.csv` (or `markers.csv` for marker-only runs)
//! — memory bounded by the frames buffered to settle orientation, not by the video's length.

use crate::emitter::Emitter;
use crate::error::TrackError;
use crate::follower::{median, Follower};
use crate::gray::Gray;
use crate::head_identity::FrameCue;
use crate::marker_run::{marker_names, track_markers};
use crate::midline::Method;
use crate::midline_sink::{orient_rows, Sink};
use crate::segmentation::Segmenter;
pub use crate::track_options::TrackOptions;
pub use crate::track_summary::TrackSummary;
use crate::tracked::Tracked;
use sandswim_ingest::frame_files::FrameFiles;
use sandswim_ingest::{Calibration, Frame, FrameFault, RunFolder, View};
use std::path::Path;

/// How many frames to sample for the background.
pub const BACKGROUND_SAMPLES: usize = 31;

/// Frames spread evenly over a run for its background (one pass over the run).
pub fn background_samples(folder: &RunFolder, calibration: Option<&Calibration>) -> Result<Vec<Frame>, TrackError> {
    let n = folder.open_source()?.len_hint().unwrap_or(0);
    let stride = (n / BACKGROUND_SAMPLES).max(1);
    let taken: Vec<Frame> = folder.frames(calibration)?.enumerate().filter(|(i, _)| i % stride == 0).map(|(_, f)| f).collect();
    Ok(crate::background::thin_samples(taken, BACKGROUND_SAMPLES))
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
/// them while it checks the run's frames), `out` the run's output folder. The steps: the
/// segmenter and method from the samples, then (for a mid-line run) the outputs opened, every
/// frame streamed through the followers, head and tail decided and the outputs closed.
pub fn track_run(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    mm_per_px: f64,
    samples: &[Frame],
    out: &Path,
    opts: &TrackOptions,
    tick: &(dyn Fn() + Sync),
) -> Result<TrackSummary, TrackError> {
    let (segmenter, opts, mut summary) = set_up(folder, calibration, samples, opts)?;
    let streaming = std::time::Instant::now();
    std::fs::create_dir_all(out).map_err(|e| TrackError::io(out, e))?;
    let marker_names = marker_names(folder);
    if folder.config.view == View::Overhead || !marker_names.is_empty() && folder.config.view != View::XrayDorsal {
        return track_markers(folder, calibration, mm_per_px, &segmenter, &marker_names, out, summary, tick);
    }
    summary.mode = "midline".into();
    let overlay_at = overlay_frames(folder, opts.overlay_frames);
    let mut sink = open_sink(folder, &segmenter, &opts, &overlay_at, mm_per_px, out)?;
    let streamed = stream(folder, calibration, &segmenter, &opts, &overlay_at, &mut sink, tick)?;
    summary.frames = streamed.read;
    summary.faults = streamed.faults.clone();
    summary.decode_s = streamed.decode_s;
    summary.median_length_px = median(&streamed.all_lengths);
    let closing = std::time::Instant::now();
    close(sink, &streamed, out, &mut summary)?;
    summary.close_s = closing.elapsed().as_secs_f64();
    summary.problem = diagnose(&mut summary, &segmenter);
    summary.track_s = streaming.elapsed().as_secs_f64();
    Ok(summary)
}

/// The run's segmenter from the samples, the mid-line method (`--method auto` chooses it from
/// them), and the summary begun with what they found.
fn set_up(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    samples: &[Frame],
    opts: &TrackOptions,
) -> Result<(Segmenter, TrackOptions, TrackSummary), TrackError> {
    let setup = std::time::Instant::now();
    let grays: Vec<Gray> = samples.iter().map(Gray::from_frame).collect();
    let segmenter = segmenter_for(folder, calibration, &grays)?;
    let (method, method_why) = match opts.method {
        Method::Auto => crate::method_choice::choose(&segmenter, &grays, opts.stations),
        m => (m, "--method".to_string()),
    };
    let opts = TrackOptions { method, ..opts.clone() };
    let setup_s = setup.elapsed().as_secs_f64();
    tracing::info!(
        run = %folder.dir.display(),
        method = method.name(),
        why = %method_why,
        polarity = %segmenter.polarity_note,
        threshold = segmenter.threshold,
        "tracking set up in {setup_s:.2} s"
    );
    let summary = TrackSummary {
        setup_s,
        method: opts.method.name().into(),
        method_why,
        polarity: segmenter.polarity_note.clone(),
        polarity_evidence: segmenter.polarity.clone(),
        background: segmenter.plan.clone(),
        flicker: segmenter.flicker.clone(),
        threshold: segmenter.threshold,
        low_threshold: segmenter.low_threshold,
        noise_sigma: segmenter.noise_sigma,
        contrast: segmenter.peak,
        ..Default::default()
    };
    Ok((segmenter, opts, summary))
}

/// The frames drawn as overlays: `count` spread evenly over the run, or every 50th from the
/// start when its length is not known.
fn overlay_frames(folder: &RunFolder, count: usize) -> Vec<usize> {
    match folder.open_source().ok().and_then(|s| s.len_hint()) {
        Some(n) if count > 0 => (0..count).map(|i| (i * n.saturating_sub(1)) / (count - 1).max(1)).collect(),
        _ => (0..count).map(|i| i * 50).collect(),
    }
}

/// The run's outputs, opened: `midlines.csv` as a temporary file with its header, the overlay
/// folder, and the overlay video where asked.
fn open_sink(
    folder: &RunFolder,
    segmenter: &Segmenter,
    opts: &TrackOptions,
    overlay_at: &[usize],
    mm_per_px: f64,
    out: &Path,
) -> Result<Sink, TrackError> {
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
    Ok(Sink {
        csv,
        path: csv_path,
        video,
        overlay_dir,
        overlay_at: overlay_at.to_vec(),
        overlays: Vec::new(),
        mm_per_px,
        stations: opts.stations,
        written: Vec::new(),
    })
}

/// What streaming a run gathered: the frames read, every line's length, and what decides head
/// and tail (each usable line's cues, the segment of every line, the links between segments).
struct Streamed {
    read: usize,
    /// Seconds spent decoding frames.
    decode_s: f64,
    all_lengths: Vec<f64>,
    cues: Vec<FrameCue>,
    line_segments: Vec<u32>,
    links: Vec<i8>,
    segments: usize,
    /// The frames found unreadable on the way.
    faults: Vec<FrameFault>,
}

/// Streams every frame of the run (those of the segmenter's size) through the followers into
/// `sink`. Frames are tracked in batches: with several threads, each chunk of a batch by its
/// own follower (continuity within the chunk, stitched to the last chunk's orientation after);
/// with one, a single follower keeps continuity throughout. Memory: two batches of frames. With
/// several threads a batch holds one chunk more than there are threads: while the chunks are
/// tracked, one thread also decodes the next batch and writes out the last one, and the extra
/// chunk keeps the other threads busy meanwhile.
fn stream(
    folder: &RunFolder,
    calibration: Option<&Calibration>,
    segmenter: &Segmenter,
    opts: &TrackOptions,
    overlay_at: &[usize],
    sink: &mut Sink,
    tick: &(dyn Fn() + Sync),
) -> Result<Streamed, TrackError> {
    let (w, h) = (segmenter.w, segmenter.h);
    let sagittal = folder.config.view == View::XraySagittal;
    let threads = rayon::current_num_threads();
    if threads > 1 {
        if let Some(files) = FrameFiles::of(folder, calibration)? {
            return stream_files(&files, segmenter, opts, overlay_at, sagittal, sink, tick);
        }
    }
    let mut frames = folder.frames(calibration)?;
    const CHUNK: usize = 64;
    let batch_len = if threads > 1 { (threads + 1) * CHUNK } else { CHUNK };
    let mut single = Follower::new(segmenter, opts, sagittal, overlay_at);
    // Reads the next batch of frames (the frames of the right size), counting them.
    let read_batch = |frames: &mut sandswim_ingest::run_folder::RunFrames, count: &mut usize, decode_s: &mut f64| -> Vec<Frame> {
        let started = std::time::Instant::now();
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
        *decode_s += started.elapsed().as_secs_f64();
        batch
    };
    let mut emitter = Emitter::new(sink);
    let (mut read, mut decode_s) = (0usize, 0.0);
    let mut batch = read_batch(&mut frames, &mut read, &mut decode_s);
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
                            let mut f = Follower::new(segmenter, opts, sagittal, overlay_at);
                            c.iter().enumerate().map(|(i, fr)| f.step(fr, (ci * CHUNK + i).checked_sub(1).map(|j| &batch[j]))).collect()
                        })
                        .collect()
                },
                || {
                    let emitted = done.take().map_or(Ok(()), |d| emitter.take(d));
                    (read_batch(&mut frames, &mut read, &mut decode_s), emitted)
                },
            )
        } else {
            let tracked: Vec<Vec<Tracked>> =
                vec![batch.iter().enumerate().map(|(i, fr)| single.step(fr, i.checked_sub(1).map(|j| &batch[j]))).collect()];
            emitter.take(tracked)?;
            (Vec::new(), (read_batch(&mut frames, &mut read, &mut decode_s), Ok(())))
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
    Ok(Streamed { read, decode_s, all_lengths, cues, line_segments, links, segments, faults: frames.faults.clone() })
}

/// Streams an image sequence's frames with several threads: each chunk of 64 frames is decoded
/// and tracked by the thread that takes it (its follower continuing from the frame before it, as in
/// [`stream`]), a batch of four chunks a thread at a time, emitted in order. (A video or an MCAP
/// decodes in order only: [`stream`] reads it on one thread while the others track.) Unreadable
/// frames are skipped as the first pass over the run listed them.
fn stream_files(
    files: &FrameFiles,
    segmenter: &Segmenter,
    opts: &TrackOptions,
    overlay_at: &[usize],
    sagittal: bool,
    sink: &mut Sink,
    tick: &(dyn Fn() + Sync),
) -> Result<Streamed, TrackError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::Relaxed};
    let size = (segmenter.w, segmenter.h);
    let indices = files.in_window();
    // Chunks of 64 frames, as in `stream` (shorter ones balance the threads better in a short
    // run, but each chunk's follower starts afresh: 120-frame renders in chunks of 16 tracked
    // 0.135 and 0.185 px against 0.134 and 0.183).
    let threads = rayon::current_num_threads();
    let chunk_len = 64;
    let (read, decode_ns) = (AtomicUsize::new(0), AtomicU64::new(0));
    let faults = std::sync::Mutex::new(Vec::new());
    // A frame of the run's size, timed and counted; an unreadable one, or one of another size,
    // is a fault (skipped, as the in-order stream skips it).
    let decode = |i: usize| -> Option<Frame> {
        let started = std::time::Instant::now();
        let frame = files.read(i).and_then(|f| {
            if (f.width as usize, f.height as usize) == size {
                Ok(f)
            } else {
                Err(FrameFault {
                    file: files.file(i).to_path_buf(),
                    index: i,
                    message: format!("size {}x{} differs from the run's {}x{}", f.width, f.height, size.0, size.1),
                    fatal: false,
                })
            }
        });
        decode_ns.fetch_add(started.elapsed().as_nanos() as u64, Relaxed);
        match frame {
            Ok(f) => {
                read.fetch_add(1, Relaxed);
                Some(f)
            }
            Err(fault) => {
                faults.lock().expect("no thread panicked holding the faults").push(fault);
                None
            }
        }
    };
    let mut emitter = Emitter::new(sink);
    let batch = chunk_len * 4 * threads;
    for positions in (0..indices.len()).collect::<Vec<_>>().chunks(batch) {
        let chunks: Vec<Vec<Tracked>> = positions
            .par_chunks(chunk_len)
            .map(|chunk| {
                let mut follower = Follower::new(segmenter, opts, sagittal, overlay_at);
                // The frame before the chunk, for a repeated frame to be told (not counted).
                let mut before = chunk[0]
                    .checked_sub(1)
                    .and_then(|p| files.read(indices[p]).ok().filter(|f| (f.width as usize, f.height as usize) == size));
                let mut out = Vec::with_capacity(chunk.len());
                for &p in chunk {
                    tick();
                    if let Some(frame) = decode(indices[p]) {
                        out.push(follower.step(&frame, before.as_ref()));
                        before = Some(frame);
                    }
                }
                out
            })
            .collect();
        emitter.take(chunks)?;
    }
    let segments = if emitter.line_segments.is_empty() { 0 } else { emitter.segment + 1 };
    let Emitter { all_lengths, cues, line_segments, links, .. } = emitter;
    let decode_s = decode_ns.load(Relaxed) as f64 * 1e-9;
    let mut faults = faults.into_inner().expect("no thread panicked holding the faults");
    faults.sort_by_key(|f| f.index);
    Ok(Streamed { read: read.load(Relaxed), decode_s, all_lengths, cues, line_segments, links, segments, faults })
}

/// Head and tail, once for the run (each segment's verdict from all its frames); then the
/// outputs closed: the overlay frames drawn, the CSV turned head first and published under its
/// name only now, the video finished. Fills in the summary's head, counts and outputs.
fn close(mut sink: Sink, streamed: &Streamed, out: &Path, summary: &mut TrackSummary) -> Result<(), TrackError> {
    let verdicts = crate::head_identity::decide(&streamed.cues, &streamed.links, streamed.segments);
    summary.head_certain = !verdicts.is_empty() && verdicts.iter().all(|v| v.certain);
    sink.draw_overlays(&verdicts)?;
    let Sink { csv, path, video, written, .. } = sink;
    let tmp = csv.into_inner().map_err(|e| TrackError::table(&path, e))?.into_inner().map_err(|e| TrackError::table(&path, e.error()))?;
    let oriented = orient_rows(tmp.path(), out, &streamed.line_segments, &verdicts, summary)?;
    summary.head = verdicts;
    sandswim_core::atomic_file::publish(oriented, &path)?;
    if let Some(mut v) = video {
        use opencv::prelude::*;
        v.release().map_err(TrackError::opencv("closing the overlay video"))?;
        summary.outputs.push(out.join("overlay.avi"));
    }
    summary.outputs.push(path);
    summary.outputs.extend(written);
    Ok(())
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
