//! Cross-run statistics: η of a group as the slope of v_x/λ against f through the origin (as the
//! thesis measured it), mean ± SD of A/λ, f and v_x in body lengths, and Welch's t-test between
//! two groups.

use serde::Serialize;

/// One accepted run's numbers.
#[derive(Clone, Debug)]
pub struct RunPoint {
    pub frequency_hz: f64,
    pub forward_speed_mm_s: f64,
    pub wavelength_mm: f64,
    pub amplitude_to_wavelength: Option<f64>,
    pub body_length_mm: Option<f64>,
    pub wave_efficiency: f64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct GroupStats {
    pub n: usize,
    /// Slope of v_x/λ against f through the origin.
    pub eta_slope: f64,
    pub eta_slope_se: f64,
    /// 1 − SS_res / SS_tot about the mean of v_x/λ (can be negative for a poor line).
    pub eta_slope_r2: f64,
    pub amplitude_to_wavelength_mean: f64,
    pub amplitude_to_wavelength_sd: f64,
    pub frequency_hz_mean: f64,
    pub frequency_hz_sd: f64,
    pub forward_speed_bl_s_mean: f64,
    pub forward_speed_bl_s_sd: f64,
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = if v.len() > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt() } else { f64::NAN };
    (m, sd)
}

pub fn group_stats(points: &[RunPoint]) -> GroupStats {
    let n = points.len();
    let f: Vec<f64> = points.iter().map(|p| p.frequency_hz).collect();
    let y: Vec<f64> = points.iter().map(|p| p.forward_speed_mm_s / p.wavelength_mm).collect();
    let sff: f64 = f.iter().map(|v| v * v).sum();
    let slope = f.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / sff;
    let ss_res: f64 = f.iter().zip(&y).map(|(a, b)| (b - slope * a).powi(2)).sum();
    let (my, _) = mean_sd(&y);
    let ss_tot: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    let se = if n > 1 { (ss_res / (n - 1) as f64 / sff).sqrt() } else { f64::NAN };
    let aol: Vec<f64> = points.iter().filter_map(|p| p.amplitude_to_wavelength).collect();
    let bl: Vec<f64> = points.iter().filter_map(|p| p.body_length_mm.map(|l| p.forward_speed_mm_s / l)).collect();
    let (am, asd) = mean_sd(&aol);
    let (fm, fsd) = mean_sd(&f);
    let (bm, bsd) = mean_sd(&bl);
    GroupStats {
        n,
        eta_slope: slope,
        eta_slope_se: se,
        eta_slope_r2: if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { f64::NAN },
        amplitude_to_wavelength_mean: am,
        amplitude_to_wavelength_sd: asd,
        frequency_hz_mean: fm,
        frequency_hz_sd: fsd,
        forward_speed_bl_s_mean: bm,
        forward_speed_bl_s_sd: bsd,
    }
}

/// Welch's unequal-variance t-test: (t, degrees of freedom, two-sided p).
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<(f64, f64, f64)> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (ma, sa) = mean_sd(a);
    let (mb, sb) = mean_sd(b);
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    if va + vb <= 0.0 {
        return None;
    }
    let t = (ma - mb) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    Some((t, df, student_t_two_sided_p(t, df)))
}

/// P(|T| > |t|) for Student's t with `df` degrees of freedom (statrs).
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    if t == 0.0 {
        return 1.0;
    }
    match StudentsT::new(0.0, 1.0, df) {
        Ok(d) => (2.0 * d.sf(t.abs())).clamp(0.0, 1.0),
        Err(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_distribution_matches_tables() {
        // Two-sided p for t = 2.228 with 10 df is 0.05; t = 1.96 with a huge df ≈ 0.05.
        assert!((student_t_two_sided_p(2.228, 10.0) - 0.05).abs() < 2e-4);
        assert!((student_t_two_sided_p(1.96, 1e6) - 0.05).abs() < 2e-4);
        // Tables to more digits: t = 3.169 with 10 df, p = 0.01; t = 12.706 with 1 df, p = 0.05.
        assert!((student_t_two_sided_p(3.169, 10.0) - 0.01).abs() < 1e-5);
        assert!((student_t_two_sided_p(12.706, 1.0) - 0.05).abs() < 1e-5);
        assert!((student_t_two_sided_p(0.0, 5.0) - 1.0).abs() < 1e-12);
        // t = 1 with 1 df (Cauchy): p = 0.5.
        assert!((student_t_two_sided_p(1.0, 1.0) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn slope_through_origin_and_welch() {
        let pts: Vec<RunPoint> = [1.0, 2.0, 3.0, 4.0]
            .iter()
            .map(|&f| RunPoint {
                frequency_hz: f,
                forward_speed_mm_s: 0.5 * f * 80.0,
                wavelength_mm: 80.0,
                amplitude_to_wavelength: Some(0.2),
                body_length_mm: Some(120.0),
                wave_efficiency: 0.5,
            })
            .collect();
        let g = group_stats(&pts);
        assert!((g.eta_slope - 0.5).abs() < 1e-12 && g.eta_slope_se < 1e-12 && (g.eta_slope_r2 - 1.0).abs() < 1e-12);
        let (t, df, p) = welch_t_test(&[0.50, 0.52, 0.49, 0.51], &[0.40, 0.42, 0.41, 0.39]).unwrap();
        assert!(t > 5.0 && df > 3.0 && p < 0.01, "{t} {df} {p}");
        let (_, _, p_same) = welch_t_test(&[0.50, 0.52, 0.49, 0.51], &[0.51, 0.50, 0.52, 0.49]).unwrap();
        assert!(p_same > 0.5);
    }
}
