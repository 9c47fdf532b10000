//! The estimate out and back in (`dualctl_controller_estimate` +
//! `reset_estimate`), the reference sampler (`dualctl_trajectory_*`)
//! against the simulator's trajectories, and the struct versions (an ABI 1
//! `dualctl_config`, `dualctl_abi_version`), called as C calls them.

#![allow(unsafe_code)]

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{Controller as _, Measurement, RefSample, ReferenceTrajectory, StepInput};
use dualctl_ffi::dualctl_status::*;
use dualctl_ffi::*;
use dualctl_sim::{ControllerKind, DynController, TrajectoryKind};
use dualctl_study::Scenario;
use std::ptr::{null, null_mut};

fn last_error() -> String {
    let mut buf = [0 as std::ffi::c_char; 1024];
    // SAFETY: 1024 writable bytes.
    unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
    // SAFETY: NUL-terminated by dualctl_last_error.
    unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_string()
}

fn default_config() -> dualctl_config {
    // SAFETY: an all-zero dualctl_config is valid (plain numbers).
    let mut cfg: dualctl_config = unsafe { std::mem::zeroed() };
    cfg.size = std::mem::size_of::<dualctl_config>();
    // SAFETY: a valid, writable config with its size set.
    assert_eq!(unsafe { dualctl_config_default(&mut cfg) }, DUALCTL_OK);
    cfg
}

fn new(cfg: &dualctl_config) -> *mut dualctl_controller {
    let mut c = null_mut();
    // SAFETY: valid pointers.
    let s = unsafe { dualctl_controller_new(cfg, &mut c) };
    assert_eq!(s, DUALCTL_OK, "{}", last_error());
    c
}

fn free(mut c: *mut dualctl_controller) {
    // SAFETY: a live handle, freed once.
    assert_eq!(unsafe { dualctl_controller_free(&mut c) }, DUALCTL_OK);
}

fn sample(s: &RefSample) -> dualctl_ref_sample {
    dualctl_ref_sample {
        pose: [s.pose[0], s.pose[1], s.pose[2]],
        v: s.v,
        omega: s.omega,
    }
}

fn sample_bits(s: &dualctl_ref_sample) -> [u64; 5] {
    [
        s.pose[0].to_bits(),
        s.pose[1].to_bits(),
        s.pose[2].to_bits(),
        s.v.to_bits(),
        s.omega.to_bits(),
    ]
}

/// Every number of an output, as bits (NaN payloads included), the
/// counters but `resets` (which counts the estimate resets since the
/// controller was built, restarts included).
fn output_bits(o: &dualctl_output) -> Vec<u64> {
    let mut v: Vec<u64> = [
        o.torque[0],
        o.torque[1],
        o.nu_command[0],
        o.nu_command[1],
        o.nis,
        o.nis_gate,
        o.trace_p,
        o.innovation[0],
        o.innovation[1],
        o.p_min_pivot,
        o.gain_condition,
    ]
    .iter()
    .map(|x| x.to_bits())
    .collect();
    v.push(o.update as u64);
    v.push(o.flags as u64);
    let c = &o.counters;
    v.extend([c.dropped, c.bad_measurement, c.gated, c.saturated, c.timing]);
    v
}

