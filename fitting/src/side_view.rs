//! The vertical plane from a side view: each frame's mid-line as depth below the bed's surface
//! against the position along the travel axis, and what a run reports of it — the body's pitch,
//! the entry angle and the time to bury, the steady swimming depth and how fast it changes.
//!
//! Definitions (the same for a render's truth and for a measured run):
//! - the **head's** and the **tail's** depth are the medians of the first and the last tenth of
//!   the stations (a skeleton's end hooks by a few pixels);
//! - a frame is **entering** when the head is below the surface (depth > 0: the body's mid-plane,
//!   not its back) and the tail is not — or the frame's mid-line ends at the surface, the rest of
//!   the body above it unseen (an x-ray saturates in the air) — and **buried** when both are below
//!   and the whole body is seen;
//! - **pitch**: the angle of the least-squares line through the stations, depth against the
//!   position along the axis, positive when the head is deeper than the tail (nose down);
//! - **entry angle**: the angle of the head's path into the bed over the entering frames, while
//!   the head is within the top 80 % of the depth it reaches in them (where the path levels off
//!   it no longer dives): the least-squares slope of its depth against its position along the axis
//!   (at least [`MIN_ENTRY_FRAMES`] frames);
//! - **time to bury**: from the head's arrival at the surface — the first frame with the head
//!   below after one with it above, or, where the part in the air is unseen, when the seen
//!   length of the entering frames, extrapolated linearly in time, is zero — to the first buried
//!   frame;
//! - **steady** frames: buried frames within [`LEVEL_DEG`] of level; the **swimming depth** is their
//!   mean depth (mean over the stations), its SE from four consecutive blocks, and the
//!   **vertical speed** the slope of that depth against time (positive: sinking).

use crate::run_fit::Estimate;
use sandswim_core::line_fit::line_fit;
use sandswim_core::median::median;

/// Frames of the head's dive an entry angle needs.
pub const MIN_ENTRY_FRAMES: usize = 5;

/// A steady frame's pitch is within this of level (degrees).
pub const LEVEL_DEG: f64 = 2.0;

/// One frame's mid-line, head first: position along the travel axis and depth below the
/// surface of each station (mm).
#[derive(Clone, Debug)]
pub struct SideFrame {
    pub t_s: f64,
    pub along_mm: Vec<f64>,
    pub depth_mm: Vec<f64>,
    /// The mid-line stops at the surface: the rest of the body is above it and not seen.
    pub ends_at_surface: bool,
}

impl SideFrame {
    /// Stations in the tenth at each end.
    fn end(&self) -> usize {
        (self.depth_mm.len() / 10).max(1)
    }
    pub fn head_depth(&self) -> f64 {
        median(&mut self.depth_mm[..self.end().min(self.depth_mm.len())].to_vec())
    }
    pub fn tail_depth(&self) -> f64 {
        median(&mut self.depth_mm[self.depth_mm.len().saturating_sub(self.end())..].to_vec())
    }
    pub fn mean_depth(&self) -> f64 {
        self.depth_mm.iter().sum::<f64>() / self.depth_mm.len().max(1) as f64
    }
    pub fn buried(&self) -> bool {
        !self.ends_at_surface && self.head_depth() > 0.0 && self.tail_depth() > 0.0
    }
    pub fn entering(&self) -> bool {
        self.head_depth() > 0.0 && (self.ends_at_surface || self.tail_depth() <= 0.0)
    }
    /// The mid-line's length as seen (mm).
    pub fn length_mm(&self) -> f64 {
        self.along_mm.windows(2).zip(self.depth_mm.windows(2)).map(|(a, z)| (a[1] - a[0]).hypot(z[1] - z[0])).sum()
    }

    /// The pitch (degrees; positive: head deeper, nose down).
    pub fn pitch_deg(&self) -> f64 {
        let n = self.along_mm.len().min(self.depth_mm.len());
        if n < 2 {
            return f64::NAN;
        }
        let points: Vec<(f64, f64)> = self.along_mm[..n].iter().copied().zip(self.depth_mm[..n].iter().copied()).collect();
        // Depth rises towards the head when the slope's sign agrees with the head's side.
        let head_side = (self.along_mm[0] - self.along_mm[n - 1]).signum();
        line_fit(&points).map_or(f64::NAN, |(_, b)| (b * head_side).atan().to_degrees())
    }
}

