//! SLEAP's analysis HDF5 (File → Export Analysis HDF5, or `sleap-convert --format analysis`):
//! `tracks` (tracks × 2 × nodes × frames, NaN where a node was not found), `point_scores`
//! (tracks × nodes × frames), `node_names` and `track_names` (byte strings). Read through the
//! system's HDF5 library.

use super::{BodyPoints, LOST};
use crate::IngestError;
use hdf5::types::{FixedAscii, VarLenAscii, VarLenUnicode};
use hdf5_metno as hdf5;
use std::path::Path;

/// A dataset of names: fixed-length byte strings (what SLEAP writes) or variable-length ones.
fn names(file: &hdf5::File, path: &Path, name: &str) -> Result<Vec<String>, IngestError> {
    let ds = file.dataset(name).map_err(|_| {
        IngestError::source(path, format!("no `{name}` dataset (expected a SLEAP analysis HDF5: tracks, point_scores, node_names)"))
    })?;
    if let Ok(v) = ds.read_raw::<FixedAscii<256>>() {
        return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
    }
    if let Ok(v) = ds.read_raw::<VarLenUnicode>() {
        return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
    }
    ds.read_raw::<VarLenAscii>()
        .map(|v| v.iter().map(|s| s.as_str().to_string()).collect())
        .map_err(|e| IngestError::source(path, format!("`{name}` is not a list of names: {e}")))
}

