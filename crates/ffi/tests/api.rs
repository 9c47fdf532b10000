//! The C ABI called as C calls it (the `extern "C"` functions through raw
//! pointers): bit-for-bit equality with the Rust API on a recorded closed
//! loop, the config validated by the scenario layer's code and messages,
//! and every misuse (NULL, wrong sizes, bad arguments) an error code.

#![allow(unsafe_code)]

use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{Controller as _, Measurement, RefSample, ReferenceTrajectory, StepInput};
use dualctl_ffi::dualctl_status::*;
use dualctl_ffi::*;
use dualctl_sim::{ControllerKind, DynController, SafetyPreset};
use dualctl_study::Scenario;
use std::ptr::{null, null_mut};

fn last_error() -> String {
    // SAFETY: NULL, 0 asks for the length only.
    let n = unsafe { dualctl_last_error(null_mut(), 0) };
    let mut buf = vec![0 as std::ffi::c_char; n + 1];
    // SAFETY: `buf` has n + 1 writable bytes.
    let m = unsafe { dualctl_last_error(buf.as_mut_ptr(), buf.len()) };
    assert_eq!(m, n);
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

fn new(cfg: &dualctl_config) -> Result<*mut dualctl_controller, (dualctl_status, String)> {
    let mut c = null_mut();
    // SAFETY: valid pointers.
    match unsafe { dualctl_controller_new(cfg, &mut c) } {
        DUALCTL_OK => Ok(c),
        s => {
            assert!(c.is_null(), "no handle on an error");
            Err((s, last_error()))
        }
    }
}

fn free(mut c: *mut dualctl_controller) {
    // SAFETY: a live handle, freed once.
    assert_eq!(unsafe { dualctl_controller_free(&mut c) }, DUALCTL_OK);
    assert!(c.is_null());
}

fn sample(s: &RefSample) -> dualctl_ref_sample {
    dualctl_ref_sample {
        pose: [s.pose[0], s.pose[1], s.pose[2]],
        v: s.v,
        omega: s.omega,
    }
}

fn c_input(i: &StepInput) -> (dualctl_measurement, dualctl_reference) {
    let m = &i.measurement;
    (
        dualctl_measurement {
            size: std::mem::size_of::<dualctl_measurement>(),
            pose: [m.pose[0], m.pose[1], m.pose[2]],
            nu: [m.nu[0], m.nu[1]],
            y: m.y.map_or([0.0; 2], |y| [y[0], y[1]]),
            applied_torque: i.applied_torque.map_or([0.0; 2], |a| [a[0], a[1]]),
            has_y: m.y.is_some() as u32,
            has_applied_torque: i.applied_torque.is_some() as u32,
        },
        dualctl_reference {
            size: std::mem::size_of::<dualctl_reference>(),
            now: sample(&i.reference_now),
            next: sample(&i.reference_next),
        },
    )
}

fn zero_output() -> dualctl_output {
    // SAFETY: all-zero is a valid dualctl_output (plain numbers).
    let mut o: dualctl_output = unsafe { std::mem::zeroed() };
    o.size = std::mem::size_of::<dualctl_output>();
    o
}

fn step(
    c: *mut dualctl_controller,
    t: f64,
    m: &dualctl_measurement,
    r: &dualctl_reference,
) -> dualctl_output {
    let mut o = zero_output();
    // SAFETY: a live handle and valid structs.
    assert_eq!(
        unsafe { dualctl_controller_step(c, t, m, r, &mut o) },
        DUALCTL_OK,
        "{}",
        last_error()
    );
    o
}

/// A closed loop through the Rust API: the scenario's controller on its
/// robot loaded with 4 kg, the discrete model (6) with 5 substeps, some
/// wheel-speed noise, dropped and non-finite samples, one late sample;
/// returns the inputs it fed and the outputs it got.
fn rust_closed_loop(
    kind: ControllerKind,
    sc: &Scenario,
    steps: usize,
) -> Vec<(f64, StepInput, dualctl_core::StepOutput)> {
    let plan = sc.build().unwrap();
    let mut c =
        DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim().seed).unwrap();
    let mut robot = plan.robot;
    robot.params = robot.params.with_point_load(4.0, 0.1).unwrap();
    let period = plan.settings.period;
    let (mut pose, mut nu) = (Pose::new(0.0, -0.05, 0.02), Wheels::zeros());
    let mut record = Vec::with_capacity(steps);
    for k in 0..steps {
        let mut t = k as f64 * period;
        if k == 150 {
            t += 0.4 * period; // a late sample
        }
        let noise = 0.02 * ((k as f64) * 1.3).sin();
        let mut measured = Wheels::new(nu[0] + noise, nu[1] - noise);
        if k % 97 == 13 {
            measured = Wheels::new(f64::NAN, f64::NAN); // dropped
        }
        if k % 131 == 7 {
            measured[0] = f64::INFINITY;
        }
        let input = StepInput {
            measurement: Measurement {
                pose,
                nu: measured,
                y: None,
            },
            reference_now: plan.trajectory.sample(t),
            reference_next: plan.trajectory.sample(t + period),
            applied_torque: (k % 50 == 25).then(|| Wheels::new(0.1, -0.1)),
        };
        let out = c.step_at(t, &input);
        for _ in 0..5 {
            pose += robot.params.pose_rate(&pose, &nu) * (period / 5.0);
            nu = robot.discrete_step(&nu, &out.torque, period / 5.0);
        }
        record.push((t, input, out));
    }
    record
}

