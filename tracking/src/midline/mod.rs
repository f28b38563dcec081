//! Mid-line extractors behind one trait. Each returns K stations uniform in arc length, in
//! sub-pixel image coordinates (orientation is settled later by [`crate::head_tail`]), with a
//! quality score.

mod contour;
mod model;
mod skeleton;
mod wide_end;

pub use contour::Contour;
pub use model::Model;
pub use skeleton::Skeleton;

use crate::segmentation::Segmentation;

/// A mid-line: K points from one end to the other, uniform in arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Midline {
    pub points: Vec<[f64; 2]>,
    /// 0 (useless) to 1: how well the line explains the image.
    pub quality: f64,
}

impl Midline {
    pub fn length(&self) -> f64 {
        polyline_length(&self.points)
    }
    pub fn reversed(&self) -> Midline {
        Midline { points: self.points.iter().rev().cloned().collect(), quality: self.quality }
    }
}

/// The three methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Thinning, longest path, tips extended along the axis (the contour is faster: docs/tracking.md).
    Skeleton,
    /// The sub-pixel outline split at the tips, the two sides paired and averaged.
    Contour,
    /// A smooth centre line fitted to the grey levels across the body, seeded by the previous
    /// frame: the accurate one in noise.
    Model,
    /// Chosen per run by [`crate::method_choice`]: the model unless its length is far less
    /// steady than the skeleton's over the sampled frames (pigment patterns — a larva's eyes —
    /// break the model's symmetric cross-sections). Resolved before tracking; its own
    /// extractor is the model's.
    Auto,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Skeleton, Method::Contour, Method::Model];
    pub fn name(self) -> &'static str {
        match self {
            Method::Skeleton => "skeleton",
            Method::Contour => "contour",
            Method::Model => "model",
            Method::Auto => "auto",
        }
    }
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().chain([Method::Auto]).find(|m| m.name() == s)
    }
    pub fn extractor(self) -> Box<dyn MidlineExtractor> {
        match self {
            Method::Skeleton => Box::new(Skeleton),
            Method::Contour => Box::new(Contour),
            Method::Model | Method::Auto => Box::new(Model::default()),
        }
    }
}

/// One method of finding the mid-line in a segmented frame.
pub trait MidlineExtractor: Send {
    /// `threshold` is the segmentation's level on the smoothed difference image; `prev` the
    /// previous frame's mid-line when tracking; `k` the number of stations.
    fn extract(&mut self, seg: &Segmentation, threshold: f32, prev: Option<&Midline>, k: usize) -> Option<Midline>;
}

pub use sandswim_core::polyline::{distance_to_polyline, polyline_length};

/// Taubin's λ|μ smoothing [Taubin 1995, SIGGRAPH]: a smoothing step and a slightly larger
/// un-smoothing step, so zigzag noise is damped without the moving average's shrinking of
/// bends (which pulls a line ~0.3 px inside the sandfish's crests). Ends stay fixed.
pub fn taubin(p: &[[f64; 2]], rounds: usize) -> Vec<[f64; 2]> {
    let mut cur = p.to_vec();
    let n = cur.len();
    if n < 3 {
        return cur;
    }
    for _ in 0..rounds {
        for f in [0.5, -0.53] {
            let prev = cur.clone();
            for i in 1..n - 1 {
                for d in 0..2 {
                    cur[i][d] = prev[i][d] + f * (0.5 * (prev[i - 1][d] + prev[i + 1][d]) - prev[i][d]);
                }
            }
        }
    }
    cur
}

/// `k` points uniform in arc length along a polyline.
pub fn resample(p: &[[f64; 2]], k: usize) -> Vec<[f64; 2]> {
    let total = polyline_length(p);
    if p.len() < 2 || total <= 0.0 {
        return vec![p[0]; k];
    }
    let mut out = Vec::with_capacity(k);
    let (mut seg, mut s0) = (0usize, 0.0);
    let seg_len = |i: usize| ((p[i + 1][0] - p[i][0]).powi(2) + (p[i + 1][1] - p[i][1]).powi(2)).sqrt();
    let mut l = seg_len(0);
    for q in 0..k {
        let s = total * q as f64 / (k - 1) as f64;
        while seg + 2 < p.len() && s > s0 + l {
            s0 += l;
            seg += 1;
            l = seg_len(seg);
        }
        let u = if l > 0.0 { ((s - s0) / l).clamp(0.0, 1.0) } else { 0.0 };
        out.push([p[seg][0] + u * (p[seg + 1][0] - p[seg][0]), p[seg][1] + u * (p[seg + 1][1] - p[seg][1])]);
    }
    out
}

