//! Output folders and the writers of every result file: CSV time series,
//! JSON provenance and figures, all written to a temporary name and renamed
//! when complete (never a half-written file under its real name).
//!
//! # Output folders
//! [`prepare_out`] (and its short form [`prepare_out_dir`]) takes an
//! advisory lock on the folder (`.dualctl-lock`, holding the owner's pid)
//! for the rest of the process or until [`release`]: a second process on
//! the same folder is refused with [`Refusal::InUse`]. The operating system
//! drops the lock when the process ends, however it ends (exit, panic,
//! SIGKILL). A folder inside a locked one (e.g. `reproduce`'s `fig5/`)
//! shares its lock.
//!
//! Each locked folder carries a manifest, `.dualctl-manifest.json`
//! ([`Manifest`]): the files dualctl wrote there (paths relative to the
//! folder), the command and its settings hash. Every writer of this module
//! claims its file in the manifest before writing it; unless the folder was
//! opened with [`OutMode::Force`], a file that exists and is not in the
//! manifest (a user's `report.md`) is never overwritten: the write is
//! refused with [`Refusal::NotOurs`] naming it. [`OutMode::Force`] lifts
//! that refusal for the files a command writes, and a forced command
//! removes only files the manifest lists ([`remove_listed`]), never a
//! user's. The manifest also records the checksum of each file dualctl
//! checks before re-using it ([`write_atomic_checked`],
//! [`verify_checksum`]: `costs.csv`). The lock and manifest are
//! kept in a table of this process (the one piece of global state of the
//! crate), so every writer sees them without a handle being passed around.
//!
//! # Atomic writes
//! [`write_atomic`] and [`AtomicFile`] write to `.<name>.tmp-<pid>` beside
//! the target, `fsync` it, rename it over the target and `fsync` the
//! folder: the target holds its old content or the new, never a part. On
//! an error (a full disk) the temporary file is removed, the target is left
//! as it was, and the error ([`StudyError::Io`]) names the target. Temporary
//! files left by a killed process are removed when the folder is next
//! locked.

use crate::error::{Refusal, Result, StudyError};
use dualctl_core::Robot;
use dualctl_sim::StepRecord;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The name of the lock file of an output folder.
pub const LOCK_FILE: &str = ".dualctl-lock";
/// The name of the manifest of an output folder.
pub const MANIFEST_FILE: &str = ".dualctl-manifest.json";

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

/// The temporary name beside `path` that the atomic writers use.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Whether `name` is a temporary file of the atomic writers.
fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp-")
}

