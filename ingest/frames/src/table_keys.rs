//! Typed access to the keys of a TOML table (`run.toml`, its `[calibration]`, scene files),
//! each error naming the file and the key's dotted path.

use crate::error::IngestError;
use std::path::{Path, PathBuf};

/// Typed access to a TOML table's keys, with errors that name the file and the key (its dotted
/// path: `prefix` names the sub-table, e.g. `"calibration."`). Shared by `run.toml` and scenes.
pub struct TableKeys<'a> {
    pub path: &'a Path,
    pub table: &'a toml::Table,
    pub prefix: &'a str,
}

impl<'a> TableKeys<'a> {
    pub fn new(path: &'a Path, table: &'a toml::Table) -> Self {
        TableKeys { path, table, prefix: "" }
    }

    /// The keys of sub-table `key` (`empty` when absent), errors prefixed with `prefix`.
    pub fn sub(&self, key: &str, prefix: &'a str, empty: &'a toml::Table) -> Result<TableKeys<'a>, IngestError> {
        let table: &'a toml::Table = self.table;
        match table.get(key) {
            None => Ok(TableKeys { path: self.path, table: empty, prefix }),
            Some(toml::Value::Table(t)) => Ok(TableKeys { path: self.path, table: t, prefix }),
            Some(v) => Err(self.err(key, &format!("expected a table, found {v}"))),
        }
    }

    /// The tables of array `key` (`[[key]]`; empty when absent), errors prefixed `key.`.
    pub fn tables(&self, key: &str, prefix: &'a str) -> Result<Vec<TableKeys<'a>>, IngestError> {
        let table: &'a toml::Table = self.table;
        let Some(v) = table.get(key) else { return Ok(Vec::new()) };
        let arr = v.as_array().ok_or_else(|| self.err(key, &format!("expected an array of tables ([[{key}]])")))?;
        arr.iter()
            .map(|item| match item.as_table() {
                Some(t) => Ok(TableKeys { path: self.path, table: t, prefix }),
                None => Err(self.err(key, &format!("expected tables ([[{key}]]), found {item}"))),
            })
            .collect()
    }

    pub fn err(&self, key: &str, message: &str) -> IngestError {
        IngestError::RunKey { path: self.path.to_owned(), key: format!("{}{key}", self.prefix), message: message.to_string() }
    }

    /// Errors for keys not in `known`, naming the first and listing the allowed ones.
    pub fn only(&self, known: &[&str]) -> Result<(), IngestError> {
        match self.table.keys().find(|k| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(self.err(k, &format!("unknown key (expected one of {})", known.join(", ")))),
        }
    }

    pub fn boolean(&self, key: &str) -> Result<Option<bool>, IngestError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.err(key, &format!("expected true or false, found {v}"))),
        }
    }

    pub fn number(&self, key: &str) -> Result<Option<f64>, IngestError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Float(x)) if x.is_finite() => Ok(Some(*x)),
            Some(toml::Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v) => Err(self.err(key, &format!("expected a finite number, found {v}"))),
        }
    }

    pub fn positive(&self, key: &str) -> Result<Option<f64>, IngestError> {
        match self.number(key)? {
            Some(x) if x <= 0.0 => Err(self.err(key, &format!("must be > 0, found {x}"))),
            other => Ok(other),
        }
    }

    pub fn non_negative(&self, key: &str) -> Result<Option<f64>, IngestError> {
        match self.number(key)? {
            Some(x) if x < 0.0 => Err(self.err(key, &format!("must be ≥ 0, found {x}"))),
            other => Ok(other),
        }
    }

    pub fn count(&self, key: &str) -> Result<Option<u32>, IngestError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Integer(i)) if *i > 0 && *i <= 10_000 => Ok(Some(*i as u32)),
            Some(v) => Err(self.err(key, &format!("expected a whole number from 1 to 10000, found {v}"))),
        }
    }

    pub fn string(&self, key: &str) -> Result<Option<String>, IngestError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.err(key, &format!("expected a string, found {v}"))),
        }
    }

    pub fn path(&self, key: &str) -> Result<Option<PathBuf>, IngestError> {
        let base = self.path.parent().unwrap_or(Path::new("."));
        Ok(self.string(key)?.map(|s| base.join(s)))
    }
}
