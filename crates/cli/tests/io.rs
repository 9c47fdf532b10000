//! Files, folders and streams (issue 25, items 1, 3, 4, 10, 13, 16, 20):
//! `--force` deletes only dualctl's files, a failed write to standard
//! output is never a panic, every input file is read with a cap, an edited
//! `costs.csv` is refused, the disk check says what it checks, a torn
//! journal line is warned about, and damaged files are named as damaged.

use crate::support::{bin, ok, same_bytes, stderr, Scratch};
use dualctl_study::journal::{journal_line, settings_hash};
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

/// A study of two points of two trials (also used by `data_reliability::`).
pub(crate) const TWO_DURATIONS: &str =
    "trials = 2\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [0.1, 0.2]\n";

/// Removes the checksums from the manifest of `dir`, as an older dualctl
/// wrote it.
fn drop_checksums(dir: &Path) -> serde_json::Value {
    let mpath = dir.join(".dualctl-manifest.json");
    let mut m = crate::support::json(&mpath);
    let was = m.as_object_mut().unwrap().remove("checksums");
    fs::write(&mpath, serde_json::to_string(&m).unwrap()).unwrap();
    was.unwrap_or_default()
}

/// A one-line error (the last line of standard error, after any
/// progress lines) with exit code `code` and no panic.
fn one_line_error(o: &Output, code: i32) -> String {
    let all = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{all}");
    assert!(!all.contains("panicked"), "{all}");
    let errors: Vec<&str> = all.lines().filter(|l| !is_progress(l)).collect();
    assert_eq!(errors.len(), 1, "{all}");
    assert!(errors[0].starts_with("dualctl: error: "), "{all}");
    assert!(all.ends_with(&format!("{}\n", errors[0])), "{all}");
    errors[0].to_string()
}

/// A progress line on standard error (`montecarlo: 1/2 trials (50 %), 0.0 s`).
fn is_progress(line: &str) -> bool {
    line.ends_with(" s") && line.contains(" %), ")
}

use crate::data_reliability::{journal, leave_journal, mc, rows_of, MC};

/// A user's files under `points/` of a study folder: beside dualctl's
/// (`points/000/`), in a folder of their own and deeper.
const USER_FILES: [&str; 3] = [
    "points/mine.txt",
    "points/000/notes.txt",
    "points/a/b/deep.txt",
];

fn plant_user_files(dir: &Path) {
    for f in USER_FILES {
        let p = dir.join(f);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, "x\n").unwrap();
    }
}

fn assert_user_files(dir: &Path) {
    for f in USER_FILES {
        assert_eq!(
            fs::read_to_string(dir.join(f)).ok().as_deref(),
            Some("x\n"),
            "{f} was removed"
        );
    }
}

/// Item 1: `study --force` removes only the files its manifest lists
/// under `points/` (a stale point of the earlier, larger study goes; a
/// user's files at any depth stay).
#[test]
fn study_force_keeps_a_users_files_under_points() {
    let t = Scratch::new();
    t.write(
        "a.toml",
        "trials = 2\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [0.1, 0.2, 0.3]\n",
    );
    t.write(
        "b.toml",
        "trials = 2\n[[factor]]\nkey = \"trajectory.duration\"\nlevels = [0.1, 0.15]\n",
    );
    let d = t.join("d");
    ok(&t.run("study a.toml --out d"));
    assert!(d.join("points/002/costs.csv").exists());
    plant_user_files(&d);
    ok(&t.run("study b.toml --out d --force"));
    assert_user_files(&d);
    // dualctl's own files of the old third point are gone, the new
    // study's are there.
    assert!(!d.join("points/002").exists());
    assert!(d.join("points/001/costs.csv").exists());
    let study = fs::read_to_string(d.join("study.csv")).unwrap();
    assert!(study.contains("0.15"), "{study}");
}

/// Item 1: the same for `sweep --force`.
#[test]
fn sweep_force_keeps_a_users_files_under_points() {
    let sweep = "sweep q3 --points 2 --trials 2 --trajectory line --duration 0.1 --out s";
    let t = Scratch::new();
    ok(&t.run(sweep));
    let d = t.join("s");
    plant_user_files(&d);
    ok(&t.run(&format!("{sweep} --force --seed 3")));
    assert_user_files(&d);
    assert!(d.join("points/001/costs.csv").exists());
}

/// Item 3: a full device is a one-line error, exit 1, never a panic.
#[test]
fn a_full_stdout_is_a_one_line_error() {
    let Ok(full) = fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("skipped: no /dev/full here");
        return;
    };
    let o = bin()
        .args(["scenario", "default"])
        .stdout(full)
        .output()
        .unwrap();
    let msg = one_line_error(&o, 1);
    assert!(msg.contains("standard output"), "{msg}");
    // --help too.
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = bin().arg("--help").stdout(full).output().unwrap();
    one_line_error(&o, 1);
}