/// Moving average over `half` neighbours each side, ends kept fixed.
pub fn smooth(p: &[[f64; 2]], half: usize) -> Vec<[f64; 2]> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let h = half.min(i).min(n - 1 - i);
            let (mut x, mut y) = (0.0, 0.0);
            for j in i - h..=i + h {
                x += p[j][0];
                y += p[j][1];
            }
            let m = (2 * h + 1) as f64;
            [x / m, y / m]
        })
        .collect()
}

/// A sample of the mass profile along an end of the body: arc position (negative inside the
/// path, positive beyond its end), point, unit normal.
type Sample = (f64, [f64; 2], [f64; 2]);

/// Brightness mass across the body at `p` with unit normal `n`: the signed sum of the smoothed
/// difference over ±`reach` (unbiased by noise, ∝ width × thickness there).
pub fn cross_mass(seg: &Segmentation, p: [f64; 2], n: [f64; 2], reach: f64) -> f64 {
    // 1 px steps: the difference image is smoothed, and this sum runs in every tip search.
    let mut m = 0.0;
    let mut u = -reach;
    while u <= reach {
        m += seg.diff_at(p[0] + u * n[0], p[1] + u * n[1]);
        u += 1.0;
    }
    m
}

/// The tip beyond the first point of `inward` (a path starting at one end of the body and
/// running into it). The body's cross-section mass m(s) along the axis is sampled from well
/// inside to beyond the end: a tapered end (the sandfish's snout and tail) makes m fall
/// linearly to zero at the tip, so the tip is where the line fitted to the 30 %→5 % part of the
/// fall reaches zero; a blunt end falls within the blur, and its tip is the half-way point.
/// (A threshold on grey levels would stop short wherever the tip is thinner than the blur.)
///
/// Returns the followed ridge from the path's trimmed end to the tip (a single point when the
/// tip lies inside the path).
pub fn find_tip_path(seg: &Segmentation, inward: &[[f64; 2]], half_width: f64) -> Vec<[f64; 2]> {
    if let Some(path) = wide_end::wide_end_tip(seg, inward, half_width) {
        return path;
    }
    // The last half-width of a path is where thinning and pairing bend it: start inside that,
    // and aim along the path's direction over the next two half-widths.
    let original_end = inward[0];
    let total = polyline_length(inward);
    let trim = half_width.min(0.1 * total);
    let inward: Vec<[f64; 2]> = {
        let pts = resample(inward, (total.ceil() as usize).max(4));
        let skip = trim.round() as usize;
        pts[skip.min(pts.len() - 3)..].to_vec()
    };
    let inward = &inward[..];
    let end = inward[0];
    let unit = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = (dx * dx + dy * dy).sqrt().max(1e-9);
        [dx / l, dy / l]
    };
    let out_dir = unit(point_at(inward, (2.0 * half_width).min(0.3 * total)), end);
    let reach = 1.6 * half_width + 1.5;
    // Samples: inside along the path (1 px apart), outside straight along its end direction.
    let inside = resample(inward, (polyline_length(inward).floor() as usize).max(2));
    let inside_len = inside.len().min((4.0 * reach) as usize + 40).min(inside.len());
    let mut samples: Vec<Sample> = Vec::new();
    for i in (1..inside_len).rev().filter(|i| i % 2 == 0 || *i < 8) {
        let t = unit(inside[(i + 1).min(inside.len() - 1)], inside[i.saturating_sub(1)]);
        samples.push((-(i as f64), inside[i], [-t[1], t[0]]));
    }
    let inside_mass: Vec<f64> = samples.iter().map(|(_, p, n)| cross_mass(seg, *p, *n, reach)).collect();
    let inside_peak = inside_mass.iter().copied().fold(0.0, f64::max);
    let inside_samples = samples;
    // Outside: straight on along the body's axis at its end — first the principal axis of the
    // body's brightness within two half-widths of the end (the path's own last direction bends
    // with the thinning), then, twice, the axis of the part between the end and the tip found
    // so far — until the mass has fallen to the noise for 2 px (what lies beyond is another
    // part of a curled body).
    // An axis more than 40° off the path's own direction is not the end's (a faint tail's few
    // pixels against the noise, or a scratch across the field, weigh more than the tail there).
    let dir = end_axis(seg, end, 2.0 * half_width + 2.0)
        .map(|a| if a[0] * out_dir[0] + a[1] * out_dir[1] < 0.0 { [-a[0], -a[1]] } else { a })
        .filter(|a| a[0] * out_dir[0] + a[1] * out_dir[1] > 40f64.to_radians().cos())
        .unwrap_or(out_dir);
    // No tip found: leave the path's end as it was.
    let Some((s_tip, ridge)) = tip_along(seg, &inside_samples, &inside_mass, end, dir, reach, inside_peak) else {
        return vec![original_end];
    };
    if s_tip < 0.0 {
        // The tip lies inside the path's end: cut the path back to it — unless by more than two
        // half-widths while the path's end is still on the segmented body: there the body's
        // mass has not tapered but stepped down (a larva's faint thin tail behind its dark
        // head), and the body goes on. (A path run past the body — a line seeded by the frame
        // before, far off at a few frames a cycle — ends off the mask and is cut back.)
        if -s_tip > 2.0 * half_width + 2.0 && seg.in_mask(original_end[0], original_end[1]) {
            return vec![original_end];
        }
        return vec![point_at(inward, (-s_tip).min(polyline_length(inward)))];
    }
    let outside: Vec<&Sample> = ridge.iter().filter(|(s, _, _)| *s >= 0.0).collect();
    let mut path: Vec<[f64; 2]> = Vec::new();
    for (s, p, _) in &outside {
        if *s >= s_tip {
            break;
        }
        path.push(*p);
    }
    let tip = match outside.iter().position(|(s, _, _)| *s >= s_tip) {
        Some(i) if i > 0 => {
            let ((s0, p0, _), (s1, p1, _)) = (outside[i - 1], outside[i]);
            let u = ((s_tip - s0) / (s1 - s0).max(1e-9)).clamp(0.0, 1.0);
            [p0[0] + u * (p1[0] - p0[0]), p0[1] + u * (p1[1] - p0[1])]
        }
        Some(_) => end,
        None => {
            let (s_last, p_last, n_last) = *outside[outside.len() - 1];
            let d = [n_last[1], -n_last[0]];
            [p_last[0] + (s_tip - s_last) * d[0], p_last[1] + (s_tip - s_last) * d[1]]
        }
    };
    path.push(tip);
    path
}

