//! Closed-loop properties on the continuous plant.

use dualctl_core::mlp::Mlp5;
use dualctl_core::{Friction, ReferenceTrajectory};
use dualctl_sim::controllers::{initial_estimate, loaded_robot};
use dualctl_sim::{
    simulate, AnyController, ControllerKind, ControllerSettings, SimConfig, Trajectory,
    TrajectoryKind, TrialParams, TrialRanges,
};

fn run(kind: ControllerKind, robot: &dualctl_core::Robot, seed: u64) -> dualctl_sim::SimResult {
    run_keeping(kind, robot, seed).0
}

/// The default controller `kind` of seed `seed` on the demanding
/// trajectory, run; its result and the controller as the run left it.
fn run_keeping(
    kind: ControllerKind,
    robot: &dualctl_core::Robot,
    seed: u64,
) -> (dualctl_sim::SimResult, AnyController<5, 27>) {
    let settings = ControllerSettings::default();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let z0 = initial_estimate::<27>(seed, settings.z0_variance);
    let mut c = AnyController::<5, 27>::build(kind, &settings, robot, z0).unwrap();
    let cfg = SimConfig {
        seed,
        ..SimConfig::default()
    };
    let r = simulate(robot, &mut c, &traj, &cfg).expect("valid run settings");
    (r, c)
}

/// PTNA cancels the dynamics exactly up to the Euler error of (6) and the
/// noise: its cost on the default trajectory is small (about 0.002 for every
/// robot: the residual is noise and discretisation, not the model); NTNA's is
/// far larger for a loaded, high-friction robot.
#[test]
fn ptna_small_ntna_larger_on_loaded_high_friction_robot() {
    let robot = loaded_robot(10.0, 0.45, Friction::new(0.5, 0.45).unwrap()).unwrap();
    let ptna = run(ControllerKind::Ptna, &robot, 1);
    let ntna = run(ControllerKind::Ntna, &robot, 1);
    assert!(ptna.cost < 0.005, "PTNA cost {}", ptna.cost);
    assert!(
        ntna.cost > 100.0 * ptna.cost,
        "NTNA {} vs PTNA {}",
        ntna.cost,
        ptna.cost
    );
    assert!(!ptna.diverged && !ntna.diverged);
}

/// After the transient the network has learned the inverse dynamics that
/// the controller needs: over the last 10 s, the certainty-equivalent torque
/// of the estimates, `G̃⁻¹(ν_{c,k+1} − ν_k − f̃(ν_k))`, matches the torque
/// that computed torque (10) with the true model (7) demands,
/// `G⁻¹(ν_{c,k+1} − ν_k − f(ν_k))`, to 10 % relative RMS (measured: 8.6 % UT-DUA, 5.0 % EKF-DUA). `G̃` alone is only
/// weakly identifiable along one smooth trajectory (τ is nearly a function
/// of ν, so f̃ absorbs part of Gτ, and the sampled plant's own input matrix is
/// 10-30 % below T M̄⁻¹ of (7) at high friction), so its diagonal is only
/// checked for sign and magnitude (within 0.4-1.3 of (7)).
#[test]
fn estimation_converges_in_closed_loop() {
    let robot = loaded_robot(6.0, 0.2, Friction::new(0.3, 0.2).unwrap()).unwrap();
    for kind in [ControllerKind::UtDua, ControllerKind::EkfDua] {
        let (r, c) = run_keeping(kind, &robot, 3);
        let (z, _) = c.estimate().unwrap();
        let g_true = robot.discrete_g(0.05);
        let g_est = Mlp5::g(z);
        let ratio = g_est[(0, 0)] / g_true[(0, 0)];
        assert!((0.4..1.3).contains(&ratio), "{kind}: G̃₁₁/G₁₁ = {ratio}");
        let (g_inv, gt_inv) = (g_est.try_inverse().unwrap(), g_true.try_inverse().unwrap());
        let (mut num, mut den) = (0.0, 0.0);
        for rec in r.records.iter().filter(|r| r.t > 30.0) {
            let dnu = rec.nu_command - rec.nu;
            let tau_est = g_inv * (dnu - Mlp5::f(z, &Mlp5::input(&rec.nu)));
            let tau_true = gt_inv * (dnu - robot.discrete_f(&rec.nu, 0.05));
            num += (tau_est - tau_true).norm_squared();
            den += tau_true.norm_squared();
        }
        let rel = (num / den).sqrt();
        eprintln!(
            "{kind}: G̃₁₁/G₁₁ = {ratio:.3}, inverse-dynamics torque relative RMS error {rel:.4}"
        );
        assert!(rel < 0.10, "{kind}: inverse-dynamics relative error {rel}");
    }
}