/// A closed loop on the Rust API (the scenario's robot loaded with 4 kg,
/// the discrete model (6), some wheel-speed noise and a dropped sample
/// now and then): the inputs it fed, with their times.
fn closed_loop_inputs(
    kind: ControllerKind,
    cfg: &dualctl_config,
    steps: usize,
) -> Vec<(f64, StepInput)> {
    let mut sc = Scenario::default();
    sc.controller.safety = dualctl_sim::SafetyPreset::ALL[cfg.safety as usize];
    sc.controller.neurons = cfg.neurons as usize;
    let plan = sc.build().unwrap();
    let mut c =
        DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim().seed).unwrap();
    let mut robot = plan.robot;
    robot.params = robot.params.with_point_load(4.0, 0.1).unwrap();
    let period = plan.settings.period;
    let (mut pose, mut nu) = (Pose::new(0.0, -0.05, 0.02), Wheels::zeros());
    let mut record = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * period;
        let noise = 0.02 * ((k as f64) * 1.3).sin();
        let mut measured = Wheels::new(nu[0] + noise, nu[1] - noise);
        if k % 97 == 13 {
            measured = Wheels::new(f64::NAN, f64::NAN);
        }
        let input = StepInput {
            measurement: Measurement {
                pose,
                nu: measured,
                y: None,
            },
            reference_now: plan.trajectory.sample(t),
            reference_next: plan.trajectory.sample(t + period),
            applied_torque: None,
        };
        let out = c.step_at(t, &input);
        for _ in 0..5 {
            pose += robot.params.pose_rate(&pose, &nu) * (period / 5.0);
            nu = robot.discrete_step(&nu, &out.torque, period / 5.0);
        }
        record.push((t, input));
    }
    record
}

fn c_step(c: *mut dualctl_controller, t: f64, i: &StepInput) -> dualctl_output {
    let m = &i.measurement;
    let cm = dualctl_measurement {
        size: std::mem::size_of::<dualctl_measurement>(),
        pose: [m.pose[0], m.pose[1], m.pose[2]],
        nu: [m.nu[0], m.nu[1]],
        y: [0.0; 2],
        applied_torque: [0.0; 2],
        has_y: 0,
        has_applied_torque: 0,
    };
    let cr = dualctl_reference {
        size: std::mem::size_of::<dualctl_reference>(),
        now: sample(&i.reference_now),
        next: sample(&i.reference_next),
    };
    // SAFETY: all-zero is a valid dualctl_output (plain numbers).
    let mut o: dualctl_output = unsafe { std::mem::zeroed() };
    o.size = std::mem::size_of::<dualctl_output>();
    // SAFETY: a live handle and valid structs.
    let s = unsafe { dualctl_controller_step(c, t, &cm, &cr, &mut o) };
    assert_eq!(s, DUALCTL_OK, "{}", last_error());
    o
}

fn estimate(c: *mut dualctl_controller, n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut z, mut p) = (vec![f64::NAN; n], vec![f64::NAN; n * n]);
    // SAFETY: n and n * n writable doubles.
    let s = unsafe { dualctl_controller_estimate(c, z.as_mut_ptr(), n, p.as_mut_ptr(), n * n) };
    assert_eq!(s, DUALCTL_OK, "{}", last_error());
    (z, p)
}