/// Where along `dir` from `end` the body ends, in px (negative: inside), from the mass profile
/// of `inside` samples followed by samples straight out along `dir`.
/// `inside_mass` holds the inside samples' cross masses (computed once by the caller).
#[allow(clippy::too_many_arguments)]
fn tip_along(
    seg: &Segmentation,
    inside: &[Sample],
    inside_mass: &[f64],
    end: [f64; 2],
    dir: [f64; 2],
    reach: f64,
    inside_peak: f64,
) -> Option<(f64, Vec<Sample>)> {
    let mut samples = inside.to_vec();
    let mut masses = inside_mass.to_vec();
    const STEP: f64 = 1.0;
    // Along the ridge: each 0.5 px step recentres on the brightness across it within a window
    // as narrow as the body is there (its mass says how wide), so a bending snout is followed
    // and other parts of the body stay out of the window.
    let (mut pos, mut dir) = (end, dir);
    let half = reach / 1.6;
    let mut s = 0.0;
    let mut below = 0.0;
    let mut last_m = inside_peak;
    let mut low = f64::MAX;
    // The body has ended where its cross mass falls to 3 % of the peak inside, or into the
    // noise: twice the σ of a sum of 2·reach + 1 samples (a faint tail's own mass is small, and
    // on a noisy field 3 % of it is well inside the noise; the ridge would wander on through it).
    let noise_floor = 2.0 * seg.noise_sigma as f64 * (2.0 * reach + 1.0).sqrt();
    let floor = (0.03 * inside_peak).max(noise_floor);
    // On a body with faint parts, where that noise sets the floor, a thin part can carry less
    // mass than the full-width sum's noise while it stands clear of the noise across its own
    // width (a larva's faint tail in a burst, blurred by its own speed: the line stopped a third
    // of the way along it). There the ridge goes on while the ±2 px sum at its centre is over
    // 2 σ of that sum's noise: the difference image's [1 2 1] smoothing correlates samples 1 px
    // apart, so the 5-sample sum's σ is √11.3 σ, not √5 σ. A body of even contrast keeps the
    // full-width floor alone: on a blurred, noisy x-ray body entering the field the centre's
    // sum ran on into the noise (its fixture's median error 0.73 → 0.77 px).
    let thin_floor = (seg.faint_parts && noise_floor > 0.03 * inside_peak).then(|| 2.0 * seg.noise_sigma as f64 * 11.3f64.sqrt());
    // Nor does it run on far past its segmented mask: two half-widths and the blur's 2 px at
    // most (a tapered tip lies a little beyond the mask's edge; a ridge followed further is the
    // field's texture).
    let (mut beyond, beyond_max) = (0.0, 2.0 * half + 2.0);
    // Nor does it run back along the body: a path whose end hooks round into one side of a
    // wide, notched end (one of a larva's two eyes) points back at the trunk, and a ridge
    // followed from it would run down the trunk.
    let trunk: Vec<[f64; 2]> = inside.iter().filter(|(si, _, _)| *si < -(2.0 * half + 2.0)).map(|(_, p, _)| *p).collect();
    while s <= 3.0 * reach + 10.0 {
        if s > 0.0 && trunk.iter().any(|q| (q[0] - pos[0]).powi(2) + (q[1] - pos[1]).powi(2) < half * half) {
            break;
        }
        let nrm = [-dir[1], dir[0]];
        if seg.in_mask(pos[0], pos[1]) {
            beyond = 0.0;
        } else {
            beyond += STEP;
            if beyond > beyond_max {
                break;
            }
        }
        let m = cross_mass(seg, pos, nrm, reach);
        // Rising again after the fall: the ridge has run into another part of the body.
        if low < 0.3 * inside_peak && m > low + 0.2 * inside_peak {
            break;
        }
        samples.push((s, pos, nrm));
        masses.push(m);
        if m < 0.3 * inside_peak {
            low = low.min(m);
        }
        // The centre's sum only where the body-wide one has fallen under its floor.
        if m < floor && !thin_floor.is_some_and(|f| cross_mass(seg, pos, nrm, 2.0) > f) {
            below += STEP;
            if below >= 2.0 {
                break;
            }
        } else {
            below = 0.0;
            last_m = m;
        }
        let q = [pos[0] + STEP * dir[0], pos[1] + STEP * dir[1]];
        let window = half * (last_m / inside_peak).clamp(0.0, 1.0) + 1.5;
        let (mut m0, mut m1) = (0.0, 0.0);
        let mut u = -window;
        while u <= window {
            let v = seg.diff_at(q[0] + u * nrm[0], q[1] + u * nrm[1]).max(0.0);
            m0 += v;
            m1 += v * u;
            u += 0.25;
        }
        let shift = if m0 > 0.0 && below == 0.0 { (m1 / m0).clamp(-0.4 * STEP, 0.4 * STEP) } else { 0.0 };
        let next = [q[0] + shift * nrm[0], q[1] + shift * nrm[1]];
        let (dx, dy) = (next[0] - pos[0], next[1] - pos[1]);
        let l = (dx * dx + dy * dy).sqrt().max(1e-9);
        dir = [0.7 * dir[0] + 0.3 * dx / l, 0.7 * dir[1] + 0.3 * dy / l];
        let dl = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        dir = [dir[0] / dl, dir[1] / dl];
        pos = next;
        s += STEP;
    }
    let m: Vec<(f64, f64)> = samples.iter().zip(&masses).map(|((s, _, _), v)| (*s, *v)).collect();
    // The plateau: a high percentile of the inside masses (the maximum would follow the noise).
    let mut inside_m: Vec<f64> = m.iter().filter(|(s, _)| *s < 0.0).map(|(_, v)| *v).collect();
    if inside_m.is_empty() {
        return None;
    }
    inside_m.sort_by(|a, b| a.total_cmp(b));
    let peak = inside_m[(inside_m.len() as f64 * 0.9) as usize];
    let peak_idx = (0..m.len()).rfind(|&i| m[i].0 < 0.0 && m[i].1 >= peak)?;
    if peak <= 0.0 {
        return None;
    }
    // Going out from the peak, where the mass falls through 30 % and then 5 % of the plateau:
    // near its end the fall is closest to the straight line of a linear taper (further in, the
    // attenuation's curvature and the body's bend round it off).
    let first_below = |from: usize, level: f64| m[from..].iter().position(|(_, v)| *v < level).map(|j| from + j);
    let crossing = |level: f64| -> f64 {
        let j = (peak_idx..m.len() - 1).find(|&j| m[j + 1].1 < level).unwrap_or(peak_idx);
        let (a, b) = (m[j], m[j + 1]);
        a.0 + (b.0 - a.0) * ((a.1 - level) / (a.1 - b.1).max(1e-9)).clamp(0.0, 1.0)
    };
    // Where the fall stalls — above 30 % of the plateau, or above a fifth before the ridge
    // runs into another part of the body — the end is blunt and turned from the axis it is
    // sought along, so the cross-sections beyond it still cut the body's side (the flat-head
    // sandfish's square snout and tail at a bend: 470 → 130–150 within 4 px, then level):
    // the edge is half-way down, as at any blunt end, if the mass gets there.
    let blunt = || first_below(peak_idx, 0.5 * peak).map(|_| (crossing(0.5 * peak), samples.clone()));
    let Some(hi_idx) = first_below(peak_idx, 0.3 * peak) else { return blunt() };
    // Where the fall stops short of 5 % (the ridge ran into something), its lowest point.
    let lowest = (hi_idx..m.len()).min_by(|&i, &j| m[i].1.total_cmp(&m[j].1)).filter(|&i| m[i].1 < 0.2 * peak && i > hi_idx);
    let Some(lo_idx) = first_below(hi_idx, 0.05 * peak).or(lowest) else { return blunt() };
    if let Some(s_tip) = faint_part_end(seg, &samples[hi_idx..], half) {
        return Some((s_tip, samples));
    }
    let (s_hi, s_lo) = (m[hi_idx].0, m[lo_idx].0);
    let tip_s = if s_lo - s_hi < 3.0 {
        // Blunt: the fall is the blur's; the edge is half-way down.
        crossing(0.5 * peak)
    } else {
        let pts = &m[hi_idx.saturating_sub(1)..=lo_idx];
        let k = pts.len() as f64;
        let (ms, mv) = (pts.iter().map(|p| p.0).sum::<f64>() / k, pts.iter().map(|p| p.1).sum::<f64>() / k);
        let sxy: f64 = pts.iter().map(|p| (p.0 - ms) * (p.1 - mv)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - ms).powi(2)).sum();
        let slope = sxy / sxx.max(1e-9);
        if slope >= 0.0 {
            s_lo
        } else {
            ms - mv / slope
        }
    };
    // The tip cannot lie past where the mass has ended.
    let s_end = m.iter().skip(lo_idx).find(|(_, v)| *v < 0.03 * peak).map(|(s, _)| *s).unwrap_or(m[m.len() - 1].0);
    Some((tip_s.min(s_end + 1.0), samples))
}