fn bits(v: f64) -> u64 {
    v.to_bits()
}

fn opt_bits(v: Option<f64>) -> u64 {
    v.unwrap_or(f64::NAN).to_bits()
}

/// Fed the recorded inputs of a closed-loop run, the C API returns exactly
/// the torques (and diagnostics) of the Rust API, for every kind, in the
/// paper and the robust preset.
#[test]
fn the_c_api_returns_the_rust_apis_torques_bit_for_bit() {
    for safety in [SafetyPreset::Paper, SafetyPreset::Robust] {
        // In the order of the C API's `dualctl_kind`.
        for (i, kind) in ControllerKind::ALL.into_iter().enumerate() {
            let mut sc = Scenario::default();
            sc.controller.safety = safety;
            sc.controller.torque_limit = 8.0;
            sc.simulation.seed = 42;
            let record = rust_closed_loop(kind, &sc, 400);
            let mut cfg = default_config();
            cfg.kind = i as u32;
            cfg.safety = safety as u32;
            cfg.torque_limit = 8.0;
            cfg.seed = 42;
            let c = new(&cfg).unwrap();
            for (k, (t, input, rust)) in record.iter().enumerate() {
                let (m, r) = c_input(input);
                let o = step(c, *t, &m, &r);
                let d = &rust.diagnostics;
                let at = format!("{kind:?} {safety:?} step {k}");
                assert_eq!(
                    (bits(o.torque[0]), bits(o.torque[1])),
                    (bits(rust.torque[0]), bits(rust.torque[1])),
                    "{at}: torque"
                );
                assert_eq!(
                    (bits(o.nu_command[0]), bits(o.nu_command[1])),
                    (bits(rust.nu_command[0]), bits(rust.nu_command[1])),
                    "{at}: nu_c"
                );
                assert_eq!(bits(o.trace_p), opt_bits(d.trace_p), "{at}: trace P");
                assert_eq!(bits(o.nis), opt_bits(d.nis), "{at}: NIS");
                assert_eq!(o.counters.dropped, d.counters.dropped, "{at}");
                assert_eq!(o.counters.bad_measurement, d.counters.bad_measurement);
                assert_eq!(o.counters.timing, d.counters.timing, "{at}");
                assert_eq!(o.counters.saturated, d.counters.saturated, "{at}");
                assert_eq!(
                    o.flags & DUALCTL_FLAG_TIMING_FAULT != 0,
                    d.timing_fault,
                    "{at}"
                );
                assert_eq!(o.flags & DUALCTL_FLAG_SATURATED != 0, d.saturated, "{at}");
                assert_eq!(o.update, update_of(d.update) as u32, "{at}: {:?}", d.update);
            }
            free(c);
        }
    }
}

fn update_of(u: dualctl_core::UpdateStatus) -> dualctl_update {
    use dualctl_core::UpdateStatus as U;
    use dualctl_update::*;
    match u {
        U::NotAdaptive => DUALCTL_UPDATE_NOT_ADAPTIVE,
        U::FirstStep => DUALCTL_UPDATE_FIRST_STEP,
        U::Ran => DUALCTL_UPDATE_RAN,
        U::SkippedBadMeasurement => DUALCTL_UPDATE_BAD_MEASUREMENT,
        U::SkippedNumerical => DUALCTL_UPDATE_NUMERICAL,
        U::SkippedDropped => DUALCTL_UPDATE_DROPPED,
        U::SkippedFrozen => DUALCTL_UPDATE_FROZEN,
        U::SkippedGated => DUALCTL_UPDATE_GATED,
        U::SkippedTiming => DUALCTL_UPDATE_TIMING,
        U::GateReopened => DUALCTL_UPDATE_GATE_REOPENED,
        U::Clipped => DUALCTL_UPDATE_CLIPPED,
        U::Reanchored => DUALCTL_UPDATE_REANCHORED,
    }
}