fn to_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The learned estimate, saved at "shutdown" and restored into a new
/// controller with `reset_estimate`, reads back bit for bit, and from then
/// on the new controller and the old one (reset, then restored the same
/// way) give identical outputs step by step; a fresh controller without it
/// does not. For every adaptive kind, both presets, two network sizes.
#[test]
fn the_estimate_round_trips_bit_for_bit() {
    for (i, kind) in ControllerKind::ALL.into_iter().enumerate() {
        if !kind.is_adaptive() {
            continue;
        }
        for (safety, neurons) in [(0u32, 5u32), (1, 2)] {
            let mut cfg = default_config();
            cfg.kind = i as u32;
            cfg.safety = safety;
            cfg.neurons = neurons;
            let at = format!("{kind:?} safety {safety} L = {neurons}");
            let inputs = closed_loop_inputs(kind, &cfg, 500);
            let (learn, replay) = inputs.split_at(300);
            let a = new(&cfg);
            let mut n = 0;
            // SAFETY: valid pointers.
            assert_eq!(
                unsafe { dualctl_controller_parameters(a, &mut n) },
                DUALCTL_OK
            );
            assert_eq!(n, 5 * neurons as usize + 2);
            let (z0, _) = estimate(a, n);
            for (t, input) in learn {
                c_step(a, *t, input);
            }
            let (z, p) = estimate(a, n);
            assert_ne!(to_bits(&z), to_bits(&z0), "{at}: it learned");
            assert!(z.iter().chain(&p).all(|x| x.is_finite()), "{at}");
            for r in 0..n {
                for c in 0..n {
                    assert_eq!(
                        p[r * n + c].to_bits(),
                        p[c * n + r].to_bits(),
                        "{at}: P is exactly symmetric ({r}, {c})"
                    );
                }
            }
            // Restored in a new controller: read back bit for bit.
            let b = new(&cfg);
            // SAFETY: n and n * n readable doubles.
            let s =
                unsafe { dualctl_controller_reset_estimate(b, z.as_ptr(), n, p.as_ptr(), n * n) };
            assert_eq!(s, DUALCTL_OK, "{at}: {}", last_error());
            let (zb, pb) = estimate(b, n);
            assert_eq!(to_bits(&zb), to_bits(&z), "{at}: z");
            assert_eq!(to_bits(&pb), to_bits(&p), "{at}: P");
            // The old controller after a restart with the same estimate.
            // SAFETY: a live handle; n and n * n readable doubles.
            unsafe {
                assert_eq!(dualctl_controller_reset(a), DUALCTL_OK);
                let s = dualctl_controller_reset_estimate(a, z.as_ptr(), n, p.as_ptr(), n * n);
                assert_eq!(s, DUALCTL_OK);
            }
            let fresh = new(&cfg);
            let mut differs = false;
            for (k, (t, input)) in replay.iter().enumerate() {
                let (oa, ob, of) = (
                    c_step(a, *t, input),
                    c_step(b, *t, input),
                    c_step(fresh, *t, input),
                );
                assert_eq!(output_bits(&oa), output_bits(&ob), "{at}: step {k}");
                // a: reset() (back to the prior) and the restore; b: the restore.
                assert_eq!((oa.counters.resets, ob.counters.resets), (2, 1), "{at}");
                differs |= oa.torque[0].to_bits() != of.torque[0].to_bits();
            }
            assert!(differs, "{at}: the restored estimate changes the torques");
            let (za, pa) = estimate(a, n);
            let (zb, pb) = estimate(b, n);
            assert_eq!(
                (to_bits(&za), to_bits(&pa)),
                (to_bits(&zb), to_bits(&pb)),
                "{at}"
            );
            for c in [a, b, fresh] {
                free(c);
            }
        }
    }
}

/// Wrong lengths, NULLs and the non-adaptive kinds are refused with their
/// status and a message naming the value and N; nothing is written.
#[test]
fn estimate_checks_its_arguments() {
    let c = new(&default_config());
    let n = 27;
    let (mut z, mut p) = (vec![7.0; n], vec![7.0; n * n]);
    // SAFETY (every call below): valid pointers with the lengths passed,
    // or NULL.
    unsafe {
        assert_eq!(
            dualctl_controller_estimate(c, z.as_mut_ptr(), n - 1, p.as_mut_ptr(), n * n),
            DUALCTL_ERR_ARGUMENT
        );
        assert_eq!(
            last_error(),
            "dualctl_controller_estimate: z_len = 26, p_len = 729: must be N = 27 and N * N = 729"
        );
        assert_eq!(
            dualctl_controller_estimate(c, z.as_mut_ptr(), n, p.as_mut_ptr(), n * n + 1),
            DUALCTL_ERR_ARGUMENT
        );
        assert_eq!(
            dualctl_controller_estimate(c, null_mut(), n, p.as_mut_ptr(), n * n),
            DUALCTL_ERR_NULL
        );
        assert_eq!(last_error(), "dualctl_controller_estimate: z is NULL");
        assert_eq!(
            dualctl_controller_estimate(c, z.as_mut_ptr(), n, null_mut(), n * n),
            DUALCTL_ERR_NULL
        );
        assert_eq!(last_error(), "dualctl_controller_estimate: p is NULL");
        assert_eq!(
            dualctl_controller_estimate(null_mut(), z.as_mut_ptr(), n, p.as_mut_ptr(), n * n),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            last_error(),
            "dualctl_controller_estimate: controller is NULL"
        );
    }
    assert!(z.iter().chain(&p).all(|&x| x == 7.0), "nothing written");
    free(c);
    for kind in [
        dualctl_kind::DUALCTL_KIND_NTNA,
        dualctl_kind::DUALCTL_KIND_PTNA,
    ] {
        let mut cfg = default_config();
        cfg.kind = kind as u32;
        let c = new(&cfg);
        // SAFETY: as above.
        unsafe {
            assert_eq!(
                dualctl_controller_estimate(c, z.as_mut_ptr(), n, p.as_mut_ptr(), n * n),
                DUALCTL_ERR_NOT_ADAPTIVE
            );
            assert_eq!(
                last_error(),
                "dualctl_controller_estimate: NTNA and PTNA have no estimate, nor have the baselines pi and ce-rls (N = 0)"
            );
            assert_eq!(
                dualctl_controller_estimate(c, null_mut(), 0, null_mut(), 0),
                DUALCTL_ERR_NOT_ADAPTIVE
            );
        }
        assert!(z.iter().chain(&p).all(|&x| x == 7.0), "nothing written");
        free(c);
    }
}

