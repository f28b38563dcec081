//! A run's mid-lines as the fitter sees them: per frame a time, whether tracking trusted it, and
//! K stations (mm, snout first) — read from `midlines.csv`.

use crate::error::FitError;
use sandswim_core::Flags;
use std::path::Path;

/// A frame's stations that were found (finite), in order: a body part another tracker lost in
/// one frame (below its likelihood cutoff, or not tracked) is NaN there and is left out of that
/// frame's fits, station by station, while the frame keeps its others.
pub fn found_stations(p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    p.iter().copied().filter(is_found).collect()
}

/// Whether a station was found (both coordinates finite; a lost one is NaN).
pub fn is_found(q: &[f64; 2]) -> bool {
    q[0].is_finite() && q[1].is_finite()
}

/// Whether a frame of `found` found stations out of `k` may enter fits: at least half of them,
/// and two.
pub fn holds_enough(found: usize, k: usize) -> bool {
    found >= 2 && 2 * found >= k
}

/// The mean of a frame's stations.
pub fn centroid(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len() as f64;
    [p.iter().map(|q| q[0]).sum::<f64>() / n, p.iter().map(|q| q[1]).sum::<f64>() / n]
}

/// The centroid of the mid-line's first `length` mm from the snout (arc-length weighted): the
/// line cut there, or carried on along its last segment if it is shorter. A tapered tail fades
/// into noise, so how much of it a tracker finds changes from frame to frame and drifts over a
/// run; the plain mean of the stations follows that and carries it into the body's speed and the
/// wave's phase. Anchored at the snout with one length for the whole run, it is a body-fixed point.
pub fn anchored_centroid(p: &[[f64; 2]], length: f64) -> [f64; 2] {
    let (mut acc, mut left) = ([0.0, 0.0], length);
    for w in p.windows(2) {
        let (a, b) = (w[0], w[1]);
        let seg = (b[0] - a[0]).hypot(b[1] - a[1]);
        if seg <= 0.0 {
            continue;
        }
        let used = seg.min(left);
        let u = 0.5 * used / seg;
        acc[0] += used * (a[0] + u * (b[0] - a[0]));
        acc[1] += used * (a[1] + u * (b[1] - a[1]));
        left -= used;
        if left <= 0.0 {
            break;
        }
    }
    if left > 0.0 && p.len() >= 2 {
        // Shorter than `length`: carried on straight from the last station.
        let (a, b) = (p[p.len() - 2], p[p.len() - 1]);
        let seg = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-12);
        let dir = [(b[0] - a[0]) / seg, (b[1] - a[1]) / seg];
        acc[0] += left * (b[0] + 0.5 * left * dir[0]);
        acc[1] += left * (b[1] + 0.5 * left * dir[1]);
    }
    if length <= 0.0 {
        return centroid(p);
    }
    [acc[0] / length, acc[1] / length]
}

/// Frames × stations, stations stored flat (`frame * k + station`).
#[derive(Clone, Debug, Default)]
pub struct MidlineSeries {
    /// Stations per frame.
    pub k: usize,
    pub frame: Vec<usize>,
    pub t_s: Vec<f64>,
    /// Whether the frame may enter fits (tracked, no disqualifying flag).
    pub usable: Vec<bool>,
    /// Station positions in mm (image axes: x right, y down); NaN where untracked.
    pub xy_mm: Vec<[f64; 2]>,
}

impl MidlineSeries {
    pub fn frames(&self) -> usize {
        self.t_s.len()
    }

    /// Stations of frame `i`.
    pub fn stations(&self, i: usize) -> &[[f64; 2]] {
        &self.xy_mm[i * self.k..(i + 1) * self.k]
    }

    /// Indices of the usable frames.
    pub fn usable_frames(&self) -> Vec<usize> {
        (0..self.frames()).filter(|&i| self.usable[i]).collect()
    }

    /// Each station's lateral displacement (mm) from the frame's centroid, across the travel
    /// axis (first to last usable centroid): frames × stations, NaN for unusable frames. What a
    /// kymograph shows.
    pub fn lateral_displacement(&self) -> Vec<f64> {
        let usable = self.usable_frames();
        let centroid = |i: usize| centroid(self.stations(i));
        let (Some(&a), Some(&b)) = (usable.first(), usable.last()) else { return vec![f64::NAN; self.xy_mm.len()] };
        let (ca, cb) = (centroid(a), centroid(b));
        let heading = (cb[1] - ca[1]).atan2(cb[0] - ca[0]);
        let (sn, cs) = heading.sin_cos();
        let mut out = Vec::with_capacity(self.xy_mm.len());
        for i in 0..self.frames() {
            if !self.usable[i] {
                out.extend(std::iter::repeat_n(f64::NAN, self.k));
                continue;
            }
            let c = centroid(i);
            out.extend(self.stations(i).iter().map(|p| -(p[0] - c[0]) * sn + (p[1] - c[1]) * cs));
        }
        out
    }

    /// Builds a series from frames of stations (tests, simulations): every frame usable.
    pub fn from_frames(t_s: Vec<f64>, frames: Vec<Vec<[f64; 2]>>) -> MidlineSeries {
        let k = frames.first().map_or(0, Vec::len);
        let n = frames.len();
        MidlineSeries { k, frame: (0..n).collect(), t_s, usable: vec![true; n], xy_mm: frames.into_iter().flatten().collect() }
    }

