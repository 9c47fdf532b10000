//! Issue 13, items 5-9: bounds on the size of a run and on every value,
//! checked before anything is written.

use crate::support::{ok, stderr, Scratch};

/// `dualctl LINE` in `t`: exit 2, one line naming `needle`, and nothing in
/// the folder but what the test put there.
fn refused(t: &Scratch, line: &str, needle: &str) {
    let before = std::fs::read_dir(t.path()).unwrap().count();
    crate::support::refused(&t.run(line), &[needle]);
    let after = std::fs::read_dir(t.path()).unwrap().count();
    assert_eq!(before, after, "{line} wrote into {}", t.path().display());
}

#[test]
fn too_many_steps_are_refused_before_any_file() {
    let t = Scratch::new();
    // Used to abort with a 14 TB allocation, leaving an empty folder.
    refused(
        &t,
        "simulate --controller ekf-dua --period 1e-9 --out o",
        "--period 1e-9",
    );
    // 4e7 steps: beyond the 1e7 a run may have (1e-5 s, 4e6 steps, runs,
    // streamed: see the data tests).
    refused(
        &t,
        "simulate --controller ekf-dua --period 1e-6 --out o",
        "at most 10000000 control periods",
    );
}

#[test]
fn scenario_check_refuses_what_a_run_refuses() {
    let t = Scratch::new();
    for (name, text, needle) in [
        (
            "eight.toml",
            "[trajectory]\nkind = \"figure-eight\"\nperiod = 1e9\n",
            "trajectory.period",
        ),
        (
            "far.toml",
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[1e11,1,0],[2e11,2,1]]\n",
            "trajectory.waypoints",
        ),
        (
            "long.toml",
            "[trajectory]\nkind = \"waypoints\"\nwaypoints = [[0,0,0],[50000,1,0],[100000,2,1]]\n",
            "trajectory.waypoints",
        ),
    ] {
        t.write(name, text);
        refused(&t, &format!("scenario check {name}"), needle);
        refused(
            &t,
            &format!("simulate --controller ut-dua --scenario {name} --out o"),
            needle,
        );
    }
}

#[test]
fn threads_beyond_the_machine_are_refused() {
    let t = Scratch::new();
    refused(
        &t,
        "montecarlo --trials 4 --threads 1000000000 --out o",
        "--threads 1000000000",
    );
    refused(
        &t,
        "reproduce --trials 2 --threads 0 --out o",
        "--threads 0",
    );
}

#[test]
fn absurd_values_are_refused() {
    let t = Scratch::new();
    for (args, needle) in [
        ("--friction 1e308,0.25", "1e308"),
        ("--noise-std 1e300", "--noise-std 1e300"),
    ] {
        refused(
            &t,
            &format!("simulate --controller ut-dua --out o {args}"),
            needle,
        );
    }
    // Scenario values: each in a file of its own.
    let absurd = [
        ("alpha = 1e-300", "controller.alpha = 1e-300"),
        ("p0 = 1e300\nq_rho = 1e300", "controller.p0 = 1e300"),
    ];
    for (i, (keys, needle)) in absurd.into_iter().enumerate() {
        let name = format!("absurd{i}.toml");
        t.write(&name, &format!("[controller]\n{keys}\n"));
        refused(&t, &format!("scenario check {name}"), needle);
    }
}

/// Issue 25, item 5: one seed range, [0, 2^63 - 1], refused above it by
/// every command's `--seed` and by a scenario file, with the schema's one
/// message (seeds were clamped to 2^63 - 1, so "different" seeds gave the
/// same files); the other integer flags show the value given, not a clamp.
#[test]
fn seeds_beyond_the_one_range_are_refused_everywhere() {
    const ALLOWED: &str =
        "must be an integer in [0, 9223372036854775807] (2^63 - 1, the largest TOML integer)";
    let t = Scratch::new();
    for seed in [
        "9223372036854775808",
        "18446744073709551615",
        "18446744073709551616",
        "-1",
        "1.5",
    ] {
        for cmd in [
            "simulate --controller ut-dua",
            "compare",
            "montecarlo --trials 2",
            "sweep q3",
            "experiment tracking",
        ] {
            let line = format!("{cmd} --seed {seed} --out x");
            let before = std::fs::read_dir(t.path()).unwrap().count();
            let out = t.run(&line);
            let err = stderr(&out);
            assert_eq!(out.status.code(), Some(2), "{line}: {err}");
            assert_eq!(
                err.trim_end(),
                format!("dualctl: error: invalid --seed {seed}: {ALLOWED}"),
                "{line}"
            );
            assert_eq!(
                std::fs::read_dir(t.path()).unwrap().count(),
                before,
                "{line} wrote"
            );
        }
    }
    for (flag, value, needle) in [
        (
            "--trials",
            "18446744073709551615",
            "invalid --trials 18446744073709551615: must be in [2, 1000000]",
        ),
        (
            "--substeps",
            "18446744073709551615",
            "invalid --substeps 18446744073709551615: must be in [1, 100000]",
        ),
    ] {
        refused(&t, &format!("montecarlo {flag} {value} --out x"), needle);
    }
    t.write("s.toml", "[simulation]\nseed = 9223372036854775808\n");
    refused(
        &t,
        "scenario check s.toml",
        &format!("s.toml:2:1: simulation.seed = 9223372036854775808: {ALLOWED}"),
    );
    t.write("s.toml", "[simulation]\nseed = 9223372036854775807\n");
    ok(&t.run("scenario check s.toml"));
}
