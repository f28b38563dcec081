//! The drags a body's elements feel while it swims, measured in a DEM swim, as an RFT law.
//!
//! `calibrate-rft` drags one element through a fresh bed; in a swimming body each element moves
//! through grains the segments ahead of it have just moved, the interaction the thesis holds
//! responsible for the RFT's excess. A DEM run records, for every segment between two records,
//! its velocity, its axis and the grains' force on it ([`crate::dem_tier::segment_drag`],
//! `segments.csv`). Here each such record becomes a sample of the law: ψ, the angle between the
//! axis and the velocity, and the force per unit length against the velocity's parts across and
//! along the axis. The samples of the steady cycles (after the first, when there are two or
//! more) are binned in ψ; the bins' means, with the lone element's drags at the angles the swim
//! does not reach, make the law's table, and the granular RFT's smooth form ([`LawFit`]) is
//! fitted to it ([`law_from_bins`]): a law read as the lone element's is, from the swim itself.

use super::force_law::{ForceLaw, LawFit};
use crate::dem_tier::segment_drag::SegmentDrag;

/// One segment's drag over one record interval: ψ (rad, 0–π/2) and the force per length (N/m)
/// against its motion across and along its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragSample {
    pub psi: f64,
    pub perp: f64,
    pub par: f64,
}

/// The samples of ψ in one bin: their mean angle (°), the mean drags (N/m) with their standard
/// errors, and how many there were.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragBin {
    pub psi_deg: f64,
    pub perp: f64,
    pub perp_se: f64,
    pub par: f64,
    pub par_se: f64,
    pub count: usize,
}

/// Segments moving slower than this fraction of the samples' median speed are left out: their
/// angle is set by noise in a velocity near zero.
pub const SLOW_FRACTION: f64 = 0.05;

/// The samples of `records` from the steady cycles: those after the first when the run has two
/// or more, else all; slow segments ([`SLOW_FRACTION`]) left out.
pub fn samples(records: &[SegmentDrag]) -> Vec<DragSample> {
    let last = records.iter().map(|r| r.cycle).max().unwrap_or(0);
    let steady: Vec<&SegmentDrag> = records.iter().filter(|r| last < 2 || r.cycle >= 2).collect();
    let speed = |r: &SegmentDrag| r.velocity[0].hypot(r.velocity[1]);
    let mut speeds: Vec<f64> = steady.iter().map(|r| speed(r)).collect();
    speeds.sort_by(f64::total_cmp);
    let median = speeds.get(speeds.len() / 2).copied().unwrap_or(0.0);
    steady
        .into_iter()
        .filter(|r| speed(r) > SLOW_FRACTION * median && r.length_m > 0.0)
        .map(|r| {
            let (t, v) = (r.axis, r.velocity);
            let n = [-t[1], t[0]];
            let (along, across) = (v[0] * t[0] + v[1] * t[1], v[0] * n[0] + v[1] * n[1]);
            let (f_along, f_across) =
                ((r.force[0] * t[0] + r.force[1] * t[1]) / r.length_m, (r.force[0] * n[0] + r.force[1] * n[1]) / r.length_m);
            DragSample { psi: across.abs().atan2(along.abs()), perp: -f_across * across.signum(), par: -f_along * along.signum() }
        })
        .collect()
}