    /// Reads `midlines.csv` (columns `frame, t_s, station, …, x_mm, y_mm, quality, flags`):
    /// sandswim's, or one written from another tracker's body points (`sandswim fit`).
    pub fn read_csv(path: &Path) -> Result<MidlineSeries, FitError> {
        let err = |line: u64, what: &str| FitError::table(path, Some(line), what);
        let mut reader = csv::Reader::from_path(path).map_err(|e| FitError::table(path, None, e.to_string()))?;
        let header = reader.headers().map_err(|e| FitError::table(path, None, e.to_string()))?.clone();
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| FitError::table(path, None, format!("no `{name}` column (expected a sandswim midlines.csv)")))
        };
        let (c_frame, c_t, c_station, c_x, c_y) = (col("frame")?, col("t_s")?, col("station")?, col("x_mm")?, col("y_mm")?);
        let c_flags = header.iter().position(|h| h == "flags");
        let mut s = MidlineSeries::default();
        let mut current: Option<usize> = None;
        let mut stations: Vec<[f64; 2]> = Vec::new();
        let mut frame_ok = true;
        let mut record = csv::StringRecord::new();
        let finish = |s: &mut MidlineSeries, stations: &mut Vec<[f64; 2]>, ok: bool, line: u64| -> Result<(), FitError> {
            if s.k == 0 {
                s.k = stations.len();
            }
            if stations.len() != s.k {
                return Err(err(
                    line,
                    &format!("frame {} has {} stations, earlier frames {}", s.frame.last().copied().unwrap_or(0), stations.len(), s.k),
                ));
            }
            let found = found_stations(stations).len();
            s.usable.push(ok && holds_enough(found, s.k));
            s.xy_mm.append(stations);
            Ok(())
        };
        let mut last_line = 0;
        while reader.read_record(&mut record).map_err(|e| FitError::table(path, None, e.to_string()))? {
            let line = record.position().map_or(0, |p| p.line());
            last_line = line;
            let cell = |c: usize| record.get(c).unwrap_or("");
            let frame: usize = cell(c_frame).parse().map_err(|_| err(line, "`frame` is not a whole number"))?;
            let t: f64 = cell(c_t).parse().map_err(|_| err(line, "`t_s` is not a number"))?;
            let station: usize = cell(c_station).parse().map_err(|_| err(line, "`station` is not a whole number"))?;
            if current != Some(frame) {
                if current.is_some() {
                    finish(&mut s, &mut stations, frame_ok, line)?;
                }
                current = Some(frame);
                s.frame.push(frame);
                s.t_s.push(t);
                frame_ok = true;
            }
            if station != stations.len() {
                return Err(err(line, &format!("station {station} out of order (expected {})", stations.len())));
            }
            let (x, y) = (cell(c_x), cell(c_y));
            let flags = c_flags.map(|c| Flags::parse(cell(c))).unwrap_or_default();
            // A frame is usable when its flags allow it and it holds at least half its
            // stations; an empty station in a usable frame is a point lost there (another
            // tracker's), left out of that frame alone.
            if !flags.usable() {
                frame_ok = false;
            }
            let num = |v: &str| {
                if v.is_empty() {
                    Ok(f64::NAN)
                } else {
                    v.parse::<f64>().map_err(|_| err(line, "`x_mm`/`y_mm` is not a number"))
                }
            };
            stations.push([num(x)?, num(y)?]);
        }
        if current.is_some() {
            finish(&mut s, &mut stations, frame_ok, last_line)?;
        }
        if s.frames() == 0 {
            return Err(FitError::table(path, None, "no mid-lines (the file has no rows)"));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchored_centroid_ignores_how_much_tail_was_found() {
        // A bent line; the same body with its last 3 mm missing has the same anchored centroid.
        let line: Vec<[f64; 2]> = (0..=40)
            .map(|i| {
                let s = i as f64 * 2.0;
                [s, 5.0 * (s / 13.0).sin()]
            })
            .collect();
        let len: f64 = line.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
        let cut = &line[..39];
        let a = anchored_centroid(&line, 0.9 * len);
        let b = anchored_centroid(cut, 0.9 * len);
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9, "{a:?} {b:?}");
        assert!((centroid(&line)[0] - centroid(cut)[0]).abs() > 0.5);
        // A straight line carried on past its end.
        let a = anchored_centroid(&[[0.0, 0.0], [10.0, 0.0]], 20.0);
        assert!((a[0] - 10.0).abs() < 1e-12 && a[1].abs() < 1e-12, "{a:?}");
    }

    #[test]
    fn reads_frames_and_flags() {
        let tmp = std::env::temp_dir().join(format!("sandswim-midlines-{}.csv", std::process::id()));
        std::fs::write(
            &tmp,
            "frame,t_s,station,s_mm,x_px,y_px,x_mm,y_mm,quality,flags\n0,0.0,0,0,1,2,0.1,0.2,1,\n0,0.0,1,1,1,2,0.3,0.4,1,\n1,0.01,0,,,,,,0,\
                no-body\n1,0.01,1,,,,,,0,no-body\n2,0.02,0,0,1,2,0.1,0.2,1,rejoined\n2,0.02,1,0,1,2,0.5,0.6,1,rejoined\n",
        )
        .unwrap();
        let s = MidlineSeries::read_csv(&tmp).unwrap();
        assert_eq!((s.k, s.frames()), (2, 3));
        assert_eq!(s.usable, vec![true, false, true]);
        assert_eq!(s.stations(2)[1], [0.5, 0.6]);
        std::fs::write(&tmp, "frame,t_s,station,x_mm,y_mm\n0,0,0,1,1\n0,0,2,1,1\n").unwrap();
        let e = MidlineSeries::read_csv(&tmp).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("out of order"), "{e}");
        std::fs::remove_file(&tmp).ok();
    }
}