/// The default config is the default scenario's `[controller]` (and
/// `robot.r`, `robot.b`, `simulation.seed`), kind UT-DUA.
#[test]
fn the_default_config_holds_the_scenario_defaults() {
    let cfg = default_config();
    let sc = Scenario::default();
    let c = &sc.controller;
    assert_eq!(cfg.kind, dualctl_kind::DUALCTL_KIND_UT_DUA as u32);
    assert_eq!(cfg.period, c.period);
    assert_eq!(cfg.neurons as usize, c.neurons);
    assert_eq!((cfg.p0, cfg.q_rho, cfg.r_eps), (c.p0, c.q_rho, c.r_eps));
    assert_eq!((cfg.q1, cfg.q2), (c.q1, c.q2));
    assert_eq!((cfg.alpha, cfg.beta, cfg.kappa), (c.alpha, c.beta, c.kappa));
    assert_eq!((cfg.k1, cfg.k2, cfg.k3, cfg.k_d), (c.k1, c.k2, c.k3, c.k_d));
    assert_eq!(
        (cfg.z0_variance, cfg.z0_mean, cfg.q3_ratio),
        (c.z0_variance, c.z0_mean, c.q3_ratio)
    );
    assert_eq!(
        (cfg.torque_limit, cfg.hold_timeout),
        (c.torque_limit, c.hold_timeout)
    );
    assert_eq!(cfg.safety, dualctl_safety::DUALCTL_SAFETY_PAPER as u32);
    assert_eq!(cfg.resync_after, c.resync_after);
    assert_eq!((cfg.robot_r, cfg.robot_b), (sc.robot.r, sc.robot.b));
    assert_eq!(cfg.seed, sc.simulation.seed);
}

/// Every field of the config is validated by the scenario layer under its
/// scenario key: a bad value is DUALCTL_ERR_CONFIG with exactly the message
/// a scenario file with that key gets.
#[test]
fn a_bad_field_gets_the_scenario_keys_message() {
    type Set = fn(&mut dualctl_config);
    let nan = f64::NAN;
    let cases: Vec<(&str, toml::Value, Set)> = vec![
        ("controller.period", nan.into(), |c| c.period = f64::NAN),
        ("controller.period", 2.0.into(), |c| c.period = 2.0),
        ("controller.neurons", 7.into(), |c| c.neurons = 7),
        ("controller.p0", (-1.0).into(), |c| c.p0 = -1.0),
        ("controller.q_rho", nan.into(), |c| c.q_rho = f64::NAN),
        ("controller.r_eps", (-1.0).into(), |c| c.r_eps = -1.0),
        (
            "controller.q1",
            toml::Value::Array(vec![(-1.0).into(), 1.0.into()]),
            |c| c.q1[0] = -1.0,
        ),
        (
            "controller.q2",
            toml::Value::Array(vec![0.0.into(), nan.into()]),
            |c| {
                c.q2 = [0.0, f64::NAN];
            },
        ),
        ("controller.alpha", nan.into(), |c| c.alpha = f64::NAN),
        ("controller.beta", nan.into(), |c| c.beta = f64::NAN),
        ("controller.kappa", (-1000.0).into(), |c| c.kappa = -1000.0),
        ("controller.k1", (-1.0).into(), |c| c.k1 = -1.0),
        ("controller.k2", nan.into(), |c| c.k2 = f64::NAN),
        ("controller.k3", (-1.0).into(), |c| c.k3 = -1.0),
        ("controller.k_d", nan.into(), |c| c.k_d = f64::NAN),
        ("controller.z0_variance", (-1.0).into(), |c| {
            c.z0_variance = -1.0
        }),
        ("controller.z0_mean", 100.0.into(), |c| c.z0_mean = 100.0),
        ("controller.q3_ratio", 1.0.into(), |c| c.q3_ratio = 1.0),
        ("controller.torque_limit", (-1.0).into(), |c| {
            c.torque_limit = -1.0
        }),
        ("controller.hold_timeout", nan.into(), |c| {
            c.hold_timeout = f64::NAN
        }),
        ("controller.resync_after", 0.into(), |c| c.resync_after = 0),
        ("robot.r", (-0.1).into(), |c| c.robot_r = -0.1),
        ("robot.b", nan.into(), |c| c.robot_b = f64::NAN),
    ];
    for (key, value, set) in cases {
        let scenario = Scenario::default()
            .with_values([(key, value.clone())])
            .unwrap();
        let want = scenario
            .build()
            .expect_err(&format!("{key} = {value} is a bad value"))
            .to_string();
        assert!(want.starts_with(key), "{want}");
        let mut cfg = default_config();
        set(&mut cfg);
        let (status, msg) = new(&cfg).expect_err(key);
        assert_eq!(status, DUALCTL_ERR_CONFIG, "{key}");
        assert_eq!(msg, want, "{key}");
    }
    // The two enumerations, which a scenario spells by name.
    let mut cfg = default_config();
    cfg.kind = 10;
    let (s, msg) = new(&cfg).unwrap_err();
    assert_eq!(s, DUALCTL_ERR_CONFIG);
    assert_eq!(
        msg,
        "kind = 10: must be one of 0 (ekf-hce), 1 (ekf-cau), 2 (ekf-dua), 3 (ut-hce), 4 (ut-cau), 5 (ut-dua), 6 (ntna), 7 (ptna), 8 (pi), 9 (ce-rls)"
    );
    let mut cfg = default_config();
    cfg.safety = 2;
    let (_, msg) = new(&cfg).unwrap_err();
    assert_eq!(
        msg,
        "controller.safety = 2: must be one of 0 (paper), 1 (robust)"
    );
    // Every valid value of each is accepted (the baselines' codes 8 and 9
    // follow the eight's, unchanged).
    assert_eq!(dualctl_kind::DUALCTL_KIND_PI as u32, 8);
    assert_eq!(dualctl_kind::DUALCTL_KIND_CE_RLS as u32, 9);
    for kind in 0..10 {
        for safety in 0..2 {
            let mut cfg = default_config();
            cfg.kind = kind;
            cfg.safety = safety;
            cfg.neurons = 3;
            free(new(&cfg).unwrap());
        }
    }
}

