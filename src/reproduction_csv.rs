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
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    for column in need {
        anyhow::ensure!(
            header.contains(column),
            "{}: not a reproduction.csv (no column {column}), or one an older `reproduce` wrote (run it again)",
            path.display()
        );
    }
    let mut rows = Vec::new();
    for (k, text) in lines.enumerate() {
        if text.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = text.split(',').collect();
        anyhow::ensure!(
            cells.len() == header.len(),
            "{} line {}: {} fields where the header has {}",
            path.display(),
            k + 2,
            cells.len(),
            header.len()
        );
        rows.push(Row { line: k + 2, cells: header.iter().zip(cells).map(|(h, c)| (h.to_string(), c.to_string())).collect() });
    }
    Ok(rows)
}