/// Every adaptive controller tracks the default trajectory with bounded
/// error on the randomised robots of seeds 0..=20.
#[test]
fn adaptive_controllers_track_for_seeds_0_to_20() {
    let ranges = TrialRanges::default();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let mut worst = 0.0f64;
    for seed in 0..=20u64 {
        let robot = TrialParams::draw(seed, &ranges).robot().unwrap();
        for kind in ControllerKind::ADAPTIVE {
            let r = run(kind, &robot, seed);
            if kind.mode() == Some(dualctl_core::Mode::Hce) && seed == 3 {
                // Seed 3 draws ĝ₀ = (0.013, 0.311): Ĝ₀ has a negative
                // eigenvalue along [1, −1], HCE drives the differential mode
                // the wrong way with the full inverse, and the run blows up
                // (the paper's "excessive control actions"). Cautious and dual
                // modes survive the same draw.
                assert!(r.max_pose_error > 1.0, "{kind} seed 3 no longer fails");
                continue;
            }
            assert!(!r.diverged, "{kind} seed {seed} diverged");
            assert!(
                r.max_pose_error < 1.0,
                "{kind} seed {seed}: max pose error {}",
                r.max_pose_error
            );
            // Bounded at the end too: the last 10 s are tracked to within 10 cm
            // (individual trials are sensitive to rounding, so the bound has margin).
            let late = r
                .records
                .iter()
                .filter(|x| x.t > traj.duration() - 10.0)
                .map(|x| (x.reference - x.pose).xy().norm())
                .fold(0.0, f64::max);
            assert!(late < 0.1, "{kind} seed {seed}: late error {late}");
            worst = worst.max(r.max_pose_error);
        }
    }
    assert!(worst > 0.0);
}

/// A seed reproduces a run bit for bit.
#[test]
fn runs_are_reproducible() {
    let robot = TrialParams::draw(9, &TrialRanges::default())
        .robot()
        .unwrap();
    let a = run(ControllerKind::UtDua, &robot, 9);
    let b = run(ControllerKind::UtDua, &robot, 9);
    assert_eq!(a, b);
    let c = run(ControllerKind::UtDua, &robot, 10);
    assert_ne!(a.cost, c.cost);
}

/// The one driver: stepping a [`dualctl_sim::Session`] by hand (as a
/// front-end's own loop would) gives exactly the records and cost of
/// `simulate`; on the ideal plant the delivered torque is the request.
#[test]
fn session_steps_reproduce_simulate() {
    use dualctl_sim::{IdealPlant, Session};
    let robot = loaded_robot(4.0, -0.2, Friction::new(0.2, 0.3).unwrap()).unwrap();
    let whole = run(ControllerKind::UtDua, &robot, 7);
    let settings = ControllerSettings::default();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    let z0 = initial_estimate::<27>(7, settings.z0_variance);
    let mut c =
        AnyController::<5, 27>::build(ControllerKind::UtDua, &settings, &robot, z0).unwrap();
    let cfg = SimConfig {
        seed: 7,
        ..SimConfig::default()
    };
    let plant = IdealPlant::new(
        robot,
        cfg.integrator,
        cfg.period,
        cfg.noise_std,
        cfg.noise_mode,
    )
    .unwrap();
    let mut s = Session::new(
        plant,
        &mut c,
        &traj,
        cfg.period,
        traj.duration(),
        cfg.initial_error,
        cfg.seed,
        &[],
    )
    .unwrap();
    assert_eq!(s.steps(), 800);
    let mut records = Vec::new();
    while let Some(r) = s.step() {
        assert_eq!(r.torque, r.torque_requested);
        assert_eq!(r.torque, r.torque_command);
        assert!(!r.plant_saturated);
        records.push(r);
    }
    assert!(s.step().is_none(), "a finished session stays finished");
    let by_hand = s.finish(records);
    assert_eq!(by_hand, whole);
    assert_eq!(by_hand.records.len(), 801);
}

