//! Unit tests of the journal.

use super::*;
use dualctl_sim::run::SimConfig;
use dualctl_sim::trajectory::{Trajectory, TrajectoryKind};
use dualctl_sim::trial::TrialRanges;
use dualctl_sim::ControllerSettings;
use std::fs;

fn study(trials: u64) -> MonteCarlo {
    MonteCarlo {
        trials,
        seed: 42,
        trajectory: Trajectory::builtin(TrajectoryKind::Demanding).with_duration(3.0),
        settings: ControllerSettings::default(),
        sim: SimConfig::default(),
        ranges: TrialRanges::default(),
        faults: Vec::new(),
    }
}

#[test]
fn identical_for_any_thread_count_and_after_resume() {
    let s = study(6);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let ra = run_study(&s, a.path(), "{}", Existing::Refuse, Some(1), &|_, _| {})
        .unwrap()
        .rows;
    let rb = run_study(&s, b.path(), "{}", Existing::Refuse, Some(2), &|_, _| {})
        .unwrap()
        .rows;
    assert_eq!(ra, rb);
    let ca = fs::read(a.path().join("costs.csv")).unwrap();
    assert_eq!(ca, fs::read(b.path().join("costs.csv")).unwrap());
    // Refuses to overwrite a finished run.
    assert!(matches!(
        run_study(&s, a.path(), "{}", Existing::Refuse, None, &|_, _| {}),
        Err(StudyError::Refused { .. })
    ));
    // A partial journal (3 complete trials and a torn line) resumes to the same file.
    let c = tempfile::tempdir().unwrap();
    let mut journal = format!("{JOURNAL_HEADER}\n");
    for r in ra.iter().filter(|r| r.trial < 3) {
        journal.push_str(&journal_line(r, settings_hash("{}")));
        journal.push('\n');
    }
    journal.push_str("3,EKF-HCE,0.12");
    fs::write(c.path().join("costs.partial.csv"), journal).unwrap();
    fs::write(c.path().join("montecarlo.json"), "{}\n").unwrap();
    let ran = AtomicU64::new(0);
    let rc = run_study(&s, c.path(), "{}", Existing::Resume, Some(2), &|_, _| {
        ran.fetch_add(1, Ordering::SeqCst);
    })
    .unwrap()
    .rows;
    assert_eq!(rc, ra);
    assert_eq!(fs::read(c.path().join("costs.csv")).unwrap(), ca);
    // 1 initial report + 3 trials run.
    assert_eq!(ran.load(Ordering::SeqCst), 4);
    assert!(!c.path().join("costs.partial.csv").exists());
    // Resume with other settings is refused.
    assert!(matches!(
        run_study(
            &s,
            c.path(),
            "{\"x\":1}",
            Existing::Resume,
            None,
            &|_, _| {}
        ),
        Err(StudyError::Refused { .. })
    ));
}

/// A front-end's own workers (here: this thread, out of order, a trial
/// twice) appending to an open journal give the thread pool's file.
#[test]
fn external_appends_equal_the_pool_run() {
    let s = study(5);
    let a = tempfile::tempdir().unwrap();
    let ra = run_study(&s, a.path(), "{}", Existing::Refuse, Some(2), &|_, _| {})
        .unwrap()
        .rows;
    let b = tempfile::tempdir().unwrap();
    let all: Vec<u64> = (0..5).collect();
    let Opened::Journal(j) = Journal::open(b.path(), "{}", 5, &all, Existing::Refuse).unwrap()
    else {
        panic!("a fresh folder opens a journal");
    };
    let trial = |t: u64| s.run_trial(t).unwrap();
    let (t4, t1, t0) = (trial(4), trial(1), trial(0));
    j.append_many(&[&t4, &t1, &t4]).unwrap();
    assert_eq!(j.missing(), vec![0, 2, 3]);
    // Not a whole trial, or not this run's: refused, nothing written.
    assert!(matches!(j.append(&t0[..7]), Err(StudyError::Rows(_))));
    let mut beyond = t0.clone();
    for r in &mut beyond {
        r.trial = 9;
    }
    assert!(matches!(
        j.append_many(&[&t0, &beyond]),
        Err(StudyError::Rows(_))
    ));
    assert_eq!(j.missing(), vec![0, 2, 3]);
    assert!(matches!(j.finish(), Err(StudyError::Rows(_))));
    let Opened::Journal(j) = Journal::open(b.path(), "{}", 5, &all, Existing::Resume).unwrap()
    else {
        panic!("a partial folder opens its journal");
    };
    assert_eq!(j.missing(), vec![0, 2, 3]);
    for t in [3, 0, 2] {
        j.append(&trial(t)).unwrap();
    }
    let rb = j.finish().unwrap().rows;
    assert_eq!(rb, ra);
    assert_eq!(
        fs::read(a.path().join("costs.csv")).unwrap(),
        fs::read(b.path().join("costs.csv")).unwrap()
    );
}
