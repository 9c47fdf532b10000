//! Output folders: the claim, the lock and the manifest.
//!
//! [`prepare_out`] (and its short form [`prepare_out_dir`]) takes an
//! advisory lock on the folder (`.dualctl-lock`, holding the owner's pid)
//! for the rest of the process or until [`release`]: a second process on
//! the same folder is refused with [`Refusal::InUse`]. [`release`] and
//! [`release_all`] (what the CLI calls when a command ends, successfully
//! or not) remove the lock file; the operating system drops the lock when
//! the process ends, however it ends (exit, panic, SIGKILL), and the lock
//! file a killed process leaves behind is taken over by the next command. A folder inside a locked one (e.g. `reproduce`'s `fig5/`)
//! shares its lock.
//!
//! Each locked folder carries a manifest, `.dualctl-manifest.json`
//! ([`Manifest`]): the files dualctl wrote there (paths relative to the
//! folder), the command and its settings hash. Every writer of this crate
//! claims its file in the manifest before writing it; unless the folder was
//! opened with [`OutMode::Force`], a file that exists and is not in the
//! manifest (a user's `report.md`) is never overwritten: the write is
//! refused with [`Refusal::NotOurs`] naming it. [`OutMode::Force`] lifts
//! that refusal for the files a command writes, and a forced command
//! removes only files the manifest lists ([`remove_listed`]), never a
//! user's. The manifest also records the checksum of each file dualctl
//! checks before re-using it
//! ([`write_atomic_checked`](crate::write_atomic_checked),
//! [`verify_checksum`]: `costs.csv`). The lock and manifest are kept in a
//! table of this process (the one piece of global state of the crate), so
//! every writer sees them without a handle being passed around.

use crate::error::{Refusal, Result, StudyError};
use crate::read::{read_capped, read_text, SETTINGS_CAP};
use crate::temp::{fnv1a64, is_temp_name, write_atomic_unchecked};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The name of the lock file of an output folder.
pub const LOCK_FILE: &str = ".dualctl-lock";
/// The name of the manifest of an output folder.
pub const MANIFEST_FILE: &str = ".dualctl-manifest.json";

/// The checksum recorded for `path` by [`write_atomic_checked`](crate::write_atomic_checked): from the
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
        if let Ok(bytes) = read_capped(&m, SETTINGS_CAP, "manifest") {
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
pub(crate) fn claim_with(path: &Path, checksum: Option<u64>) -> Result<()> {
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

/// Releases this process's lock on `dir` (a no-op if it holds none) and
/// removes its lock file: a finished folder keeps no `.dualctl-lock` (the
/// lock is otherwise held until the process ends, and the file of a killed
/// process is stale: the next command takes its lock, as the pid in it is
/// no one's lock). The file is removed while the lock is still held, so no
/// other process can have taken it in between.
pub fn release(dir: &Path) {
    let mut held = lock_table();
    let (gone, kept): (Vec<Held>, Vec<Held>) = held.drain(..).partition(|h| h.root == dir);
    *held = kept;
    drop(held);
    gone.into_iter().for_each(unlock);
}

/// Releases every lock this process holds ([`release`] of each): what a
/// command calls when it finishes, successfully or not.
pub fn release_all() {
    let gone: Vec<Held> = lock_table().drain(..).collect();
    gone.into_iter().for_each(unlock);
}

/// Removes `h`'s lock file, then drops its lock.
fn unlock(h: Held) {
    let _ = fs::remove_file(h.root.join(LOCK_FILE));
    drop(h);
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
                pid = read_text(&path, SETTINGS_CAP, "lock file")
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
    // Refused once locked (the lock file was a killed run's): the lock
    // file goes with the lock.
    let refused = |e: StudyError| {
        let _ = fs::remove_file(dir.join(LOCK_FILE));
        Err(e)
    };
    if let Some(e) = journal() {
        return refused(e);
    }
    match has_results(&dir) {
        Ok(true) if mode == OutMode::Fresh => return refused(refuse(Refusal::NotEmpty)),
        Ok(_) => {}
        Err(e) => return refused(unusable(e)),
    }
    if let Err(e) = write_pid(&dir, &mut lock) {
        return refused(e);
    }
    remove_stale_temps(&dir, 3);
    let manifest = read_capped(&dir.join(MANIFEST_FILE), SETTINGS_CAP, "manifest")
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
const JOURNALS: [(&str, &str, &str); 5] = [
    ("costs.partial.csv", "partial Monte Carlo run", "montecarlo"),
    (
        "evaluations.partial.csv",
        "partial calibration",
        "calibrate",
    ),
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

#[cfg(test)]
#[path = "tests/folder.rs"]
mod tests;