/// A zero, negative or non-finite period or duration is an error naming
/// it, not an unbounded run (`round(duration / 0)` would be `usize::MAX`).
#[test]
fn bad_period_or_duration_is_an_error() {
    let robot = dualctl_core::Robot::nominal();
    let settings = ControllerSettings::default();
    let traj = Trajectory::builtin(TrajectoryKind::Line);
    for (period, duration, key) in [
        (0.0, 1.0, "period"),
        (-0.05, 1.0, "period"),
        (f64::NAN, 1.0, "period"),
        (0.05, f64::INFINITY, "duration"),
        (0.05, -1.0, "duration"),
        (1e-12, 1e4, "duration"),
    ] {
        let z0 = initial_estimate::<27>(0, 0.025);
        let mut c =
            AnyController::<5, 27>::build(ControllerKind::Ntna, &settings, &robot, z0).unwrap();
        let e = simulate(
            &robot,
            &mut c,
            &traj,
            &SimConfig {
                period,
                duration,
                ..SimConfig::default()
            },
        )
        .unwrap_err();
        assert_eq!(e.key, key, "T = {period}, duration {duration}");
    }
}

/// The settings the paper leaves open, as keys (issue 12).
#[test]
fn initial_speed_divergence_speed_z0_mean_and_q3_ratio() {
    use dualctl_sim::run::InitialSpeed;
    use dualctl_sim::trajectory::DemandingParams;
    let robot = dualctl_core::Robot::nominal();
    let traj = Trajectory::demanding(DemandingParams {
        v0: 1.0,
        duration: 5.0,
        ..DemandingParams::default()
    });
    let settings = ControllerSettings::default();
    let build = |kind, s: &ControllerSettings| {
        AnyController::<5, 27>::build(kind, s, &robot, s.prior_draw::<27>(3)).unwrap()
    };
    // At rest the wheels start still; "reference" starts them at the
    // reference's wheel speeds (v0 = 1 m/s, no turn yet: ν = v/r both).
    for (initial, expect) in [
        (InitialSpeed::Rest, 0.0),
        (InitialSpeed::Reference, 1.0 / robot.params.r),
    ] {
        let mut c = build(ControllerKind::Ptna, &settings);
        let cfg = SimConfig {
            initial_speed: initial,
            ..SimConfig::default()
        };
        let r = simulate(&robot, &mut c, &traj, &cfg).unwrap();
        let nu0 = r.records[0].nu;
        let omega0 = traj.sample(0.0).omega;
        let want = robot.params.wheel_speeds(1.0, omega0);
        if expect == 0.0 {
            assert_eq!(nu0, dualctl_core::math::Wheels::zeros());
        } else {
            assert_eq!(nu0, want);
            // The wheels move the body at the reference's (v, ω).
            let (v, w) = robot.params.body_velocity(&nu0);
            assert!((v - 1.0).abs() < 1e-12 && (w - omega0).abs() < 1e-12);
            assert!((0.5 * (nu0[0] + nu0[1]) - expect).abs() < 1e-12 * expect);
        }
        assert!(!r.diverged);
    }
    // A threshold of 1 rad/s: the same run has diverged.
    let mut c = build(ControllerKind::Ptna, &settings);
    let cfg = SimConfig {
        divergence_speed: 1.0,
        ..SimConfig::default()
    };
    let r = simulate(&robot, &mut c, &traj, &cfg).unwrap();
    assert!(r.diverged && r.cost == f64::INFINITY && r.diverged_at.is_some());
    // ẑ₀'s mean shifts every entry of the same draw.
    let shifted = ControllerSettings {
        z0_mean: 0.3,
        ..settings
    };
    let (a, b) = (settings.prior_draw::<27>(9), shifted.prior_draw::<27>(9));
    assert!(a.iter().zip(b.iter()).all(|(x, y)| *y == *x + 0.3));
    // Dual mode's Q₃ = q3_ratio Q₁: −1 is HCE's Q₃, so UT-DUA with −1 runs
    // as UT-HCE; −0.8 is the paper's dual.
    let hce_like = ControllerSettings {
        q3_ratio: -1.0,
        ..settings
    };
    let cfg = SimConfig::default();
    let run = |kind, s: &ControllerSettings| {
        let mut c = build(kind, s);
        simulate(&robot, &mut c, &traj, &cfg).unwrap()
    };
    assert_eq!(
        run(ControllerKind::UtDua, &hce_like).records,
        run(ControllerKind::UtHce, &settings).records
    );
    assert_ne!(
        run(ControllerKind::UtDua, &settings).records,
        run(ControllerKind::UtHce, &settings).records
    );
}