/// Where a faint part at the body's end stops (arc position along `samples`, px), when it is
/// one: a larva's thin tail behind its dark trunk is a long plateau of faint mass that ends in
/// a step to the field, not a taper, and its mass lies near any fixed fraction of the trunk's
/// over its whole length, so one noisy sample decides where it crosses. Here the brightness
/// along the ridge's centre (±1.5 px across: matched to a thin part, against the ±reach sum's
/// noise) is fitted with a step — a level, then the field's — over the samples from where the
/// mass fell under 30 % of the plateau (`samples`), continued 12 px straight on past the last
/// one. It is a faint part when the level before the step is flat (it falls by under half of
/// itself along its length, where a taper falls by all of it), over four half-widths long (a
/// tapered end read flat through the noise is 2–3), and stands over 3 noise σ above the field's.
fn faint_part_end(seg: &Segmentation, samples: &[Sample], half: f64) -> Option<f64> {
    let (&(s_last, p_last, n_last), _) = samples.split_last()?;
    let along = [n_last[1], -n_last[0]];
    let centre = |p: [f64; 2], n: [f64; 2]| {
        (-2..=2).map(|j| seg.diff_at(p[0] + 0.75 * j as f64 * n[0], p[1] + 0.75 * j as f64 * n[1])).sum::<f64>() / 5.0
    };
    let mut prof: Vec<(f64, f64)> = samples.iter().map(|(s, p, n)| (*s, centre(*p, *n))).collect();
    for d in 1..=12 {
        let d = d as f64;
        prof.push((s_last + d, centre([p_last[0] + d * along[0], p_last[1] + d * along[1]], n_last)));
    }
    let n = prof.len();
    if n < 12 {
        return None;
    }
    // Prefix sums for the two levels' squared errors at every split.
    let (mut c1, mut c2) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    for (i, (_, v)) in prof.iter().enumerate() {
        c1[i + 1] = c1[i] + v;
        c2[i + 1] = c2[i] + v * v;
    }
    let sse = |a: usize, b: usize| c2[b] - c2[a] - (c1[b] - c1[a]).powi(2) / (b - a) as f64;
    let j = (3..n - 3).min_by(|&x, &y| (sse(0, x) + sse(x, n)).total_cmp(&(sse(0, y) + sse(y, n))))?;
    let (level, field) = (c1[j] / j as f64, (c1[n] - c1[j]) / (n - j) as f64);
    let length = prof[j - 1].0 - prof[0].0;
    let sigma = seg.noise_sigma as f64 / 5f64.sqrt();
    let (ms, mv) = (prof[..j].iter().map(|p| p.0).sum::<f64>() / j as f64, level);
    let sxy: f64 = prof[..j].iter().map(|p| (p.0 - ms) * (p.1 - mv)).sum();
    let sxx: f64 = prof[..j].iter().map(|p| (p.0 - ms).powi(2)).sum();
    let fall = -(sxy / sxx.max(1e-9)) * length;
    let faint = length >= 4.0 * half && fall < 0.5 * level && level - field > 3.0 * sigma;
    // A faint tail crossing the field's texture fades and comes back (a larva's, blurred in a
    // burst: 43 → 7 → 23 → 0 over 8 px): the step fitted to the whole profile takes the fade.
    // The part goes on to the last run of three samples 4 σ above the field beyond them.
    let beyond = |k: usize| (c1[n] - c1[k + 1]) / (n - k - 1) as f64;
    let j = (j + 2..n - 5)
        .rev()
        .find(|&k| prof[k - 2..=k].iter().all(|p| p.1 > (beyond(k) + 4.0 * sigma).max(0.3 * level)))
        .map_or(j, |k| k + 1);
    faint.then(|| 0.5 * (prof[j - 1].0 + prof[j].0))
}

