//! Parquet copies of the CSV tables (`summary.parquet`, `<run>/midlines.parquet`), written with
//! polars from the CSV sandswim already wrote, in row groups of bounded size, atomically.
//!
//! Each column's type comes from its name (see [`ColumnKind::of`]): counts and indices are
//! integers, measured quantities floats, the rest text; an empty cell is null. A metadata column
//! (a `run.toml` key, not one of sandswim's own columns) named like a quantity (`grain_mm`) is a
//! float only when every cell is a number: `grain_mm = "0.25-0.3"` makes it a text column.

use crate::error::ReportError;
use polars::prelude::*;
use sandswim_core::atomic_file::publish;
use std::path::Path;

/// Rows per row group: memory stays bounded however long the run.
const ROWS_PER_GROUP: usize = 65_536;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    Int,
    Float,
    Text,
}

impl ColumnKind {
    /// The type of a column of sandswim's tables, from its name.
    pub fn of(name: &str) -> ColumnKind {
        const INTS: &[&str] = &["frame", "station", "frames", "frames_tracked", "frames_skipped"];
        const TEXTS: &[&str] = &["run", "status", "reason", "view", "flags"];
        const FLOAT_SUFFIXES: &[&str] = &["_mm", "_px", "_s", "_hz", "_mm_s", "_se", "_bl_per_cycle"];
        const FLOATS: &[&str] = &["quality", "cycles", "amplitude_to_wavelength", "wave_efficiency", "periods_on_body", "r2"];
        if INTS.contains(&name) {
            ColumnKind::Int
        } else if TEXTS.contains(&name) {
            ColumnKind::Text
        } else if FLOATS.contains(&name) || FLOAT_SUFFIXES.iter().any(|s| name.ends_with(s)) {
            ColumnKind::Float
        } else {
            // Metadata: kept as the text it was written as.
            ColumnKind::Text
        }
    }
}

/// The columns sandswim writes itself, whose type is fixed by name: a cell of another type there
/// is an error. Every other column is a run's metadata.
fn is_own_column(name: &str, summary_columns: &[String]) -> bool {
    const PER_FRAME: &[&str] = &["frame", "t_s", "station", "s_mm", "x_px", "y_px", "x_mm", "y_mm", "quality", "flags", "name"];
    PER_FRAME.contains(&name) || summary_columns.iter().any(|c| c == name)
}

/// The metadata columns of `csv` named like numbers (by [`ColumnKind::of`]) that hold a cell that
/// is not one: they are written as text.
fn text_metadata(csv: &Path, header: &[String], kinds: &[ColumnKind]) -> Result<Vec<bool>, ReportError> {
    let mut text = vec![false; header.len()];
    let own = crate::summary::columns();
    let check: Vec<usize> = (0..header.len()).filter(|&i| kinds[i] != ColumnKind::Text && !is_own_column(&header[i], &own)).collect();
    if check.is_empty() {
        return Ok(text);
    }
    let mut reader = csv::Reader::from_path(csv).map_err(|e| ReportError::table(csv.to_path_buf(), format!("a CSV table: {e}")))?;
    for record in reader.records() {
        let record = record.map_err(|e| ReportError::table(csv.to_path_buf(), format!("CSV rows: {e}")))?;
        for &i in &check {
            let cell = record.get(i).unwrap_or("");
            let number = match kinds[i] {
                ColumnKind::Int => cell.parse::<i64>().is_ok(),
                _ => cell.parse::<f64>().is_ok(),
            };
            text[i] |= !cell.is_empty() && !number;
        }
    }
    Ok(text)
}

fn parse_err(path: &Path, line: u64, col: &str, cell: &str, what: &str) -> ReportError {
    ReportError::table(path.to_path_buf(), format!("line {line}, column `{col}`: {what}, found `{cell}`"))
}

/// One row group's worth of columns being filled.
enum Buffer {
    Int(Vec<Option<i64>>),
    Float(Vec<Option<f64>>),
    Text(Vec<Option<String>>),
}

