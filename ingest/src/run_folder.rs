//! A run folder: its validated `run.toml`, where its frames are, and the stream of frames
//! (windowed by `start_s`/`end_s`, undistorted when calibrated).

use crate::calibration::Calibration;
use crate::error::IngestError;
use crate::frame::Frame;
use crate::frame_source::{FrameFault, FrameSource};
use crate::image_sequence::{is_image_file, ImageSequence, IMAGE_EXTENSIONS};
use crate::mcap_source::McapSource;
use crate::run_config::RunConfig;
use crate::video_file::{is_video_file, VideoFile, VIDEO_EXTENSIONS};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SourceKind {
    ImageSequence,
    Video,
    Mcap,
}

impl SourceKind {
    pub fn name(self) -> &'static str {
        match self {
            SourceKind::ImageSequence => "image-sequence",
            SourceKind::Video => "video",
            SourceKind::Mcap => "mcap",
        }
    }
}

#[derive(Clone, Debug)]
pub struct RunFolder {
    pub dir: PathBuf,
    pub config: RunConfig,
    pub kind: SourceKind,
    /// The `frames/` folder, the video file or the MCAP file.
    pub source_path: PathBuf,
}

/// A run may go on with skipped frames only while at least this share of its frames was readable.
pub const MIN_READABLE_FRACTION: f64 = 0.5;
/// Fewer readable frames than this and there is nothing to measure.
pub const MIN_FRAMES: usize = 2;

impl RunFolder {
    /// Reads `dir/run.toml` and finds the run's one frame source.
    pub fn open(dir: &Path) -> Result<RunFolder, IngestError> {
        let config = RunConfig::load(&dir.join("run.toml"))?;
        let (kind, source_path) = locate_source(dir)?;
        tracing::debug!(run = %dir.display(), source = %source_path.display(), fps = config.fps, "run opened");
        Ok(RunFolder { dir: dir.to_owned(), config, kind, source_path })
    }

    /// The grid calibration of the run, when `run.toml` has a `[calibration]` table.
    pub fn calibrate(&self) -> Result<Option<Calibration>, IngestError> {
        self.config.calibration.as_ref().map(Calibration::compute).transpose()
    }

    /// Opens the raw source (no window, no undistortion).
    pub fn open_source(&self) -> Result<Box<dyn FrameSource>, IngestError> {
        let fps = self.config.fps;
        Ok(match self.kind {
            SourceKind::ImageSequence => Box::new(ImageSequence::open(&self.source_path, fps)?),
            SourceKind::Video => Box::new(VideoFile::open(&self.source_path, fps)?),
            SourceKind::Mcap => Box::new(McapSource::open(&self.source_path, self.config.topic.as_deref(), fps)?),
        })
    }

    /// Streams the run's frames within its time window, undistorted by `calibration` if given.
    pub fn frames<'a>(&'a self, calibration: Option<&'a Calibration>) -> Result<RunFrames<'a>, IngestError> {
        Ok(RunFrames { source: self.open_source()?, config: &self.config, calibration, faults: Vec::new(), read: 0, past_window: false })
    }

    /// A fingerprint of the inputs (run.toml text, source file names, sizes and times), so a
    /// re-run can tell whether finished outputs are still current.
    pub fn fingerprint(&self) -> String {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        std::fs::read(self.dir.join("run.toml")).unwrap_or_default().hash(&mut h);
        let mut files = vec![self.source_path.clone()];
        if let Some(c) = &self.config.calibration {
            files.push(c.image.clone());
        }
        if self.source_path.is_dir() {
            files.extend(std::fs::read_dir(&self.source_path).into_iter().flatten().flatten().map(|e| e.path()));
        }
        files.sort();
        for f in files {
            f.hash(&mut h);
            if let Ok(m) = std::fs::metadata(&f) {
                m.len().hash(&mut h);
                m.modified().ok().hash(&mut h);
            }
        }
        format!("{:016x}", h.finish())
    }
}

