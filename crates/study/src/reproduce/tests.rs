//! Unit tests of `reproduce`: its arguments are checked before any file.

use super::*;

/// Issue 13, item 8: a bad argument of any stage is refused before the
/// first file (the library call, not only the CLI's flag check).
#[test]
fn bad_arguments_are_refused_before_any_file() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    for (trials, threads, key) in [
        (2, Some(0), "threads"),
        (2, Some(1_000_000_000), "threads"),
        (1, None, "montecarlo.trials"),
    ] {
        let options = ReproduceOptions {
            trials,
            threads,
            force: false,
        };
        match reproduce(Some(&out), &options, &|_| {}, &|_, _| {}) {
            Err(StudyError::Config(e)) => assert_eq!(e.key, key),
            other => panic!("expected a config error, got {:?}", other.map(|r| r.dir)),
        }
        assert!(!out.exists(), "{key}: wrote {}", out.display());
    }
}
