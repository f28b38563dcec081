//! Finding runs: any folder holding a `run.toml` is a run; a folder of runs is searched recursively.

use crate::error::IngestError;
use std::path::{Path, PathBuf};

/// A run found on disk: its name in outputs (`OUT/<name>/`) and its folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FoundRun {
    pub name: String,
    pub dir: PathBuf,
}

/// Runs under each input, in sorted order. A run's name is its path below the input (or the
/// input's folder name when the input is itself a run); names that two inputs share are
/// prefixed with the input's own folder name.
pub fn discover_runs(inputs: &[PathBuf]) -> Result<Vec<FoundRun>, IngestError> {
    let mut runs: Vec<(PathBuf, FoundRun)> = Vec::new();
    for input in inputs {
        let meta = std::fs::metadata(input).map_err(|e| IngestError::io(input, e))?;
        if !meta.is_dir() {
            return Err(IngestError::NoFrames {
                path: input.clone(),
                message: "not a folder: expected a run folder (with run.toml) or a folder of runs".into(),
            });
        }
        let mut found = Vec::new();
        walk(input, input, &mut found)?;
        if found.is_empty() {
            return Err(IngestError::NoFrames {
                path: input.clone(),
                message: "no run.toml in this folder or below: a run is a folder with run.toml and its frames".into(),
            });
        }
        runs.extend(found.into_iter().map(|r| (input.clone(), r)));
    }
    let mut out: Vec<FoundRun> = Vec::with_capacity(runs.len());
    for (input, run) in &runs {
        let clash = runs.iter().filter(|(_, r)| r.name == run.name).count() > 1;
        let name = if clash { format!("{}/{}", folder_name(input), run.name) } else { run.name.clone() };
        if out.iter().any(|r| r.name == name) {
            // The same folder given twice, or two inputs with the same name: keep the first.
            continue;
        }
        out.push(FoundRun { name, dir: run.dir.clone() });
    }
    Ok(out)
}

fn folder_name(p: &Path) -> String {
    let canon = p.canonicalize().unwrap_or_else(|_| p.to_owned());
    canon.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into())
}

fn walk(root: &Path, dir: &Path, out: &mut Vec<FoundRun>) -> Result<(), IngestError> {
    if dir.join("run.toml").is_file() {
        let rel = dir.strip_prefix(root).unwrap_or(dir);
        let name = if rel.as_os_str().is_empty() {
            folder_name(dir)
        } else {
            rel.components().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
        };
        out.push(FoundRun { name, dir: dir.to_owned() });
        return Ok(());
    }
    let mut subdirs = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| IngestError::io(dir, e))? {
        let entry = entry.map_err(|e| IngestError::io(dir, e))?;
        let hidden = entry.file_name().to_string_lossy().starts_with('.');
        if !hidden && entry.file_type().map(|t| t.is_dir()).unwrap_or(false) {
            subdirs.push(entry.path());
        }
    }
    subdirs.sort();
    for sub in subdirs {
        walk(root, &sub, out)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_runs_and_names_them() {
        let tmp = tempfile::tempdir().unwrap();
        for d in ["study/loose/t1", "study/loose/t2", "study/close/t1", "study/notes"] {
            std::fs::create_dir_all(tmp.path().join(d)).unwrap();
        }
        for d in ["study/loose/t1", "study/loose/t2", "study/close/t1"] {
            std::fs::write(tmp.path().join(d).join("run.toml"), "fps = 1").unwrap();
        }
        let runs = discover_runs(&[tmp.path().join("study")]).unwrap();
        let names: Vec<_> = runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["close/t1", "loose/t1", "loose/t2"]);
        let one = discover_runs(&[tmp.path().join("study/loose/t2")]).unwrap();
        assert_eq!(one[0].name, "t2");
        let e = discover_runs(&[tmp.path().join("study/notes")]).unwrap_err().to_string();
        assert!(e.contains("notes") && e.contains("no run.toml"), "{e}");
        let e = discover_runs(&[tmp.path().join("nope")]).unwrap_err().to_string();
        assert!(e.contains("nope"), "{e}");
    }
}
