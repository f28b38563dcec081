//! A run's frames read in any order: an image sequence's files, each decoded on its own. A
//! video or an MCAP decodes in order only; an image sequence's frames can be decoded by every
//! thread at once, each by the thread that tracks it (see `sandswim_tracking::track`).

use crate::calibration::Calibration;
use crate::frame::Frame;
use crate::frame_source::FrameFault;
use crate::image_sequence::{decode_image_file, list_images};
use crate::run_folder::{RunFolder, SourceKind};
use std::path::PathBuf;

/// The frames of an image-sequence run: the files in order, the frame rate, the run's time
/// window and its calibration.
pub struct FrameFiles<'a> {
    files: Vec<PathBuf>,
    folder: &'a RunFolder,
    calibration: Option<&'a Calibration>,
}

impl<'a> FrameFiles<'a> {
    /// The run's frame files where its frames are an image sequence; `None` for a video or an
    /// MCAP.
    pub fn of(folder: &'a RunFolder, calibration: Option<&'a Calibration>) -> Result<Option<FrameFiles<'a>>, crate::IngestError> {
        if folder.kind != SourceKind::ImageSequence {
            return Ok(None);
        }
        Ok(Some(FrameFiles { files: list_images(&folder.source_path)?, folder, calibration }))
    }

    /// The frames' files (all of them, in or out of the run's time window).
    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Frame `index`'s file.
    pub fn file(&self, index: usize) -> &std::path::Path {
        &self.files[index]
    }

    /// Frame `index`'s time (s).
    pub fn time_of(&self, index: usize) -> f64 {
        index as f64 / self.folder.config.fps
    }

    /// The indices of the frames within the run's time window, in order.
    pub fn in_window(&self) -> Vec<usize> {
        (0..self.files.len()).filter(|&i| self.folder.config.in_window(self.time_of(i))).collect()
    }

    /// Frame `index`, decoded (and undistorted where the run is calibrated); a fault naming the
    /// file where it cannot be read.
    pub fn read(&self, index: usize) -> Result<Frame, FrameFault> {
        let file = &self.files[index];
        let fault = |message: String| FrameFault { file: file.clone(), index, message, fatal: false };
        let (width, height, pixels) = decode_image_file(file).map_err(|m| fault(m.to_string()))?;
        let mut frame = Frame { index, t_s: self.time_of(index), width, height, pixels };
        if let Some(c) = self.calibration {
            c.undistort(&mut frame).map_err(|m| fault(m.to_string()))?;
        }
        Ok(frame)
    }
}
