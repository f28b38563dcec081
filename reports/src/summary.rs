//! `summary.csv`: one row per run, in the DESIGN.md column order, then the runs' metadata.
//!
//! Each run's row is also kept as `OUT/<run>/summary.json`, written last: its presence marks a
//! run's outputs as complete, and `summary.csv` is assembled from these rows.

use sandswim_ingest::atomic_file::{write_atomic, write_bytes_atomic};
use sandswim_ingest::IngestError;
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
            input_fingerprint: String::new(),
            metadata: BTreeMap::new(),
        }
    }
}

const COLUMNS: &[&str] = &["run", "status", "reason", "view", "frames", "frames_tracked", "frames_skipped", "duration_s", "body_length_mm"];

fn cell<T: ToString>(v: &Option<T>) -> String {
    v.as_ref().map(T::to_string).unwrap_or_default()
}

/// Writes `summary.csv` atomically; metadata columns are the union over rows, sorted.
pub fn write_summary_csv(path: &Path, rows: &[SummaryRow]) -> Result<(), IngestError> {
    let meta: BTreeSet<&str> = rows.iter().flat_map(|r| r.metadata.keys().map(String::as_str)).filter(|k| !COLUMNS.contains(k)).collect();
    write_atomic(path, |w| {
        let mut csv = csv::Writer::from_writer(w);
        let header: Vec<&str> = COLUMNS.iter().copied().chain(meta.iter().copied()).collect();
        csv.write_record(&header)?;
        for r in rows {
            let mut rec = vec![
                r.run.clone(),
                r.status.name().to_string(),
                r.reason.clone(),
                r.view.clone(),
                cell(&r.frames),
                cell(&r.frames_tracked),
                cell(&r.frames_skipped),
                r.duration_s.map(|d| format!("{d:.6}")).unwrap_or_default(),
                cell(&r.body_length_mm),
            ];
            rec.extend(meta.iter().map(|k| r.metadata.get(*k).cloned().unwrap_or_default()));
            csv.write_record(&rec)?;
        }
        csv.flush()
    })
}

/// Writes a run's row as JSON (atomically; it marks the run's outputs complete).
pub fn write_row_json(path: &Path, row: &SummaryRow) -> Result<(), IngestError> {
    let json = serde_json::to_vec_pretty(row).expect("a summary row serialises");
    write_bytes_atomic(path, &json)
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
        assert_eq!(lines.next().unwrap(), "run,status,reason,view,frames,frames_tracked,frames_skipped,duration_s,body_length_mm,packing");
        assert_eq!(lines.next().unwrap(), "a,ok,,,10,,,0.500000,,loose");
        assert_eq!(lines.next().unwrap(), "\"b, with comma\",failed,b/run.toml: key `fps`: missing,,,,,,,");
        let leftovers: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with(".partial")).collect();
        assert!(leftovers.is_empty());
    }
}