/// Issue 25, item 5: a seed above 2^63 - 1 is refused (not clamped) with
/// the schema's one seed range, naming `simulation.seed`; the largest
/// allowed seed is accepted.
#[test]
fn a_seed_beyond_the_one_seed_range_is_refused() {
    for seed in [1u64 << 63, u64::MAX] {
        let mut cfg = default_config();
        cfg.seed = seed;
        let (status, msg) = new(&cfg).unwrap_err();
        assert_eq!(status, DUALCTL_ERR_CONFIG);
        assert_eq!(
            msg,
            format!(
                "simulation.seed = {seed}: must be {}",
                dualctl_study::config::SEED_ALLOWED
            )
        );
    }
    let mut cfg = default_config();
    cfg.seed = dualctl_study::config::MAX_SEED;
    free(new(&cfg).unwrap());
}

/// The issue-25 keys `blind_stop` and `change_threshold` through the C
/// struct: NaN, ±∞, 0, negative and huge values get the scenario key's
/// message (or are the documented "off"), as from a scenario file.
#[test]
fn blind_stop_and_change_threshold_are_checked_as_their_keys() {
    for v in [f64::NAN, f64::NEG_INFINITY, -1.0] {
        let mut cfg = default_config();
        cfg.blind_stop = v;
        let (status, msg) = new(&cfg).unwrap_err();
        assert_eq!(status, DUALCTL_ERR_CONFIG);
        assert!(msg.starts_with("controller.blind_stop = "), "{msg}");
        let mut cfg = default_config();
        cfg.change_threshold = v;
        let (status, msg) = new(&cfg).unwrap_err();
        assert_eq!(status, DUALCTL_ERR_CONFIG);
        assert!(msg.starts_with("controller.change_threshold = "), "{msg}");
    }
    let mut cfg = default_config();
    cfg.change_threshold = 0.0;
    let (status, msg) = new(&cfg).unwrap_err();
    assert_eq!(status, DUALCTL_ERR_CONFIG);
    assert!(msg.starts_with("controller.change_threshold = 0"), "{msg}");
    // 0 and +inf are "off", a huge value is a value.
    for v in [0.0, f64::INFINITY, 1e300] {
        let mut cfg = default_config();
        cfg.blind_stop = v;
        cfg.change_threshold = if v == 0.0 { f64::INFINITY } else { v };
        free(new(&cfg).unwrap());
    }
}

