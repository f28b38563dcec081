//! The one trait every frame source implements: a stream of decoded frames, never the whole video.

use crate::frame::Frame;
use std::path::PathBuf;

/// A frame that could not be read: which file, which frame, what went wrong.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameFault {
    pub file: PathBuf,
    pub index: usize,
    pub message: String,
    /// The source cannot go on past this fault (a truncated video or MCAP).
    pub fatal: bool,
}

impl std::fmt::Display for FrameFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: frame {}: {}", self.file.display(), self.index, self.message)
    }
}

/// Streams frames in order. A `FrameFault` with `fatal == false` skips one frame; after a fatal
/// one the source yields nothing more.
pub trait FrameSource: Send {
    /// Frames the source declares (may be `None` where the container does not say).
    fn len_hint(&self) -> Option<usize>;
    fn next_frame(&mut self) -> Option<Result<Frame, FrameFault>>;
    /// Notes about the source worth keeping with the run (e.g. a container frame rate that
    /// disagrees with `run.toml`).
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }
}

impl Iterator for dyn FrameSource + '_ {
    type Item = Result<Frame, FrameFault>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame()
    }
}
