//! Data reliability end to end (issue 13, items 1-4): a resume start-up
//! killed at random never loses a finished trial, damaged journals are
//! repaired or refused by name, output folders are locked and carry a
//! manifest (a user's file is never overwritten), and a full disk names
//! the file and leaves no half-written one.

use dualctl_sim::montecarlo::CostRow;
use dualctl_study::journal::{journal_line, read_journal, settings_hash, JOURNAL_HEADER};
use std::collections::BTreeSet;
use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use crate::support::{bin, no_temp_files, refused, same_bytes, stderr, words, Scratch};

/// Short Monte Carlo settings (the line trajectory for 0.05 s).
pub(crate) const MC: [&str; 7] = [
    "montecarlo",
    "--trajectory",
    "line",
    "--duration",
    "0.05",
    "--threads",
    "1",
];

/// `montecarlo` with [`MC`], `trials` trials into `dir` (also used by `io::`).
pub(crate) fn mc(dir: &Path, trials: u64, extra: &[&str]) -> Output {
    bin()
        .args(MC)
        .args(["--trials", &trials.to_string(), "--out"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap()
}

/// The rows of a `costs.csv` (also used by `io::`).
pub(crate) fn rows_of(costs_csv: &Path) -> Vec<CostRow> {
    fs::read_to_string(costs_csv)
        .unwrap()
        .lines()
        .skip(1)
        .filter_map(CostRow::from_csv)
        .collect()
}

/// Turns the finished run in `dir` into one interrupted after the trials
/// below `keep`: its journal (with a torn last line, as a kill leaves it)
/// and no `costs.csv`.
fn interrupt(dir: &Path, keep: u64) {
    let rows = rows_of(&dir.join("costs.csv"));
    let meta = fs::read_to_string(dir.join("montecarlo.json")).unwrap();
    let id = settings_hash(&meta);
    let mut text = journal(rows.iter().filter(|r| r.trial < keep), id);
    text.push_str("9999,EKF-HCE,0.1");
    leave_journal(dir, &text);
}

/// A journal of `rows` under the settings hash `id`: its header, then a
/// line a row (also used by `io::`).
pub(crate) fn journal<'a>(rows: impl IntoIterator<Item = &'a CostRow>, id: u64) -> String {
    let mut text = format!("{JOURNAL_HEADER}\n");
    for r in rows {
        text.push_str(&journal_line(r, id));
        text.push('\n');
    }
    text
}

/// Turns the finished run in `dir` back into a killed one whose journal is
/// `text`: `costs.csv` removed, `costs.partial.csv` written and listed in
/// the manifest, as a killed run leaves it (also used by `io::`).
pub(crate) fn leave_journal(dir: &Path, text: &str) {
    fs::write(dir.join("costs.partial.csv"), text).unwrap();
    fs::remove_file(dir.join("costs.csv")).unwrap();
    let mpath = dir.join(".dualctl-manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&mpath).unwrap()).unwrap();
    m["files"]
        .as_array_mut()
        .unwrap()
        .push("costs.partial.csv".into());
    fs::write(&mpath, serde_json::to_string(&m).unwrap()).unwrap();
}

/// The trials finished in `dir`: complete in its journal or in `costs.csv`.
fn finished(dir: &Path, trials: u64) -> BTreeSet<u64> {
    let mut done = BTreeSet::new();
    let final_path = dir.join("costs.csv");
    if final_path.exists() {
        done.extend(rows_of(&final_path).iter().map(|r| r.trial));
    }
    let meta = fs::read_to_string(dir.join("montecarlo.json")).unwrap();
    let j = read_journal(&dir.join("costs.partial.csv"), settings_hash(&meta), trials).unwrap();
    done.extend(j.done.keys().copied());
    done
}

/// A small seeded generator (xorshift64*) for the kill points.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) % n
    }
}