/// NULL pointers and wrong sizes are error codes naming the argument, and
/// nothing is written.
#[test]
fn null_pointers_and_wrong_sizes_are_errors() {
    let cfg = default_config();
    let c = new(&cfg).unwrap();
    let (m, r) = c_input(&rust_closed_loop(ControllerKind::UtDua, &Scenario::default(), 1)[0].1);
    // SAFETY (every call below): NULL or valid pointers, as the contract allows.
    unsafe {
        assert_eq!(dualctl_config_default(null_mut()), DUALCTL_ERR_NULL);
        assert_eq!(last_error(), "dualctl_config_default: out is NULL");
        let mut small = cfg;
        small.size -= 8;
        small.period = 123.0;
        assert_eq!(dualctl_config_default(&mut small), DUALCTL_ERR_SIZE);
        assert_eq!(small.period, 123.0, "nothing written");
        assert!(last_error().starts_with("dualctl_config_default: out->size = "));
        let mut out = null_mut();
        assert_eq!(dualctl_controller_new(null(), &mut out), DUALCTL_ERR_NULL);
        assert_eq!(dualctl_controller_new(&cfg, null_mut()), DUALCTL_ERR_NULL);
        assert_eq!(last_error(), "dualctl_controller_new: out is NULL");
        let mut big = cfg;
        big.size += 1;
        assert_eq!(dualctl_controller_new(&big, &mut out), DUALCTL_ERR_SIZE);
        assert!(out.is_null());

        let mut o = zero_output();
        assert_eq!(
            dualctl_controller_step(null_mut(), 0.0, &m, &r, &mut o),
            DUALCTL_ERR_NULL
        );
        assert_eq!(last_error(), "dualctl_controller_step: controller is NULL");
        assert_eq!(
            dualctl_controller_step(c, 0.0, null(), &r, &mut o),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_controller_step(c, 0.0, &m, null(), &mut o),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_controller_step(c, 0.0, &m, &r, null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(last_error(), "dualctl_controller_step: out is NULL");
        let mut bad_m = m;
        bad_m.size = 0;
        assert_eq!(
            dualctl_controller_step(c, 0.0, &bad_m, &r, &mut o),
            DUALCTL_ERR_SIZE
        );
        assert_eq!(
            last_error(),
            format!(
                "dualctl_controller_step: measurement->size = 0: must be sizeof(dualctl_measurement) = {} (set it to sizeof of the struct of the header you compiled against)",
                std::mem::size_of::<dualctl_measurement>()
            )
        );
        let mut bad_r = r;
        bad_r.size = 1;
        assert_eq!(
            dualctl_controller_step(c, 0.0, &m, &bad_r, &mut o),
            DUALCTL_ERR_SIZE
        );
        let mut bad_o = zero_output();
        bad_o.size = 7;
        assert_eq!(
            dualctl_controller_step(c, 0.0, &m, &r, &mut bad_o),
            DUALCTL_ERR_SIZE
        );
        assert_eq!(bad_o.torque, [0.0; 2], "nothing written");
        assert_eq!(o.torque, [0.0; 2], "nothing written");

        assert_eq!(dualctl_controller_reset(null_mut()), DUALCTL_ERR_NULL);
        assert_eq!(
            dualctl_controller_reset_estimate(null_mut(), null(), 0, null(), 0),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_controller_parameters(null_mut(), null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(
            dualctl_controller_parameters(c, null_mut()),
            DUALCTL_ERR_NULL
        );
        assert_eq!(dualctl_controller_free(null_mut()), DUALCTL_OK);
        let mut none: *mut dualctl_controller = null_mut();
        assert_eq!(dualctl_controller_free(&mut none), DUALCTL_OK);

        // The error is this thread's: another thread sees none.
        let other = std::thread::spawn(|| {
            let mut buf = [1 as std::ffi::c_char; 4];
            (dualctl_last_error(buf.as_mut_ptr(), 4), buf[0])
        })
        .join()
        .unwrap();
        assert_eq!(other, (0, 0));
        // A short buffer gets a NUL-terminated prefix and the full length.
        let full = last_error();
        let mut buf = [1 as std::ffi::c_char; 5];
        assert_eq!(dualctl_last_error(buf.as_mut_ptr(), 5), full.len());
        assert_eq!(
            std::ffi::CStr::from_ptr(buf.as_ptr()).to_str().unwrap(),
            &full[..4]
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(dualctl_version())
                .to_str()
                .unwrap(),
            env!("CARGO_PKG_VERSION")
        );
    }
    free(c);
}

/// reset_estimate: lengths, finiteness and kinds are checked; a reset to
/// the initial estimate with a reset makes the controller replay a fresh
/// one exactly.
#[test]
fn reset_estimate_checks_its_arguments_and_restores_the_prior() {
    let mut cfg = default_config();
    cfg.neurons = 2;
    let c = new(&cfg).unwrap();
    let mut n = 0usize;
    // SAFETY: valid pointers.
    assert_eq!(
        unsafe { dualctl_controller_parameters(c, &mut n) },
        DUALCTL_OK
    );
    assert_eq!(n, 12);
    let record = rust_closed_loop(ControllerKind::UtDua, &Scenario::default(), 60);
    let run = |c| -> Vec<u64> {
        record
            .iter()
            .map(|(t, i, _)| {
                let (m, r) = c_input(i);
                bits(step(c, *t, &m, &r).torque[0])
            })
            .collect()
    };
    let first = run(c);
    let z = vec![0.01; n];
    let mut p = vec![0.0; n * n];
    for i in 0..n {
        p[i * n + i] = 2.0;
    }
    // SAFETY (every call below): valid pointers and lengths as passed.
    unsafe {
        assert_eq!(
            dualctl_controller_reset_estimate(c, z.as_ptr(), n - 1, p.as_ptr(), n * n),
            DUALCTL_ERR_ARGUMENT
        );
        assert_eq!(
            last_error(),
            "dualctl_controller_reset_estimate: z_len = 11, p_len = 144: must be N = 12 and N * N = 144"
        );
        assert_eq!(
            dualctl_controller_reset_estimate(c, z.as_ptr(), n, null(), n * n),
            DUALCTL_ERR_NULL
        );
        let mut bad = p.clone();
        bad[5] = f64::NAN;
        assert_eq!(
            dualctl_controller_reset_estimate(c, z.as_ptr(), n, bad.as_ptr(), n * n),
            DUALCTL_ERR_ARGUMENT
        );
        assert_eq!(
            last_error(),
            "dualctl_controller_reset_estimate: p[5] = NaN: must be finite"
        );
        assert_eq!(
            dualctl_controller_reset_estimate(c, z.as_ptr(), n, p.as_ptr(), n * n),
            DUALCTL_OK
        );
        assert_eq!(dualctl_controller_reset(c), DUALCTL_OK);
    }
    assert_eq!(run(c), first, "reset restores the state after new");
    // SAFETY: valid handle.
    unsafe {
        assert_eq!(
            dualctl_controller_reset_estimate(c, null(), 0, null(), 0),
            DUALCTL_OK
        );
    }
    free(c);
    let mut cfg = default_config();
    cfg.kind = dualctl_kind::DUALCTL_KIND_NTNA as u32;
    let c = new(&cfg).unwrap();
    // SAFETY: valid handle.
    unsafe {
        assert_eq!(
            dualctl_controller_reset_estimate(c, null(), 0, null(), 0),
            DUALCTL_ERR_NOT_ADAPTIVE
        );
        assert_eq!(dualctl_controller_parameters(c, &mut n), DUALCTL_OK);
    }
    assert_eq!(n, 0);
    free(c);
}

/// Any numbers in (NaN, infinities, huge, a clock going backwards) give a
/// finite torque and an OK status.
#[test]
fn non_finite_inputs_give_finite_torques() {
    let mut cfg = default_config();
    cfg.safety = dualctl_safety::DUALCTL_SAFETY_ROBUST as u32;
    let c = new(&cfg).unwrap();
    let record = rust_closed_loop(ControllerKind::UtDua, &Scenario::default(), 20);
    let weird = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        0.0,
    ];
    for (k, (t, i, _)) in record.iter().enumerate() {
        let (mut m, mut r) = c_input(i);
        let w = weird[k % weird.len()];
        m.pose[k % 3] = w;
        m.nu[k % 2] = w;
        r.next.v = w;
        r.now.pose[(k + 1) % 3] = w;
        let t = if k % 5 == 4 {
            f64::NAN
        } else {
            *t - (k % 3) as f64
        };
        let o = step(c, t, &m, &r);
        assert!(
            o.torque.iter().all(|x| x.is_finite()),
            "step {k}: {:?}",
            o.torque
        );
    }
    free(c);
}
