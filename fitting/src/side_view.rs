//! The vertical plane from a side view: each frame's mid-line as depth below the bed's surface
//! against the position along the travel axis, and what a run reports of it — the body's pitch,
//! the entry angle and the time to bury, the steady swimming depth and how fast it changes.
//!
//! Definitions (the same for a render's truth and for a measured run):
//! - the **head's** and the **tail's** depth are the medians of the first and the last tenth of
//!   the stations (a skeleton's end hooks by a few pixels);
//! - a frame's **length in the sand** is its mid-line's length below the surface (depth > 0: the
//!   body's mid-plane, not its back); the run's **body** is its median over the frames with the
//!   tail tip below the surface and the mid-line not ending at it;
//! - a frame is **whole** when its tail tip is below the surface, its mid-line does not end at
//!   the surface (the rest of the body above it unseen: an x-ray saturates in the air) and it
//!   shows at least [`WHOLE`] of the body; frames before the first whole one (of which most of
//!   the next [`PERSIST`] are whole too) with some of the body in the sand are **entering**,
//!   whole ones from it on **buried**; the run's **pitch** is the median over the buried frames;
//! - **pitch**: the angle of the least-squares line through the stations at least the margin
//!   (below) from either end, depth against the position along the axis, positive when the head
//!   is deeper than the tail (nose down);
//! - the **margin**: [`MARGIN_HALF_WIDTHS`] of the body's half width at half maximum seen
//!   side-on; above that depth an x-ray sees only the body's part below the surface (its middle
//!   lies deeper than the mid-line), and within it of an end a column through an inclined body
//!   crosses the end's cap;
//! - **entry angle**: one least-squares slope through the entering frames with at least
//!   [`MIN_ENTRY_LENGTH`] of the body in the sand, each frame's points about their own mean, of
//!   the stations at least the margin deep and from the head, while the head is within the top
//!   80 % of the depth it reaches in them (where the path levels off it no longer dives); at
//!   least [`MIN_ENTRY_FRAMES`] frames;
//! - **time to bury**: from the head's arrival at the surface — the first frame with some of the
//!   body in the sand — to the first whole frame (a render's truth takes the snout's and the
//!   tail tip's crossings of the surface, interpolated between frames);
//! - **steady** frames: buried frames within [`LEVEL_DEG`] of level; the **swimming depth** is their
//!   mean depth (mean over the stations), its SE from four consecutive blocks, and the
//!   **vertical speed** the slope of that depth against time (positive: sinking).

use crate::run_fit::Estimate;
use sandswim_core::line_fit::line_fit;
use sandswim_core::median::median;

/// Frames of the head's dive an entry angle needs.
pub const MIN_ENTRY_FRAMES: usize = 5;

/// The entry's angle and the pitch are read from the stations at least this many of the body's
/// half widths at half maximum (seen side-on) deep and from the body's ends.
pub const MARGIN_HALF_WIDTHS: f64 = 1.5;

/// Frames from the first whole one of which most must be whole too.
pub const PERSIST: usize = 5;

/// Part of the body a frame shows to count as whole.
pub const WHOLE: f64 = 0.85;

