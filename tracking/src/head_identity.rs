//! Head identity over a whole run: which end of the tracked lines is the head, decided once per
//! stretch of frames that continuity links (a *segment*), from every cue the stretch holds:
//!
//! - **wave**: the bending wave travels from head to tail in every undulator this tool is for, so
//!   the lateral displacement at each of 30 %, 40 % … 80 % of the line lags the one a tenth of
//!   the line before it when station 0 is the head (a tenth apart, the phase between them stays
//!   under half a cycle up to five waves on the body);
//! - **motion**: a swimmer moves head first;
//! - **taper**: the body is fuller near its head ([`crate::head_tail::taper_score`]).
//!
//! Within a segment each line was turned to continue the last, so the segment is flipped or kept
//! whole, never frame by frame. A segment whose cues disagree, or that has none and no link to a
//! decided neighbour, is flagged `head-uncertain`, its votes in `tracking.json`.

use serde::Serialize;

/// Stations the wave is read at: 20 % to 80 % of the line, a tenth apart.
pub const LATERAL: usize = 7;

/// What one tracked frame holds for the decision, in its line's as-tracked orientation.
#[derive(Clone, Copy, Debug)]
pub struct FrameCue {
    pub segment: usize,
    pub taper: Option<f64>,
    pub centroid: [f64; 2],
    /// Station 0 minus the line's centroid, over the line's length (the direction station 0 lies in).
    pub toward_first: [f64; 2],
    pub length: f64,
    /// Lateral displacement (px) at 20 %, 30 % … 80 % of the line from its principal axis, the
    /// axis turned to point from the last station to the first.
    pub lateral: [f64; LATERAL],
}

