//! `OUT/groups.csv`: accepted runs grouped by metadata (`--group-by packing,medium`), with η as the
//! slope of v_x/λ against f, mean ± SD of A/λ, f, v_x (body lengths/s), and Welch's t-test on
//! the runs' η when exactly two groups have two runs or more.

use sandswim_fitting::groups::{group_stats, welch_t_test, GroupStats, RunPoint};
use sandswim_reports::{RunStatus, SummaryRow};
use std::collections::BTreeMap;
use std::path::Path;

/// One group: its key values, its statistics and its runs' η.
pub struct Group {
    pub key: Vec<String>,
    pub stats: GroupStats,
    pub etas: Vec<f64>,
}

/// Groups the accepted rows that have f, v_x and λ by the values of `keys`.
pub fn groups(rows: &[SummaryRow], keys: &[String]) -> Vec<Group> {
    let mut by: BTreeMap<Vec<String>, Vec<RunPoint>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.status == RunStatus::Ok) {
        let k = &r.kinematics;
        let (Some(f), Some(v), Some(l), Some(eta)) =
            (k.frequency_hz.value, k.forward_speed_mm_s.value, k.wavelength_mm.value, k.wave_efficiency.value)
        else {
            continue;
        };
        let key = keys.iter().map(|key| r.metadata.get(key).cloned().unwrap_or_default()).collect();
        by.entry(key).or_default().push(RunPoint {
            frequency_hz: f,
            forward_speed_mm_s: v,
            wavelength_mm: l,
            amplitude_to_wavelength: k.amplitude_to_wavelength.value,
            body_length_mm: r.body_length_mm,
            wave_efficiency: eta,
        });
    }
    by.into_iter()
        .map(|(key, points)| Group { key, stats: group_stats(&points), etas: points.iter().map(|p| p.wave_efficiency).collect() })
        .collect()
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        String::new()
    }
}

/// Welch's test of two groups' η: t, degrees of freedom and the two-sided p.
type Welch = (f64, f64, f64);

/// Writes `groups.csv` atomically; returns the groups.
pub fn write_groups_csv(path: &Path, rows: &[SummaryRow], keys: &[String]) -> anyhow::Result<(Vec<Group>, Option<Welch>)> {
    let gs = groups(rows, keys);
    // Welch's test when exactly two groups have two runs or more (a lone run has no variance).
    let testable: Vec<usize> = (0..gs.len()).filter(|&i| gs[i].etas.len() >= 2).collect();
    let welch = if testable.len() == 2 { welch_t_test(&gs[testable[0]].etas, &gs[testable[1]].etas) } else { None };
    let label: Vec<String> = if keys.is_empty() { vec!["group".into()] } else { keys.to_vec() };
    const COLUMNS: [&str; 13] = [
        "n",
        "eta_slope",
        "eta_slope_se",
        "eta_slope_r2",
        "amplitude_to_wavelength_mean",
        "amplitude_to_wavelength_sd",
        "frequency_hz_mean",
        "frequency_hz_sd",
        "forward_speed_bl_s_mean",
        "forward_speed_bl_s_sd",
        "eta_welch_t",
        "eta_welch_df",
        "eta_welch_p",
    ];
    sandswim_core::atomic_file::write_atomic(path, |w| {
        let mut w = csv::Writer::from_writer(w);
        w.write_record(label.iter().map(String::as_str).chain(COLUMNS))?;
        for (i, g) in gs.iter().enumerate() {
            let s = &g.stats;
            let key: Vec<String> = if keys.is_empty() { vec!["all".to_string()] } else { g.key.clone() };
            let (t, df, p) = match (welch, testable.iter().position(|&j| j == i)) {
                (Some((t, df, p)), Some(side)) => (if side == 0 { t } else { -t }, df, p),
                _ => (f64::NAN, f64::NAN, f64::NAN),
            };
            let cells = [
                s.eta_slope,
                s.eta_slope_se,
                s.eta_slope_r2,
                s.amplitude_to_wavelength_mean,
                s.amplitude_to_wavelength_sd,
                s.frequency_hz_mean,
                s.frequency_hz_sd,
                s.forward_speed_bl_s_mean,
                s.forward_speed_bl_s_sd,
                t,
                df,
                p,
            ];
            let p_cell = if p.is_finite() { format!("{p:.3e}") } else { String::new() };
            let record = key.into_iter().chain([s.n.to_string()]).chain(cells[..11].iter().map(|v| num(*v))).chain([p_cell]);
            w.write_record(record)?;
        }
        w.flush()
    })?;
    Ok((gs, welch))
}

