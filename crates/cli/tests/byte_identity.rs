//! No result changes across refactors: a short `reproduce`, a `simulate`
//! with a fault, a multi-seed `experiment` and a `sweep` are hashed and
//! compared with `tests/golden/results.tsv`, written by the code before the
//! configuration/study refactor (issue 11).
//!
//! What is compared, per file:
//! - CSV files: each column of the golden file by header name, as text,
//!   byte for byte (a hash of the column's cells). Adding a column or
//!   moving one does not break the check; changing any value does.
//! - JSON files: the document in canonical form (keys sorted, serde_json's
//!   shortest round-trip floats), so key order does not matter but every
//!   value does.
//!
//! Left out on purpose (bug fixes of issue 11, or non-results): the
//! experiment CSV's `update` column (was Rust `Debug` text, now the
//! kebab-case name), provenance JSON (`run.json`, `summary.json`,
//! `montecarlo.json`: settings, not results), timings, figures and
//! reports.
//!
//! `DUALCTL_BLESS=1 cargo test -p dualctl --test cli byte_identity::` rewrites
//! the golden file (only ever on purpose, with the reason in the commit).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/results.tsv");

/// FNV-1a, 64 bit: a stable, dependency-free fingerprint (identity, not security).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn run(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_dualctl"))
        .args(args)
        .output()
        .expect("run dualctl");
    assert!(
        out.status.success(),
        "dualctl {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn files(dir: &Path, base: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, base, out);
        } else {
            out.push(p.strip_prefix(base).unwrap().to_path_buf());
        }
    }
}

/// `file -> column -> hash` of every result file below `root`.
fn fingerprints(root: &Path) -> BTreeMap<(String, String), u64> {
    let mut list = Vec::new();
    files(root, root, &mut list);
    let mut map = BTreeMap::new();
    for rel in list {
        let name = rel.to_string_lossy().replace('\\', "/");
        let file = rel.file_name().unwrap().to_string_lossy().to_string();
        let path = root.join(&rel);
        if file.ends_with(".csv") {
            let text = std::fs::read_to_string(&path).unwrap();
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
            let mut cols: Vec<String> = vec![String::new(); header.len()];
            for line in lines {
                for (i, cell) in line.split(',').enumerate() {
                    if let Some(c) = cols.get_mut(i) {
                        c.push_str(cell);
                        c.push('\n');
                    }
                }
            }
            let experiment = name.starts_with("experiment") || name.contains("/experiments/");
            for (h, c) in header.iter().zip(cols) {
                if experiment && *h == "update" {
                    continue;
                }
                map.insert((name.clone(), (*h).to_string()), fnv1a(c.as_bytes()));
            }
        } else if file == "stats.json" {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let canonical = serde_json::to_string(&v).unwrap();
            map.insert((name, "*".into()), fnv1a(canonical.as_bytes()));
        }
    }
    map
}

#[test]
fn results_are_those_of_the_golden_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let d = |s: &str| tmp.path().join(s).to_string_lossy().to_string();
    run(&["reproduce", "--trials", "4", "--out", &d("reproduce")]);
    run(&[
        "simulate",
        "--controller",
        "ut-dua",
        "--seed",
        "3",
        "--duration",
        "10",
        "--safety",
        "robust",
        "--torque-limit",
        "20",
        "--out",
        &d("simulate"),
    ]);
    run(&[
        "experiment",
        "all",
        "--seeds",
        "2",
        "--duration",
        "8",
        "--reset-time",
        "3",
        "--out",
        &d("experiment"),
    ]);
    run(&[
        "sweep",
        "q3",
        "--points",
        "2",
        "--trials",
        "3",
        "--trajectory",
        "line",
        "--duration",
        "5",
        "--out",
        &d("sweep"),
    ]);
    let got = fingerprints(tmp.path());
    assert!(got.len() > 100, "too few columns hashed: {}", got.len());
    if std::env::var_os("DUALCTL_BLESS").is_some() {
        let mut text = String::from("# file\tcolumn\tfnv1a64 (see tests/byte_identity.rs)\n");
        for ((f, c), h) in &got {
            text.push_str(&format!("{f}\t{c}\t{h:016x}\n"));
        }
        std::fs::create_dir_all(Path::new(GOLDEN).parent().unwrap()).unwrap();
        std::fs::write(GOLDEN, text).unwrap();
        return;
    }
    let golden = std::fs::read_to_string(GOLDEN).expect("golden file");
    let mut checked = 0;
    let mut bad = Vec::new();
    for line in golden.lines().filter(|l| !l.starts_with('#')) {
        let mut it = line.split('\t');
        let (f, c, h) = (it.next().unwrap(), it.next().unwrap(), it.next().unwrap());
        match got.get(&(f.to_string(), c.to_string())) {
            Some(v) if format!("{v:016x}") == h => checked += 1,
            Some(_) => bad.push(format!("{f} [{c}]: changed")),
            None => bad.push(format!("{f} [{c}]: missing")),
        }
    }
    assert!(
        bad.is_empty(),
        "{} differences:\n{}",
        bad.len(),
        bad.join("\n")
    );
    assert!(checked > 100, "only {checked} columns checked");
}
