//! What the test modules share: running the binary (in a folder, from a
//! command line), a scratch folder to run it in, and the checks of what
//! it printed and wrote.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test.
pub(crate) fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dualctl"))
}

/// `dualctl ARGS` run in `dir`.
pub(crate) fn dualctl_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run dualctl")
}

/// `dualctl ARGS` run here.
pub(crate) fn dualctl(args: &[&str]) -> Output {
    dualctl_in(Path::new("."), args)
}

/// The words of a command line split at white space (the tests' arguments
/// hold none, so there is no quoting).
pub(crate) fn words(line: &str) -> Vec<&str> {
    line.split_whitespace().collect()
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub(crate) fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit 0 (else the exit code and stderr); returns stdout.
pub(crate) fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(o)
    );
    stdout(o)
}

/// Exit 2, one line naming every one of `needles`; returns stderr.
pub(crate) fn refused(o: &Output, needles: &[&str]) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in {err}");
    }
    err
}

/// A JSON file, parsed.
pub(crate) fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// Every one of `files` is in `dir`.
pub(crate) fn all_exist(dir: &Path, files: &[&str]) {
    for f in files {
        assert!(dir.join(f).exists(), "{f} missing in {}", dir.display());
    }
}

/// Every one of `files` is byte for byte the same in `a` and in `b`.
pub(crate) fn same_bytes(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        assert_eq!(
            fs::read(a.join(f)).unwrap(),
            fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

/// No temporary file (`*.tmp-*`) is left in `dir`.
pub(crate) fn no_temp_files(dir: &Path) {
    let left: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// A scratch folder, removed when dropped; commands run in it, so their
/// paths are relative to it.
pub(crate) struct Scratch(tempfile::TempDir);

impl Scratch {
    pub(crate) fn new() -> Self {
        Self(tempfile::tempdir().unwrap())
    }

    pub(crate) fn path(&self) -> &Path {
        self.0.path()
    }

    pub(crate) fn join(&self, name: &str) -> PathBuf {
        self.path().join(name)
    }

    /// Writes `text` into the file `name` of the folder; returns its path.
    pub(crate) fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.join(name);
        fs::write(&p, text).unwrap();
        p
    }

    /// `dualctl LINE` (see [`words`]) run in the folder.
    pub(crate) fn run(&self, line: &str) -> Output {
        dualctl_in(self.path(), &words(line))
    }

    /// `dualctl ARGS` run in the folder.
    pub(crate) fn run_args(&self, args: &[&str]) -> Output {
        dualctl_in(self.path(), args)
    }
}