/// The groups as the report shows them: each accepted run's f and v_x/λ with their SEs, the
/// group's η ± SE and its groups.csv columns.
pub fn report_groups(rows: &[SummaryRow], keys: &[String], groups: &[Group]) -> Vec<sandswim_reports::html_report::ReportGroup> {
    use sandswim_reports::charts::eta_slope::{EtaGroup, EtaPoint};
    groups
        .iter()
        .map(|g| {
            let label = if keys.is_empty() {
                "all runs".to_string()
            } else {
                keys.iter().zip(&g.key).map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ")
            };
            let members: Vec<&SummaryRow> = rows
                .iter()
                .filter(|r| {
                    r.status == RunStatus::Ok && keys.iter().zip(&g.key).all(|(k, v)| r.metadata.get(k).map_or("", String::as_str) == v)
                })
                .collect();
            let pair = |v: &sandswim_reports::Value| v.value.map(|x| (x, v.se.unwrap_or(f64::NAN)));
            let runs = [
                members.iter().filter_map(|r| pair(&r.kinematics.amplitude_to_wavelength)).collect(),
                members.iter().filter_map(|r| pair(&r.kinematics.frequency_hz)).collect(),
                members.iter().filter_map(|r| pair(&r.kinematics.wave_efficiency)).collect(),
            ];
            let points: Vec<EtaPoint> = members
                .iter()
                .filter_map(|r| {
                    let k = &r.kinematics;
                    let (f, v, l) = (k.frequency_hz.value?, k.forward_speed_mm_s.value?, k.wavelength_mm.value?);
                    k.wave_efficiency.value?;
                    let rel = |x: &sandswim_reports::Value, m: f64| x.se.map_or(0.0, |s| s / m);
                    let q = v / l;
                    Some(EtaPoint {
                        f,
                        f_se: k.frequency_hz.se.unwrap_or(f64::NAN),
                        v_over_lambda: q,
                        v_over_lambda_se: q.abs() * rel(&k.forward_speed_mm_s, v).hypot(rel(&k.wavelength_mm, l)),
                    })
                })
                .collect();
            let s = &g.stats;
            let pm = |m: f64, sd: f64, d: usize| match (m.is_finite(), sd.is_finite()) {
                (true, true) => format!("{m:.d$} ± {sd:.d$}"),
                (true, false) => format!("{m:.d$}"),
                _ => String::new(),
            };
            let columns = vec![
                ("slope R²".to_string(), if s.eta_slope_r2.is_finite() { format!("{:.3}", s.eta_slope_r2) } else { String::new() }),
                ("A/λ (mean ± SD)".to_string(), pm(s.amplitude_to_wavelength_mean, s.amplitude_to_wavelength_sd, 3)),
                ("f (Hz, mean ± SD)".to_string(), pm(s.frequency_hz_mean, s.frequency_hz_sd, 2)),
                ("v_x (body lengths/s, mean ± SD)".to_string(), pm(s.forward_speed_bl_s_mean, s.forward_speed_bl_s_sd, 2)),
            ];
            sandswim_reports::html_report::ReportGroup {
                eta: EtaGroup { label, points, slope: s.eta_slope, slope_se: s.eta_slope_se },
                runs,
                columns,
            }
        })
        .collect()
}