/// Syncs the folder of `path` so a rename or a new file in it is durable
/// (best effort: not every platform can open a directory).
fn sync_parent(path: &Path) {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

/// [`write_atomic`] without the manifest check (the manifest itself).
fn write_atomic_unchecked(path: &Path, bytes: &[u8]) -> Result<()> {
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

/// [`write_atomic`] for a file whose content dualctl checks before it
/// re-uses it (`costs.csv`): its checksum (FNV-1a 64 of `bytes`) is
/// recorded in the folder's manifest with the claim, in the same save,
/// before the file is renamed into place; [`verify_checksum`] then
/// refuses an edited file. A kill between the two leaves the file as it
/// was (absent, for `costs.csv`, whose writers remove it first) under the
/// new checksum.
pub fn write_atomic_checked(path: &Path, bytes: &[u8]) -> Result<()> {
    claim_with(path, Some(fnv1a64(bytes)))?;
    write_atomic_unchecked(path, bytes)
}

/// The checksum recorded for `path` by [`write_atomic_checked`]: from the
/// manifest of the folder this process holds, else from the manifest
/// file of the nearest folder above `path` (at most three levels, a
/// study's `points/NNN/`) that lists it. `None` if no manifest records
/// one (a file of an older dualctl).
#[must_use]
pub fn recorded_checksum(path: &Path) -> Option<u64> {
    let parse = |s: &String| u64::from_str_radix(s, 16).ok();
    {
        let mut held = lock_table();
        if let Some((h, rel)) = find_held(&mut held, path) {
            return h.manifest.checksums.get(&rel).and_then(parse);
        }
    }
    let mut rel: Vec<String> = vec![path.file_name()?.to_string_lossy().to_string()];
    let mut dir = path.parent()?;
    for _ in 0..3 {
        let m = dir.join(MANIFEST_FILE);
        if let Ok(bytes) = crate::read::read_capped(&m, crate::read::SETTINGS_CAP, "manifest") {
            let manifest: Manifest = serde_json::from_slice(&bytes).ok()?;
            let key = rel.iter().rev().cloned().collect::<Vec<_>>().join("/");
            return manifest.checksums.get(&key).and_then(parse);
        }
        rel.push(dir.file_name()?.to_string_lossy().to_string());
        dir = dir.parent()?;
    }
    None
}

/// Checks `bytes`, just read from `path`, against the checksum its
/// manifest records ([`recorded_checksum`]): refused with
/// [`Refusal::Changed`] if they differ. A file with no recorded checksum
/// (written by an older dualctl) passes unverified.
pub fn verify_checksum(path: &Path, bytes: &[u8]) -> Result<()> {
    match recorded_checksum(path) {
        Some(sum) if sum != fnv1a64(bytes) => Err(StudyError::Refused {
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            kind: Refusal::Changed(path.to_path_buf()),
        }),
        _ => Ok(()),
    }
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
}

impl AtomicFile {
    /// Claims `path` ([`claim`]) and opens its temporary file.
    pub fn create(path: &Path) -> Result<Self> {
        claim(path)?;
        let tmp = temp_path(path);
        let file = File::create(&tmp).map_err(StudyError::io(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            file: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The target path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file over its target, then syncs the
    /// folder.
    pub fn commit(mut self) -> Result<()> {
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
/// manifest. Returns the two paths.
pub fn save_figure(fig: &dualctl_plot::Figure, stem: &Path) -> Result<Vec<PathBuf>> {
    let svg = dualctl_plot::render_svg(fig)?;
    let png = dualctl_plot::render_png(fig)?;
    let (svg_path, png_path) = dualctl_plot::figure_paths(stem);
    write_atomic(&svg_path, svg.as_bytes())?;
    write_atomic(&png_path, &png)?;
    Ok(vec![svg_path, png_path])
}

/// Removes `path` (if it exists) and its entry in its folder's manifest.
pub fn remove(path: &Path) -> Result<()> {
    match fs::remove_file(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(StudyError::io(path)(e)),
    }
    let mut held = lock_table();
    if let Some((h, rel)) = find_held(&mut held, path) {
        let listed = h.manifest.files.remove(&rel);
        if h.manifest.checksums.remove(&rel).is_some() || listed {
            h.save()?;
        }
    }
    Ok(())
}

/// Removes, below `sub` of the locked folder `dir` (e.g. a study's
/// `points`), every file the folder's manifest lists (at any depth), then
/// every folder left empty; nothing else: a user's file there, and the
/// folders holding it, stay. For [`OutMode::Force`], which may overwrite
/// dualctl's files but never deletes anyone else's. Not a locked folder:
/// nothing is removed.
pub fn remove_listed(dir: &Path, sub: &str) -> Result<()> {
    let listed: Vec<String> = {
        let held = lock_table();
        let Some(h) = held.iter().find(|h| h.root == dir) else {
            return Ok(());
        };
        let prefix = format!("{sub}/");
        h.manifest
            .files
            .iter()
            .filter(|f| f.starts_with(&prefix))
            .cloned()
            .collect()
    };
    // Every file first, then the manifest once (a study of many points
    // lists thousands of files): a kill in between leaves entries of
    // files that are gone, which a later write claims again.
    let mut removed = Vec::with_capacity(listed.len());
    for rel in listed {
        let p = dir.join(&rel);
        match fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => continue,
            Ok(_) => fs::remove_file(&p).map_err(StudyError::io(&p))?,
            Err(_) => {}
        }
        removed.push(rel);
    }
    {
        let mut held = lock_table();
        if let Some(h) = held.iter_mut().find(|h| h.root == dir) {
            for rel in &removed {
                h.manifest.files.remove(rel);
                h.manifest.checksums.remove(rel);
            }
            h.save()?;
        }
    }
    remove_empty_dirs(&dir.join(sub));
    Ok(())
}

/// Removes the empty folders below and including `dir`, deepest first
/// (best effort: a folder that holds anything stays).
fn remove_empty_dirs(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        if e.file_type().is_ok_and(|t| t.is_dir()) {
            remove_empty_dirs(&e.path());
        }
    }
    // Fails (and is left) when not empty.
    let _ = fs::remove_dir(dir);
}

/// The manifest of an output folder, `.dualctl-manifest.json`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The last command that wrote here (`montecarlo`, `simulate`, ...;
    /// empty until one says so).
    #[serde(default)]
    pub command: String,
    /// That command's settings hash (FNV-1a 64 of its canonical settings
    /// JSON, 16 hex digits), if it has one.
    #[serde(default)]
    pub settings_hash: Option<String>,
    /// The files dualctl wrote, relative to the folder (`/`-separated).
    #[serde(default)]
    pub files: BTreeSet<String>,
    /// The checksum (FNV-1a 64, 16 hex digits) of each file dualctl checks
    /// before re-using it (`costs.csv`), by its path in [`files`](Self::files).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub checksums: BTreeMap<String, String>,
}

/// How an output folder may be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutMode {
    /// A new run: the folder must be empty (or not exist); files not in
    /// the manifest are never overwritten.
    Fresh,
    /// Continue a run: the folder may hold results; only files in its
    /// manifest are overwritten.
    Resume,
    /// Anything in the folder may be overwritten.
    Force,
}

#[derive(Debug)]
struct Held {
    root: PathBuf,
    _lock: File,
    manifest: Manifest,
    strict: bool,
}

impl Held {
    fn save(&self) -> Result<()> {
        let mut s = serde_json::to_string_pretty(&self.manifest).map_err(|e| StudyError::Io {
            path: self.root.join(MANIFEST_FILE),
            source: e.into(),
        })?;
        s.push('\n');
        write_atomic_unchecked(&self.root.join(MANIFEST_FILE), s.as_bytes())
    }
}

static HELD: Mutex<Vec<Held>> = Mutex::new(Vec::new());

fn lock_table() -> std::sync::MutexGuard<'static, Vec<Held>> {
    HELD.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The held folder containing `path` (the innermost) and `path` relative
/// to it.
fn find_held<'a>(held: &'a mut [Held], path: &Path) -> Option<(&'a mut Held, String)> {
    let h = held
        .iter_mut()
        .filter(|h| path.starts_with(&h.root))
        .max_by_key(|h| h.root.components().count())?;
    let rel = path
        .strip_prefix(&h.root)
        .ok()?
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect::<Vec<_>>()
        .join("/");
    Some((h, rel))
}

/// Claims `path` for writing in its output folder's manifest: refused
/// ([`Refusal::NotOurs`]) if the folder is not forced, `path` exists and
/// dualctl did not write it. The entry is saved before the file is
/// written, so a kill never leaves a file of dualctl's unlisted. A path
/// outside every locked folder is not checked.
pub fn claim(path: &Path) -> Result<()> {
    claim_with(path, None)
}

/// [`claim`], recording `checksum` for `path` (or, with `None`, dropping
/// a checksum recorded before: the file is about to change) in the same
/// save.
fn claim_with(path: &Path, checksum: Option<u64>) -> Result<()> {
    let mut held = lock_table();
    let Some((h, rel)) = find_held(&mut held, path) else {
        return Ok(());
    };
    if rel.is_empty() {
        return Ok(());
    }
    let sum = checksum.map(|s| format!("{s:016x}"));
    let sum_unchanged = h.manifest.checksums.get(&rel) == sum.as_ref();
    if h.manifest.files.contains(&rel) && sum_unchanged {
        return Ok(());
    }
    if !h.manifest.files.contains(&rel) && h.strict && fs::symlink_metadata(path).is_ok() {
        return Err(StudyError::Refused {
            dir: h.root.clone(),
            kind: Refusal::NotOurs(path.to_path_buf()),
        });
    }
    match sum {
        Some(s) => {
            h.manifest.checksums.insert(rel.clone(), s);
        }
        None => {
            h.manifest.checksums.remove(&rel);
        }
    }
    h.manifest.files.insert(rel);
    h.save()
}

/// Checks, without writing, that each of `names` (relative to `dir`) could
/// be written: for a command to refuse before it runs rather than after.
pub fn check_claimable(dir: &Path, names: &[&str]) -> Result<()> {
    let mut held = lock_table();
    for name in names {
        let path = dir.join(name);
        if let Some((h, rel)) = find_held(&mut held, &path) {
            if h.strict && !h.manifest.files.contains(&rel) && fs::symlink_metadata(&path).is_ok() {
                return Err(StudyError::Refused {
                    dir: h.root.clone(),
                    kind: Refusal::NotOurs(path),
                });
            }
        }
    }
    Ok(())
}

/// Records the command and its settings hash in the manifest of the
/// locked folder `dir` (no-op for a folder this process has not locked,
/// such as a folder inside one).
pub fn set_identity(dir: &Path, command: &str, settings_hash: Option<u64>) -> Result<()> {
    let mut held = lock_table();
    if let Some(h) = held.iter_mut().find(|h| h.root == dir) {
        let hash = settings_hash.map(|x| format!("{x:016x}"));
        if h.manifest.command != command || h.manifest.settings_hash != hash {
            h.manifest.command = command.to_string();
            h.manifest.settings_hash = hash;
            h.save()?;
        }
    }
    Ok(())
}

/// The manifest of the locked folder `dir`, if this process holds it.
#[must_use]
pub fn manifest(dir: &Path) -> Option<Manifest> {
    let held = lock_table();
    held.iter()
        .find(|h| h.root == dir)
        .map(|h| h.manifest.clone())
}

/// Releases this process's lock on `dir` (a no-op if it holds none); the
/// lock is otherwise held until the process ends.
pub fn release(dir: &Path) {
    lock_table().retain(|h| h.root != dir);
}

/// Whether `dir` holds anything but dualctl's own bookkeeping files (lock,
/// manifest, temporary files).
fn has_results(dir: &Path) -> std::io::Result<bool> {
    for e in fs::read_dir(dir)? {
        let name = e?.file_name().to_string_lossy().to_string();
        if name != LOCK_FILE && name != MANIFEST_FILE && !is_temp_name(&name) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Removes the temporary files of the atomic writers below `dir` (left by
/// a killed process; only called with the folder locked).
fn remove_stale_temps(dir: &Path, depth: usize) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().to_string();
        match e.file_type() {
            Ok(t) if t.is_dir() && depth > 0 => remove_stale_temps(&p, depth - 1),
            Ok(t) if t.is_file() && is_temp_name(&name) => {
                let _ = fs::remove_file(&p);
            }
            _ => {}
        }
    }
}

/// Takes the advisory lock of `dir` (creating its lock file), or says who
/// holds it.
fn lock_dir(dir: &Path) -> Result<File> {
    let path = dir.join(LOCK_FILE);
    let unusable = |e: std::io::Error| StudyError::Refused {
        dir: dir.to_path_buf(),
        kind: Refusal::Unusable(format!("not writable: {e}")),
    };
    let f = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(unusable)?;
    match f.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            // The holder writes its pid right after locking: wait briefly
            // for it.
            let mut pid = None;
            for _ in 0..50 {
                pid = crate::read::read_text(&path, crate::read::SETTINGS_CAP, "lock file")
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok());
                if pid.is_some() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            return Err(StudyError::Refused {
                dir: dir.to_path_buf(),
                kind: Refusal::InUse(pid),
            });
        }
        Err(fs::TryLockError::Error(e)) => return Err(unusable(e)),
    }
    Ok(f)
}

/// Writes this process's pid into the lock file `f` (once the lock is
/// ours and the folder accepted).
fn write_pid(dir: &Path, f: &mut File) -> Result<()> {
    let unusable = |e: std::io::Error| StudyError::Refused {
        dir: dir.to_path_buf(),
        kind: Refusal::Unusable(format!("not writable: {e}")),
    };
    let pid = format!("{}\n", std::process::id());
    (|| -> std::io::Result<()> {
        f.set_len(0)?;
        std::io::Seek::seek(f, std::io::SeekFrom::Start(0))?;
        f.write_all(pid.as_bytes())?;
        f.sync_all()
    })()
    .map_err(unusable)
}

/// Resolves, creates and locks the output directory (by default a new
/// `runs/<timestamp>-<name>`, with `-2`, `-3`, … appended when that exists)
/// for `mode`. A fresh run in a folder holding an interrupted run's journal
/// is refused with [`Refusal::HoldsStudy`] (the way on is to resume it). Refuses a path that is not a directory, a
/// directory in use by another process ([`Refusal::InUse`]) and, for
/// [`OutMode::Fresh`], a directory holding results; a refusal leaves the
/// file system untouched. See the [module docs](self) for the lock and the
/// manifest.
pub fn prepare_out(out: Option<&Path>, default_name: &str, mode: OutMode) -> Result<PathBuf> {
    let dir = match out {
        Some(p) => p.to_path_buf(),
        None => new_default_dir(
            Path::new("runs"),
            &format!("{}-{default_name}", timestamp()),
        )?,
    };
    let refuse = |kind| StudyError::Refused {
        dir: dir.clone(),
        kind,
    };
    let unusable = |e: std::io::Error| refuse(Refusal::Unusable(e.to_string()));
    // An interrupted run's journal: the way on is to resume it, not a new
    // run (checked once the folder is known not to be in use).
    let journal = || {
        JOURNALS
            .iter()
            .find(|(name, _, _)| mode == OutMode::Fresh && dir.join(name).is_file())
            .map(|&(_, what, command)| refuse(Refusal::HoldsStudy { what, command }))
    };
    if dir.exists() {
        if !dir.is_dir() {
            return Err(refuse(Refusal::NotADirectory));
        }
        let lock_exists = dir.join(LOCK_FILE).exists();
        let nested = {
            let mut held = lock_table();
            find_held(&mut held, &dir).is_some()
        };
        if !lock_exists || nested {
            if let Some(e) = journal() {
                return Err(e);
            }
            if mode == OutMode::Fresh && has_results(&dir).map_err(unusable)? {
                return Err(refuse(Refusal::NotEmpty));
            }
        }
    }
    {
        // Inside a folder this process holds: its lock covers this one.
        let mut held = lock_table();
        if find_held(&mut held, &dir).is_some() {
            fs::create_dir_all(&dir).map_err(unusable)?;
            return Ok(dir);
        }
    }
    fs::create_dir_all(&dir).map_err(unusable)?;
    let mut lock = lock_dir(&dir)?;
    if let Some(e) = journal() {
        return Err(e);
    }
    if mode == OutMode::Fresh && has_results(&dir).map_err(unusable)? {
        return Err(refuse(Refusal::NotEmpty));
    }
    write_pid(&dir, &mut lock)?;
    remove_stale_temps(&dir, 3);
    let manifest = crate::read::read_capped(
        &dir.join(MANIFEST_FILE),
        crate::read::SETTINGS_CAP,
        "manifest",
    )
    .ok()
    .and_then(|s| serde_json::from_slice(&s).ok())
    .unwrap_or_default();
    let h = Held {
        root: dir.clone(),
        _lock: lock,
        manifest,
        strict: mode != OutMode::Force,
    };
    h.save()?;
    lock_table().push(h);
    Ok(dir)
}

/// [`prepare_out`] for a new run ([`OutMode::Fresh`]), or with `force`
/// one that may overwrite anything ([`OutMode::Force`]).
pub fn prepare_out_dir(out: Option<&Path>, default_name: &str, force: bool) -> Result<PathBuf> {
    prepare_out(
        out,
        default_name,
        if force {
            OutMode::Force
        } else {
            OutMode::Fresh
        },
    )
}

/// The journals of the resumable commands (the file and what it holds):
/// [`prepare_out`] refuses a fresh run in a folder holding one with
/// [`Refusal::HoldsStudy`], whose words name resuming.
const JOURNALS: [(&str, &str, &str); 4] = [
    ("costs.partial.csv", "partial Monte Carlo run", "montecarlo"),
    (
        "seeds.partial.csv",
        "partial multi-seed experiment",
        "experiment",
    ),
    (
        "tracking/seeds.partial.csv",
        "partial multi-seed experiment",
        "experiment",
    ),
    (
        "line-reset/seeds.partial.csv",
        "partial multi-seed experiment",
        "experiment",
    ),
];

/// Creates and returns `parent/stem`, or `parent/stem-2`, `-3`, … when it
/// exists: the default output folder of a run is always a new one (two
/// runs in the same second, or two processes at once, get two folders;
/// `create_dir` is atomic, so the first to create a name owns it).
fn new_default_dir(parent: &Path, stem: &str) -> Result<PathBuf> {
    fs::create_dir_all(parent).map_err(|e| StudyError::Refused {
        dir: parent.to_path_buf(),
        kind: Refusal::Unusable(e.to_string()),
    })?;
    for n in 1u32.. {
        let dir = if n == 1 {
            parent.join(stem)
        } else {
            parent.join(format!("{stem}-{n}"))
        };
        match fs::create_dir(&dir) {
            Ok(()) => return Ok(dir),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => {
                return Err(StudyError::Refused {
                    dir,
                    kind: Refusal::Unusable(e.to_string()),
                })
            }
        }
    }
    unreachable!("u32 folder counter exhausted")
}

/// `YYYYmmdd-HHMMSS` (UTC) of the current time.
pub fn timestamp() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil-from-days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// The column header of every `timeseries*.csv`, on any plant: the run
/// (21 columns), what the plant did with the torque (6: the request, the
/// saturated command, whether it clipped, and `‖p_r − p‖`; on the ideal
/// plant the request is what was delivered), then the per-step health
/// record.
#[rustfmt::skip]
pub const TIMESERIES_HEADER: [&str; 53] = [
    "t", "x", "y", "phi", "nu_r", "nu_l", "nu_r_meas", "nu_l_meas", "x_ref", "y_ref", "phi_ref",
    "nu_c_r", "nu_c_l", "tau_r", "tau_l", "e1", "e2", "e3", "trace_p", "innov_r", "innov_l",
    "tau_req_r", "tau_req_l", "tau_cmd_r", "tau_cmd_l", "plant_saturated", "pose_error",
    "update", "nis", "nis_gate", "p_min_pivot", "gain_cond", "gain_suspect", "saturated",
    "timing_fault", "measurement_fault", "n_bad", "n_dropped", "n_frozen", "n_gated",
    "n_reopened", "n_numerical", "n_timing", "n_saturated", "n_covariance", "n_resets",
    "n_clipped", "n_pose_rejected", "n_estimate_resets", "n_resyncs", "n_hold_expired",
    "n_blind_stops", "n_plant_change",
];

/// What a column of `timeseries*.csv` holds, for front-ends that load it
/// into typed arrays (Python): [`TIMESERIES_KINDS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// A float in shortest round-trip form; empty when absent (NaN).
    Float,
    /// `0` or `1`.
    Flag,
    /// A non-negative integer count.
    Count,
    /// A name (the `update` status).
    Text,
}