/// The samples in `count` equal bins of ψ over [0°, 90°]; bins with fewer than
/// [`MIN_BIN_SHARE`] of the samples (or [`MIN_BIN_SAMPLES`]) are left out.
pub fn bins(samples: &[DragSample], count: usize) -> Vec<DragBin> {
    let min_count = ((MIN_BIN_SHARE * samples.len() as f64).ceil() as usize).max(MIN_BIN_SAMPLES);
    let width = std::f64::consts::FRAC_PI_2 / count as f64;
    let mut groups: Vec<Vec<&DragSample>> = vec![Vec::new(); count];
    for s in samples {
        groups[((s.psi / width) as usize).min(count - 1)].push(s);
    }
    let mean_se = |x: &[f64]| {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let var = if x.len() > 1 { x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
        (m, (var / n).sqrt())
    };
    groups
        .iter()
        .filter(|g| g.len() >= min_count)
        .map(|g| {
            let psi: Vec<f64> = g.iter().map(|s| s.psi.to_degrees()).collect();
            let (perp, perp_se) = mean_se(&g.iter().map(|s| s.perp).collect::<Vec<_>>());
            let (par, par_se) = mean_se(&g.iter().map(|s| s.par).collect::<Vec<_>>());
            DragBin { psi_deg: mean_se(&psi).0, perp, perp_se, par, par_se, count: g.len() }
        })
        .collect()
}

/// The share of all samples a bin needs to count (and at least [`MIN_BIN_SAMPLES`]): a bin at
/// the edge of the angles a swim reaches holds a few records of its tightest moments, too few
/// to stand for the law there.
pub const MIN_BIN_SHARE: f64 = 0.01;
pub const MIN_BIN_SAMPLES: usize = 20;

/// The law the swim gives, over the angles it reaches, and the lone element's beyond them: the
/// table of the swim's bins (of `bin_width_deg`) and of `lone`'s points above the last bin's
/// upper edge, with the symmetry's zeros at 0° and 90°; the smooth form fitted to it, written as
/// `[fit]`. A body swimming near its wave's speed moves its elements within a few tens of
/// degrees of their axes, so the swim says nothing of broadside drag: there the law is the lone
/// element's. The medium, element, depth and head drag are `lone`'s.
pub fn law_from_bins(lone: &ForceLaw, bins: &[DragBin], bin_width_deg: f64, source: &str) -> Result<ForceLaw, crate::SimError> {
    let err = |m: String| crate::SimError::ForceLaw { file: source.to_string(), message: m };
    if bins.len() < 2 {
        return Err(err(format!("{} bins of ψ with enough samples; the law needs at least 2", bins.len())));
    }
    let reach = ((bins[bins.len() - 1].psi_deg / bin_width_deg).floor() + 1.0) * bin_width_deg;
    let mut psi: Vec<f64> = bins.iter().map(|b| b.psi_deg).collect();
    let mut perp: Vec<f64> = bins.iter().map(|b| b.perp.max(0.0)).collect();
    let mut par: Vec<f64> = bins.iter().map(|b| b.par.max(0.0)).collect();
    for (k, &d) in lone.psi_deg.iter().enumerate() {
        if d > reach {
            psi.push(d);
            perp.push(lone.perp_n_per_m[k]);
            par.push(lone.par_n_per_m[k]);
        }
    }
    let fit = LawFit::fit(&psi, &perp, &par).map_err(err)?;
    if psi[psi.len() - 1] < 90.0 {
        psi.push(90.0);
        perp.push(fit.at(std::f64::consts::FRAC_PI_2).0);
        par.push(0.0);
    }
    let law = ForceLaw {
        medium: lone.medium.clone(),
        width_mm: lone.width_mm,
        depth_mm: lone.depth_mm,
        source: source.to_string(),
        psi_deg: [0.0].into_iter().chain(psi).collect(),
        perp_n_per_m: [0.0].into_iter().chain(perp).collect(),
        par_n_per_m: [fit.at(0.0).1].into_iter().chain(par).collect(),
        head_drag_n: lone.head_drag_n,
        fit: Some(fit),
    };
    law.validate(source)?;
    Ok(law)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lone() -> ForceLaw {
        ForceLaw {
            medium: "glass-3mm".into(),
            width_mm: 16.0,
            depth_mm: 29.0,
            source: "test".into(),
            psi_deg: vec![0.0, 90.0],
            perp_n_per_m: vec![0.0, 1.0],
            par_n_per_m: vec![1.0, 0.0],
            head_drag_n: Some(0.2),
            fit: None,
        }
    }

    /// Records made from a known law (segments at every angle, axes and velocities turned
    /// every way, some noise) give that law back through the bins and the fit.
    #[test]
    fn records_drawn_from_a_law_give_it_back() {
        let truth = LawFit {
            c_s_n_per_m: 20.0,
            gamma: 1.5,
            c_f_n_per_m: 3.0,
            c_l_n_per_m: 0.0,
            perp_rms_n_per_m: 0.0,
            par_rms_n_per_m: 0.0,
            worst_relative: 0.0,
        };
        let mut records = Vec::new();
        let mut noise = 0.37f64;
        for k in 0..4000 {
            // A segment at a yaw, moving at ψ off its axis, either way along and across.
            let yaw = 0.7 * k as f64;
            let psi = std::f64::consts::FRAC_PI_2 * ((k * 7919) % 4000) as f64 / 4000.0;
            let (sa, sc) = (if k % 2 == 0 { 1.0 } else { -1.0 }, if k % 3 == 0 { 1.0 } else { -1.0 });
            let t = [yaw.cos(), yaw.sin()];
            let n = [-t[1], t[0]];
            let speed = 0.05;
            let (va, vc) = (sa * speed * psi.cos(), sc * speed * psi.sin());
            let v = [va * t[0] + vc * n[0], va * t[1] + vc * n[1]];
            let (perp, par) = truth.at(psi);
            noise = (noise * 3.9 * (1.0 - noise)).clamp(0.01, 0.99);
            let (fa, fc) = (-par * sa + (noise - 0.5), -perp * sc + 2.0 * (noise - 0.5));
            let length = 0.002;
            let f = [(fa * t[0] + fc * n[0]) * length, (fa * t[1] + fc * n[1]) * length];
            records.push(SegmentDrag { t: 0.0, cycle: 2, segment: k % 50, velocity: v, axis: t, force: f, length_m: length });
        }
        // A first cycle with other drags: left out of a run with two.
        let mut start = records[0];
        start.cycle = 1;
        start.force = [100.0, 100.0];
        records.extend(std::iter::repeat_n(start, 500));
        let s = samples(&records);
        assert_eq!(s.len(), 4000);
        let b = bins(&s, 10);
        assert_eq!(b.len(), 10);
        let law = law_from_bins(&lone(), &b, 9.0, "swim").unwrap();
        let fit = law.fit.unwrap();
        assert!((fit.gamma / truth.gamma - 1.0).abs() < 0.05, "{fit:?}");
        assert!((fit.c_s_n_per_m / truth.c_s_n_per_m - 1.0).abs() < 0.02, "{fit:?}");
        assert!((fit.c_f_n_per_m - 3.0).abs() < 0.1, "{fit:?}");
        assert_eq!((law.medium.as_str(), law.head_drag_n), ("glass-3mm", Some(0.2)));
        // A swim that reaches 27°: the lone element's points beyond, none of its own below.
        let mut wide = lone();
        wide.psi_deg = vec![0.0, 10.0, 45.0, 90.0];
        wide.perp_n_per_m = vec![0.0, 99.0, 18.0, 21.0];
        wide.par_n_per_m = vec![9.0, 9.0, 1.5, 0.0];
        let narrow: Vec<DragSample> = s.iter().copied().filter(|x| x.psi < 27f64.to_radians()).collect();
        let b = bins(&narrow, 10);
        assert_eq!(b.len(), 3);
        let law = law_from_bins(&wide, &b, 9.0, "swim").unwrap();
        assert_eq!(&law.psi_deg[4..], &[45.0, 90.0]);
        assert_eq!((&law.perp_n_per_m[4..], &law.par_n_per_m[4..]), (&[18.0, 21.0][..], &[1.5, 0.0][..]));
        assert!((law.perp_n_per_m[2] - truth.at(law.psi_deg[2].to_radians()).0).abs() < 0.3, "{law:?}");
        // Too few bins: refused, naming the source.
        assert!(law_from_bins(&lone(), &b[..1], 9.0, "swim.toml").unwrap_err().to_string().contains("swim.toml"));
    }
}