/// What a run reports of the vertical plane.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SideMeasures {
    /// Swimming depth of the mid-line over the steady frames (mm) and its SE.
    pub depth_mm: Estimate,
    /// Mean pitch over the buried frames (degrees).
    pub pitch_deg: f64,
    pub entry_angle_deg: f64,
    pub time_to_bury_s: f64,
    /// Slope of the steady frames' depth against time (mm/s; positive: sinking).
    pub vertical_speed_mm_s: f64,
    pub frames_buried: usize,
    pub frames_steady: usize,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The standard error of a mean of correlated samples, from four consecutive blocks.
fn block_se(v: &[f64]) -> f64 {
    if v.len() < 8 {
        return f64::NAN;
    }
    let blocks: Vec<f64> = v.chunks(v.len().div_ceil(4)).map(mean).collect();
    let (m, k) = (mean(&blocks), blocks.len() as f64);
    (blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>() / (k * (k - 1.0))).sqrt()
}

/// The angle (degrees, positive: into the bed) of a path of (position along the axis, depth)
/// points by least squares, whichever way along the axis it runs.
fn path_angle_deg(path: &[(f64, f64)]) -> f64 {
    if path.len() < MIN_ENTRY_FRAMES {
        return f64::NAN;
    }
    let forward = (path[path.len() - 1].0 - path[0].0).signum();
    line_fit(path).map_or(f64::NAN, |(_, b)| (b * forward).atan().to_degrees())
}

