//! Atomic writers of every result file: raw bytes, CSV, JSON and figures.
//!
//! # Atomic writes
//! [`write_atomic`] and [`AtomicFile`] write to `.<name>.tmp-<pid>` beside
//! the target, `fsync` it, rename it over the target and `fsync` the
//! folder: the target holds its old content or the new, never a part. On
//! an error (a full disk) the temporary file is removed, the target is left
//! as it was, and the error ([`StudyError::Io`]) names the target. Temporary
//! files left by a killed process are removed when the folder is next
//! locked.
//!
//! Every writer claims its file in the folder's manifest first
//! ([`crate::folder`]), so a file dualctl did not write is never
//! overwritten.

use crate::error::{Result, StudyError};
use crate::folder::{claim, claim_with};
use crate::temp::{fnv1a64, sync_parent, temp_path, write_atomic_unchecked};
use dualctl_core::Robot;
use serde::Serialize;
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// [`write_atomic`] for a file whose content dualctl checks before it
/// re-uses it (`costs.csv`): its checksum (FNV-1a 64 of `bytes`) is
/// recorded in the folder's manifest with the claim, in the same save,
/// before the file is renamed into place; [`verify_checksum`](crate::verify_checksum) then
/// refuses an edited file. A kill between the two leaves the file as it
/// was (absent, for `costs.csv`, whose writers remove it first) under the
/// new checksum.
pub fn write_atomic_checked(path: &Path, bytes: &[u8]) -> Result<()> {
    claim_with(path, Some(fnv1a64(bytes)))?;
    write_atomic_unchecked(path, bytes)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, synced,
/// then renamed over `path` and the folder synced, so `path` holds either
/// its old content or the new, never a part. The file is first claimed in
/// its output folder's manifest ([`claim`]); on an error the temporary file
/// is removed and the error names `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    claim(path)?;
    write_atomic_unchecked(path, bytes)
}

/// A file being written under a temporary name, buffered, renamed over its
/// real name by [`commit`](Self::commit). Dropped without a commit (an
/// error, a panic), the temporary file is removed and the target is left as
/// it was. Write errors name the target.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
    /// Whether `path` is claimed yet ([`create_unclaimed`](Self::create_unclaimed)).
    claimed: bool,
}

impl AtomicFile {
    /// Claims `path` ([`claim`]) and opens its temporary file.
    pub fn create(path: &Path) -> Result<Self> {
        claim(path)?;
        Self::open(path, true)
    }

    /// Opens the temporary file of `path` without claiming it: the claim
    /// is made by [`commit`](Self::commit) (or
    /// [`commit_checked`](Self::commit_checked)), so a file can be written
    /// before its folder is set up and dropped, leaving nothing, if what
    /// should accompany it fails (`dualctl merge` writes `costs.csv`
    /// while it computes the statistics).
    pub fn create_unclaimed(path: &Path) -> Result<Self> {
        Self::open(path, false)
    }

    fn open(path: &Path, claimed: bool) -> Result<Self> {
        let tmp = temp_path(path);
        let file = File::create(&tmp).map_err(StudyError::io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            file: Some(BufWriter::with_capacity(1 << 16, file)),
            claimed,
        })
    }

    /// Records `checksum` (FNV-1a 64 of every byte written: the caller's
    /// promise, as [`write_atomic_checked`] computes it) with the claim of
    /// the target, then commits ([`commit`](Self::commit)).
    pub fn commit_checked(mut self, checksum: u64) -> Result<()> {
        claim_with(&self.path, Some(checksum))?;
        self.claimed = true;
        self.commit()
    }

    /// The target path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file over its target, then syncs the
    /// folder (claiming the target first if it was
    /// [created unclaimed](Self::create_unclaimed)).
    pub fn commit(mut self) -> Result<()> {
        if !self.claimed {
            claim(&self.path)?;
        }
        let w = self.file.take().expect("not yet committed");
        let done = (|| -> std::io::Result<()> {
            let f = w
                .into_inner()
                .map_err(std::io::IntoInnerError::into_error)?;
            f.sync_all()?;
            drop(f);
            fs::rename(&self.tmp, &self.path)?;
            sync_parent(&self.path);
            Ok(())
        })();
        done.map_err(|e| {
            let _ = fs::remove_file(&self.tmp);
            StudyError::Io {
                path: self.path.clone(),
                source: e,
            }
        })
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            // Not committed: discard the buffer and the temporary file.
            let (f, _) = f.into_parts();
            drop(f);
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// An [`AtomicFile`] whose checksum (FNV-1a 64 of every byte written) is
/// recorded in the folder's manifest when it is committed, before the
/// rename: the streamed form of [`write_atomic_checked`], for a file too
/// large to hold in memory (`costs.csv` of 10⁶ trials). The bytes and the
/// checksum are those `write_atomic_checked` writes and records for the
/// same content.
pub struct CheckedFile {
    file: AtomicFile,
    hash: fnv::FnvHasher,
}

impl std::fmt::Debug for CheckedFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CheckedFile")
            .field("file", &self.file)
            .finish_non_exhaustive()
    }
}

