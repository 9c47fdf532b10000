//! Reading the files dualctl is given or left behind, each with a size cap:
//! no input (`/dev/zero`, a runaway file) makes dualctl read without limit.
//!
//! Every file the library and its front-ends read goes through
//! [`read_capped`], [`read_text`] or [`open_capped`] with one of the two
//! caps below, stated once here. A file over its cap is refused before it
//! is read ([`StudyError::TooLarge`], naming the file, its size and the
//! cap); a stream with no size (a device, a pipe) is read up to the cap and
//! refused there. Text that is not UTF-8 is refused with its file and line
//! ([`StudyError::NotUtf8`]).

use crate::error::{Result, StudyError};
use dualctl_scenario::TRIALS;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

/// The cap of a settings file: a scenario or study file (TOML),
/// `montecarlo.json`, `study.json`, `shard.json`, `run.json`, the folder
/// manifest: 16 MB (a real one is a few kB; a study of a thousand points
/// stays under 1 MB).
pub const SETTINGS_CAP: u64 = 16_000_000;

/// The bytes of a line of a Monte Carlo table allowed for in
/// [`TABLE_CAP`]: a `costs.csv` row of real values (costs up to 10¹²,
/// loads, frictions, torques and times to 17 significant digits, in
/// shortest round-trip form) is under 250 bytes, a journal row 34 more.
pub const TABLE_LINE_MAX: u64 = 512;

/// The cap of a table of trials (`costs.csv`, the journals
/// `costs.partial.csv` and `seeds.partial.csv`): the largest study's
/// ([`TRIALS`], 10⁶ trials × 8 rows) at [`TABLE_LINE_MAX`] bytes a row,
/// plus 4 kB of header: 4.1 GB.
pub const TABLE_CAP: u64 = *TRIALS.end() * 8 * TABLE_LINE_MAX + 4096;

/// Opens `path` (a `what`, e.g. "scenario file", for the message) for
/// reading at most `cap` bytes: refused ([`StudyError::TooLarge`]) if it
/// is a regular file larger than `cap`. The reader fails with
/// [`too_large_io`] once it has read more than `cap` bytes (a device or a
/// pipe); [`StudyError::from_read`] turns that into
/// [`StudyError::TooLarge`].
pub fn open_capped(path: &Path, cap: u64, what: &'static str) -> Result<CappedReader> {
    let file = File::open(path).map_err(StudyError::io(path))?;
    let meta = file.metadata().map_err(StudyError::io(path))?;
    if meta.is_file() && meta.len() > cap {
        return Err(StudyError::TooLarge {
            path: path.to_path_buf(),
            size: Some(meta.len()),
            cap,
            what,
        });
    }
    Ok(CappedReader {
        inner: BufReader::with_capacity(1 << 16, file),
        size: meta.is_file().then_some(meta.len()),
        left: cap,
        cap,
        what,
    })
}

/// The bytes of `path`, at most `cap` of them (see [`open_capped`]).
pub fn read_capped(path: &Path, cap: u64, what: &'static str) -> Result<Vec<u8>> {
    let mut r = open_capped(path, cap, what)?;
    // A regular file's size reserved at once: a gigabyte read into a
    // growing vector is copied again at every doubling.
    let mut bytes = Vec::with_capacity(r.size.map_or(0, |n| usize::try_from(n).unwrap_or(0)));
    r.read_to_end(&mut bytes)
        .map_err(|e| StudyError::from_read(path, e))?;
    Ok(bytes)
}

/// The text of `path`, at most `cap` bytes (see [`open_capped`]); text
/// that is not UTF-8 is refused naming the file and the first bad line
/// ([`StudyError::NotUtf8`]).
pub fn read_text(path: &Path, cap: u64, what: &'static str) -> Result<String> {
    utf8(path, read_capped(path, cap, what)?)
}

/// `bytes` (the content of `path`) as text, or [`StudyError::NotUtf8`]
/// with the 1-based line of the first invalid byte.
pub fn utf8(path: &Path, bytes: Vec<u8>) -> Result<String> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        StudyError::NotUtf8 {
            path: path.to_path_buf(),
            line,
        }
    })
}

/// A file being read with a cap ([`open_capped`]): buffered, and failing
/// with [`too_large_io`] past the cap.
#[derive(Debug)]
pub struct CappedReader {
    inner: BufReader<File>,
    /// A regular file's size when opened (at most the cap).
    size: Option<u64>,
    left: u64,
    cap: u64,
    what: &'static str,
}

