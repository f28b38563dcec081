//! Atomic writes: a temporary file in the target's folder, renamed into place when complete,
//! so an interrupted run never leaves a file that looks finished.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file that could not be written: its path and the I/O error.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct FileError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    pub fn new(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        FileError { path: path.into(), source }
    }
}

/// Writes `path` through `fill`; the file appears only when `fill` succeeded and the data is
/// flushed.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), FileError>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
{
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| FileError::new(dir, e))?;
    let mut tmp = tempfile::Builder::new().prefix(".partial-").tempfile_in(dir).map_err(|e| FileError::new(dir, e))?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| FileError::new(path, e))?;
        w.flush().map_err(|e| FileError::new(path, e))?;
    }
    tmp.as_file().sync_data().map_err(|e| FileError::new(path, e))?;
    publish(tmp, path)
}

/// Gives a finished temporary file the usual permissions (temporary files are created
/// owner-only) and renames it to `path`.
pub fn publish(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), FileError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644)).map_err(|e| FileError::new(path, e))?;
    }
    tmp.persist(path).map_err(|e| FileError::new(path, e.error))?;
    Ok(())
}

/// Writes bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_atomic(path, |w| w.write_all(bytes))
}
