//! End-to-end tests of the `dualctl` binary.

use crate::support::{all_exist, json, ok, Scratch};
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{Friction, Robot, RobotParams};
use std::path::Path;
use std::process::Output;

/// Exit 2, nothing on stdout, `needle` in the first line (what is wrong).
/// Our own validation errors are that one line; clap's usage errors (an
/// unknown flag, a value not among the allowed) keep their fix lines and end
/// with the pointer to `--help` (issue 14, item 1).
pub(crate) fn assert_usage_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    let first = err.lines().next().unwrap_or("");
    assert!(
        first.contains(needle),
        "'{needle}' not in the first line: {err}"
    );
    if err.contains("For more information, try '--help'") {
        assert!(
            err.trim_end()
                .ends_with("For more information, try '--help'."),
            "clap error cut: {err}"
        );
    } else {
        assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    }
    assert!(out.stdout.is_empty());
}

/// `dualctl CMD ARGS --out run` of each `(ARGS, needle)` in one scratch
/// folder is a usage error naming `needle`, and none creates `run` (also
/// used by `experiment::`); returns the folder.
pub(crate) fn each_refused_writing_nothing(cmd: &str, cases: &[(&str, &str)]) -> Scratch {
    let t = Scratch::new();
    for (args, needle) in cases {
        assert_usage_error(&t.run(&format!("{cmd} {args} --out run")), needle);
        assert!(
            !t.join("run").exists(),
            "{args:?} created the output directory"
        );
    }
    t
}

#[test]
fn bad_input_is_one_line_exit_2_and_writes_nothing() {
    let t = each_refused_writing_nothing(
        "simulate",
        &[
            ("--controller pid", "'pid'"),
            ("--controller ptna --load-mass -2", "-2"),
            ("--controller ntna --k-d 1.5", "1.5"),
            ("--controller ntna --k-d -1", "-1"),
            ("--controller ptna --friction 0.1,nan", "nan"),
            ("--controller ptna --period 0", "--period"),
            // An element of a vector flag is named by the flag.
            (
                "--controller ptna --friction=-1,0.25",
                "invalid --friction -1",
            ),
        ],
    );
    // Unwritable: a path below a regular file.
    let file = t.write("file", "keep");
    assert_usage_error(&t.run("simulate --controller ptna --out file/sub"), "sub");
    assert_eq!(std::fs::read(&file).unwrap(), b"keep");
    assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 1);
}

/// `dualctl LINE` (its `--out run`) is refused while `run/` holds a
/// `file` of the user's, which it leaves as it was, and runs with `--force`
/// (also used by `experiment::`).
pub(crate) fn refuses_a_full_folder_but_with_force(line: &str, file: &str) -> Scratch {
    let t = Scratch::new();
    let path = t.join("run").join(file);
    std::fs::create_dir(t.join("run")).unwrap();
    std::fs::write(&path, b"precious").unwrap();
    assert_usage_error(&t.run(line), "not empty");
    assert_eq!(std::fs::read(&path).unwrap(), b"precious");
    ok(&t.run(&format!("{line} --force")));
    t
}