/// The run's measures from its frames in time order (NaN where the run does not show it).
pub fn measure(frames: &[SideFrame]) -> SideMeasures {
    let buried: Vec<&SideFrame> = frames.iter().filter(|f| f.buried()).collect();
    let steady: Vec<&SideFrame> = buried.iter().copied().filter(|f| f.pitch_deg().abs() <= LEVEL_DEG).collect();
    let depths: Vec<f64> = steady.iter().map(|f| f.mean_depth()).collect();
    let entering: Vec<(f64, f64)> =
        frames.iter().filter(|f| f.entering()).filter_map(|f| f.along_mm.first().map(|&x| (x, f.head_depth()))).collect();
    let deepest = entering.iter().map(|p| p.1).fold(0.0, f64::max);
    let diving: Vec<(f64, f64)> = entering.into_iter().filter(|p| p.1 <= 0.8 * deepest).collect();
    // The head reaching the surface is seen only after a frame with it above.
    let sliding_in: Vec<(f64, f64)> = frames.iter().filter(|f| f.ends_at_surface && f.entering()).map(|f| (f.t_s, f.length_mm())).collect();
    let head_in = frames.windows(2).find(|w| w[0].head_depth() <= 0.0 && w[1].head_depth() > 0.0).map(|w| w[1].t_s).or_else(|| {
        // The seen length grows as the body slides in: where its line meets zero.
        let (a, b) = line_fit(&sliding_in)?;
        (sliding_in.len() >= MIN_ENTRY_FRAMES && b > 0.0).then(|| -a / b)
    });
    let first_buried = frames.iter().find(|f| f.buried()).map(|f| f.t_s);
    let time_to_bury_s = match (head_in, first_buried) {
        (Some(a), Some(b)) if b >= a => b - a,
        _ => f64::NAN,
    };
    let vertical_speed_mm_s = if steady.len() >= 3 {
        let t_depth: Vec<(f64, f64)> = steady.iter().map(|f| f.t_s).zip(depths.iter().copied()).collect();
        line_fit(&t_depth).map_or(f64::NAN, |(_, b)| b)
    } else {
        f64::NAN
    };
    SideMeasures {
        depth_mm: Estimate::new(mean(&depths), block_se(&depths)),
        pitch_deg: mean(&buried.iter().map(|f| f.pitch_deg()).filter(|p| p.is_finite()).collect::<Vec<_>>()),
        entry_angle_deg: path_angle_deg(&diving),
        time_to_bury_s,
        vertical_speed_mm_s,
        frames_buried: buried.len(),
        frames_steady: steady.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight body of 100 mm moving along +x at 100 mm/s into the bed at 20° down to 25 mm.
    fn diving(frames: usize) -> Vec<SideFrame> {
        let tan = 20f64.to_radians().tan();
        (0..frames)
            .map(|i| {
                let t = i as f64 * 0.01;
                let head = -20.0 + 100.0 * t;
                let along: Vec<f64> = (0..11).map(|k| head - 10.0 * k as f64).collect();
                let depth = along.iter().map(|&x| (x * tan).clamp(-8.0, 25.0)).collect();
                SideFrame { t_s: t, along_mm: along, depth_mm: depth, ends_at_surface: false }
            })
            .collect()
    }

    #[test]
    fn a_dive_gives_its_angle_depth_and_time_to_bury() {
        let m = measure(&diving(300));
        assert!((m.entry_angle_deg - 20.0).abs() < 0.5, "entry {}", m.entry_angle_deg);
        assert!((m.depth_mm.value - 25.0).abs() < 0.3 && m.depth_mm.se < 0.1, "{:?}", m.depth_mm);
        assert!(m.vertical_speed_mm_s.abs() < 1.0, "{}", m.vertical_speed_mm_s);
        // The head crosses the surface at x = 0 (t = 0.2 s), the tail 100 mm later (t = 1.2 s);
        // frames every 10 ms.
        assert!((m.time_to_bury_s - 1.0).abs() <= 0.011, "{}", m.time_to_bury_s);
        assert!(m.frames_steady > 0 && m.frames_buried >= m.frames_steady);
    }

    /// The same dive as an x-ray that saturates in the air sees it: only the part in the sand,
    /// the mid-line ending at the surface while the body enters.
    #[test]
    fn a_dive_seen_only_below_the_surface() {
        let seen: Vec<SideFrame> = diving(300)
            .into_iter()
            .filter_map(|f| {
                let below: Vec<usize> = (0..f.depth_mm.len()).filter(|&k| f.depth_mm[k] > 0.0).collect();
                (below.len() >= 2).then(|| SideFrame {
                    t_s: f.t_s,
                    along_mm: below.iter().map(|&k| f.along_mm[k]).collect(),
                    depth_mm: below.iter().map(|&k| f.depth_mm[k]).collect(),
                    ends_at_surface: below.len() < f.depth_mm.len(),
                })
            })
            .collect();
        let m = measure(&seen);
        assert!((m.entry_angle_deg - 20.0).abs() < 0.5, "entry {}", m.entry_angle_deg);
        // The seen length's line meets zero when the head reaches the surface (to within the
        // stations' 10 mm, 0.1 s of travel, that quantise the seen length).
        assert!((m.time_to_bury_s - 1.0).abs() <= 0.05, "{}", m.time_to_bury_s);
        assert!((m.depth_mm.value - 25.0).abs() < 0.3);
    }

    #[test]
    fn pitch_sign_follows_the_head_whichever_way_it_faces() {
        let f = |along: Vec<f64>, depth: Vec<f64>| SideFrame { t_s: 0.0, along_mm: along, depth_mm: depth, ends_at_surface: false };
        assert!((f(vec![10.0, 0.0], vec![10.0, 0.0]).pitch_deg() - 45.0).abs() < 1e-9);
        assert!((f(vec![0.0, 10.0], vec![10.0, 0.0]).pitch_deg() - 45.0).abs() < 1e-9);
        assert!((f(vec![0.0, 10.0], vec![0.0, 10.0]).pitch_deg() + 45.0).abs() < 1e-9);
    }

    #[test]
    fn a_run_already_buried_has_no_entry_and_a_sinking_one_its_speed() {
        let frames: Vec<SideFrame> = (0..50)
            .map(|i| SideFrame {
                t_s: i as f64 * 0.1,
                along_mm: vec![10.0, 0.0],
                depth_mm: vec![20.0 + 0.2 * i as f64; 2],
                ends_at_surface: false,
            })
            .collect();
        let m = measure(&frames);
        assert!(m.entry_angle_deg.is_nan() && m.time_to_bury_s.is_nan());
        assert!((m.vertical_speed_mm_s - 2.0).abs() < 1e-9, "{}", m.vertical_speed_mm_s);
        assert!(m.depth_mm.se > 0.0);
    }
}