impl FrameCue {
    /// The cue of a line of stations (`centroid` the body's, `taper` the frame's taper score).
    pub fn of(points: &[[f64; 2]], centroid: [f64; 2], taper: Option<f64>, segment: usize) -> FrameCue {
        let k = points.len();
        let n = k as f64;
        let (mx, my) = (points.iter().map(|p| p[0]).sum::<f64>() / n, points.iter().map(|p| p[1]).sum::<f64>() / n);
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in points {
            let (dx, dy) = (p[0] - mx, p[1] - my);
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut axis = [angle.cos(), angle.sin()];
        let (first, last) = (points[0], points[k - 1]);
        if (first[0] - last[0]) * axis[0] + (first[1] - last[1]) * axis[1] < 0.0 {
            axis = [-axis[0], -axis[1]];
        }
        let normal = [-axis[1], axis[0]];
        let side = |i: usize| (points[i][0] - mx) * normal[0] + (points[i][1] - my) * normal[1];
        let length = crate::midline::polyline_length(points).max(1e-9);
        FrameCue {
            segment,
            taper,
            centroid,
            toward_first: [(first[0] - mx) / length, (first[1] - my) / length],
            length,
            lateral: std::array::from_fn(|j| side(((0.2 + 0.1 * j as f64) * (k - 1) as f64).round() as usize)),
        }
    }
}

/// One segment's cues, votes and verdict.
#[derive(Clone, Debug, Serialize)]
pub struct SegmentVotes {
    /// Index of the segment's first cue (of those usable lines with cues), and how many it has.
    pub first: usize,
    pub frames: usize,
    /// Mean taper score (positive: station 0 fuller).
    pub taper: f64,
    /// Head-first travel (body lengths: positive, station 0 led).
    pub motion_bl: f64,
    /// The wave's direction: signed coherence in [−1, 1] (positive: it runs from station 0).
    pub wave: f64,
    /// Each cue's vote: +1 station 0 is the head, −1 the last station is, 0 abstains.
    pub taper_vote: i8,
    pub motion_vote: i8,
    pub wave_vote: i8,
    /// The segment's lines are turned round (the last station was the head).
    pub flip: bool,
    /// The votes agree (or a decided neighbour's continuity settles a segment with none).
    pub certain: bool,
    pub why: String,
}

/// Thresholds for a vote: taper ±0.08 mean; motion ±0.1 body lengths; the wave's coherence
/// ±0.3 over at least 8 frame pairs.
const TAPER_VOTE: f64 = 0.08;
const MOTION_VOTE: f64 = 0.1;
const WAVE_VOTE: f64 = 0.3;

/// The verdict of each of `segments` segments (ids 0 to `segments` − 1; `cues` in order of
/// their segment, a segment with no usable line holding none). `links[s]` is the continuity
/// between segment `s` and `s + 1`: 1 weakly linked (better aligned one way round), 0 not.
pub fn decide(cues: &[FrameCue], links: &[i8], segments: usize) -> Vec<SegmentVotes> {
    let mut out: Vec<SegmentVotes> = Vec::with_capacity(segments);
    let mut start = 0;
    for s in 0..segments {
        let end = cues[start..].iter().position(|c| c.segment != s).map_or(cues.len(), |p| start + p);
        out.push(votes(&cues[start..end], start));
        start = end;
    }
    // Segments with no vote take their linked neighbour's orientation, outward from the decided.
    let decided: Vec<bool> = out.iter().map(|v| v.taper_vote != 0 || v.motion_vote != 0 || v.wave_vote != 0).collect();
    for pass in 0..2 {
        for i in 0..out.len() {
            let i = if pass == 0 { i } else { out.len() - 1 - i };
            if decided[i] || out[i].certain {
                continue;
            }
            let neighbour = if pass == 0 {
                i.checked_sub(1).filter(|&j| links.get(j) == Some(&1))
            } else {
                Some(i + 1).filter(|&j| j < out.len() && links.get(i) == Some(&1))
            };
            if let Some(j) = neighbour.filter(|&j| decided[j] || out[j].certain) {
                out[i].flip = out[j].flip;
                out[i].certain = out[j].certain;
                out[i].why = format!("no cue of its own; continuity with segment {j}");
            }
        }
    }
    out
}

/// The votes of one segment's cues (`offset`: the first cue's index).
fn votes(cues: &[FrameCue], offset: usize) -> SegmentVotes {
    let tapers: Vec<f64> = cues.iter().filter_map(|c| c.taper).collect();
    let taper = if tapers.is_empty() { 0.0 } else { tapers.iter().sum::<f64>() / tapers.len() as f64 };
    // Head-first travel: each step of the centroid along the direction station 0 lies in.
    let motion_bl: f64 = cues
        .windows(2)
        .map(|w| {
            let d = [w[1].centroid[0] - w[0].centroid[0], w[1].centroid[1] - w[0].centroid[1]];
            let u = w[0].toward_first;
            let ul = u[0].hypot(u[1]).max(1e-9);
            (d[0] * u[0] + d[1] * u[1]) / ul / w[0].length
        })
        .sum();
    // The wave: for each pair a = y(s), b = y(s + a tenth), b lagging a by φ,
    // Σ (a_t b_{t+1} − b_t a_{t+1}) ∝ sin φ > 0. Its coherence: the sum over the sum of the
    // terms' magnitudes.
    let (mut sum, mut mag) = (0.0, 0.0);
    for w in cues.windows(2) {
        for j in 0..LATERAL - 1 {
            let (a0, b0, a1, b1) = (w[0].lateral[j], w[0].lateral[j + 1], w[1].lateral[j], w[1].lateral[j + 1]);
            let term = a0 * b1 - b0 * a1;
            sum += term;
            mag += term.abs();
        }
    }
    let wave = if mag > 0.0 { sum / mag } else { 0.0 };
    let pairs = cues.len().saturating_sub(1);
    let vote = |v: f64, bar: f64| {
        if v > bar {
            1i8
        } else if v < -bar {
            -1
        } else {
            0
        }
    };
    let taper_vote = vote(taper, TAPER_VOTE);
    let motion_vote = vote(motion_bl, MOTION_VOTE);
    let wave_vote = if pairs >= 8 { vote(wave, WAVE_VOTE) } else { 0 };
    // The wave weighs most (it holds in every undulator, swimming or holding station), then the
    // motion, then the taper (a body's fullness depends on the animal).
    let score = 3 * wave_vote as i32 + 2 * motion_vote as i32 + taper_vote as i32;
    let cast: Vec<i8> = [taper_vote, motion_vote, wave_vote].into_iter().filter(|&v| v != 0).collect();
    let agree = cast.windows(2).all(|w| w[0] == w[1]);
    let (flip, certain, why) = if cast.is_empty() {
        (
            false,
            false,
            if cues.is_empty() {
                "no usable line".to_string()
            } else {
                "no cue: the body neither moved, tapered nor undulated clearly".to_string()
            },
        )
    } else if score == 0 {
        (false, false, "the cues cancel".to_string())
    } else if agree {
        (
            score < 0,
            true,
            format!("{} cue{} agree{}", cast.len(), if cast.len() == 1 { "" } else { "s" }, if cast.len() == 1 { "s" } else { "" }),
        )
    } else {
        (score < 0, false, "the cues disagree: the wave (weight 3), motion (2) and taper (1) decide by weight".to_string())
    };
    SegmentVotes { first: offset, frames: cues.len(), taper, motion_bl, wave, taper_vote, motion_vote, wave_vote, flip, certain, why }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// A body along x, head at +x, its wave running head to tail, swimming towards +x at
    /// `speed` px a frame; `reversed` lists it tail first.
    fn cues(reversed: bool, speed: f64, taper: f64) -> Vec<FrameCue> {
        cues_of(reversed, speed, taper, 1.0)
    }

    /// As [`cues`], with `waves` wavelengths on the body.
    fn cues_of(reversed: bool, speed: f64, taper: f64, waves: f64) -> Vec<FrameCue> {
        (0..60)
            .map(|t| {
                let pts: Vec<[f64; 2]> = (0..41)
                    .map(|i| {
                        let x = 100.0 - 2.5 * i as f64 + speed * t as f64;
                        // Station i lags the head by its distance along the body.
                        [x, 6.0 * (TAU * (t as f64 / 12.0 - waves * i as f64 / 40.0)).sin()]
                    })
                    .collect();
                let pts: Vec<[f64; 2]> = if reversed { pts.into_iter().rev().collect() } else { pts };
                let c = [pts.iter().map(|p| p[0]).sum::<f64>() / 41.0, pts.iter().map(|p| p[1]).sum::<f64>() / 41.0];
                FrameCue::of(&pts, c, Some(if reversed { -taper } else { taper }), 0)
            })
            .collect()
    }

    #[test]
    fn every_cue_votes_for_the_head() {
        for reversed in [false, true] {
            let v = &decide(&cues(reversed, 1.0, 0.2), &[], 1)[0];
            let s = if reversed { -1 } else { 1 };
            assert_eq!((v.wave_vote, v.motion_vote, v.taper_vote), (s, s, s), "{v:?}");
            assert_eq!(v.flip, reversed);
            assert!(v.certain);
        }
    }

    /// A body holding station: the wave alone decides; with the taper against it, the wave still
    /// wins but the segment is uncertain.
    #[test]
    fn the_wave_decides_a_station_holder() {
        let v = &decide(&cues(true, 0.0, 0.0), &[], 1)[0];
        assert_eq!((v.wave_vote, v.motion_vote, v.taper_vote), (-1, 0, 0));
        assert!(v.flip && v.certain);
        let v = &decide(&cues(true, 0.0, 0.3), &[], 1)[0];
        assert!(v.flip && v.certain, "taper agrees: {v:?}");
        let v = &decide(&cues(true, 0.0, -0.3), &[], 1)[0];
        assert!(v.flip && !v.certain, "taper disagrees: {v:?}");
    }

    /// Two waves on the body (ξ 2) and half a wave (ξ 0.5): the wave still votes for the head.
    #[test]
    fn the_wave_votes_right_from_half_a_wave_to_two() {
        for waves in [0.5, 1.5, 2.0] {
            for reversed in [false, true] {
                let v = &decide(&cues_of(reversed, 0.0, 0.0, waves), &[], 1)[0];
                assert_eq!(v.wave_vote, if reversed { -1 } else { 1 }, "ξ {waves}, reversed {reversed}: {v:?}");
            }
        }
    }

    /// A still, straight segment takes its linked neighbour's verdict.
    #[test]
    fn a_segment_without_cues_follows_its_link() {
        let mut all = cues(true, 1.0, 0.2);
        let last = all[59];
        all.extend((0..5).map(|_| FrameCue { segment: 1, lateral: [0.0; LATERAL], taper: None, ..last }));
        let v = decide(&all, &[1], 2);
        assert!(v[1].flip && v[1].certain, "{:?}", v[1]);
        let v = decide(&all, &[0], 2);
        assert!(!v[1].certain, "{:?}", v[1]);
    }
}