/// The kind of each column of [`TIMESERIES_HEADER`], in order.
pub const TIMESERIES_KINDS: [ColumnKind; 53] = {
    use ColumnKind::{Count as C, Flag as B, Float as F, Text as S};
    [
        F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, F, // the run
        F, F, F, F, B, F, // the plant
        S, F, F, F, F, B, B, B, B, // the step's health
        C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, C, // the counters
    ]
};

/// One typed cell of a `timeseries*.csv` row ([`timeseries_values`]); its
/// variant is its column's [`ColumnKind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// A float, written in shortest round-trip form ([`ColumnKind::Float`]).
    Real(f64),
    /// A float that may be absent: an empty cell, NaN in an array
    /// ([`ColumnKind::Float`]).
    Opt(Option<f64>),
    /// `0` or `1` ([`ColumnKind::Flag`]).
    Flag(bool),
    /// A counter ([`ColumnKind::Count`]).
    Count(u64),
    /// A name ([`ColumnKind::Text`]).
    Text(&'static str),
}

impl Cell {
    /// The kind of the column the cell belongs to.
    #[must_use]
    pub fn kind(&self) -> ColumnKind {
        match self {
            Self::Real(_) | Self::Opt(_) => ColumnKind::Float,
            Self::Flag(_) => ColumnKind::Flag,
            Self::Count(_) => ColumnKind::Count,
            Self::Text(_) => ColumnKind::Text,
        }
    }