/// Reads one track's nodes. Points scored under `min_score` are lost. Where the file holds
/// several tracks, `track` names the one to read (required then).
pub fn read(path: &Path, min_score: f64, track: Option<&str>) -> Result<BodyPoints, IngestError> {
    let file = hdf5::File::open(path).map_err(|e| IngestError::source(path, format!("not an HDF5 file SLEAP wrote ({e})")))?;
    let nodes = names(&file, path, "node_names")?;
    let tracks_ds =
        file.dataset("tracks").map_err(|_| IngestError::source(path, "no `tracks` dataset (expected a SLEAP analysis HDF5)"))?;
    let shape = tracks_ds.shape();
    if shape.len() != 4 || shape[1] != 2 || shape[2] != nodes.len() {
        return Err(IngestError::source(
            path,
            format!("`tracks` has shape {shape:?}; a SLEAP analysis file's is tracks × 2 × nodes ({}) × frames", nodes.len()),
        ));
    }
    let (n_tracks, n_nodes, n_frames) = (shape[0], shape[2], shape[3]);
    let xy: Vec<f64> = tracks_ds.read_raw::<f64>().map_err(|e| IngestError::source(path, format!("`tracks`: {e}")))?;
    let scores: Option<Vec<f64>> = match file.dataset("point_scores") {
        Ok(ds) if ds.shape() == vec![n_tracks, n_nodes, n_frames] => {
            Some(ds.read_raw::<f64>().map_err(|e| IngestError::source(path, format!("`point_scores`: {e}")))?)
        }
        Ok(ds) => return Err(IngestError::source(path, format!("`point_scores` has shape {:?}, `tracks` {shape:?}", ds.shape()))),
        Err(_) => None,
    };
    let track_names = if file.dataset("track_names").is_ok() { names(&file, path, "track_names")? } else { Vec::new() };
    let t = match (track, n_tracks) {
        (Some(want), _) => track_names.iter().position(|n| n == want).ok_or_else(|| {
            IngestError::source(
                path,
                format!(
                    "no track `{want}` (the file has {})",
                    if track_names.is_empty() { "unnamed tracks".to_string() } else { track_names.join(", ") }
                ),
            )
        })?,
        (None, 0) => return Err(IngestError::source(path, "no tracks")),
        (None, 1) => 0,
        (None, n) => {
            return Err(IngestError::source(
                path,
                format!("holds {n} tracks ({}); name the one to fit with --individual", track_names.join(", ")),
            ))
        }
    };
    let at = |c: usize, node: usize, frame: usize| xy[((t * 2 + c) * n_nodes + node) * n_frames + frame];
    let mut out = BodyPoints {
        source: path.to_path_buf(),
        parts: nodes,
        frames: (0..n_frames).collect(),
        xy_px: Vec::with_capacity(n_frames * n_nodes),
    };
    let mut below = 0usize;
    for frame in 0..n_frames {
        for node in 0..n_nodes {
            let (x, y) = (at(0, node, frame), at(1, node, frame));
            let score = scores.as_ref().map_or(1.0, |s| s[(t * n_nodes + node) * n_frames + frame]);
            if x.is_finite() && score < min_score {
                below += 1;
            }
            out.xy_px.push(if x.is_finite() && y.is_finite() && !(score < min_score) { [x, y] } else { LOST });
        }
    }
    out.check_found(&format!("{below} points scored under {min_score}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Writes a file in SLEAP's analysis layout: `tracks` t × 2 × n × f, `point_scores` t × n × f,
    /// fixed-length byte-string names.
    pub fn write_sleap(
        path: &Path,
        nodes: &[&str],
        tracks: &[&str],
        xy: &dyn Fn(usize, usize, usize) -> [f64; 2],
        score: &dyn Fn(usize, usize, usize) -> f64,
        frames: usize,
    ) {
        let f = hdf5::File::create(path).unwrap();
        let fixed = |v: &[&str]| v.iter().map(|s| FixedAscii::<16>::from_ascii(s.as_bytes()).unwrap()).collect::<Vec<_>>();
        f.new_dataset_builder().with_data(&fixed(nodes)).create("node_names").unwrap();
        f.new_dataset_builder().with_data(&fixed(tracks)).create("track_names").unwrap();
        let (t, n) = (tracks.len(), nodes.len());
        let mut data = vec![0.0; t * 2 * n * frames];
        let mut sc = vec![0.0; t * n * frames];
        for ti in 0..t {
            for ni in 0..n {
                for fi in 0..frames {
                    let p = xy(ti, ni, fi);
                    data[((ti * 2) * n + ni) * frames + fi] = p[0];
                    data[((ti * 2 + 1) * n + ni) * frames + fi] = p[1];
                    sc[(ti * n + ni) * frames + fi] = score(ti, ni, fi);
                }
            }
        }
        f.new_dataset::<f64>().shape((t, 2, n, frames)).create("tracks").unwrap().write_raw(&data).unwrap();
        f.new_dataset::<f64>().shape((t, n, frames)).create("point_scores").unwrap().write_raw(&sc).unwrap();
    }

    #[test]
    fn reads_one_track_with_its_scores() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("fish.analysis.h5");
        let xy = |t: usize, n: usize, f: usize| {
            if (n, f) == (1, 2) {
                [f64::NAN, f64::NAN]
            } else {
                [100.0 * t as f64 + 10.0 * n as f64 + f as f64, 5.0 * n as f64]
            }
        };
        let score = |_: usize, n: usize, f: usize| if (n, f) == (0, 1) { 0.1 } else { 0.9 };
        write_sleap(&p, &["snout", "mid", "tail"], &["track_0", "track_1"], &xy, &score, 4);
        let err = read(&p, 0.5, None).unwrap_err().to_string();
        assert!(err.contains("2 tracks (track_0, track_1)") && err.contains("--individual"), "{err}");
        let b = read(&p, 0.5, Some("track_1")).unwrap();
        assert_eq!(b.parts, ["snout", "mid", "tail"]);
        assert_eq!(b.frames, [0, 1, 2, 3]);
        assert_eq!(b.row(0), [[100.0, 0.0], [110.0, 5.0], [120.0, 10.0]]);
        assert!(b.row(1)[0][0].is_nan(), "under the score: lost");
        assert!(b.row(2)[1][0].is_nan(), "not found: lost");
        assert!(read(&p, 0.5, Some("track_9")).unwrap_err().to_string().contains("no track `track_9` (the file has track_0, track_1)"));
    }

    #[test]
    fn a_file_that_is_not_sleaps_is_a_named_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("other.h5");
        hdf5::File::create(&p).unwrap().new_dataset::<f64>().shape(3).create("x").unwrap();
        let err = read(&p, 0.5, None).unwrap_err().to_string();
        assert!(err.contains("other.h5: no `node_names` dataset"), "{err}");
        let text = dir.path().join("text.h5");
        std::fs::write(&text, "not hdf5").unwrap();
        assert!(read(&text, 0.5, None).unwrap_err().to_string().contains("text.h5: not an HDF5 file SLEAP wrote"));
    }
}