#[test]
fn existing_results_are_never_overwritten_without_force() {
    refuses_a_full_folder_but_with_force(
        "simulate --controller ptna --duration 1 --out run",
        "timeseries.csv",
    );
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// `timeseries.csv` replays: integrating (1)+(5) from the logged torques with
/// an independent integrator (explicit midpoint, 2000 steps per period) from
/// the robot in `run.json` reproduces the logged poses and wheel speeds.
#[test]
fn timeseries_replays() {
    let t = Scratch::new();
    let dir = t.join("run");
    let stdout = ok(&t.run(
        "simulate --controller ut-dua --load-mass 4 --load-offset 0.3 \
         --friction 0.2,0.4 --duration 8 --seed 5 --out run",
    ));
    assert!(stdout.contains("UT-DUA: cost C = "), "{stdout}");
    all_exist(
        &dir,
        &[
            "timeseries.csv",
            "run.json",
            "trajectory.svg",
            "trajectory.png",
            "errors.svg",
            "errors.png",
            "health.svg",
            "health.png",
        ],
    );
    let json = json(&dir.join("run.json"));
    let rb = &json["robot"];
    let g = |k: &str| rb[k].as_f64().unwrap();
    let robot = Robot {
        params: RobotParams::new(
            g("r"),
            g("b"),
            g("d"),
            g("m_c"),
            g("m_w"),
            g("I_c"),
            g("I_w"),
            g("I_m"),
        )
        .unwrap(),
        friction: Friction::new(
            rb["friction"][0].as_f64().unwrap(),
            rb["friction"][1].as_f64().unwrap(),
        )
        .unwrap(),
    };
    // The loaded robot: 21 + 4 kg with d = 4·0.3/25.
    assert!((g("m_c") - 25.0).abs() < 1e-12 && (g("d") - 0.048).abs() < 1e-12);
    let (header, rows) = read_csv(&dir.join("timeseries.csv"));
    assert_eq!(
        header[..21].join(","),
        "t,x,y,phi,nu_r,nu_l,nu_r_meas,nu_l_meas,x_ref,y_ref,phi_ref,nu_c_r,nu_c_l,tau_r,tau_l,e1,e2,e3,trace_p,innov_r,innov_l"
    );
    // Then the health record.
    for h in [
        "update",
        "nis",
        "p_min_pivot",
        "gain_condition",
        "saturated",
        "counters.gated",
        "counters.resets",
    ] {
        assert!(header[21..].iter().any(|x| x == h), "{h} missing");
    }
    assert_eq!(rows.len(), 161);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (ix, iy, ip, ir, il, tr, tl) = (
        col("x"),
        col("y"),
        col("phi"),
        col("nu_r"),
        col("nu_l"),
        col("tau_r"),
        col("tau_l"),
    );
    let mut pose = Pose::new(rows[0][ix], rows[0][iy], rows[0][ip]);
    let mut nu = Wheels::new(rows[0][ir], rows[0][il]);
    let mut worst = 0.0f64;
    for k in 0..rows.len() - 1 {
        let tau = Wheels::new(rows[k][tr], rows[k][tl]);
        let n = 2000;
        let h = 0.05 / n as f64;
        for _ in 0..n {
            let rate = |p: &Pose, v: &Wheels| {
                (
                    robot.params.pose_rate(p, v),
                    robot.wheel_acceleration(v, &tau),
                )
            };
            let (dp, dv) = rate(&pose, &nu);
            let (pm, vm) = (pose + dp * (0.5 * h), nu + dv * (0.5 * h));
            let (dp2, dv2) = rate(&pm, &vm);
            pose += dp2 * h;
            nu += dv2 * h;
        }
        let logged = Pose::new(rows[k + 1][ix], rows[k + 1][iy], rows[k + 1][ip]);
        let dphi = dualctl_core::math::wrap_angle(pose[2] - logged[2]);
        let err = ((pose - logged).xy().norm()).max(dphi.abs());
        worst = worst
            .max(err)
            .max((nu - Wheels::new(rows[k + 1][ir], rows[k + 1][il])).norm() * 1e-2);
    }
    assert!(worst < 1e-6, "replay mismatch {worst}");
    // The adaptive columns are filled after the first step.
    assert!(rows[0][col("innov_r")].is_nan() && !rows[5][col("innov_r")].is_nan());
    assert!(rows[5][col("trace_p")] > 0.0);
}

#[test]
fn nonadaptive_rows_leave_adaptive_columns_empty() {
    let t = Scratch::new();
    ok(&t.run("simulate --controller ntna --duration 1 --out run"));
    let (header, rows) = read_csv(&t.join("run/timeseries.csv"));
    let i = header.iter().position(|h| h == "trace_p").unwrap();
    assert!(rows.iter().all(|r| r[i].is_nan()));
}

#[test]
fn compare_draws_fig5_and_prints_eight_costs() {
    let t = Scratch::new();
    let dir = t.join("cmp");
    let stdout = ok(&t.run("compare --seed 2 --duration 6 --out cmp"));
    for name in [
        "EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA",
    ] {
        assert!(
            stdout.lines().any(|l| l.starts_with(name)),
            "{name} missing in {stdout}"
        );
        assert!(dir
            .join(format!("timeseries-{}.csv", name.to_ascii_lowercase()))
            .exists());
    }
    assert!(dir.join("fig5.svg").exists() && dir.join("fig5.png").exists());
    let svg = std::fs::read_to_string(dir.join("fig5.svg")).unwrap();
    assert!(svg.contains("UT-DUA") && svg.contains("Control input"));
}

/// A diverged run is never a cheap run (issue 12): with a reference that
/// starts at 1 m/s from a robot at rest, EKF-HCE of seed 32 diverges in the
/// first period; its cost is +∞, not the 0 summed so far.
#[test]
fn a_diverged_run_costs_infinity() {
    let t = Scratch::new();
    t.write("v0.toml", "[trajectory]\nv0 = 1.0\n");
    let stdout = ok(&t.run("simulate --controller ekf-hce --seed 32 --scenario v0.toml --out run"));
    assert!(
        stdout.contains("cost C = inf (diverged at t = 0.05 s)"),
        "{stdout}"
    );
    let j = json(&t.join("run/run.json"));
    assert!(j["cost"].is_null());
    assert_eq!(j["diverged"], true);
    assert_eq!(j["diverged_at"], 0.05);
    assert_eq!(j["partial_cost"], 0.0);
}