#[test]
fn killing_a_resume_start_up_never_loses_a_finished_trial() {
    const TRIALS: u64 = 10_000;
    let tmp = tempfile::tempdir().unwrap();
    let (full, dir) = (tmp.path().join("full"), tmp.path().join("med"));
    let o = mc(&full, TRIALS, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = fs::read(full.join("costs.csv")).unwrap();
    // The same run, interrupted after 9,500 trials (a ~10 MB journal).
    assert!(mc(&dir, TRIALS, &[]).status.success());
    interrupt(&dir, 9_500);
    let mut before = finished(&dir, TRIALS);
    assert_eq!(before.len(), 9_500);
    let mut rng = Rng(0x5eed_0013);
    for i in 0..20 {
        // A torn last line, as a kill mid-append leaves it: the start-up
        // then replaces the whole ~10 MB journal, the window of the bug.
        let journal = dir.join("costs.partial.csv");
        if journal.exists() {
            let mut f = fs::OpenOptions::new().append(true).open(&journal).unwrap();
            std::io::Write::write_all(&mut f, b"9999,EKF-HCE,0.1").unwrap();
        }
        let mut child = bin()
            .args(MC)
            .args(["--trials", &TRIALS.to_string(), "--resume", "--out"])
            .arg(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(rng.below(400)));
        let _ = child.kill(); // SIGKILL (a no-op if it has finished)
        child.wait().unwrap();
        let now = finished(&dir, TRIALS);
        let lost: Vec<_> = before.difference(&now).take(5).collect();
        assert!(lost.is_empty(), "kill {i}: finished trials lost: {lost:?}");
        before = now;
    }
    let o = bin()
        .args(MC)
        .args(["--trials", &TRIALS.to_string(), "--resume", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(fs::read(dir.join("costs.csv")).unwrap(), want);
    // No temporary file of a killed start-up is left behind.
    no_temp_files(&dir);
}

/// A run of 6 trials interrupted after 4, from the CLI alone: the journal
/// as the command writes it.
fn interrupted_cli(dir: &Path) {
    assert!(mc(dir, 6, &[]).status.success());
    interrupt(dir, 4);
}

#[test]
fn a_damaged_journal_row_is_dropped_with_a_warning_and_rerun() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, dir) = (tmp.path().join("full"), tmp.path().join("d"));
    assert!(mc(&full, 6, &[]).status.success());
    interrupted_cli(&dir);
    // Trial 0's first row: cost x 1000.
    let path = dir.join("costs.partial.csv");
    let text = fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.split('\n').map(String::from).collect();
    let mut f: Vec<String> = lines[1].split(',').map(String::from).collect();
    f[2] = (f[2].parse::<f64>().unwrap() * 1000.0).to_string();
    lines[1] = f.join(",");
    fs::write(&path, lines.join("\n")).unwrap();
    let o = mc(&dir, 6, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("costs.partial.csv:2: checksum mismatch"),
        "{}",
        stderr(&o)
    );
    same_bytes(&dir, &full, &["costs.csv"]);
}

#[test]
fn a_resume_with_other_settings_names_the_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    interrupted_cli(&dir);
    refused(
        &mc(&dir, 6, &["--resume", "--seed", "7"]),
        &["simulation.seed: journal has 0, this run 7"],
    );
}

#[test]
fn a_deleted_montecarlo_json_does_not_mix_seeds() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    interrupted_cli(&dir);
    fs::remove_file(dir.join("montecarlo.json")).unwrap();
    let journal = fs::read(dir.join("costs.partial.csv")).unwrap();
    // Exit 2, one line.
    refused(
        &mc(&dir, 6, &["--resume", "--seed", "7"]),
        &["belongs to another run"],
    );
    assert_eq!(fs::read(dir.join("costs.partial.csv")).unwrap(), journal);
    assert!(!dir.join("costs.csv").exists());
}

fn simulate(dir: &Path, duration: &str) -> Command {
    let mut c = bin();
    c.args([
        "simulate",
        "--controller",
        "ut-dua",
        "--duration",
        duration,
        "--out",
    ])
    .arg(dir);
    c
}

#[test]
fn two_simulates_on_one_folder_one_is_refused_naming_the_pid() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("o");
    let spawn = || {
        simulate(&dir, "600")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let (pa, pb) = (a.id(), b.id());
    let (oa, ob) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let (win, lose, winner) = match (oa.status.code(), ob.status.code()) {
        (Some(0), Some(2)) => (&oa, &ob, pa),
        (Some(2), Some(0)) => (&ob, &oa, pb),
        other => panic!("{other:?}: {} / {}", stderr(&oa), stderr(&ob)),
    };
    let _ = win;
    let msg = stderr(lose);
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert!(msg.contains(&format!("is in use by pid {winner}")), "{msg}");
    assert!(dir.join("timeseries.csv").exists());
}

#[test]
fn a_folder_locked_by_another_process_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("held");
    // This test process holds the folder.
    dualctl_study::output::prepare_out(Some(&dir), "x", dualctl_study::output::OutMode::Fresh)
        .unwrap();
    let o = simulate(&dir, "1").output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("is in use by pid {}", std::process::id())),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("timeseries.csv").exists());
    dualctl_study::output::release(&dir);
    let o = simulate(&dir, "1").output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `report.md` written by the user in `dir` survives `LINE --resume`.