impl CheckedFile {
    /// Claims `path` and opens its temporary file ([`AtomicFile::create`]).
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self {
            file: AtomicFile::create(path)?,
            hash: fnv::FnvHasher::default(),
        })
    }

    /// Opens the temporary file of `path` unclaimed
    /// ([`AtomicFile::create_unclaimed`]).
    pub fn create_unclaimed(path: &Path) -> Result<Self> {
        Ok(Self {
            file: AtomicFile::create_unclaimed(path)?,
            hash: fnv::FnvHasher::default(),
        })
    }

    /// Records the checksum with the claim, then commits
    /// ([`AtomicFile::commit_checked`]).
    pub fn commit(self) -> Result<()> {
        let (file, checksum) = self.into_parts();
        file.commit_checked(checksum)
    }

    /// The file, not committed, and the checksum of what was written to
    /// it, for [`AtomicFile::commit_checked`] later.
    #[must_use]
    pub fn into_parts(self) -> (AtomicFile, u64) {
        use std::hash::Hasher as _;
        (self.file, self.hash.finish())
    }
}

impl Write for CheckedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        use std::hash::Hasher as _;
        let n = self.file.write(buf)?;
        self.hash.write(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Writes CSV rows (header first) atomically, streamed to the temporary
/// file.
pub fn write_csv<R, I>(path: &Path, header: &[&str], rows: I) -> Result<()>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    let mut w = CsvFile::create(path, header)?;
    for r in rows {
        w.row(r)?;
    }
    w.commit()
}

/// A CSV file written row by row under a temporary name
/// ([`AtomicFile`]): memory does not grow with the rows.
#[derive(Debug)]
pub struct CsvFile {
    w: csv::Writer<AtomicFile>,
    path: PathBuf,
}

impl CsvFile {
    /// Claims `path`, opens its temporary file and writes `header`.
    pub fn create(path: &Path, header: &[&str]) -> Result<Self> {
        let mut w = csv::Writer::from_writer(AtomicFile::create(path)?);
        w.write_record(header).map_err(csv_io(path))?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
        })
    }

    /// Writes one row.
    pub fn row<R>(&mut self, row: R) -> Result<()>
    where
        R: IntoIterator,
        R::Item: AsRef<[u8]>,
    {
        self.w.write_record(row).map_err(csv_io(&self.path))
    }

    /// Flushes and renames the file over its target.
    pub fn commit(self) -> Result<()> {
        let path = self.path;
        let file = self.w.into_inner().map_err(|e| StudyError::Io {
            path: path.clone(),
            source: e.into_error(),
        })?;
        file.commit()
    }
}

fn csv_io(path: &Path) -> impl FnOnce(csv::Error) -> StudyError + '_ {
    move |e| StudyError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

/// Renders `fig` and writes `<stem>.svg` and `<stem>.png`
/// ([`figure_paths`](dualctl_plot::figure_paths)) through [`write_atomic`],
/// so that they are synced, renamed into place and entered in the folder's
/// manifest. Returns the two paths. The two renderings run on two workers
/// (each is the same bytes either way).
pub fn save_figure(fig: &dualctl_plot::Figure, stem: &Path) -> Result<Vec<PathBuf>> {
    let (svg, png) = render_figure(fig)?;
    let (svg_path, png_path) = dualctl_plot::figure_paths(stem);
    write_atomic(&svg_path, svg.as_bytes())?;
    write_atomic(&png_path, &png)?;
    Ok(vec![svg_path, png_path])
}

/// `fig` rendered as [`save_figure`] writes it: the SVG text and the PNG
/// bytes (the two on the workers).
pub fn render_figure(fig: &dualctl_plot::Figure) -> Result<(String, Vec<u8>)> {
    let (svg, png) = rayon::join(
        || dualctl_plot::render_svg(fig),
        || dualctl_plot::render_png(fig),
    );
    Ok((svg?, png?))
}

/// The robot as written in provenance JSON: the fields of
/// [`RobotParams`](dualctl_core::RobotParams) (`r`, `b`, `d`, `m_c`, `m_w`,
/// `I_c`, `I_w`, `I_m`) beside `"friction": [F_r, F_l]`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RobotJson {
    /// The physical parameters, flattened into the object.
    #[serde(flatten)]
    pub params: dualctl_core::RobotParams,
    /// `[F_r, F_l]`.
    pub friction: [f64; 2],
}

impl From<&Robot> for RobotJson {
    fn from(robot: &Robot) -> Self {
        Self {
            params: robot.params,
            friction: [robot.friction.right, robot.friction.left],
        }
    }
}

/// Writes `value` as pretty JSON (with a final newline), atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value).map_err(|e| StudyError::Io {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    s.push('\n');
    write_atomic(path, s.as_bytes())
}

#[cfg(test)]
#[path = "tests/atomic.rs"]
mod tests;
