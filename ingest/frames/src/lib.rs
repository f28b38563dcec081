//! Frames and what names and stores them, without video codecs (no OpenCV): the pixels
//! ([`frame`]), the view a run was filmed in ([`view`]), `run.toml`'s typed tables
//! ([`table_keys`]) and errors ([`error`]), MCAP messages and writing ([`foxglove`],
//! [`mcap_writer`]), and run folders written as image sequences, MCAP or — through a
//! [`run_writer::VideoEncoder`] the caller supplies — video ([`run_writer`]).

pub mod error;
pub mod foxglove;
pub mod frame;
pub mod mcap_writer;
pub mod run_writer;
pub mod table_keys;
pub mod view;

pub use error::{FrameError, IngestError};
pub use frame::{Frame, Pixels};
pub use run_writer::{FrameFormat, RunWriter, VideoEncoder, VideoTrack};
pub use table_keys::TableKeys;
pub use view::View;