/// Part of the body in the sand a frame needs for its angle to count in the entry's.
pub const MIN_ENTRY_LENGTH: f64 = 0.2;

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
    /// Whether the frame shows the whole body in the sand: not ending at the surface, its tail
    /// tip below it, its length in the sand (`length_mm`) at least [`WHOLE`] of `body_mm`.
    fn whole(&self, length_mm: f64, body_mm: f64) -> bool {
        length_mm > 0.0 && !self.ends_at_surface && self.depth_mm.last().is_some_and(|&z| z > 0.0) && length_mm >= WHOLE * body_mm
    }

    /// The length (mm) of the mid-line below the surface, the crossing interpolated.
    pub fn sand_length_mm(&self) -> f64 {
        self.along_mm
            .windows(2)
            .zip(self.depth_mm.windows(2))
            .map(|(a, z)| {
                let full = (a[1] - a[0]).hypot(z[1] - z[0]);
                match (z[0] > 0.0, z[1] > 0.0) {
                    (true, true) => full,
                    (false, false) => 0.0,
                    _ => full * z[0].max(z[1]) / (z[0] - z[1]).abs(),
                }
            })
            .sum()
    }

    /// The part in the sand for the entry's angle: (along, depth) of the stations at least
    /// `margin_mm` deep and at least `margin_mm` from the deep end (the head, first): a column
    /// through the inclined body near its end crosses the end's cap, not the mid-line.
    fn entry_part(&self, margin_mm: f64) -> Vec<(f64, f64)> {
        let (Some(&a0), Some(&z0)) = (self.along_mm.first(), self.depth_mm.first()) else {
            return Vec::new();
        };
        self.along_mm
            .iter()
            .zip(&self.depth_mm)
            .filter(|(&a, &z)| z >= margin_mm.max(0.0) && (a - a0).hypot(z - z0) >= margin_mm)
            .map(|(&a, &z)| (a, z))
            .collect()
    }

    /// The mid-line's length as seen (mm).
    pub fn length_mm(&self) -> f64 {
        self.along_mm.windows(2).zip(self.depth_mm.windows(2)).map(|(a, z)| (a[1] - a[0]).hypot(z[1] - z[0])).sum()
    }

    /// The pitch (degrees; positive: head deeper, nose down) of the stations at least
    /// `margin_mm` from either end (all where fewer than three are).
    pub fn pitch_deg(&self, margin_mm: f64) -> f64 {
        let n = self.along_mm.len().min(self.depth_mm.len());
        if n < 2 {
            return f64::NAN;
        }
        let all: Vec<(f64, f64)> = self.along_mm[..n].iter().copied().zip(self.depth_mm[..n].iter().copied()).collect();
        let off_ends = |p: &&(f64, f64)| {
            let from = |q: (f64, f64)| (p.0 - q.0).hypot(p.1 - q.1);
            from(all[0]) >= margin_mm && from(all[n - 1]) >= margin_mm
        };
        let interior: Vec<(f64, f64)> = all.iter().filter(off_ends).copied().collect();
        let points = if interior.len() >= 3 { interior } else { all };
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
    /// Median pitch over the buried frames (degrees).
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

/// How the body went in: the run's body length in the sand, its entry angle, and the times its
/// head reached the surface and its first whole frame (NaN where the run does not show them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    pub body_mm: f64,
    pub angle_deg: f64,
    pub head_in_s: f64,
    /// The first whole frame's time (∞ when none is).
    pub buried_s: f64,
    /// Depth and distance from the ends (mm) of the stations angles are read from.
    pub margin_mm: f64,
}

impl Entry {
    /// `hwhm_mm`: the body's half width at half maximum seen side-on (see [`measure`]).
    pub fn of(frames: &[SideFrame], hwhm_mm: f64) -> Entry {
        let margin_mm = MARGIN_HALF_WIDTHS * hwhm_mm;
        let lengths: Vec<f64> = frames.iter().map(SideFrame::sand_length_mm).collect();
        // The median over the frames that may be whole: not ending at the surface, the tail in.
        let mut seen: Vec<f64> = (0..frames.len()).filter(|&k| frames[k].whole(lengths[k], 0.0)).map(|k| lengths[k]).collect();
        let body_mm = if seen.is_empty() { 0.0 } else { median(&mut seen) };
        let whole = |k: usize| frames[k].whole(lengths[k], body_mm);
        // The first whole frame that most of the next few are too: one frame's mid-line can pass
        // for the whole body while its tail is still at the surface.
        let settled = |k: usize| {
            let next: Vec<usize> = (k..frames.len()).take(PERSIST).collect();
            2 * next.iter().filter(|&&j| whole(j)).count() > next.len()
        };
        let first = (0..frames.len()).find(|&k| whole(k) && settled(k));
        let buried_s = first.map_or(f64::INFINITY, |k| frames[k].t_s);
        let entering: Vec<usize> = (0..first.unwrap_or(frames.len())).filter(|&k| lengths[k] > 0.0).collect();
        // The angle, from the frames with enough of the body in to read it, still diving.
        let long: Vec<usize> = entering.iter().copied().filter(|&k| lengths[k] >= MIN_ENTRY_LENGTH * body_mm).collect();
        let deepest = long.iter().map(|&k| frames[k].head_depth()).fold(0.0, f64::max);
        // One slope through every frame's part about its own mean (the head's way positive):
        // a long part weighs as its spread, a short noisy one little.
        let (mut sxz, mut sxx, mut used) = (0.0, 0.0, 0usize);
        for f in long.iter().map(|&k| &frames[k]).filter(|f| f.head_depth() <= 0.8 * deepest) {
            let part = f.entry_part(margin_mm);
            if part.len() < 3 {
                continue;
            }
            let forward = (f.along_mm[0] - f.along_mm[f.along_mm.len() - 1]).signum();
            let (mx, mz) = (mean(&part.iter().map(|p| p.0).collect::<Vec<_>>()), mean(&part.iter().map(|p| p.1).collect::<Vec<_>>()));
            for p in &part {
                sxz += forward * (p.0 - mx) * (p.1 - mz);
                sxx += (p.0 - mx).powi(2);
            }
            used += 1;
        }
        let angle_deg = if used >= MIN_ENTRY_FRAMES && sxx > 0.0 { (sxz / sxx).atan().to_degrees() } else { f64::NAN };
        // The head's arrival: the first frame with the body in the sand. (The length in the
        // sand grows unevenly as the undulating front swings across the view: a line through
        // it, on a render's true stations, put the arrival 0.07 s early.)
        let head_in_s = entering.first().map_or(f64::NAN, |&k| frames[k].t_s);
        Entry { body_mm, angle_deg, head_in_s, buried_s, margin_mm }
    }