fn locate_source(dir: &Path) -> Result<(SourceKind, PathBuf), IngestError> {
    let frames_dir = dir.join("frames");
    let mut candidates: Vec<(SourceKind, PathBuf)> = Vec::new();
    if frames_dir.is_dir() {
        candidates.push((SourceKind::ImageSequence, frames_dir));
    }
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(dir).map_err(|e| IngestError::io(dir, e))?.flatten().map(|e| e.path()).filter(|p| p.is_file()).collect();
    files.sort();
    for f in files {
        if is_video_file(&f) {
            candidates.push((SourceKind::Video, f));
        } else if f.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap")) {
            candidates.push((SourceKind::Mcap, f));
        }
    }
    match candidates.len() {
        1 => Ok(candidates.pop().unwrap()),
        0 => {
            let stray = std::fs::read_dir(dir)
                .into_iter()
                .flatten()
                .flatten()
                .any(|e| is_image_file(&e.path()) && e.file_name() != "calibration.png");
            let hint = if stray { " (image files must be in a frames/ subfolder)" } else { "" };
            Err(IngestError::NoFrames {
                path: dir.to_owned(),
                message: format!(
                    "no frames: expected frames/*.{{{}}}, or one video (*.{}), or one *.mcap{hint}",
                    IMAGE_EXTENSIONS.join(","),
                    VIDEO_EXTENSIONS.join(" *.")
                ),
            })
        }
        _ => Err(IngestError::NoFrames {
            path: dir.to_owned(),
            message: format!(
                "several frame sources ({}): a run holds exactly one of frames/, a video or an MCAP",
                candidates
                    .iter()
                    .map(|(_, p)| p.file_name().unwrap_or_default().to_string_lossy().into_owned())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// Whether `read` frames, with `faults` unreadable, are enough for a run to go on; else the
/// reason it fails.
pub fn readable_verdict(read: usize, faults: &[FrameFault]) -> Result<(), IngestError> {
    let bad = faults.len();
    let first = faults.first().map(|f| format!("; first: {f}")).unwrap_or_default();
    let refuse = |message: String| IngestError::TooFewReadable { readable: read, unreadable: bad, message };
    if read < MIN_FRAMES {
        return Err(refuse(format!("{read} readable frames (at least {MIN_FRAMES} needed), {bad} unreadable{first}")));
    }
    let fraction = read as f64 / (read + bad) as f64;
    if fraction < MIN_READABLE_FRACTION {
        return Err(refuse(format!(
            "only {read} of {} frames readable (at least {:.0} % needed){first}",
            read + bad,
            MIN_READABLE_FRACTION * 100.0
        )));
    }
    Ok(())
}

/// The frames of a run in order; unreadable frames are skipped and listed in `faults`.
pub struct RunFrames<'a> {
    source: Box<dyn FrameSource>,
    config: &'a RunConfig,
    calibration: Option<&'a Calibration>,
    /// Frames that could not be read, with file, index and reason.
    pub faults: Vec<FrameFault>,
    read: usize,
    past_window: bool,
}

impl RunFrames<'_> {
    pub fn len_hint(&self) -> Option<usize> {
        self.source.len_hint()
    }

    pub fn notes(&self) -> Vec<String> {
        self.source.notes()
    }

    /// Frames yielded so far.
    pub fn read(&self) -> usize {
        self.read
    }

    /// Whether enough frames were readable for the run to go on; else the reason it fails.
    pub fn verdict(&self) -> Result<(), IngestError> {
        readable_verdict(self.read, &self.faults)
    }
}

impl Iterator for RunFrames<'_> {
    type Item = Frame;

    fn next(&mut self) -> Option<Frame> {
        while !self.past_window {
            match self.source.next_frame()? {
                Err(fault) => self.faults.push(fault),
                Ok(mut frame) => {
                    if self.config.end_s.is_some_and(|b| frame.t_s > b + 1e-9) {
                        self.past_window = true;
                        return None;
                    }
                    if !self.config.in_window(frame.t_s) {
                        continue;
                    }
                    if let Some(c) = self.calibration {
                        if let Err(message) = c.undistort(&mut frame) {
                            self.faults.push(FrameFault {
                                file: self.config_file(),
                                index: frame.index,
                                message: message.to_string(),
                                fatal: false,
                            });
                            continue;
                        }
                    }
                    self.read += 1;
                    return Some(frame);
                }
            }
        }
        None
    }
}

impl RunFrames<'_> {
    fn config_file(&self) -> PathBuf {
        self.config.calibration.as_ref().map(|c| c.image.clone()).unwrap_or_default()
    }
}