/// Principal axis of the positive difference within `radius` of `c` (unit vector, sign free).
fn end_axis(seg: &Segmentation, c: [f64; 2], radius: f64) -> Option<[f64; 2]> {
    let (mut m, mut mx, mut my, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let r = radius.ceil() as i64;
    for dy in -r..=r {
        for dx in -r..=r {
            if (dx * dx + dy * dy) as f64 > radius * radius {
                continue;
            }
            let (x, y) = (c[0].round() + dx as f64, c[1].round() + dy as f64);
            let v = seg.diff_at(x, y).max(0.0);
            m += v;
            mx += v * x;
            my += v * y;
            sxx += v * x * x;
            sxy += v * x * y;
            syy += v * y * y;
        }
    }
    if m <= 0.0 {
        return None;
    }
    let (cx, cy) = (mx / m, my / m);
    let (a, b, d) = (sxx / m - cx * cx, sxy / m - cx * cy, syy / m - cy * cy);
    let angle = 0.5 * (2.0 * b).atan2(a - d);
    Some([angle.cos(), angle.sin()])
}

/// The point at arc length `s` along a polyline.
pub fn point_at(p: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut acc = 0.0;
    for w in p.windows(2) {
        let l = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        if acc + l >= s {
            let u = if l > 0.0 { (s - acc) / l } else { 0.0 };
            return [w[0][0] + u * (w[1][0] - w[0][0]), w[0][1] + u * (w[1][1] - w[0][1])];
        }
        acc += l;
    }
    *p.last().unwrap()
}

/// Re-finds both tips of an ordered centre path (see [`find_tip_path`]): the path, at 1 px spacing,
/// loses the half-width at each end where its shape is least reliable (or more, where a tip lies
/// inside it) and gains the tips.
pub fn refine_tips(seg: &Segmentation, path: &[[f64; 2]], half_width: f64) -> Vec<[f64; 2]> {
    let total = polyline_length(path);
    if path.len() < 4 || total < 4.0 * half_width.min(0.1 * total) + 4.0 {
        return path.to_vec();
    }
    let head = find_tip_path(seg, path, half_width);
    let rev: Vec<[f64; 2]> = path.iter().rev().cloned().collect();
    let tail = find_tip_path(seg, &rev, half_width);
    let dense = resample(path, (total.ceil() as usize).max(4));
    let n = dense.len();
    let nearest = |tip: [f64; 2]| -> usize {
        (0..n)
            .min_by(|&i, &j| {
                let d = |k: usize| (dense[k][0] - tip[0]).powi(2) + (dense[k][1] - tip[1]).powi(2);
                d(i).total_cmp(&d(j))
            })
            .unwrap_or(0)
    };
    // A ridge continues the path from where it starts (the trimmed end, or further in for a
    // wide end); a single point is a tip inside the path.
    let a = if head.len() > 1 { nearest(head[0]) } else { nearest(head[0]).max(1) };
    let b = if tail.len() > 1 { nearest(tail[0]) } else { nearest(tail[0]).min(n - 2) };
    let mut out: Vec<[f64; 2]> = head.iter().rev().cloned().collect();
    if a < b {
        out.extend_from_slice(&dense[a + 1..b]);
    }
    out.extend(tail.iter().cloned());
    out
}

/// Half-width of the body estimated from its mask: area over twice the length.
pub fn half_width(seg: &Segmentation, length: f64) -> f64 {
    let area = seg.mask.iter().filter(|&&v| v == 1).count() as f64;
    (area / (2.0 * length.max(1.0))).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gray::Rect;
    use sandswim_core::Flags;

    /// A larva's end: a thin trunk along y = 50 from x = 26 to 110, a head 20 px long and 18
    /// wide, and two dark eyes either side of its axis at x = 24. The path runs in from its end
    /// `hook`, then along the trunk.
    fn larva(hook: &[[f64; 2]]) -> (Segmentation, Vec<[f64; 2]>) {
        let (w, h) = (140usize, 100usize);
        let mut diff = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let (fx, fy) = (x as f64, y as f64);
                let trunk = if (26.0..=110.0).contains(&fx) { (1.0 - ((fy - 50.0) / 3.0).powi(2)).max(0.0) * 40.0 } else { 0.0 };
                let eye = |cy: f64| if (fx - 24.0).powi(2) + (fy - cy).powi(2) <= 16.0 { 100.0 } else { 0.0 };
                let head = if ((fx - 30.0) / 10.0).powi(2) + ((fy - 50.0) / 9.0).powi(2) <= 1.0 { 50.0 } else { 0.0 };
                diff[y * w + x] = trunk.max(head).max(eye(44.0)).max(eye(56.0)) as f32;
            }
        }
        let mask = diff.iter().map(|&v| (v > 10.0) as u8).collect();
        let seg =
            Segmentation { roi: Rect::full(w, h), diff, mask, body: None, flags: Flags::default(), noise_sigma: 1.0, faint_parts: false };
        let mut path = hook.to_vec();
        path.extend((0..=40).map(|i| [30.0 + 2.0 * i as f64, 50.0]));
        (seg, path)
    }

    /// A path whose end hooks into one eye and back towards the trunk: the tip lies no further
    /// back along the body than the path's end (a ridge followed on from the hook ran across
    /// the head and 7-8 px back along the body).
    #[test]
    fn a_tip_ridge_does_not_run_back_along_the_body() {
        for hook in [
            &[[33.0, 57.0], [28.0, 58.0], [24.0, 56.0], [26.0, 52.0]][..],
            &[[31.0, 44.0], [27.0, 42.0], [23.0, 44.0], [25.0, 48.0]],
            &[[24.0, 56.0]],
        ] {
            let (seg, path) = larva(hook);
            let ridge = find_tip_path(&seg, &path, 3.0);
            let tip = *ridge.last().unwrap();
            assert!(tip[0] <= hook[0][0] + 1.0, "from {:?}: tip {tip:?}, ridge {ridge:?}", hook[0]);
        }
    }

    /// The same head, wider than its trunk, is read as one part: from a path that hooks into
    /// either eye, or stops in one, the tip is the head's front on its axis (x = 20, y = 50),
    /// where a ridge followed into the eye put it 6 px off the axis.
    #[test]
    fn a_wide_head_ends_at_its_front_on_its_axis() {
        for hook in [
            &[[33.0, 57.0], [28.0, 58.0], [24.0, 56.0], [26.0, 52.0]][..],
            &[[31.0, 44.0], [27.0, 42.0], [23.0, 44.0], [25.0, 48.0]],
            &[[24.0, 56.0]],
        ] {
            let (seg, path) = larva(hook);
            let tip = *find_tip_path(&seg, &path, 3.0).last().unwrap();
            assert!((tip[0] - 20.0).abs() < 1.5 && (tip[1] - 50.0).abs() < 1.0, "from {:?}: tip {tip:?}", hook[0]);
        }
    }

    /// The worst error of the tip found at the end of a faint thin tail (a larva's) over eight
    /// seeds of noise of σ 2 per pixel: a trunk ±3 px wide from x = 20 to 80, then 40 px of
    /// tail at `tail_level`, ±1.5 px wide, ending at x = 120; the path stops 10 px short of the
    /// tail's end. With `dip`, the tail fades to a fifth of its level over x = 110–113 and goes
    /// on at 0.7 of it (a blurred tail crossing the field's texture).
    fn faint_tail_tip_error(tail_level: f64, dip: bool) -> f64 {
        let (w, h) = (160usize, 100usize);
        let mut worst: f64 = 0.0;
        for seed in 0..8u64 {
            let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
            let mut noise = || {
                // Sum of four uniforms: near-normal, σ 2.
                (0..4)
                    .map(|_| {
                        state ^= state << 13;
                        state ^= state >> 7;
                        state ^= state << 17;
                        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                    })
                    .sum::<f64>()
                    * 2.0
                    * 3f64.sqrt()
            };
            let mut diff = vec![0f32; w * h];
            for y in 0..h {
                for x in 0..w {
                    let (fx, fy) = (x as f64, y as f64);
                    let trunk = if (20.0..80.0).contains(&fx) { (1.0 - ((fy - 50.0) / 4.0).powi(2)).max(0.0) * 50.0 } else { 0.0 };
                    let fade = match fx {
                        _ if !dip || fx < 110.0 => 1.0,
                        _ if fx < 113.0 => 0.2,
                        _ => 0.7,
                    };
                    let tail = if (80.0..120.0).contains(&fx) && (fy - 50.0).abs() <= 1.5 { tail_level * fade } else { 0.0 };
                    diff[y * w + x] = (trunk.max(tail) + noise()) as f32;
                }
            }
            let mask = (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f64, (i / w) as f64);
                    (((20.0..80.0).contains(&x) && (y - 50.0).abs() <= 3.0) || ((80.0..110.0).contains(&x) && (y - 50.0).abs() <= 1.0))
                        as u8
                })
                .collect();
            let seg = Segmentation {
                roi: Rect::full(w, h),
                diff,
                mask,
                body: None,
                flags: Flags::default(),
                noise_sigma: 2.0,
                faint_parts: true,
            };
            let inward: Vec<[f64; 2]> = (0..=45).map(|i| [110.0 - 2.0 * i as f64, 50.0]).collect();
            let ridge = find_tip_path(&seg, &inward, 3.0);
            let tip = *ridge.last().unwrap();
            worst = worst.max((tip[0] - 120.0).abs());
        }
        worst
    }

    /// A tail at a fifth of the trunk's contrast: the tip is found within 3 px of the tail's
    /// end (read off the fall of the mass instead, up to 36 px off).
    #[test]
    fn a_faint_tail_ends_where_its_plateau_steps_down() {
        let worst = faint_tail_tip_error(10.0, false);
        assert!(worst < 3.0, "the tail's end is off by up to {worst:.1} px");
    }

    /// A fainter tail (a larva's in a burst, blurred by its own speed), at 3 noise σ: its
    /// mass across the search's ±6 px is close to twice that sum's noise σ, so a search on that
    /// sum alone met two samples under it in a row within a few px and cut the tail off at the
    /// trunk (40 px off); the ±2 px sum at its centre stands clear of its own noise, and the tip
    /// is found within 3 px of the end.
    #[test]
    fn a_tail_under_the_wide_sums_noise_is_followed_by_its_centre() {
        let worst = faint_tail_tip_error(6.0, false);
        assert!(worst < 3.0, "the tail's end is off by up to {worst:.1} px");
    }

    /// A faint tail that fades and comes back before its end: a step fitted to the whole
    /// profile ends it at the fade (10 px short); it ends at the last run of samples standing
    /// clear of the field.
    #[test]
    fn a_faint_tail_goes_on_past_a_fade() {
        let worst = faint_tail_tip_error(14.0, true);
        assert!(worst < 3.0, "the tail's end is off by up to {worst:.1} px");
    }
}
