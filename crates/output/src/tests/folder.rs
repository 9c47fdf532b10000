//! Unit tests of the output folder: its manifest and what a forced command removes.

use super::*;
use crate::{verify_checksum, write_atomic, write_atomic_checked};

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
