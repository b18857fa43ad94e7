//! Writing files all or nothing: used by every output writer, and by the GPU layer for the
//! pipeline cache. Depends on nothing but the error type.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Writes `bytes` to `path` all or nothing: into a new temporary file beside it, renamed
/// over `path` only once complete. On any failure the temporary file is removed, so nothing
/// new is left behind and an existing file at `path` is untouched. Every output writer
/// (images, reports, sweep tables and plots) goes through here.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let fail = |cause| Error::Write { path: path.into(), cause };
    if path.is_dir() {
        return Err(fail(std::io::Error::new(std::io::ErrorKind::IsADirectory, "it is a directory")));
    }
    let tmp = temp_name(path);
    let written = (|| {
        use std::io::Write as _;
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(cause) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(cause));
    }
    Ok(())
}

/// A name beside `path` that no other writer (another process, another thread) uses.
fn temp_name(path: &Path) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}-{n}.partial", std::process::id()));
    path.with_file_name(name)
}