fn trajectory_default() -> dualctl_trajectory_config {
    // SAFETY: all-zero is a valid config (numbers and a NULL pointer).
    let mut cfg: dualctl_trajectory_config = unsafe { std::mem::zeroed() };
    cfg.size = std::mem::size_of::<dualctl_trajectory_config>();
    // SAFETY: valid, size set.
    assert_eq!(unsafe { dualctl_trajectory_default(&mut cfg) }, DUALCTL_OK);
    cfg
}

fn trajectory_new(
    cfg: &dualctl_trajectory_config,
) -> Result<*mut dualctl_trajectory, (dualctl_status, String)> {
    let mut t = null_mut();
    // SAFETY: valid pointers (the waypoints as the config says).
    match unsafe { dualctl_trajectory_new(cfg, &mut t) } {
        DUALCTL_OK => Ok(t),
        s => {
            assert!(t.is_null());
            Err((s, last_error()))
        }
    }
}

/// The trajectory of each kind, with parameters off their defaults, as
/// the C config and as the scenario (the simulator's), sampled at the
/// same times (before 0, within, past the duration, far past it):
/// bit-for-bit equal, `reference` is (sample(t), sample(t + T)), and the
/// durations agree.
#[test]
fn the_trajectory_samples_are_the_simulators_bit_for_bit() {
    let waypoints = [
        [0.0, 0.0, 0.0],
        [2.0, 0.5, 0.1],
        [4.0, 1.0, 0.6],
        [7.0, 1.2, 1.5],
        [9.5, 0.4, 2.0],
    ];
    for kind in TrajectoryKind::ALL {
        let mut sc = Scenario::default();
        let t = &mut sc.trajectory;
        t.kind = kind;
        match kind {
            TrajectoryKind::Demanding => {
                t.v0 = 0.3;
                t.v_max = 1.4;
                t.kappa_max = -0.8;
                t.curvature_period = 11.0;
                t.duration = 25.0;
            }
            TrajectoryKind::Line => t.speed = 0.25,
            TrajectoryKind::Circle => {
                t.radius = 0.8;
                t.speed = 0.35;
            }
            TrajectoryKind::FigureEight => {
                t.size = 1.3;
                t.period = 21.0;
            }
            TrajectoryKind::Waypoints => t.waypoints = waypoints.to_vec(),
        }
        let rust = sc.trajectory().unwrap();
        let t = &sc.trajectory;
        let mut cfg = trajectory_default();
        cfg.kind = TrajectoryKind::ALL.iter().position(|k| *k == kind).unwrap() as u32;
        cfg.duration = t.duration;
        cfg.v0 = t.v0;
        cfg.v_max = t.v_max;
        cfg.kappa_max = t.kappa_max;
        cfg.curvature_period = t.curvature_period;
        cfg.speed = t.speed;
        cfg.radius = t.radius;
        cfg.figure_eight_size = t.size;
        cfg.period = t.period;
        let flat: Vec<f64> = t.waypoints.iter().flatten().copied().collect();
        cfg.waypoints = if flat.is_empty() {
            null()
        } else {
            flat.as_ptr()
        };
        cfg.waypoints_len = t.waypoints.len();
        let mut c = trajectory_new(&cfg).unwrap();
        let mut duration = f64::NAN;
        // SAFETY: a live handle, a writable double.
        assert_eq!(
            unsafe { dualctl_trajectory_duration(c, &mut duration) },
            DUALCTL_OK
        );
        assert_eq!(duration.to_bits(), rust.duration().to_bits(), "{kind:?}");
        let period = 0.05;
        let times = (-20..2400).map(|k| k as f64 * period).chain([
            1e-9,
            12.345678,
            rust.duration() + 59.99,
            rust.duration() + 200.0,
        ]);
        let mut count = 0;
        for time in times {
            let mut s = dualctl_ref_sample {
                pose: [f64::NAN; 3],
                v: f64::NAN,
                omega: f64::NAN,
            };
            // SAFETY: a live handle and a writable sample.
            assert_eq!(
                unsafe { dualctl_trajectory_sample(c, time, &mut s) },
                DUALCTL_OK
            );
            assert_eq!(
                sample_bits(&s),
                sample_bits(&sample(&rust.sample(time))),
                "{kind:?} t = {time}"
            );
            // SAFETY: all-zero is a valid reference; size set.
            let mut r: dualctl_reference = unsafe { std::mem::zeroed() };
            r.size = std::mem::size_of::<dualctl_reference>();
            // SAFETY: a live handle and a writable reference.
            assert_eq!(
                unsafe { dualctl_trajectory_reference(c, time, period, &mut r) },
                DUALCTL_OK
            );
            assert_eq!(sample_bits(&r.now), sample_bits(&s));
            assert_eq!(
                sample_bits(&r.next),
                sample_bits(&sample(&rust.sample(time + period))),
                "{kind:?} t + T = {time} + {period}"
            );
            assert!(
                s.pose.iter().all(|x| x.is_finite()) && s.v.is_finite(),
                "{kind:?}"
            );
            count += 1;
        }
        assert!(count > 2400);
        // SAFETY: the live handle, freed once, then the NULL it leaves.
        unsafe {
            assert_eq!(dualctl_trajectory_free(&mut c), DUALCTL_OK);
            assert!(c.is_null());
            assert_eq!(dualctl_trajectory_free(&mut c), DUALCTL_OK);
            assert_eq!(dualctl_trajectory_free(null_mut()), DUALCTL_OK);
        }
    }
}