impl Buffer {
    fn new(kind: ColumnKind) -> Buffer {
        match kind {
            ColumnKind::Int => Buffer::Int(Vec::new()),
            ColumnKind::Float => Buffer::Float(Vec::new()),
            ColumnKind::Text => Buffer::Text(Vec::new()),
        }
    }

    fn push(&mut self, cell: &str) -> Result<(), &'static str> {
        let empty = cell.is_empty();
        match self {
            Buffer::Int(v) => v.push(if empty { None } else { Some(cell.parse().map_err(|_| "an integer")?) }),
            Buffer::Float(v) => v.push(if empty { None } else { Some(cell.parse().map_err(|_| "a number")?) }),
            Buffer::Text(v) => v.push(if empty { None } else { Some(cell.to_string()) }),
        }
        Ok(())
    }

    fn take(&mut self, name: &str) -> Column {
        let name = PlSmallStr::from(name);
        match self {
            Buffer::Int(v) => Column::new(name, std::mem::take(v)),
            Buffer::Float(v) => Column::new(name, std::mem::take(v)),
            Buffer::Text(v) => Column::new(name, std::mem::take(v)),
        }
    }
}

/// Writes `parquet` from the CSV table at `csv` (header first), streaming in row groups.
pub fn csv_to_parquet(csv: &Path, parquet: &Path) -> Result<(), ReportError> {
    let mut reader = csv::Reader::from_path(csv).map_err(|e| ReportError::table(csv.to_path_buf(), format!("a CSV table: {e}")))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| ReportError::table(csv.to_path_buf(), format!("a CSV header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut kinds: Vec<ColumnKind> = header.iter().map(|h| ColumnKind::of(h)).collect();
    let text = text_metadata(csv, &header, &kinds)?;
    for (kind, text) in kinds.iter_mut().zip(text) {
        if text {
            *kind = ColumnKind::Text;
        }
    }
    let mut buffers: Vec<Buffer> = kinds.iter().map(|k| Buffer::new(*k)).collect();
    let dir = parquet.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let tmp = tempfile::Builder::new().prefix(".partial-").tempfile_in(dir).map_err(|e| ReportError::io(dir, e))?;
    let polars_err = |e: PolarsError| ReportError::Write { path: parquet.to_path_buf(), message: e.to_string() };
    // Buffered: the Parquet writer writes its page headers and footer a few bytes at a time (a
    // run's mid-lines took 7000 write calls unbuffered).
    let mut writer: Option<polars::io::parquet::write::BatchedWriter<std::io::BufWriter<std::fs::File>>> = None;
    let mut rows = 0usize;
    let flush = |buffers: &mut Vec<Buffer>, writer: &mut Option<_>| -> Result<(), ReportError> {
        let columns: Vec<Column> = buffers.iter_mut().zip(&header).map(|(b, h)| b.take(h)).collect();
        let df = DataFrame::new_infer_height(columns).map_err(polars_err)?;
        if writer.is_none() {
            let file = tmp.reopen().map_err(|e| ReportError::io(parquet, e))?;
            let file = std::io::BufWriter::with_capacity(1 << 16, file);
            *writer = Some(ParquetWriter::new(file).with_compression(ParquetCompression::Snappy).batched(df.schema()).map_err(polars_err)?);
        }
        writer.as_mut().expect("opened above").write_batch(&df).map_err(polars_err)
    };
    let mut record = csv::StringRecord::new();
    loop {
        let more = reader.read_record(&mut record).map_err(|e| ReportError::table(csv.to_path_buf(), format!("CSV rows: {e}")))?;
        if !more {
            break;
        }
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        for ((b, cell), name) in buffers.iter_mut().zip(record.iter()).zip(&header) {
            b.push(cell).map_err(|what| parse_err(csv, line, name, cell, what))?;
        }
        rows += 1;
        if rows.is_multiple_of(ROWS_PER_GROUP) {
            flush(&mut buffers, &mut writer)?;
        }
    }
    if !rows.is_multiple_of(ROWS_PER_GROUP) || writer.is_none() {
        flush(&mut buffers, &mut writer)?;
    }
    let writer = writer.expect("at least one batch written");
    let size = writer.finish().map_err(polars_err)?;
    // Dropping the writer flushes its buffer, without a word where that fails: the file's
    // length says whether it all got there.
    drop(writer);
    let written = tmp.as_file().metadata().map_err(|e| ReportError::io(parquet, e))?.len();
    if written != size {
        return Err(ReportError::Write { path: parquet.to_path_buf(), message: format!("{written} of its {size} bytes written") });
    }
    Ok(publish(tmp, parquet)?)
}

/// Reads a Parquet table back (tests and comparisons).
pub fn read_parquet(path: &Path) -> Result<DataFrame, ReportError> {
    let file = std::fs::File::open(path).map_err(|e| ReportError::io(path, e))?;
    ParquetReader::new(file).finish().map_err(|e| ReportError::table(path.to_path_buf(), format!("a Parquet table: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn midlines_round_trip_with_types_and_nulls() {
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("midlines.csv");
        let mut text = String::from("frame,t_s,station,s_mm,x_px,y_px,x_mm,y_mm,quality,flags\n");
        for f in 0..3 {
            for s in 0..2 {
                text.push_str(&format!("{f},{},{s},{},{}.5,2.25,1,2,0.9,\n", f as f64 * 0.01, s as f64 * 3.0, 10 + f));
            }
        }
        text.push_str("3,0.03,,,,,,,0,no_body\n");
        std::fs::write(&csv, text).unwrap();
        let pq = tmp.path().join("midlines.parquet");
        csv_to_parquet(&csv, &pq).unwrap();
        let df = read_parquet(&pq).unwrap();
        assert_eq!(df.height(), 7);
        assert_eq!(df.column("frame").unwrap().dtype(), &DataType::Int64);
        assert_eq!(df.column("x_px").unwrap().dtype(), &DataType::Float64);
        assert_eq!(df.column("flags").unwrap().dtype(), &DataType::String);
        let x = df.column("x_px").unwrap().f64().unwrap();
        assert_eq!(x.get(2), Some(11.5));
        assert_eq!(x.get(6), None);
        assert_eq!(df.column("flags").unwrap().str().unwrap().get(6), Some("no_body"));
    }

    #[test]
    fn a_bad_cell_names_file_line_and_column() {
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("midlines.csv");
        std::fs::write(&csv, "frame,x_px\n0,1.5\n1,abc\n").unwrap();
        let err = csv_to_parquet(&csv, &tmp.path().join("m.parquet")).unwrap_err().to_string();
        assert!(err.contains("midlines.csv") && err.contains("line 3") && err.contains("x_px"), "{err}");
        assert!(!tmp.path().join("m.parquet").exists());
    }

    /// A metadata value that is not a number makes its column text, however it is named; a
    /// metadata column of numbers named like a quantity stays a float.
    #[test]
    fn metadata_that_is_not_a_number_is_text() {
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("summary.csv");
        std::fs::write(&csv, "run,frames,grain_mm,depth_mm,medium\na,10,0.25-0.3,5,glass\nb,12,0.3,6.5,glass\n").unwrap();
        let pq = tmp.path().join("summary.parquet");
        csv_to_parquet(&csv, &pq).unwrap();
        let df = read_parquet(&pq).unwrap();
        assert_eq!(df.column("grain_mm").unwrap().dtype(), &DataType::String);
        assert_eq!(df.column("grain_mm").unwrap().str().unwrap().get(0), Some("0.25-0.3"));
        assert_eq!(df.column("depth_mm").unwrap().dtype(), &DataType::Float64);
        assert_eq!(df.column("frames").unwrap().dtype(), &DataType::Int64);
    }
}
