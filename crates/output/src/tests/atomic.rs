//! Unit tests of the atomic writers.

use super::*;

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
