//! Journal integrity (issue 13, item 2): every damaged row is dropped with
//! a warning and its trial run again, the result is the clean run's, and a
//! journal whose study cannot be identified is refused naming the setting
//! that differs. Small settings throughout (3 s line runs, 4 trials).

use dualctl_study::journal::{
    journal_line, read_journal, settings_hash, Existing, RowProblem, JOURNAL_HEADER,
};
use dualctl_study::{montecarlo, Plan, Refusal, Scenario, StudyError};
use std::fs;
use std::path::Path;

fn plan(seed: u64) -> Plan {
    let mut s = Scenario::default();
    s.trajectory.kind = dualctl_sim::TrajectoryKind::Line;
    s.trajectory.duration = 3.0;
    s.montecarlo.trials = 4;
    s.simulation.seed = seed;
    s.build().expect("valid scenario")
}

/// A finished run of `plan` in a fresh folder: its `costs.csv` bytes and
/// the folder.
fn clean(plan: &Plan) -> (Vec<u8>, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    montecarlo::run(plan, dir.path(), Existing::Refuse, Some(1), &|_, _| {}).unwrap();
    (fs::read(dir.path().join("costs.csv")).unwrap(), dir)
}

/// A folder interrupted after every trial of `plan`: its `montecarlo.json`
/// and a journal of the lines `edit` makes of the clean journal lines.
fn interrupted(plan: &Plan, edit: impl FnOnce(&mut Vec<Vec<u8>>)) -> tempfile::TempDir {
    let (_, done) = clean(plan);
    let meta = fs::read_to_string(done.path().join("montecarlo.json")).unwrap();
    let identity = settings_hash(&meta);
    let rows = montecarlo::run(plan, done.path(), Existing::Resume, Some(1), &|_, _| {})
        .unwrap()
        .rows;
    let mut lines: Vec<Vec<u8>> = rows
        .iter()
        .map(|r| journal_line(r, identity).into_bytes())
        .collect();
    edit(&mut lines);
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("montecarlo.json"), &meta).unwrap();
    let mut text = format!("{JOURNAL_HEADER}\n").into_bytes();
    for l in lines {
        text.extend_from_slice(&l);
        text.push(b'\n');
    }
    fs::write(dir.path().join("costs.partial.csv"), text).unwrap();
    dir
}

/// Replaces the field `i` of a journal line.
fn set_field(line: &mut Vec<u8>, i: usize, value: &str) {
    let text = String::from_utf8(line.clone()).unwrap();
    let mut f: Vec<String> = text.split(',').map(String::from).collect();
    f[i] = value.to_string();
    *line = f.join(",").into_bytes();
}

/// Resumes `dir` and checks: the result is the clean run's, exactly one
/// warning of `problem` kind on `line` (1-based, after the header), and the
/// trial of that line was run again.
fn resumes_clean(dir: &Path, plan: &Plan, want: &[u8], problem: fn(&RowProblem) -> bool) {
    let ran = std::sync::atomic::AtomicU64::new(0);
    let out = montecarlo::run(plan, dir, Existing::Resume, Some(1), &|_, _| {
        ran.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    })
    .unwrap();
    assert!(
        out.warnings.iter().any(|w| problem(&w.problem)),
        "warnings: {:?}",
        out.warnings
    );
    assert_eq!(fs::read(dir.join("costs.csv")).unwrap(), want);
    // One initial report, then the one trial run again.
    assert_eq!(ran.load(std::sync::atomic::Ordering::SeqCst), 2);
    assert!(!dir.join("costs.partial.csv").exists());
}

/// A run of `plan(0)` interrupted with its journal's lines edited by
/// `edit`: the edited row fails its checksum, and the resume gives the
/// clean run's `costs.csv`.
fn fails_its_checksum_and_reruns(edit: impl FnOnce(&mut Vec<Vec<u8>>)) {
    let p = plan(0);
    let (want, _d) = clean(&p);
    let dir = interrupted(&p, edit);
    resumes_clean(dir.path(), &p, &want, |w| *w == RowProblem::Checksum);
}

#[test]
fn a_cost_times_1000_is_dropped_and_rerun() {
    fails_its_checksum_and_reruns(|l| {
        let cost: f64 = String::from_utf8(l[9].clone())
            .unwrap()
            .split(',')
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        set_field(&mut l[9], 2, &(cost * 1000.0).to_string());
    });
}

#[test]
fn a_changed_load_mass_is_dropped_and_rerun() {
    fails_its_checksum_and_reruns(|l| set_field(&mut l[17], 3, "3.5"));
}

#[test]
fn a_nan_cost_is_dropped_and_rerun() {
    let p = plan(0);
    let (want, _d) = clean(&p);
    // Edited to NaN: the checksum fails.
    let dir = interrupted(&p, |l| set_field(&mut l[2], 2, "NaN"));
    resumes_clean(dir.path(), &p, &want, |w| *w == RowProblem::Checksum);
    // Written with a NaN cost and a matching checksum (a writer bug): the
    // row is invalid all the same.
    let dir = interrupted(&p, |l| {
        let text = String::from_utf8(l[2].clone()).unwrap();
        let f: Vec<&str> = text.split(',').collect();
        let id = f[11].to_string();
        let mut csv: Vec<String> = f[..11].iter().map(|s| s.to_string()).collect();
        csv[2] = "NaN".into();
        let csv = csv.join(",");
        let sum = dualctl_study::output::fnv1a64(format!("{id},{csv}").as_bytes());
        l[2] = format!("{csv},{id},{sum:016x}").into_bytes();
    });
    resumes_clean(dir.path(), &p, &want, |w| *w == RowProblem::Invalid);
}

