//! Reading a `reproduction.csv` (written by `sandswim reproduce`) back: by `reproduce --earlier`
//! and by `sandswim tiers`. One reader, so both refuse the same malformed files the same way.

use anyhow::Context;
use std::collections::BTreeMap;
use std::path::Path;

/// One data row: its line in the file (1 is the header) and its cells by column name.
pub struct Row {
    pub line: usize,
    pub cells: BTreeMap<String, String>,
}

impl Row {
    /// The cell of `column`, "" when the file has no such column.
    pub fn get(&self, column: &str) -> &str {
        self.cells.get(column).map_or("", String::as_str)
    }
}

/// The rows of the reproduction.csv at `path`, which must hold every column in `need`; a row
/// with more or fewer fields than the header is an error naming its line.
pub fn read(path: &Path, need: &[&str]) -> anyhow::Result<Vec<Row>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: expected the reproduction.csv of `sandswim reproduce`", path.display()))?;
    let mut reader = csv::ReaderBuilder::new().flexible(true).from_reader(text.as_bytes());
    let header: Vec<String> =
        reader.headers().with_context(|| format!("{}: a CSV header", path.display()))?.iter().map(String::from).collect();
    for column in need {
        anyhow::ensure!(
            header.iter().any(|h| h == column),
            "{}: not a reproduction.csv (no column {column}), or one an older `reproduce` wrote (run it again)",
            path.display()
        );
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{}: CSV rows", path.display()))?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        anyhow::ensure!(
            record.len() == header.len(),
            "{} line {line}: {} fields where the header has {}",
            path.display(),
            record.len(),
            header.len()
        );
        rows.push(Row { line, cells: header.iter().zip(&record).map(|(h, c)| (h.clone(), c.to_string())).collect() });
    }
    Ok(rows)
}
