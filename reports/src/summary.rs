//! `summary.csv`: one row per run, in the column order of docs/usage.md, then the runs' metadata.
//!
//! Each run's row is also kept as `OUT/<run>/summary.json`, written last: its presence marks a
//! run's outputs as complete, and `summary.csv` is assembled from these rows.

use crate::error::ReportError;
use sandswim_core::atomic_file::{write_atomic, write_bytes_atomic};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    Ok,
    Rejected,
    Failed,
}

impl RunStatus {
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Rejected => "rejected",
            RunStatus::Failed => "failed",
        }
    }
}

/// One run's row. Quantities a stage has not measured are `None` and written as empty cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    pub run: String,
    pub status: RunStatus,
    pub reason: String,
    pub view: String,
    /// Frames read (inside the run's time window).
    pub frames: Option<usize>,
    /// Frames that could not be read and were skipped.
    pub frames_skipped: Option<usize>,
    /// Frames whose mid-line (or every marker) tracking could use.
    #[serde(default)]
    pub frames_tracked: Option<usize>,
    pub duration_s: Option<f64>,
    pub body_length_mm: Option<f64>,
    /// The fitted kinematics (empty until fitted).
    #[serde(default)]
    pub kinematics: Kinematics,
    /// A side view's vertical plane (empty for other views).
    #[serde(default)]
    pub side_view: SideView,
    /// Fingerprint of the inputs the row was computed from.
    #[serde(default)]
    pub input_fingerprint: String,
    pub metadata: BTreeMap<String, String>,
}

impl SummaryRow {
    pub fn failed(run: &str, reason: String) -> SummaryRow {
        SummaryRow {
            run: run.to_owned(),
            status: RunStatus::Failed,
            reason,
            view: String::new(),
            frames: None,
            frames_skipped: None,
            frames_tracked: None,
            duration_s: None,
            body_length_mm: None,
            kinematics: Kinematics::default(),
            side_view: SideView::default(),
            input_fingerprint: String::new(),
            metadata: BTreeMap::new(),
        }
    }
}

/// A fitted quantity and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Value {
    pub value: Option<f64>,
    pub se: Option<f64>,
}

impl Value {
    pub fn new(value: f64, se: f64) -> Value {
        let finite = |v: f64| v.is_finite().then_some(v);
        Value { value: finite(value), se: finite(se) }
    }
}

/// The kinematic columns of a run (docs/usage.md, outputs of `process`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Kinematics {
    pub cycles: Option<f64>,
    pub amplitude_mm: Value,
    pub wavelength_mm: Value,
    pub amplitude_to_wavelength: Value,
    pub frequency_hz: Value,
    pub wave_speed_mm_s: Value,
    pub forward_speed_mm_s: Value,
    pub wave_efficiency: Value,
    pub periods_on_body: Value,
    pub r2: Option<f64>,
}

impl Kinematics {
    /// (column, value, SE) in column order.
    pub fn columns(&self) -> [(&'static str, &Value); 8] {
        [
            ("amplitude_mm", &self.amplitude_mm),
            ("wavelength_mm", &self.wavelength_mm),
            ("amplitude_to_wavelength", &self.amplitude_to_wavelength),
            ("frequency_hz", &self.frequency_hz),
            ("wave_speed_mm_s", &self.wave_speed_mm_s),
            ("forward_speed_mm_s", &self.forward_speed_mm_s),
            ("wave_efficiency", &self.wave_efficiency),
            ("periods_on_body", &self.periods_on_body),
        ]
    }
}

/// What a side view shows of the vertical plane (`sandswim_fitting::side_view` defines each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SideView {
    /// The mid-line's swimming depth below the surface over the level buried frames (mm).
    pub depth_mm: Value,
    pub pitch_deg: Option<f64>,
    pub entry_angle_deg: Option<f64>,
    pub time_to_bury_s: Option<f64>,
    /// Positive: sinking.
    pub vertical_speed_mm_s: Option<f64>,
    /// The vertical speed over the run's frequency (run.toml's `frequency_hz`, which a side view
    /// cannot show): depth gained per cycle (mm).
    #[serde(default)]
    pub vertical_displacement_per_cycle_mm: Option<f64>,
    /// The surface's tilt in the image (degrees, positive: falling to the right).
    pub surface_tilt_deg: Option<f64>,
}