#[test]
fn a_foreign_row_is_dropped_and_rerun() {
    let p = plan(0);
    let (want, _d) = clean(&p);
    // Trial 1's UT-DUA row from a study with seed 7, checksum intact.
    let other = plan(7);
    let (_, od) = clean(&other);
    let ometa = fs::read_to_string(od.path().join("montecarlo.json")).unwrap();
    let orows = montecarlo::run(&other, od.path(), Existing::Resume, Some(1), &|_, _| {})
        .unwrap()
        .rows;
    let foreign = journal_line(&orows[13], settings_hash(&ometa));
    let dir = interrupted(&p, |l| l[13] = foreign.into_bytes());
    resumes_clean(dir.path(), &p, &want, |w| {
        matches!(w, RowProblem::OtherStudy(_))
    });
}

#[test]
fn an_invalid_utf8_line_is_dropped_and_rerun() {
    let p = plan(0);
    let (want, _d) = clean(&p);
    let dir = interrupted(&p, |l| l[25] = b"3,UT-DUA,\xff\xfe0.1".to_vec());
    resumes_clean(dir.path(), &p, &want, |w| *w == RowProblem::NotUtf8);
}

/// Issue 25 #16: a torn last line (a kill mid-write) is dropped with a
/// warning naming the file and the line, and its trial is run again.
#[test]
fn a_torn_tail_is_dropped_with_a_warning_and_rerun() {
    let p = plan(0);
    let (want, _d) = clean(&p);
    let dir = interrupted(&p, |l| l.truncate(24));
    let path = dir.path().join("costs.partial.csv");
    let mut bytes = fs::read(&path).unwrap();
    let torn_line = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
    bytes.extend_from_slice(b"3,EKF-HCE,0.12");
    fs::write(&path, bytes).unwrap();
    let out = montecarlo::run(&p, dir.path(), Existing::Resume, Some(1), &|_, _| {}).unwrap();
    let torn: Vec<_> = out
        .warnings
        .iter()
        .filter(|w| w.problem == RowProblem::Torn)
        .collect();
    assert_eq!(torn.len(), 1, "{:?}", out.warnings);
    assert_eq!(
        (torn[0].path.as_path(), torn[0].line),
        (path.as_path(), torn_line)
    );
    assert!(
        torn[0]
            .to_string()
            .contains(&format!("costs.partial.csv:{torn_line}: torn last line")),
        "{}",
        torn[0]
    );
    assert_eq!(fs::read(dir.path().join("costs.csv")).unwrap(), want);
}

#[test]
fn a_deleted_settings_file_and_another_seed_is_refused() {
    let p = plan(0);
    let dir = interrupted(&p, |l| l.truncate(16));
    fs::remove_file(dir.path().join("montecarlo.json")).unwrap();
    let journal = fs::read(dir.path().join("costs.partial.csv")).unwrap();
    let err =
        montecarlo::run(&plan(7), dir.path(), Existing::Resume, Some(1), &|_, _| {}).unwrap_err();
    assert!(
        matches!(
            &err,
            StudyError::Refused {
                kind: Refusal::ForeignJournal { .. },
                ..
            }
        ),
        "{err}"
    );
    // Nothing changed: no seed-7 trial joined the seed-0 journal.
    assert_eq!(
        fs::read(dir.path().join("costs.partial.csv")).unwrap(),
        journal
    );
    assert!(!dir.path().join("costs.csv").exists());
    // With its own seed the study is identified by its rows and resumes.
    let (want, _d) = clean(&p);
    let out = montecarlo::run(&p, dir.path(), Existing::Resume, Some(1), &|_, _| {}).unwrap();
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    assert_eq!(fs::read(dir.path().join("costs.csv")).unwrap(), want);
}

#[test]
fn other_settings_are_refused_naming_the_setting() {
    let p = plan(0);
    let dir = interrupted(&p, |l| l.truncate(16));
    let err =
        montecarlo::run(&plan(7), dir.path(), Existing::Resume, Some(1), &|_, _| {}).unwrap_err();
    match &err {
        StudyError::Refused {
            kind:
                Refusal::SettingDiffers {
                    key,
                    journal,
                    this_run,
                },
            ..
        } => {
            assert_eq!(
                (key.as_str(), journal.as_str(), this_run.as_str()),
                ("simulation.seed", "0", "7")
            );
        }
        other => panic!("{other}"),
    }
    assert!(
        err.to_string()
            .contains("simulation.seed: journal has 0, this run 7"),
        "{err}"
    );
}

#[test]
fn read_journal_reports_each_line() {
    let p = plan(0);
    let dir = interrupted(&p, |l| {
        set_field(&mut l[0], 2, "1e9");
        l[1] = b"garbage".to_vec();
    });
    let meta = fs::read_to_string(dir.path().join("montecarlo.json")).unwrap();
    let r = read_journal(
        &dir.path().join("costs.partial.csv"),
        settings_hash(&meta),
        4,
    )
    .unwrap();
    // Lines 2 and 3 of the file (after the header): trial 0 is run again.
    let lines: Vec<usize> = r.warnings.iter().map(|w| w.line).collect();
    assert!(lines.starts_with(&[2, 3]), "{:?}", r.warnings);
    assert_eq!(r.done.keys().copied().collect::<Vec<_>>(), vec![1, 2, 3]);
    assert!(r.needs_rewrite);
}