/// Item 3: a closed pipe ends quietly, with a shell's status of a process
/// killed by SIGPIPE (as `ls | head` leaves it), after every file was
/// written.
#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let mut montecarlo: Vec<&str> = MC.to_vec();
    montecarlo.extend(["--trials", "2", "--out", out.to_str().unwrap()]);
    for args in [vec!["scenario", "default"], montecarlo] {
        // The reader is gone before dualctl starts: every write is EPIPE.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = bin().args(&args).stdout(writer).output().unwrap();
        assert_eq!(o.status.code(), Some(141), "{args:?}: {}", stderr(&o));
        // Nothing but progress: no error, no panic.
        assert!(
            stderr(&o).lines().all(is_progress),
            "{args:?}: {}",
            stderr(&o)
        );
    }
    assert!(out.join("costs.csv").exists() && out.join("report.md").exists());
}

/// Item 4: `/dev/zero` as a scenario (or study) file is refused at the
/// cap, naming the file and the cap, without reading on.
#[test]
fn an_endless_input_is_refused_at_its_cap() {
    for args in [
        vec!["scenario", "check", "/dev/zero"],
        vec![
            "simulate",
            "--controller",
            "ut-dua",
            "--scenario",
            "/dev/zero",
        ],
        vec!["study", "/dev/zero"],
    ] {
        let o = bin().args(&args).output().unwrap();
        let msg = one_line_error(&o, 2);
        assert!(
            msg.contains("/dev/zero") && msg.contains("16.0 MB"),
            "{args:?}: {msg}"
        );
    }
    // A regular file over the cap: its size is said.
    let tmp = tempfile::tempdir().unwrap();
    let big = tmp.path().join("big.toml");
    let f = fs::File::create(&big).unwrap();
    f.set_len(dualctl_study::output::read::SETTINGS_CAP + 1)
        .unwrap();
    let o = bin()
        .args(["scenario", "check"])
        .arg(&big)
        .output()
        .unwrap();
    let msg = one_line_error(&o, 2);
    assert!(
        msg.contains("big.toml") && msg.contains("16000001 bytes"),
        "{msg}"
    );
}