/// The reference a simulated run fed its controller is the sampler's at
/// (kT, T): a C loop driven by `dualctl_trajectory_reference` gives the
/// controller exactly the simulator's reference.
#[test]
fn the_reference_of_a_step_is_the_simulated_runs() {
    let cfg = default_config();
    let inputs = closed_loop_inputs(ControllerKind::UtDua, &cfg, 400);
    let c = trajectory_new(&trajectory_default()).unwrap();
    for (t, input) in &inputs {
        // SAFETY: all-zero is a valid reference; size set.
        let mut r: dualctl_reference = unsafe { std::mem::zeroed() };
        r.size = std::mem::size_of::<dualctl_reference>();
        // SAFETY: a live handle and a writable reference.
        assert_eq!(
            unsafe { dualctl_trajectory_reference(c, *t, cfg.period, &mut r) },
            DUALCTL_OK
        );
        assert_eq!(
            sample_bits(&r.now),
            sample_bits(&sample(&input.reference_now))
        );
        assert_eq!(
            sample_bits(&r.next),
            sample_bits(&sample(&input.reference_next))
        );
    }
    let mut c = c;
    // SAFETY: the live handle, freed once.
    assert_eq!(unsafe { dualctl_trajectory_free(&mut c) }, DUALCTL_OK);
}