    /// The cell as written in the CSV file.
    #[must_use]
    pub fn text(&self) -> String {
        match self {
            Self::Real(x) => x.to_string(),
            Self::Opt(v) => v.map(|x| x.to_string()).unwrap_or_default(),
            Self::Flag(b) => u8::from(*b).to_string(),
            Self::Count(n) => n.to_string(),
            Self::Text(s) => (*s).to_string(),
        }
    }
}

/// The cells of one `timeseries*.csv` row (see [`TIMESERIES_HEADER`]).
#[must_use]
pub fn timeseries_cells(r: &StepRecord) -> [String; 53] {
    timeseries_row(r)
}

/// Writes the per-step records as CSV (floats in shortest round-trip form).
pub fn write_timeseries(path: &Path, records: &[StepRecord]) -> Result<()> {
    let mut w = TimeseriesFile::create(path)?;
    for r in records {
        w.push(r)?;
    }
    w.commit()
}

/// A `timeseries*.csv` written step by step (memory does not grow with the
/// steps), under a temporary name until [`commit`](Self::commit).
#[derive(Debug)]
pub struct TimeseriesFile(CsvFile);

impl TimeseriesFile {
    /// Claims `path` and writes the header ([`TIMESERIES_HEADER`]).
    pub fn create(path: &Path) -> Result<Self> {
        Ok(Self(CsvFile::create(path, &TIMESERIES_HEADER)?))
    }

