//! DeepLabCut's CSV: three header rows — `scorer`, `bodyparts`, `coords` — or four with
//! `individuals` after `scorer` (multi-animal projects); then one row per frame, its first cell
//! the frame index (or, in labelled-data files, the image's path), then `x, y, likelihood` per
//! body part (`x, y` alone in labelled data).

use super::{coordinate, BodyPoints, LOST};
use crate::IngestError;
use std::path::Path;

/// Reads a DeepLabCut CSV. Points whose likelihood is under `pcutoff` are lost. Where the file
/// holds several individuals, `individual` names the one to read (required then).
pub fn read(path: &Path, pcutoff: f64, individual: Option<&str>) -> Result<BodyPoints, IngestError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_path(path)
        .map_err(|e| IngestError::source(path, format!("{e}")))?;
    let mut rows = reader.records();
    let mut header: Vec<Vec<String>> = Vec::new();
    let expected = "a DeepLabCut CSV: header rows `scorer`, [`individuals`,] `bodyparts`, `coords`";
    while header.last().is_none_or(|r| r.first().map(String::as_str) != Some("coords")) {
        let rec = rows
            .next()
            .ok_or_else(|| IngestError::source(path, format!("ended inside the header (expected {expected})")))?
            .map_err(|e| IngestError::source(path, format!("{e}")))?;
        let row: Vec<String> = rec.iter().map(|c| c.trim().to_string()).collect();
        let name = row.first().cloned().unwrap_or_default();
        let want: &[&str] = match header.len() {
            0 => &["scorer"],
            1 => &["individuals", "bodyparts"],
            2 if header[1][0] == "individuals" => &["bodyparts"],
            _ => &["coords"],
        };
        if !want.contains(&name.as_str()) {
            return Err(IngestError::source(
                path,
                format!(
                    "line {}: `{name}` where {} was expected (expected {expected})",
                    header.len() + 1,
                    want.iter().map(|w| format!("`{w}`")).collect::<Vec<_>>().join(" or ")
                ),
            ));
        }
        header.push(row);
    }
    let row_of = |name: &str| header.iter().find(|r| r[0] == name);
    let (parts_row, coords) = (row_of("bodyparts").expect("checked above"), row_of("coords").expect("checked above"));
    let individuals = row_of("individuals");
    let width = coords.len();
    if parts_row.len() != width || individuals.is_some_and(|r| r.len() != width) {
        return Err(IngestError::source(
            path,
            format!("header rows of unequal length ({} body-part cells, {} coordinate cells)", parts_row.len(), width),
        ));
    }
    // Which individual's columns.
    let mut names: Vec<String> = Vec::new();
    if let Some(ind) = individuals {
        for n in &ind[1..] {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
    }
    let chosen: Option<String> = match (individual, names.len()) {
        (Some(want), _) if !names.iter().any(|n| n == want) => {
            return Err(IngestError::source(
                path,
                format!(
                    "no individual `{want}` (the file has {})",
                    if names.is_empty() { "none: it is a single-animal file".to_string() } else { names.join(", ") }
                ),
            ))
        }
        (Some(want), _) => Some(want.to_string()),
        (None, n) if n > 1 => {
            return Err(IngestError::source(
                path,
                format!("holds {n} individuals ({}); name the one to fit with --individual", names.join(", ")),
            ))
        }
        (None, _) => names.first().cloned(),
    };
    // Per part: its x, y and (optional) likelihood columns.
    let mut parts: Vec<(String, [Option<usize>; 3])> = Vec::new();
    for c in 1..width {
        if let (Some(ind), Some(chosen)) = (individuals, &chosen) {
            if &ind[c] != chosen {
                continue;
            }
        }
        let part = &parts_row[c];
        let slot = match coords[c].as_str() {
            "x" => 0,
            "y" => 1,
            "likelihood" => 2,
            other => {
                return Err(IngestError::source(path, format!("column {}: coordinate `{other}` (expected x, y or likelihood)", c + 1)))
            }
        };
        match parts.iter_mut().find(|(p, _)| p == part) {
            Some((_, cols)) => cols[slot] = Some(c),
            None => {
                let mut cols = [None; 3];
                cols[slot] = Some(c);
                parts.push((part.clone(), cols));
            }
        }
    }
    if let Some((p, _)) = parts.iter().find(|(_, c)| c[0].is_none() || c[1].is_none()) {
        return Err(IngestError::source(path, format!("body part `{p}` lacks an x or a y column")));
    }
    if parts.is_empty() {
        return Err(IngestError::source(path, "no body parts in the header"));
    }
    let mut out = BodyPoints { source: path.to_path_buf(), parts: parts.iter().map(|(p, _)| p.clone()).collect(), ..Default::default() };
    let mut below = 0usize;
    for (i, rec) in rows.enumerate() {
        let rec = rec.map_err(|e| IngestError::source(path, format!("{e}")))?;
        let line = header.len() + i + 1;
        if rec.len() != width {
            return Err(IngestError::source(path, format!("line {line}: {} cells, the header has {width}", rec.len())));
        }
        out.frames.push(rec[0].trim().parse::<usize>().unwrap_or(i));
        for (name, cols) in &parts {
            let get = |c: usize| coordinate(path, line, &format!("{name} {}", coords[c]), &rec[c]);
            let (x, y) = (get(cols[0].expect("checked"))?, get(cols[1].expect("checked"))?);
            let likely = match cols[2] {
                Some(c) => get(c)?,
                None => 1.0,
            };
            if likely.is_finite() && likely < pcutoff && x.is_finite() {
                below += 1;
            }
            out.xy_px.push(if likely >= pcutoff && x.is_finite() && y.is_finite() { [x, y] } else { LOST });
        }
    }
    out.check_found(&format!("{below} points under the likelihood cutoff {pcutoff}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("points.csv");
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    /// A single-animal file, as DeepLabCut's `analyze_videos` writes it: three header rows.
    #[test]
    fn reads_a_single_animal_file_with_its_cutoff() {
        let (_d, p) = write(
            "scorer,DLC_resnet50_fishJan1shuffle1_100000,DLC_resnet50_fishJan1shuffle1_100000,DLC_resnet50_fishJan1shuffle1_100000,\
                DLC_resnet50_fishJan1shuffle1_100000,DLC_resnet50_fishJan1shuffle1_100000,DLC_resnet50_fishJan1shuffle1_100000\nbodyparts,\
                snout,snout,snout,tail,tail,tail\ncoords,x,y,likelihood,x,y,likelihood\n0,10.5,20.0,0.99,30.0,21.0,0.95\n1,11.0,20.5,0.30,\
                31.0,22.0,0.97\n",
        );
        let b = read(&p, 0.6, None).unwrap();
        assert_eq!(b.parts, ["snout", "tail"]);
        assert_eq!(b.frames, [0, 1]);
        assert_eq!(b.row(0), [[10.5, 20.0], [30.0, 21.0]]);
        assert!(b.row(1)[0][0].is_nan() && b.row(1)[1] == [31.0, 22.0]);
    }

    /// A multi-animal file (four header rows): one individual is read, by name.
    #[test]
    fn reads_one_individual_of_several() {
        let (_d, p) = write(
            "scorer,s,s,s,s,s,s\nindividuals,a,a,a,b,b,b\nbodyparts,snout,snout,snout,snout,snout,snout\ncoords,x,y,likelihood,x,y,\
                likelihood\n0,1,2,0.9,5,6,0.9\n",
        );
        let err = read(&p, 0.6, None).unwrap_err().to_string();
        assert!(err.contains("2 individuals (a, b)") && err.contains("--individual"), "{err}");
        let b = read(&p, 0.6, Some("b")).unwrap();
        assert_eq!(b.row(0), [[5.0, 6.0]]);
        assert!(read(&p, 0.6, Some("c")).unwrap_err().to_string().contains("no individual `c`"));
    }

    /// Bad input: a wrong header, a short row, everything under the cutoff.
    #[test]
    fn bad_files_are_named_errors() {
        let (_d, p) = write("frame,snout_x,snout_y\n0,1,2\n");
        let err = read(&p, 0.6, None).unwrap_err().to_string();
        assert!(err.contains("points.csv") && err.contains("`frame` where `scorer` was expected"), "{err}");
        let (_d, p) = write("scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,y,likelihood\n0,1,2\n");
        assert!(read(&p, 0.6, None).unwrap_err().to_string().contains("line 4: 3 cells, the header has 4"));
        let (_d, p) = write("scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,y,likelihood\n0,1,2,0.1\n1,1,2,0.2\n");
        let err = read(&p, 0.6, None).unwrap_err().to_string();
        assert!(err.contains("every point is lost (2 points under the likelihood cutoff 0.6)"), "{err}");
    }
}