/// The demanding trajectory, but the reference of instant `at` as the
/// driver reads it for the cost (its first sample of that instant: the
/// session samples `t = 0` once when it starts, then `t_k` and `t_{k+1}`
/// once each per instant) has pose
/// `x = bad` (NaN, or so large that its squared error overflows); the
/// sample of `t_{k+1}` one instant earlier stays sane, so the plant does
/// not leave the plausible set before the cost breaks.
struct Broken {
    inner: Trajectory,
    at: usize,
    bad: f64,
    calls: std::cell::Cell<usize>,
}

impl ReferenceTrajectory for Broken {
    fn sample(&self, t: f64) -> dualctl_core::RefSample {
        let call = self.calls.get();
        self.calls.set(call + 1);
        let mut s = self.inner.sample(t);
        if call == 1 + 2 * self.at {
            s.pose[0] = self.bad;
        }
        s
    }
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
}

/// Issue 25, item 7: a cost that becomes NaN or infinite is a diverged
/// run, stopped at the first instant whose term made it non-finite: cost
/// `+∞`, `diverged_at` that instant, the finite sum before it kept as the
/// partial cost. Every controller.
#[test]
fn a_non_finite_cost_is_a_diverged_run() {
    let robot = loaded_robot(1.0, 0.0, Friction::new(0.1, 0.1).unwrap()).unwrap();
    let settings = ControllerSettings::default();
    let cfg = SimConfig {
        seed: 3,
        duration: 3.0,
        ..SimConfig::default()
    };
    let clean = |kind| {
        let z0 = initial_estimate::<27>(3, settings.z0_variance);
        let mut c = AnyController::<5, 27>::build(kind, &settings, &robot, z0).unwrap();
        let traj = Trajectory::builtin(TrajectoryKind::Demanding).with_duration(3.0);
        simulate(&robot, &mut c, &traj, &cfg).unwrap()
    };
    for bad in [f64::NAN, 1e300, f64::INFINITY] {
        for kind in ControllerKind::ALL {
            let traj = Broken {
                inner: Trajectory::builtin(TrajectoryKind::Demanding).with_duration(3.0),
                at: 20,
                bad,
                calls: std::cell::Cell::new(0),
            };
            let z0 = initial_estimate::<27>(3, settings.z0_variance);
            let mut c = AnyController::<5, 27>::build(kind, &settings, &robot, z0).unwrap();
            let r = simulate(&robot, &mut c, &traj, &cfg).unwrap();
            assert!(r.diverged, "{kind:?} {bad}: cost {}", r.cost);
            assert_eq!(r.cost, f64::INFINITY, "{kind:?} {bad}");
            // Stopped at instant 20, t = 20 T: 21 instants taken.
            assert_eq!(r.diverged_at, Some(20.0 * cfg.period), "{kind:?} {bad}");
            assert_eq!(r.steps, 21, "{kind:?} {bad}");
            assert_eq!(r.records.len(), 21);
            // The partial cost is the clean run's sum over instants 1..=19.
            let c = clean(kind);
            let before: f64 = c.records[1..20]
                .iter()
                .map(|s| s.pose_error * s.pose_error)
                .sum();
            assert!(r.partial_cost.is_finite());
            assert!(
                (r.partial_cost - before).abs() <= 1e-12 * before,
                "{kind:?} {bad}: {} vs {before}",
                r.partial_cost
            );
        }
    }
}

