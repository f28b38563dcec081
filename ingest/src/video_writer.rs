//! Video files written through OpenCV: the AVI formats of [`sandswim_frames::FrameFormat`]
//! (uncompressed `Y800`, lossless FFV1, Motion-JPEG), as [`sandswim_frames::RunWriter`]'s
//! [`VideoEncoder`].

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use opencv::core::{Mat, Size};
use opencv::prelude::*;
use opencv::videoio;
use sandswim_frames::{FrameFormat, VideoEncoder, VideoTrack};
use std::path::{Path, PathBuf};

/// The AVI encoder through OpenCV's FFmpeg backend.
pub struct OpenCvVideo;

fn cv_write(path: &Path) -> impl Fn(opencv::Error) -> IngestError + '_ {
    move |e| IngestError::Write { path: path.to_owned(), message: format!("OpenCV: {}", e.message) }
}

impl VideoEncoder for OpenCvVideo {
    fn open(&self, path: &Path, format: FrameFormat, fps: f64, width: u32, height: u32) -> Result<Box<dyn VideoTrack>, IngestError> {
        let c = match format {
            FrameFormat::AviRaw => ['Y', '8', '0', '0'],
            FrameFormat::AviFfv1 => ['F', 'F', 'V', '1'],
            FrameFormat::AviMjpg => ['M', 'J', 'P', 'G'],
            other => return Err(IngestError::Write { path: path.to_owned(), message: format!("{} is not a video format", other.name()) }),
        };
        let cv = cv_write(path);
        let fourcc = videoio::VideoWriter::fourcc(c[0], c[1], c[2], c[3]).map_err(&cv)?;
        let name = path.to_str().ok_or_else(|| IngestError::Write { path: path.to_owned(), message: "path is not UTF-8".into() })?;
        crate::video_file::quiet_opencv_logging();
        let w =
            videoio::VideoWriter::new_with_backend(name, videoio::CAP_FFMPEG, fourcc, fps, Size::new(width as i32, height as i32), false)
                .map_err(&cv)?;
        if !w.is_opened().map_err(&cv)? {
            return Err(IngestError::Write { path: path.to_owned(), message: "OpenCV cannot open a video writer for this codec".into() });
        }
        Ok(Box::new(OpenCvTrack { writer: w, path: path.to_owned() }))
    }
}

/// One AVI being written through OpenCV.
struct OpenCvTrack {
    writer: videoio::VideoWriter,
    path: PathBuf,
}

impl VideoTrack for OpenCvTrack {
    fn write(&mut self, frame: &Frame) -> Result<(), IngestError> {
        let Pixels::Gray8(p) = &frame.pixels else {
            return Err(IngestError::Write { path: self.path.clone(), message: "AVI runs hold 8-bit frames only".into() });
        };
        let cv = cv_write(&self.path);
        let mat = Mat::new_rows_cols_with_data(frame.height as i32, frame.width as i32, p.as_slice()).map_err(&cv)?;
        self.writer.write(&mat).map_err(&cv)
    }

    fn finish(mut self: Box<Self>) -> Result<(), IngestError> {
        self.writer.release().map_err(cv_write(&self.path))
    }
}