    /// Whether `f` is entering: before the first whole frame, some of it in the sand.
    pub fn entering(&self, f: &SideFrame) -> bool {
        f.t_s < self.buried_s && f.sand_length_mm() > 0.0
    }

    /// Whether `f` is buried: whole, from the first whole frame on.
    pub fn buried(&self, f: &SideFrame) -> bool {
        f.t_s >= self.buried_s && f.whole(f.sand_length_mm(), self.body_mm)
    }
}

/// The run's measures from its frames in time order (NaN where the run does not show it).
/// `hwhm_mm`: the body's half width at half maximum seen side-on; the entry's angle and the
/// pitch are read from the stations [`MARGIN_HALF_WIDTHS`] of it deep and from the body's
/// ends (shallower, an x-ray sees only the body's part below the surface, and its middle lies
/// deeper than the mid-line; near an end a column through an inclined body crosses the end's
/// cap).
pub fn measure(frames: &[SideFrame], hwhm_mm: f64) -> SideMeasures {
    let entry = Entry::of(frames, hwhm_mm);
    let buried: Vec<&SideFrame> = frames.iter().filter(|f| entry.buried(f)).collect();
    let pitch = |f: &SideFrame| f.pitch_deg(entry.margin_mm);
    let steady: Vec<&SideFrame> = buried.iter().copied().filter(|f| pitch(f).abs() <= LEVEL_DEG).collect();
    let depths: Vec<f64> = steady.iter().map(|f| f.mean_depth()).collect();
    let vertical_speed_mm_s = if steady.len() >= 3 {
        let t_depth: Vec<(f64, f64)> = steady.iter().map(|f| f.t_s).zip(depths.iter().copied()).collect();
        line_fit(&t_depth).map_or(f64::NAN, |(_, b)| b)
    } else {
        f64::NAN
    };
    SideMeasures {
        depth_mm: Estimate::new(mean(&depths), block_se(&depths)),
        pitch_deg: {
            let mut p: Vec<f64> = buried.iter().map(|f| pitch(f)).filter(|p| p.is_finite()).collect();
            if p.is_empty() {
                f64::NAN
            } else {
                median(&mut p)
            }
        },
        entry_angle_deg: entry.angle_deg,
        time_to_bury_s: Some(entry.buried_s - entry.head_in_s).filter(|d| d.is_finite() && *d >= 0.0).unwrap_or(f64::NAN),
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
        let m = measure(&diving(300), 3.0);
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
        let m = measure(&seen, 0.0);
        assert!((m.entry_angle_deg - 20.0).abs() < 0.5, "entry {}", m.entry_angle_deg);
        // A mid-line needs two stations below, 10 mm apart: the body is first seen 0.1 s after
        // the head's crossing, and the time to bury is that much short.
        assert!((m.time_to_bury_s - 0.9).abs() <= 0.011, "{}", m.time_to_bury_s);
        assert!((m.depth_mm.value - 25.0).abs() < 0.3);
    }

    #[test]
    fn pitch_sign_follows_the_head_whichever_way_it_faces() {
        let f = |along: Vec<f64>, depth: Vec<f64>| SideFrame { t_s: 0.0, along_mm: along, depth_mm: depth, ends_at_surface: false };
        assert!((f(vec![10.0, 0.0], vec![10.0, 0.0]).pitch_deg(0.0) - 45.0).abs() < 1e-9);
        assert!((f(vec![0.0, 10.0], vec![10.0, 0.0]).pitch_deg(0.0) - 45.0).abs() < 1e-9);
        assert!((f(vec![0.0, 10.0], vec![0.0, 10.0]).pitch_deg(0.0) + 45.0).abs() < 1e-9);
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
        let m = measure(&frames, 0.0);
        assert!(m.entry_angle_deg.is_nan() && m.time_to_bury_s.is_nan());
        assert!((m.vertical_speed_mm_s - 2.0).abs() < 1e-9, "{}", m.vertical_speed_mm_s);
        assert!(m.depth_mm.se > 0.0);
    }
}