/// Item 10: a finished `costs.csv` edited by hand is refused by
/// `--resume` (one line naming the file, exit 2, nothing changed); a
/// folder of an older dualctl (no checksum) is re-used as before.
#[test]
fn an_edited_costs_csv_is_refused_on_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    assert!(mc(&dir, 3, &[]).status.success());
    let path = dir.join("costs.csv");
    let stats = fs::read(dir.join("stats.json")).unwrap();
    // An untouched run resumes.
    let o = mc(&dir, 3, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One digit of one cost changed.
    let text = fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[1].split(',').map(String::from).collect();
    let digit = f[2].rfind(|c: char| c.is_ascii_digit()).unwrap();
    let old = f[2].as_bytes()[digit];
    let new = if old == b'1' { '2' } else { '1' };
    f[2].replace_range(digit..=digit, &new.to_string());
    lines[1] = f.join(",");
    let edited = lines.join("\n") + "\n";
    fs::write(&path, &edited).unwrap();
    let o = mc(&dir, 3, &["--resume"]);
    let msg = one_line_error(&o, 2);
    assert!(
        msg.contains("costs.csv") && msg.contains("was changed"),
        "{msg}"
    );
    assert_eq!(fs::read_to_string(&path).unwrap(), edited);
    assert_eq!(fs::read(dir.join("stats.json")).unwrap(), stats);
    // An older dualctl's folder: no checksum in its manifest; re-used
    // unverified, as it was.
    let checksums = drop_checksums(&dir);
    assert!(checksums["costs.csv"].is_string(), "{checksums}");
    let o = mc(&dir, 3, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Item 10: the same for a study's point (its checksum is in the study
/// folder's manifest).
#[test]
fn an_edited_point_costs_csv_is_refused_on_study_resume() {
    let t = Scratch::new();
    t.write("s.toml", TWO_DURATIONS);
    let study = |extra: &str| t.run(&format!("study s.toml --out d {extra}"));
    assert!(study("").status.success());
    let p = t.join("d/points/001/costs.csv");
    let text = fs::read_to_string(&p).unwrap();
    fs::write(&p, text.replacen(",false,", ",true,", 1)).unwrap();
    let msg = one_line_error(&study("--resume"), 2);
    assert!(msg.contains("points/001/costs.csv"), "{msg}");
}

/// Item 16: a torn last journal line is dropped with a one-line warning
/// naming the file and line, and its trial is run again.
#[test]
fn a_torn_journal_line_is_warned_about_and_its_trial_rerun() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, dir) = (tmp.path().join("full"), tmp.path().join("d"));
    assert!(mc(&full, 4, &[]).status.success());
    assert!(mc(&dir, 4, &[]).status.success());
    let meta = fs::read_to_string(dir.join("montecarlo.json")).unwrap();
    let id = settings_hash(&meta);
    let rows = rows_of(&dir.join("costs.csv"));
    // Trials 0 and 1 whole, then half of trial 2's first row.
    let mut text = journal(rows.iter().filter(|r| r.trial < 2), id);
    let torn = journal_line(&rows[16], id);
    text.push_str(&torn[..torn.len() / 2]);
    leave_journal(&dir, &text);
    let o = mc(&dir, 4, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let msg = stderr(&o);
    let warning: Vec<&str> = msg
        .lines()
        .filter(|l| l.contains("torn last line"))
        .collect();
    assert_eq!(warning.len(), 1, "{msg}");
    assert!(
        warning[0].starts_with("dualctl: warning: ")
            && warning[0].contains("costs.partial.csv:18:"),
        "{msg}"
    );
    same_bytes(&dir, &full, &["costs.csv"]);
}

/// Item 20: a garbage `montecarlo.json` is "unreadable or damaged" with
/// the parser's reason, not "missing"; bad UTF-8 in a costs.csv or a
/// study file is `file:line`, exit 2.
#[test]
fn damaged_files_are_named_damaged_with_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("g");
    assert!(mc(&dir, 2, &[]).status.success());
    let costs = fs::read(dir.join("costs.csv")).unwrap();
    fs::write(dir.join("montecarlo.json"), "garbage\n").unwrap();
    let msg = one_line_error(&mc(&dir, 2, &["--resume"]), 2);
    assert!(
        msg.contains("montecarlo.json") && msg.contains("damaged") && msg.contains("not JSON"),
        "{msg}"
    );
    assert!(!msg.contains("missing"), "{msg}");
    assert_eq!(fs::read(dir.join("costs.csv")).unwrap(), costs);
    // A journal of another run beside a garbage montecarlo.json: damaged,
    // not missing.
    let dir = tmp.path().join("j");
    assert!(mc(&dir, 2, &[]).status.success());
    let rows = rows_of(&tmp.path().join("g/costs.csv"));
    leave_journal(&dir, &journal(&rows[..8], 7));
    fs::write(dir.join("montecarlo.json"), "{\"trials\": ").unwrap();
    let msg = one_line_error(&mc(&dir, 2, &["--resume"]), 2);
    assert!(
        msg.contains("montecarlo.json") && msg.contains("damaged"),
        "{msg}"
    );
    // Bad UTF-8 on line 3 of an older run's costs.csv (no checksum).
    let dir = tmp.path().join("u");
    assert!(mc(&dir, 2, &[]).status.success());
    drop_checksums(&dir);
    let mut bad = costs.clone();
    let third = bad
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == b'\n')
        .nth(1)
        .unwrap()
        .0
        + 1;
    bad[third] = 0xff;
    fs::write(dir.join("costs.csv"), &bad).unwrap();
    let msg = one_line_error(&mc(&dir, 2, &["--resume"]), 2);
    assert!(msg.contains("costs.csv:3: not valid UTF-8"), "{msg}");
    // A study file.
    let file = tmp.path().join("s.toml");
    fs::write(&file, b"trials = 2\n# \xff\n").unwrap();
    let o = bin().arg("study").arg(&file).output().unwrap();
    let msg = one_line_error(&o, 2);
    assert!(msg.contains("s.toml:2: not valid UTF-8"), "{msg}");
}

use crate::data_reliability::SmallDisk;

/// Item 13: on a small disk the refusal states the 1 MB margin; on a
/// read-only one it says read-only. (The message function's own test is
/// `dualctl_study::design::space`'s.)
#[test]
fn the_disk_check_says_what_it_checks() {
    let Some(disk) = SmallDisk::mount("200k") else {
        return;
    };
    let simulate = |dir: &Path| {
        bin()
            .args([
                "simulate",
                "--controller",
                "ut-dua",
                "--duration",
                "1",
                "--out",
            ])
            .arg(dir)
            .output()
            .unwrap()
    };
    let msg = one_line_error(&simulate(&disk.0.join("o")), 2);
    assert!(
        msg.contains("would take about") && msg.contains("1.0 MB is kept free"),
        "{msg}"
    );
    let ro = Command::new("mount")
        .args(["-o", "remount,ro"])
        .arg(&disk.0)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ro, "remount read-only");
    let msg = one_line_error(&simulate(&disk.0.join("o")), 2);
    assert!(msg.contains("read-only file system"), "{msg}");
    assert!(!msg.contains("free"), "{msg}");
}
