//! The lowest layer of sandswim: what several crates need and none owns.
//!
//! - [`atomic_file`]: files that appear only when complete.
//! - [`flags`]: the per-frame quality flags that tracking sets and fitting reads.
//! - [`line_fit`]: the least-squares straight line through points.
//! - [`median`]: the median of a sample.
//! - [`polyline`]: distances to and lengths of mid-lines.
//! - [`progress`]: how long work says how far it has got.
//!
//! It links nothing heavy (no OpenCV, no polars), so the numeric crates above it build fast.

pub mod atomic_file;
pub mod flags;
pub mod line_fit;
pub mod median;
pub mod polyline;
pub mod progress;

pub use atomic_file::FileError;
pub use flags::Flags;
pub use progress::Progress;
