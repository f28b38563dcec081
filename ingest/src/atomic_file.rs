//! Atomic writes: a temporary file in the target's folder, renamed into place when complete,
//! so an interrupted run never leaves a file that looks finished.

use crate::error::IngestError;
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` through `fill`; the file appears only when `fill` succeeded and the data is
/// flushed.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<(), IngestError>
where
    F: FnOnce(&mut BufWriter<&mut std::fs::File>) -> std::io::Result<()>,
{
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| IngestError::io(dir, e))?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".partial-")
        .tempfile_in(dir)
        .map_err(|e| IngestError::io(dir, e))?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| IngestError::io(path, e))?;
        w.flush().map_err(|e| IngestError::io(path, e))?;
    }
    tmp.as_file().sync_data().map_err(|e| IngestError::io(path, e))?;
    publish(tmp, path)
}

/// Gives a finished temporary file the usual permissions (temporary files are created
/// owner-only) and renames it to `path`.
pub fn publish(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), IngestError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644)).map_err(|e| IngestError::io(path, e))?;
    }
    tmp.persist(path).map_err(|e| IngestError::io(path, e.error))?;
    Ok(())
}

/// Writes bytes atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), IngestError> {
    write_atomic(path, |w| w.write_all(bytes))
}
