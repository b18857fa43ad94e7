//! Writing files all or nothing: used by every output writer, and by the GPU layer for the
//! pipeline cache; and reading input files within a size limit. Depends on nothing but the
//! error type.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Reads an input file of at most `limit` bytes: a hostile scene may name a device
/// (/dev/zero), a fifo or a file of many gigabytes, and must get an error, not a hang or an
/// allocation of the whole. `Err` says what is wrong (the caller names the file's role).
pub fn read_input(path: &Path, limit: u64) -> std::result::Result<Vec<u8>, String> {
    use std::io::Read as _;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    if meta.len() > limit {
        return Err(format!("is {} bytes, more than the {limit} an input may have", meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    // The file may grow while it is read: take no more than the limit and one byte.
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > limit {
        return Err(format!("grew past the {limit} bytes an input may have while it was read"));
    }
    Ok(bytes)
}

/// `read_input` as UTF-8 text.
pub fn read_text(path: &Path, limit: u64) -> std::result::Result<String, String> {
    String::from_utf8(read_input(path, limit)?).map_err(|e| format!("is not UTF-8 text: {e}"))
}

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