    /// Writes the row of one step.
    pub fn push(&mut self, r: &StepRecord) -> Result<()> {
        self.0.row(timeseries_row(r))
    }

    /// Flushes and renames the file over its target.
    pub fn commit(self) -> Result<()> {
        self.0.commit()
    }
}

/// The typed cells of one `timeseries*.csv` row, in the order of
/// [`TIMESERIES_HEADER`]: the one mapping from a [`StepRecord`] to the
/// columns, which the CSV text ([`timeseries_cells`]) and the typed arrays
/// of a front-end (Python's `Run.timeseries`) are both made from.
#[must_use]
pub fn timeseries_values(r: &StepRecord) -> [Cell; 53] {
    let d = &r.diagnostics;
    [
        Cell::Real(r.t),
        Cell::Real(r.pose[0]),
        Cell::Real(r.pose[1]),
        Cell::Real(r.pose[2]),
        Cell::Real(r.nu[0]),
        Cell::Real(r.nu[1]),
        Cell::Real(r.nu_meas[0]),
        Cell::Real(r.nu_meas[1]),
        Cell::Real(r.reference[0]),
        Cell::Real(r.reference[1]),
        Cell::Real(r.reference[2]),
        Cell::Real(r.nu_command[0]),
        Cell::Real(r.nu_command[1]),
        Cell::Real(r.torque[0]),
        Cell::Real(r.torque[1]),
        Cell::Real(r.error[0]),
        Cell::Real(r.error[1]),
        Cell::Real(r.error[2]),
        Cell::Opt(d.trace_p),
        Cell::Opt(d.innovation.map(|i| i[0])),
        Cell::Opt(d.innovation.map(|i| i[1])),
        Cell::Real(r.torque_requested[0]),
        Cell::Real(r.torque_requested[1]),
        Cell::Real(r.torque_command[0]),
        Cell::Real(r.torque_command[1]),
        Cell::Flag(r.plant_saturated),
        Cell::Real(r.pose_error),
        Cell::Text(d.update.name()),
        Cell::Opt(d.nis),
        Cell::Opt(d.nis_gate),
        Cell::Opt(d.p_min_pivot),
        Cell::Opt(d.gain_condition),
        Cell::Flag(d.gain_suspect),
        Cell::Flag(d.saturated),
        Cell::Flag(d.timing_fault),
        Cell::Flag(d.measurement_fault),
        Cell::Count(d.counters.bad_measurement),
        Cell::Count(d.counters.dropped),
        Cell::Count(d.counters.frozen),
        Cell::Count(d.counters.gated),
        Cell::Count(d.counters.gate_reopened),
        Cell::Count(d.counters.numerical),
        Cell::Count(d.counters.timing),
        Cell::Count(d.counters.saturated),
        Cell::Count(d.counters.covariance),
        Cell::Count(d.counters.resets),
        Cell::Count(d.counters.clipped),
        Cell::Count(d.counters.pose_rejected),
        Cell::Count(d.counters.estimate_resets),
        Cell::Count(d.counters.resyncs),
        Cell::Count(d.counters.hold_expired),
        Cell::Count(d.counters.blind_stops),
        Cell::Count(d.counters.plant_changes),
    ]
}

