//! XMALab's 2D points CSV: one header row of `<marker>_cam<N>_X`, `<marker>_cam<N>_Y` per marker
//! and camera, then one row per frame (the first frame is 1), `NaN` where a marker was not
//! tracked.

use super::{coordinate, BodyPoints, LOST};
use crate::IngestError;
use std::path::Path;

/// Reads camera `camera`'s points (cameras are numbered from 1, as XMALab numbers them).
pub fn read(path: &Path, camera: usize) -> Result<BodyPoints, IngestError> {
    let mut reader = csv::ReaderBuilder::new().has_headers(true).from_path(path).map_err(|e| IngestError::source(path, format!("{e}")))?;
    let header = reader.headers().map_err(|e| IngestError::source(path, format!("{e}")))?.clone();
    // (marker, camera, axis) of each column.
    let mut columns: Vec<(String, usize, usize)> = Vec::new();
    for (c, h) in header.iter().enumerate() {
        let h = h.trim();
        let parsed = h.rsplit_once('_').and_then(|(rest, axis)| {
            let axis = match axis {
                "X" | "x" => 0,
                "Y" | "y" => 1,
                _ => return None,
            };
            let (marker, cam) = rest.rsplit_once("_cam")?;
            Some((marker.to_string(), cam.parse::<usize>().ok()?, axis))
        });
        match parsed {
            Some(p) => columns.push(p),
            None => {
                return Err(IngestError::source(
                    path,
                    format!("column {} is `{h}` (expected an XMALab 2D points CSV: `<marker>_cam<N>_X` and `_Y` columns)", c + 1),
                ))
            }
        }
    }
    let cameras: Vec<usize> = {
        let mut v: Vec<usize> = columns.iter().map(|c| c.1).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    if !cameras.contains(&camera) {
        return Err(IngestError::source(
            path,
            format!(
                "no camera {camera} (the file has camera{} {})",
                if cameras.len() == 1 { "" } else { "s" },
                cameras.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    let mut parts: Vec<(String, [Option<usize>; 2])> = Vec::new();
    for (c, (marker, cam, axis)) in columns.iter().enumerate() {
        if *cam != camera {
            continue;
        }
        match parts.iter_mut().find(|(m, _)| m == marker) {
            Some((_, cols)) => cols[*axis] = Some(c),
            None => {
                let mut cols = [None; 2];
                cols[*axis] = Some(c);
                parts.push((marker.clone(), cols));
            }
        }
    }
    if let Some((m, _)) = parts.iter().find(|(_, c)| c[0].is_none() || c[1].is_none()) {
        return Err(IngestError::source(path, format!("marker `{m}` lacks an X or a Y column for camera {camera}")));
    }
    let mut out = BodyPoints { source: path.to_path_buf(), parts: parts.iter().map(|(m, _)| m.clone()).collect(), ..Default::default() };
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| IngestError::source(path, format!("{e}")))?;
        let line = i + 2;
        out.frames.push(i + 1);
        for (name, cols) in &parts {
            let get = |c: usize, axis: &str| coordinate(path, line, &format!("{name}_cam{camera}_{axis}"), rec.get(c).unwrap_or(""));
            let (x, y) = (get(cols[0].expect("checked"), "X")?, get(cols[1].expect("checked"), "Y")?);
            out.xy_px.push(if x.is_finite() && y.is_finite() { [x, y] } else { LOST });
        }
    }
    out.check_found(&format!("no marker tracked by camera {camera}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_one_camera_with_untracked_markers() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("points2d.csv");
        std::fs::write(
            &p,
            "snout_cam1_X,snout_cam1_Y,snout_cam2_X,snout_cam2_Y,tail_cam1_X,tail_cam1_Y,tail_cam2_X,tail_cam2_Y\n1,2,100,\
            200,5,6,500,600\nNaN,NaN,101,201,5.5,6.5,501,601\n",
        )
        .unwrap();
        let b = read(&p, 1).unwrap();
        assert_eq!(b.parts, ["snout", "tail"]);
        assert_eq!(b.frames, [1, 2]);
        assert_eq!(b.row(0), [[1.0, 2.0], [5.0, 6.0]]);
        assert!(b.row(1)[0][0].is_nan() && b.row(1)[1] == [5.5, 6.5]);
        assert_eq!(read(&p, 2).unwrap().row(1), [[101.0, 201.0], [501.0, 601.0]]);
        assert!(read(&p, 3).unwrap_err().to_string().contains("no camera 3 (the file has cameras 1, 2)"));
    }

    #[test]
    fn a_wrong_header_is_a_named_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("points2d.csv");
        std::fs::write(&p, "scorer,s,s\n").unwrap();
        let err = read(&p, 1).unwrap_err().to_string();
        assert!(err.contains("points2d.csv") && err.contains("column 1 is `scorer`"), "{err}");
        std::fs::write(&p, "a_cam1_X,a_cam1_Y\nNaN,NaN\n").unwrap();
        assert!(read(&p, 1).unwrap_err().to_string().contains("every point is lost (no marker tracked by camera 1)"));
    }
}