fn user_file_survives(line: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("u");
    fs::create_dir(&dir).unwrap();
    fs::write(dir.join("report.md"), "notes\n").unwrap();
    let o = bin()
        .args(words(line))
        .args(["--resume", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{line}: {}", stderr(&o));
    let msg = stderr(&o);
    assert_eq!(msg.lines().count(), 1, "{msg}");
    assert!(msg.contains("report.md"), "{msg}");
    assert_eq!(
        fs::read_to_string(dir.join("report.md")).unwrap(),
        "notes\n"
    );
}

#[test]
fn a_users_file_survives_montecarlo_resume() {
    user_file_survives("montecarlo --trials 2 --trajectory line --duration 0.1");
}

#[test]
fn a_users_file_survives_sweep_and_study_resume() {
    user_file_survives("sweep q3 --points 2 --trials 2 --trajectory line --duration 0.1");
    let t = Scratch::new();
    let file = t.write("s.toml", crate::io::TWO_DURATIONS);
    user_file_survives(&format!("study {}", file.display()));
}

#[test]
fn a_resume_keeps_its_own_files_and_a_users_other_files() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    interrupted_cli(&dir);
    fs::write(dir.join("notes.txt"), "mine\n").unwrap();
    let o = mc(&dir, 6, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine\n");
    let manifest = crate::support::json(&dir.join(".dualctl-manifest.json"));
    let files: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(
        files.contains(&"costs.csv") && files.contains(&"report.md"),
        "{files:?}"
    );
    assert!(!files.contains(&"notes.txt") && !files.contains(&"costs.partial.csv"));
    assert_eq!(manifest["command"], "montecarlo");
}

/// A small tmpfs (root only; the test says so and passes vacuously
/// elsewhere), unmounted on drop; `.0` is its mount point (also used by
/// `io::`).
pub(crate) struct SmallDisk(
    pub(crate) std::path::PathBuf,
    #[allow(dead_code)] tempfile::TempDir,
);
impl SmallDisk {
    pub(crate) fn mount(size: &str) -> Option<Self> {
        let t = tempfile::tempdir().unwrap();
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(t.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!("skipped: cannot mount a tmpfs here (needs root)");
            return None;
        }
        Some(Self(t.path().to_path_buf(), t))
    }
}
impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_names_the_file_and_leaves_no_half_written_one() {
    let Some(disk) = SmallDisk::mount("64k") else {
        return;
    };
    // The predicted size of the time series (400 steps, about 320 kB) does
    // not fit in 64 kB: refused before anything is written (exit 2, the
    // file named). A write that fails later (the disk filled by someone
    // else) is the next test's.
    let dir = disk.0.join("o");
    let o = simulate(&dir, "20").output().unwrap();
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(
        msg.contains("timeseries.csv") && msg.contains("free"),
        "{msg}"
    );
    let names: Vec<String> = fs::read_dir(&disk.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(names.is_empty(), "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.contains("timeseries") || n.contains(".tmp-")),
        "{names:?}"
    );
}

#[test]
fn a_full_disk_leaves_finished_files_untouched() {
    let Some(disk) = SmallDisk::mount("4m") else {
        return;
    };
    // A finished run, then the disk filled, then a resume that must write
    // its outputs again: it fails, and what was there is intact.
    let dir = disk.0.join("mc");
    let o = mc(&dir, 2, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before: Vec<(String, Vec<u8>)> = {
        let mut v: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
            .map(|p| (p.display().to_string(), fs::read(&p).unwrap()))
            .collect();
        v.sort();
        v
    };
    let filler = disk.0.join("filler");
    let _ = fs::write(&filler, vec![0u8; 4 << 20]);
    let o = mc(&dir, 2, &["--resume"]);
    let msg = stderr(&o);
    // A finished folder keeps no lock file (issue 27, item 17): the resume
    // may already be refused creating it (exit 2), or fail writing (exit 1).
    assert!(matches!(o.status.code(), Some(1 | 2)), "{msg}");
    assert!(
        msg.contains("No space left on device") && msg.contains(&dir.display().to_string()),
        "{msg}"
    );
    for (p, bytes) in &before {
        assert_eq!(&fs::read(p).unwrap(), bytes, "{p} changed");
    }
    no_temp_files(&dir);
}
