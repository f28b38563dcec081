//! Body points tracked by another program (DeepLabCut, SLEAP, XMALab): named parts along the body,
//! snout to tail, per frame, in pixels. A part lost in a frame (below the tracker's likelihood
//! cutoff, or not tracked) is NaN there; the fitter leaves it out of that frame alone.
//!
//! Readers: [`dlc_csv`] (DeepLabCut's CSV), [`sleap_h5`] (SLEAP's analysis HDF5),
//! [`xmalab_csv`] (XMALab's 2D points CSV).

pub mod dlc_csv;
pub mod sleap_h5;
pub mod xmalab_csv;

use crate::IngestError;
use std::path::{Path, PathBuf};

/// Frames × parts of positions in pixels (image axes: x right, y down), NaN where lost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BodyPoints {
    /// The file read (for errors and the report).
    pub source: PathBuf,
    /// Part names, in the file's order (or as selected: snout first).
    pub parts: Vec<String>,
    /// Each row's frame number (the file's, or its row's index from 0).
    pub frames: Vec<usize>,
    /// `frame * parts + part`.
    pub xy_px: Vec<[f64; 2]>,
}

/// A lost point.
pub const LOST: [f64; 2] = [f64::NAN, f64::NAN];

impl BodyPoints {
    /// The points of row `i`.
    pub fn row(&self, i: usize) -> &[[f64; 2]] {
        let k = self.parts.len();
        &self.xy_px[i * k..(i + 1) * k]
    }

    /// How many points were found (not lost).
    pub fn found(&self) -> usize {
        self.xy_px.iter().filter(|p| p[0].is_finite() && p[1].is_finite()).count()
    }

    /// The points of `parts`, in that order (snout to tail). Unknown names are an error naming
    /// the file's parts.
    pub fn select(&self, parts: &[String]) -> Result<BodyPoints, IngestError> {
        let idx: Vec<usize> = parts
            .iter()
            .map(|p| {
                self.parts.iter().position(|q| q == p).ok_or_else(|| {
                    IngestError::source(&self.source, format!("no body part `{p}` (the file has {})", self.parts.join(", ")))
                })
            })
            .collect::<Result<_, _>>()?;
        let mut xy = Vec::with_capacity(self.frames.len() * idx.len());
        for i in 0..self.frames.len() {
            let row = self.row(i);
            xy.extend(idx.iter().map(|&j| row[j]));
        }
        Ok(BodyPoints { source: self.source.clone(), parts: parts.to_vec(), frames: self.frames.clone(), xy_px: xy })
    }

    /// An error when nothing usable was read: no rows, or every point lost.
    pub fn check_found(self, why_lost: &str) -> Result<BodyPoints, IngestError> {
        if self.frames.is_empty() {
            return Err(IngestError::source(&self.source, "no rows of points"));
        }
        if self.found() == 0 {
            return Err(IngestError::source(&self.source, format!("every point is lost ({why_lost})")));
        }
        Ok(self)
    }
}

/// `x` parsed as a coordinate: empty or `NaN` is lost.
fn coordinate(path: &Path, line: usize, column: &str, x: &str) -> Result<f64, IngestError> {
    let x = x.trim();
    if x.is_empty() || x.eq_ignore_ascii_case("nan") {
        return Ok(f64::NAN);
    }
    x.parse::<f64>().map_err(|_| IngestError::source(path, format!("line {line}: `{column}` is `{x}`, not a number")))
}