/// The marker error of a [`CappedReader`] past its cap (its text names
/// the cap and what was read).
#[derive(Debug)]
struct TooLargeMarker {
    cap: u64,
    what: &'static str,
}

impl std::fmt::Display for TooLargeMarker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "more than {}, the most a {} may be",
            crate::error::bytes_text(self.cap),
            self.what
        )
    }
}

impl std::error::Error for TooLargeMarker {}

/// The error a [`CappedReader`] returns past its cap of `cap` bytes.
#[must_use]
pub fn too_large_io(cap: u64, what: &'static str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::FileTooLarge,
        TooLargeMarker { cap, what },
    )
}

/// If `e` is a [`CappedReader`]'s past-the-cap error: its cap and what.
pub(crate) fn as_too_large(e: &std::io::Error) -> Option<(u64, &'static str)> {
    e.get_ref()
        .and_then(|i| i.downcast_ref::<TooLargeMarker>())
        .map(|m| (m.cap, m.what))
}

impl Read for CappedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // Read one byte past the cap to tell "exactly the cap" from "more".
        let room = usize::try_from(self.left.saturating_add(1)).unwrap_or(usize::MAX);
        let want = buf.len().min(room);
        let n = self.inner.read(&mut buf[..want])?;
        if n as u64 > self.left {
            return Err(too_large_io(self.cap, self.what));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

impl std::io::BufRead for CappedReader {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        let left = self.left;
        let (cap, what) = (self.cap, self.what);
        let buf = self.inner.fill_buf()?;
        if !buf.is_empty() && left == 0 {
            return Err(too_large_io(cap, what));
        }
        let n = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
        Ok(&buf[..n])
    }

    fn consume(&mut self, amt: usize) {
        self.left = self.left.saturating_sub(amt as u64);
        self.inner.consume(amt);
    }
}

impl StudyError {
    /// A read error on `path`: [`StudyError::TooLarge`] for a
    /// [`CappedReader`] past its cap, else [`StudyError::Io`].
    #[must_use]
    pub fn from_read(path: &Path, e: std::io::Error) -> Self {
        match as_too_large(&e) {
            Some((cap, what)) => Self::TooLarge {
                path: path.to_path_buf(),
                size: None,
                cap,
                what,
            },
            None => Self::Io {
                path: path.to_path_buf(),
                source: e,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_over_its_cap_is_refused_naming_it_and_the_cap() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("big.toml");
        std::fs::write(&p, vec![b'#'; 101]).unwrap();
        let e = read_text(&p, 100, "scenario file").unwrap_err();
        assert!(
            matches!(
                e,
                StudyError::TooLarge {
                    size: Some(101),
                    cap: 100,
                    ..
                }
            ),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.contains("big.toml") && text.contains("101 B") && text.contains("100 B"),
            "{text}"
        );
        assert!(e.is_input());
        std::fs::write(&p, vec![b'#'; 100]).unwrap();
        assert_eq!(read_text(&p, 100, "scenario file").unwrap().len(), 100);
    }

    #[test]
    fn a_stream_without_a_size_is_read_up_to_the_cap() {
        let e = read_capped(Path::new("/dev/zero"), 1000, "scenario file").unwrap_err();
        assert!(
            matches!(
                e,
                StudyError::TooLarge {
                    size: None,
                    cap: 1000,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().starts_with("/dev/zero: "), "{e}");
        // Line by line too (the journal's reader).
        let mut r = open_capped(Path::new("/dev/zero"), 1000, "journal").unwrap();
        let mut buf = Vec::new();
        let err = std::io::BufRead::read_until(&mut r, b'\n', &mut buf).unwrap_err();
        assert!(as_too_large(&err).is_some());
        assert!(buf.len() <= 1000);
    }

    #[test]
    fn bad_utf8_names_its_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("s.toml");
        std::fs::write(&p, b"a = 1\nb = 2\nc = \"\xff\"\n").unwrap();
        let e = read_text(&p, SETTINGS_CAP, "study file").unwrap_err();
        assert!(matches!(e, StudyError::NotUtf8 { line: 3, .. }), "{e}");
        assert_eq!(e.to_string(), format!("{}:3: not valid UTF-8", p.display()));
        assert!(e.is_input());
    }

    /// The cap of a table is the largest study's 8 rows a trial at
    /// [`TABLE_LINE_MAX`] bytes a row, plus the header (that a journal row
    /// fits in it is a test of `dualctl_study::journal`).
    #[test]
    fn the_table_cap_is_the_largest_study_at_its_line_max() {
        assert_eq!(TABLE_CAP, 4_096_004_096);
    }
}