/// A change to a trajectory config.
type Setting = fn(&mut dualctl_trajectory_config);

/// Bad settings get the scenario key's message, bad arguments their status;
/// nothing is written.
#[test]
fn the_trajectory_refuses_bad_input() {
    let cases: [(Setting, &str); 6] = [
        (|c| c.kind = 9, "trajectory.kind = 9: must be one of 0 (demanding), 1 (line), 2 (circle), 3 (figure-eight), 4 (waypoints)"),
        (|c| { c.kind = 2; c.radius = 0.0 }, "trajectory.radius = 0: "),
        (|c| c.ramp = f64::NAN, "trajectory.ramp = NaN: "),
        (|c| c.duration = -1.0, "trajectory.duration = -1: "),
        (|c| { c.kind = 3; c.figure_eight_size = f64::INFINITY }, "trajectory.size = inf: "),
        (|c| c.kind = 4, "trajectory.waypoints = 0 points: "),
    ];
    for (set, prefix) in cases {
        let mut cfg = trajectory_default();
        set(&mut cfg);
        let (s, msg) = trajectory_new(&cfg).unwrap_err();
        assert_eq!(s, DUALCTL_ERR_CONFIG, "{msg}");
        assert!(msg.starts_with(prefix), "{msg} (want {prefix}...)");
    }
    let mut cfg = trajectory_default();
    cfg.kind = 4;
    cfg.waypoints_len = 3;
    let (s, msg) = trajectory_new(&cfg).unwrap_err();
    assert_eq!(s, DUALCTL_ERR_NULL);
    assert_eq!(
        msg,
        "dualctl_trajectory_new: config->waypoints is NULL with waypoints_len = 3"
    );
    let too_close = [0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0005, 2.0, 0.0];
    cfg.waypoints = too_close.as_ptr();
    let (s, msg) = trajectory_new(&cfg).unwrap_err();
    assert_eq!(s, DUALCTL_ERR_CONFIG);
    assert!(msg.starts_with("trajectory.waypoints"), "{msg}");
    cfg.waypoints_len = usize::MAX / 2;
    let (s, msg) = trajectory_new(&cfg).unwrap_err();
    assert_eq!(s, DUALCTL_ERR_ARGUMENT);
    assert!(msg.ends_with("too large"), "{msg}");

    let mut bad = trajectory_default();
    bad.size -= 8;
    assert_eq!(trajectory_new(&bad).unwrap_err().0, DUALCTL_ERR_SIZE);
    // SAFETY (every call below): valid or NULL pointers.
    unsafe {
        assert_eq!(dualctl_trajectory_default(&mut bad), DUALCTL_ERR_SIZE);
        assert_eq!(dualctl_trajectory_default(null_mut()), DUALCTL_ERR_NULL);
        assert_eq!(
            dualctl_trajectory_new(null(), &mut null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_trajectory_new(&trajectory_default(), null_mut()),
            DUALCTL_ERR_NULL
        );
        let mut c = trajectory_new(&trajectory_default()).unwrap();
        let mut s = dualctl_ref_sample {
            pose: [1.0; 3],
            v: 1.0,
            omega: 1.0,
        };
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                dualctl_trajectory_sample(c, t, &mut s),
                DUALCTL_ERR_ARGUMENT
            );
        }
        assert_eq!(
            last_error(),
            "dualctl_trajectory_sample: t = -inf: must be finite"
        );
        assert_eq!(s.pose, [1.0; 3], "nothing written");
        assert_eq!(
            dualctl_trajectory_sample(c, 0.0, null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_trajectory_sample(null(), 0.0, &mut s),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            last_error(),
            "dualctl_trajectory_sample: trajectory is NULL"
        );
        let mut r: dualctl_reference = std::mem::zeroed();
        r.size = std::mem::size_of::<dualctl_reference>();
        for period in [0.0, -0.05, f64::NAN, f64::INFINITY] {
            assert_eq!(
                dualctl_trajectory_reference(c, 1.0, period, &mut r),
                DUALCTL_ERR_ARGUMENT
            );
        }
        assert_eq!(
            last_error(),
            "dualctl_trajectory_reference: period = inf: must be finite and > 0 s"
        );
        assert_eq!(
            dualctl_trajectory_reference(c, f64::NAN, 0.05, &mut r),
            DUALCTL_ERR_ARGUMENT
        );
        assert_eq!(r.now.v, 0.0, "nothing written");
        r.size = 3;
        assert_eq!(
            dualctl_trajectory_reference(c, 1.0, 0.05, &mut r),
            DUALCTL_ERR_SIZE
        );
        assert_eq!(
            dualctl_trajectory_reference(c, 1.0, 0.05, null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(dualctl_trajectory_duration(c, null_mut()), DUALCTL_ERR_NULL);
        assert_eq!(
            dualctl_trajectory_duration(null(), &mut 0.0),
            DUALCTL_ERR_NULL
        );
        assert_eq!(dualctl_trajectory_free(&mut c), DUALCTL_OK);
    }
}

/// A config of an older header (ABI 1: `size` = DUALCTL_CONFIG_SIZE_V1,
/// the struct ending at `seed`) is accepted: the bytes past it are not
/// read (a NaN `blind_stop` there, refused in a full-size struct, is
/// ignored) and the fields it lacks take their defaults, so its controller
/// is the default one step by step. `dualctl_config_default` writes only
/// that many bytes and keeps the size. Other sizes stay refused.
#[test]
fn an_abi_1_config_is_accepted_with_defaults_for_the_rest() {
    assert_eq!(dualctl_abi_version(), DUALCTL_ABI_VERSION);
    assert_eq!(
        DUALCTL_CONFIG_SIZE_V1,
        std::mem::offset_of!(dualctl_config, blind_stop)
    );
    let full = default_config();
    let mut old = full;
    old.size = DUALCTL_CONFIG_SIZE_V1;
    old.blind_stop = f64::NAN;
    old.change_threshold = -1.0;
    let mut refused = old;
    refused.size = std::mem::size_of::<dualctl_config>();
    let mut c = null_mut();
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { dualctl_controller_new(&refused, &mut c) },
        DUALCTL_ERR_CONFIG
    );
    let (a, b) = (new(&old), new(&full));
    for (t, input) in &closed_loop_inputs(ControllerKind::UtDua, &full, 200) {
        assert_eq!(
            output_bits(&c_step(a, *t, input)),
            output_bits(&c_step(b, *t, input))
        );
    }
    free(a);
    free(b);
    // config_default into an ABI 1 struct: 208 bytes and not one more.
    let mut buf = [0xA5u8; std::mem::size_of::<dualctl_config>() + 16];
    buf[..8].copy_from_slice(&DUALCTL_CONFIG_SIZE_V1.to_ne_bytes());
    // SAFETY: the buffer holds a whole dualctl_config (plain numbers;
    // unaligned access is what the library does).
    assert_eq!(
        unsafe { dualctl_config_default(buf.as_mut_ptr().cast()) },
        DUALCTL_OK
    );
    assert_eq!(
        &buf[..8],
        &DUALCTL_CONFIG_SIZE_V1.to_ne_bytes(),
        "size kept"
    );
    assert!(
        buf[DUALCTL_CONFIG_SIZE_V1..].iter().all(|&b| b == 0xA5),
        "nothing past it written"
    );
    // SAFETY: as above, the same bytes as a config.
    let read: dualctl_config = unsafe { buf.as_ptr().cast::<dualctl_config>().read_unaligned() };
    assert_eq!(read.period.to_bits(), full.period.to_bits());
    assert_eq!(read.seed, full.seed);
    for size in [
        DUALCTL_CONFIG_SIZE_V1 - 8,
        DUALCTL_CONFIG_SIZE_V1 + 8,
        std::mem::size_of::<dualctl_config>() + 8,
    ] {
        let mut bad = full;
        bad.size = size;
        // SAFETY: valid pointers.
        assert_eq!(
            unsafe { dualctl_controller_new(&bad, &mut c) },
            DUALCTL_ERR_SIZE
        );
        assert_eq!(
            last_error(),
            format!(
                "dualctl_controller_new: config->size = {size}: must be sizeof(dualctl_config) = {} or an older header's size [{}] (set it to sizeof of the struct of the header you compiled against)",
                std::mem::size_of::<dualctl_config>(),
                DUALCTL_CONFIG_SIZE_V1
            )
        );
    }
    assert!(c.is_null());
}

/// `DUALCTL_WHEEL_RIGHT` and `DUALCTL_WHEEL_LEFT` are the core's order: the
/// core's kinematics turn the robot left (counter-clockwise, φ̇ > 0) when
/// only the wheel at `DUALCTL_WHEEL_RIGHT` turns forward; and a controller
/// asked to turn left commands the faster speed there.
#[test]
fn the_wheel_indices_are_the_cores() {
    assert_eq!((DUALCTL_WHEEL_RIGHT, DUALCTL_WHEEL_LEFT), (0, 1));
    let plan = Scenario::default().build().unwrap();
    let mut nu = Wheels::zeros();
    nu[DUALCTL_WHEEL_RIGHT] = 1.0;
    let rate = plan.robot.params.pose_rate(&Pose::zeros(), &nu);
    assert!(rate[2] > 0.0 && rate[0] > 0.0, "{rate:?}");
    let mut cfg = default_config();
    cfg.kind = dualctl_kind::DUALCTL_KIND_PTNA as u32;
    let c = new(&cfg);
    let mut tc = trajectory_default();
    tc.kind = dualctl_trajectory_kind::DUALCTL_TRAJECTORY_CIRCLE as u32;
    let mut tr = trajectory_new(&tc).unwrap();
    // SAFETY: all-zero is a valid reference; size set.
    let mut r: dualctl_reference = unsafe { std::mem::zeroed() };
    r.size = std::mem::size_of::<dualctl_reference>();
    // SAFETY: a live handle and a writable reference.
    assert_eq!(
        unsafe { dualctl_trajectory_reference(tr, 0.0, cfg.period, &mut r) },
        DUALCTL_OK
    );
    assert!(r.now.omega > 0.0, "the circle turns left");
    let w = r.now.v / plan.robot.params.r;
    let input = StepInput {
        measurement: Measurement {
            pose: Pose::zeros(),
            nu: Wheels::new(w, w),
            y: None,
        },
        reference_now: RefSample {
            pose: Pose::new(r.now.pose[0], r.now.pose[1], r.now.pose[2]),
            v: r.now.v,
            omega: r.now.omega,
        },
        reference_next: RefSample {
            pose: Pose::new(r.next.pose[0], r.next.pose[1], r.next.pose[2]),
            v: r.next.v,
            omega: r.next.omega,
        },
        applied_torque: None,
    };
    let o = c_step(c, 0.0, &input);
    assert!(
        o.nu_command[DUALCTL_WHEEL_RIGHT] > o.nu_command[DUALCTL_WHEEL_LEFT],
        "{:?}",
        o.nu_command
    );
    free(c);
    // SAFETY: the live handle, freed once.
    assert_eq!(unsafe { dualctl_trajectory_free(&mut tr) }, DUALCTL_OK);
}