/// `simulate_until` stops at the first step whose `observe` says no, with
/// the outcome so far; to the end it is `simulate_observed` bit for bit.
#[test]
fn simulate_until_stops_where_observe_says_and_otherwise_equals_a_whole_run() {
    use dualctl_sim::{simulate_observed, simulate_until};
    let settings = ControllerSettings::default();
    let robot = loaded_robot(6.0, 0.2, Friction::new(0.3, 0.2).unwrap()).unwrap();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding).with_duration(2.0);
    let cfg = SimConfig::default();
    let controller = || {
        AnyController::<5, 27>::build(
            ControllerKind::UtDua,
            &settings,
            &robot,
            settings.prior_draw::<27>(0),
        )
        .unwrap()
    };
    let run = |stop_at: Option<usize>| {
        let mut c = controller();
        let mut n = 0usize;
        simulate_until(
            &robot,
            &mut c,
            &traj,
            &cfg,
            &[],
            &mut |_, _| {},
            &mut |_, _| {
                n += 1;
                stop_at != Some(n)
            },
        )
        .unwrap()
    };
    let stopped = run(Some(10)).unwrap_err();
    assert_eq!(stopped.steps, 10);
    let whole = run(None).unwrap();
    let observed = simulate_observed(
        &robot,
        &mut controller(),
        &traj,
        &cfg,
        &[],
        &mut |_, _| {},
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(whole.cost.to_bits(), observed.cost.to_bits());
    assert_eq!(whole.steps, observed.steps);
    assert!(stopped.steps < whole.steps);
}

/// Issue 29: the regressor of `ce-rls` is the plant's physics. For the
/// robot's true `θ`, `Y(ν, ν̇) θ + I_w ν̇ = τ` with `ν̇` the acceleration the
/// simulator's plant integrates: read off `Integrator::advance` over a
/// short interval (Richardson-extrapolated difference, error `O(h²)`), at
/// random states, torques and loaded robots.
#[test]
fn the_rls_regressor_is_the_plant_physics() {
    use dualctl_core::math::{Pose, Wheels};
    use dualctl_core::RigidRegressor;
    use dualctl_sim::plant::{Integrator, PlantState};
    let ranges = TrialRanges::default();
    for seed in 0..20u64 {
        let robot = TrialParams::draw(seed, &ranges).robot().unwrap();
        let g = RigidRegressor::of(&robot.params);
        let theta = RigidRegressor::theta_of(&robot);
        let s = seed as f64;
        let state = PlantState {
            pose: Pose::new(0.1 * s, -0.2, 0.3 * s),
            nu: Wheels::new(12.0 * (s * 0.7).sin(), 9.0 * (s * 1.3).cos()),
        };
        let tau = Wheels::new(3.0 * (s * 2.1).cos(), -2.0 * (s * 0.4).sin());
        let rk = Integrator { substeps: 1 };
        let h = 1e-4;
        let d = |dt: f64| (rk.advance(&robot, &state, &tau, dt).nu - state.nu) / dt;
        let acc = d(h / 2.0) * 2.0 - d(h);
        let back = g.torque(&theta, &state.nu, &acc);
        assert!(
            (back - tau).amax() < 1e-6 * (1.0 + tau.amax()),
            "seed {seed}: {back} vs {tau}"
        );
        // And exactly (to rounding) with the plant's own right-hand side.
        let exact = robot.dynamics().wheel_acceleration(&state.nu, &tau);
        assert!((g.torque(&theta, &state.nu, &exact) - tau).amax() < 1e-12);
    }
}

/// Issue 29: both baselines run the demanding trajectory on loaded Monte
/// Carlo robots with measurement noise without diverging, with finite
/// torques throughout; `ce-rls`'s estimate stays finite and inside its
/// projection box. (With the measurement noise in the regressor, `Δν/T`,
/// the estimate is biased, errors in variables: it is not claimed to reach
/// the truth here; noise-free convergence is tested in the core.)
#[test]
fn the_baselines_track_loaded_robots() {
    use dualctl_core::RigidRegressor;
    let ranges = TrialRanges::default();
    for seed in [1u64, 7, 12] {
        let robot = TrialParams::draw(seed, &ranges).robot().unwrap();
        for kind in ControllerKind::BASELINES {
            let (r, c) = run_keeping(kind, &robot, seed);
            assert!(
                !r.diverged && r.cost.is_finite(),
                "{kind} seed {seed}: {}",
                r.cost
            );
            assert!(r.max_torque.is_finite());
            if let AnyController::CeRls(c) = c {
                let rls = &c.dynamic.rls;
                for i in 0..5 {
                    let v = rls.estimate()[i];
                    assert!(v.is_finite() && rls.lower[i] <= v && v <= rls.upper[i]);
                }
                eprintln!(
                    "seed {seed}: θ̂ {:?}, truth {:?}",
                    rls.estimate().as_slice(),
                    RigidRegressor::theta_of(&robot).as_slice()
                );
            }
        }
    }
}
