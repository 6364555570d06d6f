//! Reading a file a user names, bounded and never blocked (a FIFO, a device, a file that grows).

use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Checks, without opening it, that `path` is a regular file (through symlinks) of at most
/// `max_bytes`: a FIFO would block the reader before any signal could stop it, and a device
/// (`/dev/zero`) never ends. Returns its size. The error names neither the path nor the
/// caller's key: the caller wraps it.
pub fn check_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<u64> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(std::io::Error::other("is a directory"));
    }
    if !meta.is_file() {
        return Err(std::io::Error::other(
            "is not a regular file (a FIFO, socket or device is refused: it could block or \
             never end)",
        ));
    }
    if meta.len() > max_bytes {
        return Err(std::io::Error::other(format!(
            "is {} bytes, more than the {max_bytes} this file may have",
            meta.len()
        )));
    }
    Ok(meta.len())
}

/// Reads `path` whole after [`check_regular_file`], never more than `max_bytes` (a file that
/// grows while it is read is refused too).
pub fn read_regular_file(path: &Path, max_bytes: u64) -> std::io::Result<Vec<u8>> {
    let len = check_regular_file(path, max_bytes)?;
    let file = File::open(path)?;
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(std::io::Error::other(format!(
            "grew past the {max_bytes} bytes this file may have while it was read"
        )));
    }
    Ok(bytes)
}