fn timeseries_row(r: &StepRecord) -> [String; 53] {
    timeseries_values(r).map(|c| c.text())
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
mod tests {
    use super::*;

    /// Every cell of a real run parses as its column's kind, and every
    /// typed value is of its column's kind.
    #[test]
    fn timeseries_cells_parse_as_their_kinds() {
        let plan = crate::Scenario::default()
            .with_values([("trajectory.duration", toml::Value::Float(1.0))])
            .unwrap()
            .build()
            .unwrap();
        for kind in [
            dualctl_sim::ControllerKind::UtDua,
            dualctl_sim::ControllerKind::Ntna,
        ] {
            let r = crate::simulate::run(&plan, kind, &[]).unwrap();
            for rec in &r.records {
                for (value, k) in timeseries_values(rec).iter().zip(TIMESERIES_KINDS) {
                    assert_eq!(value.kind(), k, "{value:?}");
                }
                for (cell, k) in timeseries_cells(rec).iter().zip(TIMESERIES_KINDS) {
                    match k {
                        ColumnKind::Float => {
                            assert!(cell.is_empty() || cell.parse::<f64>().is_ok(), "{cell}")
                        }
                        ColumnKind::Flag => assert!(cell == "0" || cell == "1", "{cell}"),
                        ColumnKind::Count => assert!(cell.parse::<u64>().is_ok(), "{cell}"),
                        ColumnKind::Text => {
                            assert!(!cell.is_empty() && cell.parse::<f64>().is_err(), "{cell}")
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn an_uncommitted_file_leaves_the_target_and_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.csv");
        fs::write(&p, "old\n").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"new, half").unwrap();
            // Dropped without commit (an error on the way).
        }
        assert_eq!(fs::read_to_string(&p).unwrap(), "old\n");
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(b"new\n").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new\n");
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_failed_write_names_the_target_and_removes_the_temporary() {
        let d = tempfile::tempdir().unwrap();
        // The target is a directory: the rename fails after the data is
        // written.
        let p = d.path().join("x");
        fs::create_dir(&p).unwrap();
        fs::write(p.join("inner"), "").unwrap();
        let e = write_atomic(&p, b"data").unwrap_err();
        assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        let names: Vec<String> = fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert_eq!(names, vec!["x".to_string()]);
    }

    #[test]
    fn the_manifest_guards_files_dualctl_did_not_write() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("out");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("report.md"), "notes\n").unwrap();
        let dir = prepare_out(Some(&dir), "t", OutMode::Resume).unwrap();
        let e = write_atomic(&dir.join("report.md"), b"x").unwrap_err();
        assert!(
            matches!(
                e,
                StudyError::Refused {
                    kind: Refusal::NotOurs(_),
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(
            fs::read_to_string(dir.join("report.md")).unwrap(),
            "notes\n"
        );
        assert!(check_claimable(&dir, &["report.md"]).is_err());
        // A new file is claimed and may then be rewritten.
        write_atomic(&dir.join("a.txt"), b"1").unwrap();
        write_atomic(&dir.join("a.txt"), b"2").unwrap();
        let m = manifest(&dir).unwrap();
        assert!(m.files.contains("a.txt") && !m.files.contains("report.md"));
        // The same process may prepare it again; another refusal is by pid.
        release(&dir);
        let again = prepare_out(Some(&dir), "t", OutMode::Fresh).unwrap_err();
        assert!(matches!(
            again,
            StudyError::Refused {
                kind: Refusal::NotEmpty,
                ..
            }
        ));
        release(&dir);
    }

    /// Issue 25 #1: a forced command removes only the manifest's files
    /// (at any depth) and the folders left empty.
    #[test]
    fn remove_listed_keeps_a_users_files_and_their_folders() {
        let d = tempfile::tempdir().unwrap();
        let dir = prepare_out(Some(&d.path().join("s")), "t", OutMode::Fresh).unwrap();
        for f in [
            "points/000/costs.csv",
            "points/001/deep/a.csv",
            "points/002/b.csv",
        ] {
            let p = dir.join(f);
            fs::create_dir_all(p.parent().unwrap()).unwrap();
            write_atomic_checked(&p, b"1\n").unwrap();
        }
        fs::write(dir.join("points/mine.txt"), "x").unwrap();
        fs::write(dir.join("points/001/deep/notes.txt"), "x").unwrap();
        remove_listed(&dir, "points").unwrap();
        assert!(dir.join("points/mine.txt").exists());
        assert!(dir.join("points/001/deep/notes.txt").exists());
        assert!(!dir.join("points/001/deep/a.csv").exists());
        assert!(!dir.join("points/000").exists() && !dir.join("points/002").exists());
        let m = manifest(&dir).unwrap();
        assert!(m.files.iter().all(|f| !f.starts_with("points/")), "{m:?}");
        assert!(m.checksums.is_empty(), "{m:?}");
        release(&dir);
    }

    /// Issue 25 #10: the checksum is recorded with the claim and an edit
    /// is refused; a file with no checksum passes.
    #[test]
    fn an_edited_checked_file_is_refused() {
        let d = tempfile::tempdir().unwrap();
        let dir = prepare_out(Some(&d.path().join("c")), "t", OutMode::Fresh).unwrap();
        let p = dir.join("costs.csv");
        write_atomic_checked(&p, b"a,b\n1,2\n").unwrap();
        verify_checksum(&p, &fs::read(&p).unwrap()).unwrap();
        let e = verify_checksum(&p, b"a,b\n1,3\n").unwrap_err();
        assert!(
            matches!(&e, StudyError::Refused { kind: Refusal::Changed(q), .. } if *q == p),
            "{e}"
        );
        // Read from the manifest file by a process that does not hold it.
        release(&dir);
        assert_eq!(recorded_checksum(&p), Some(fnv1a64(b"a,b\n1,2\n")));
        // Rewritten without a checksum (an ordinary write): none recorded.
        let dir = prepare_out(Some(&dir), "t", OutMode::Resume).unwrap();
        write_atomic(&p, b"x\n").unwrap();
        assert_eq!(recorded_checksum(&p), None);
        verify_checksum(&p, b"anything").unwrap();
        release(&dir);
    }
}
