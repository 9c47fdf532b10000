//! The primitive under every write: a temporary name beside the target,
//! synced, renamed over it, the folder synced; and the FNV-1a hash of the
//! checksums. Below both the writers ([`crate::atomic`]) and the output
//! folder ([`crate::folder`], whose manifest it writes), so that neither
//! imports the other's internals in a circle.

use crate::error::{Result, StudyError};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// 64-bit FNV-1a of `bytes` (offset basis `0xcbf29ce484222325`, prime
/// `0x100000001b3`, via the `fnv` crate): the deterministic, portable hash
/// of the journal's rows and of a study's settings (identity, not
/// security).
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    use std::hash::Hasher as _;
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    h.finish()
}

/// [`fnv1a64`] of the concatenation of `parts` (a file written in pieces).
#[must_use]
pub fn fnv1a64_parts<'a>(parts: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    use std::hash::Hasher as _;
    let mut h = fnv::FnvHasher::default();
    for p in parts {
        h.write(p);
    }
    h.finish()
}

/// The temporary name beside `path` that the atomic writers use.
pub(crate) fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Whether `name` is a temporary file of the atomic writers.
pub(crate) fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp-")
}

/// Syncs the folder of `path` so a rename or a new file in it is durable
/// (best effort: not every platform can open a directory).
pub(crate) fn sync_parent(path: &Path) {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

/// [`write_atomic`] without the manifest check (the manifest itself).
pub(crate) fn write_atomic_unchecked(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let write = || -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)?;
        sync_parent(path);
        Ok(())
    };
    write().map_err(|e| {
        let _ = fs::remove_file(&tmp);
        StudyError::Io {
            path: path.to_path_buf(),
            source: e,
        }
    })
}
