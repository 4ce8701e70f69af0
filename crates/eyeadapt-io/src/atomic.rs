//! Atomic output: write a temporary file beside the target, flush it to disk, then rename it over the target, so
//! a crash leaves either the old file or the complete new one, never half a file.

use crate::error::{Error, FileErrorKind, Result};
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

/// Write `path` atomically with `write`, which receives a buffered, seekable writer; returns what `write` returned.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> std::result::Result<T, FileErrorKind>,
) -> Result<T> {
    let err = |k: FileErrorKind| Error::new(path, k);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| err(e.into()))?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".eyeadapt-").suffix(".part");
    #[cfg(unix)]
    builder.permissions(permissions(path));
    let mut tmp = builder.tempfile_in(dir).map_err(|e| err(e.into()))?;
    let written = {
        let mut buf = BufWriter::new(tmp.as_file_mut());
        let written = write(&mut buf).map_err(err)?;
        buf.flush().map_err(|e| err(e.into()))?;
        buf.rewind().map_err(|e| err(e.into()))?;
        written
    };
    tmp.as_file().sync_all().map_err(|e| err(e.into()))?;
    tmp.persist(path).map_err(|e| err(e.error.into()))?;
    Ok(written)
}

/// The permissions of the file being replaced, or rw-r--r-- for a new one (a temporary file is created rw-------).
#[cfg(unix)]
fn permissions(path: &Path) -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).map(|m| m.permissions()).unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        let r = write_atomically(&target, |w| -> std::result::Result<(), FileErrorKind> {
            w.write_all(b"half").unwrap();
            Err(FileErrorKind::Invalid("boom".into()))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "temporary file removed");
        write_atomically(&target, |w| Ok(w.write_all(b"new")?)).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
    }
}
