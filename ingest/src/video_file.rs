//! Video source through OpenCV's videoio (AVI, MP4, MOV, MKV), decoded frame by frame.
//!
//! Frame times are `index / fps` with the `fps` of `run.toml`: high-speed cameras save their
//! videos at a playback rate that is not the recording rate, so the container's rate is only
//! compared and noted.

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use crate::frame_source::{FrameFault, FrameSource};
use opencv::core::{Mat, CV_16U, CV_8U};
use opencv::prelude::*;
use opencv::{imgproc, videoio};
use std::path::{Path, PathBuf};

pub const VIDEO_EXTENSIONS: &[&str] = &["avi", "mp4", "mov", "mkv"];

pub fn is_video_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// OpenCV prints warnings to stderr; sandswim reports problems itself, naming the file.
pub(crate) fn quiet_opencv_logging() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("OPENCV_LOG_LEVEL").is_none() {
            let _ = opencv::core::set_log_level(opencv::core::LogLevel::LOG_LEVEL_SILENT);
        }
    });
}

pub struct VideoFile {
    capture: videoio::VideoCapture,
    path: PathBuf,
    fps: f64,
    declared: Option<usize>,
    next_index: usize,
    done: bool,
    notes: Vec<String>,
    bgr: Mat,
    gray: Mat,
}

impl VideoFile {
    pub fn open(path: &Path, fps: f64) -> Result<VideoFile, IngestError> {
        let name = path.to_str().ok_or_else(|| IngestError::source(path, "path is not UTF-8, which OpenCV needs"))?;
        let cv = |e: opencv::Error| IngestError::source(path, format!("OpenCV: {}", e.message));
        std::fs::metadata(path).map_err(|e| IngestError::io(path, e))?;
        quiet_opencv_logging();
        // FFmpeg only: OpenCV's other back-ends (GStreamer, image patterns) misread lab files
        // and print their failures instead of reporting them.
        let capture = videoio::VideoCapture::from_file(name, videoio::CAP_FFMPEG).map_err(cv)?;
        if !capture.is_opened().map_err(cv)? {
            return Err(IngestError::source(path, "OpenCV cannot open this video (corrupt, or a codec this OpenCV build lacks)"));
        }
        let count = capture.get(videoio::CAP_PROP_FRAME_COUNT).map_err(cv)?;
        let declared = (count.is_finite() && count >= 1.0).then_some(count.round() as usize);
        let container_fps = capture.get(videoio::CAP_PROP_FPS).map_err(cv)?;
        let mut notes = Vec::new();
        if container_fps > 0.0 && (container_fps - fps).abs() > 1e-3 * fps {
            notes.push(format!("container frame rate {container_fps:.3} fps differs from run.toml fps = {fps}; times use run.toml"));
        }
        Ok(VideoFile {
            capture,
            path: path.to_owned(),
            fps,
            declared,
            next_index: 0,
            done: false,
            notes,
            bgr: Mat::default(),
            gray: Mat::default(),
        })
    }

    fn fault(&self, index: usize, message: String, fatal: bool) -> FrameFault {
        FrameFault { file: self.path.clone(), index, message, fatal }
    }

    fn decode_frame(&mut self, index: usize) -> Result<Frame, crate::FrameError> {
        let cv = |e: opencv::Error| e.message;
        let src = &self.bgr;
        let gray = match src.channels() {
            1 => src,
            3 => {
                imgproc::cvt_color_def(src, &mut self.gray, imgproc::COLOR_BGR2GRAY).map_err(cv)?;
                &self.gray
            }
            4 => {
                imgproc::cvt_color_def(src, &mut self.gray, imgproc::COLOR_BGRA2GRAY).map_err(cv)?;
                &self.gray
            }
            n => return Err(format!("{n}-channel video frames are not supported").into()),
        };
        let (w, h) = (gray.cols() as u32, gray.rows() as u32);
        let gray = if gray.is_continuous() { gray.clone() } else { gray.try_clone().map_err(cv)? };
        let pixels = match gray.depth() {
            CV_8U => Pixels::Gray8(gray.data_typed::<u8>().map_err(cv)?.to_vec()),
            CV_16U => Pixels::Gray16(gray.data_typed::<u16>().map_err(cv)?.to_vec()),
            d => return Err(format!("video frames of OpenCV depth {d} are not supported (8 or 16 bit expected)").into()),
        };
        Ok(Frame { index, t_s: index as f64 / self.fps, width: w, height: h, pixels })
    }
}

impl FrameSource for VideoFile {
    fn len_hint(&self) -> Option<usize> {
        self.declared
    }

    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    fn next_frame(&mut self) -> Option<Result<Frame, FrameFault>> {
        if self.done {
            return None;
        }
        let index = self.next_index;
        self.next_index += 1;
        match self.capture.read(&mut self.bgr) {
            Ok(true) if !self.bgr.empty() => Some(self.decode_frame(index).map_err(|m| self.fault(index, m.to_string(), false))),
            Ok(_) => {
                self.done = true;
                match self.declared {
                    Some(n) if index < n => Some(Err(self.fault(
                        index,
                        format!("video ends after {index} of the {n} frames its header declares (truncated?)"),
                        true,
                    ))),
                    _ => None,
                }
            }
            Err(e) => {
                self.done = true;
                Some(Err(self.fault(index, format!("cannot decode: {}", e.message), true)))
            }
        }
    }
}
