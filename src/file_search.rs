//! Files found by name in a folder tree: the `truth.json` of every run a `simulate` wrote, the
//! `segments.csv` of every DEM run.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Every file called `name` under `dir` (at any depth), sorted.
pub fn files_named(dir: &Path, name: &str) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    walk(dir, name, &mut out)?;
    out.sort();
    Ok(out)
}

fn walk(dir: &Path, name: &str, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            walk(&path, name, out)?;
        } else if path.file_name().is_some_and(|f| f == name) {
            out.push(path);
        }
    }
    Ok(())
}