impl SideView {
    /// (column, value) after the kinematic columns.
    fn cells(&self) -> [(&'static str, Option<f64>); 8] {
        [
            ("depth_mm", self.depth_mm.value),
            ("depth_mm_se", self.depth_mm.se),
            ("pitch_deg", self.pitch_deg),
            ("entry_angle_deg", self.entry_angle_deg),
            ("time_to_bury_s", self.time_to_bury_s),
            ("vertical_speed_mm_s", self.vertical_speed_mm_s),
            ("vertical_displacement_per_cycle_mm", self.vertical_displacement_per_cycle_mm),
            ("surface_tilt_deg", self.surface_tilt_deg),
        ]
    }
}

/// The fixed columns, in the order of docs/usage.md (each fitted quantity followed by its `_se`).
pub fn columns() -> Vec<String> {
    let mut c: Vec<String> =
        ["run", "status", "reason", "view", "frames", "frames_tracked", "duration_s", "cycles"].iter().map(|s| s.to_string()).collect();
    for (name, _) in Kinematics::default().columns() {
        c.push(name.to_string());
        c.push(format!("{name}_se"));
    }
    c.extend(["r2", "body_length_mm", "frames_skipped"].iter().map(|s| s.to_string()));
    c.extend(SideView::default().cells().iter().map(|(n, _)| n.to_string()));
    c
}

fn cell<T: ToString>(v: &Option<T>) -> String {
    v.as_ref().map(T::to_string).unwrap_or_default()
}

/// Writes `summary.csv` atomically; metadata columns are the union over rows, sorted.
pub fn write_summary_csv(path: &Path, rows: &[SummaryRow]) -> Result<(), ReportError> {
    let fixed = columns();
    let meta: BTreeSet<&str> =
        rows.iter().flat_map(|r| r.metadata.keys().map(String::as_str)).filter(|k| !fixed.iter().any(|c| c == k)).collect();
    let num = |v: Option<f64>| v.map(|d| format!("{d:.6}")).unwrap_or_default();
    write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let header: Vec<&str> = fixed.iter().map(String::as_str).chain(meta.iter().copied()).collect();
        csv.write_record(&header)?;
        for r in rows {
            let k = &r.kinematics;
            let mut rec = vec![
                r.run.clone(),
                r.status.name().to_string(),
                r.reason.clone(),
                r.view.clone(),
                cell(&r.frames),
                cell(&r.frames_tracked),
                num(r.duration_s),
                num(k.cycles),
            ];
            for (_, v) in k.columns() {
                rec.push(num(v.value));
                rec.push(num(v.se));
            }
            rec.extend([num(k.r2), num(r.body_length_mm), cell(&r.frames_skipped)]);
            rec.extend(r.side_view.cells().iter().map(|(_, v)| num(*v)));
            rec.extend(meta.iter().map(|k| r.metadata.get(*k).cloned().unwrap_or_default()));
            csv.write_record(&rec)?;
        }
        csv.flush()
    })?;
    Ok(())
}

/// Writes a run's row as JSON (atomically; it marks the run's outputs complete).
pub fn write_row_json(path: &Path, row: &SummaryRow) -> Result<(), ReportError> {
    let json = serde_json::to_vec_pretty(row).expect("a summary row serialises");
    Ok(write_bytes_atomic(path, &json)?)
}

/// Reads a row written by [`write_row_json`]; `None` when absent or unreadable.
pub fn read_row_json(path: &Path) -> Option<SummaryRow> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_design_columns_then_metadata() {
        let tmp = tempfile::tempdir().unwrap();
        let mut ok = SummaryRow::failed("a", String::new());
        ok.status = RunStatus::Ok;
        ok.frames = Some(10);
        ok.duration_s = Some(0.5);
        ok.metadata.insert("packing".into(), "loose".into());
        let bad = SummaryRow::failed("b, with comma", "b/run.toml: key `fps`: missing".into());
        let path = tmp.path().join("summary.csv");
        write_summary_csv(&path, &[ok, bad]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        assert!(
            header
                .starts_with("run,status,reason,view,frames,frames_tracked,duration_s,cycles,amplitude_mm,amplitude_mm_se,wavelength_mm,"),
            "{header}"
        );
        assert!(
            header.ends_with(
                ",periods_on_body,periods_on_body_se,r2,body_length_mm,frames_skipped,depth_mm,depth_mm_se,pitch_deg,\
                entry_angle_deg,time_to_bury_s,vertical_speed_mm_s,vertical_displacement_per_cycle_mm,surface_tilt_deg,packing"
            ),
            "{header}"
        );
        let empty_fit = ",".repeat(27);
        assert_eq!(lines.next().unwrap(), format!("a,ok,,,10,,0.500000,{empty_fit},loose"));
        assert_eq!(lines.next().unwrap(), format!("\"b, with comma\",failed,b/run.toml: key `fps`: missing,,,,,,{empty_fit}"));
        let leftovers: Vec<_> =
            std::fs::read_dir(tmp.path()).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with(".partial")).collect();
        assert!(leftovers.is_empty());
    }
}
