//! Each dual law is the exact minimiser of its innovation cost, with the
//! cost evaluated independently from its definition: (20) for the EKF law
//! with full Jacobians, (27) for the UT law with explicit sigma points and
//! weights (no use of κ, N, n_Gf or the centred-difference form).

use dualctl_core::math::{Mat2, NetInput, ParamCov, ParamVec, Vec2, Wheels};
use dualctl_core::mlp::Mlp5;
use dualctl_core::{
    DualLaw, EkfPredictor, EstimatorConfig, Mode, ParameterEstimator, UkfParams, UkfPredictor,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

type Z = ParamVec<27>;
type P = ParamCov<27>;

struct Case {
    z: Z,
    p: P,
    x: NetInput,
    y_d: Vec2,
}

fn case(seed: u64) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let mut z = Z::from_fn(|_, _| 0.4 * n.sample(&mut rng));
    z[25] = 0.05 + 0.01 * n.sample(&mut rng); // ĝ₁
    z[26] = -0.02 + 0.01 * n.sample(&mut rng); // ĝ₂
    let a = P::from_fn(|_, _| n.sample(&mut rng));
    let p = (a * a.transpose() / 27.0 + P::identity() * 0.05) * 0.2;
    Case {
        z,
        p,
        x: Mlp5::input(&Wheels::new(
            3.0 * n.sample(&mut rng),
            3.0 * n.sample(&mut rng),
        )),
        y_d: Vec2::new(0.3 * n.sample(&mut rng), 0.3 * n.sample(&mut rng)),
    }
}

fn quad(v: &Vec2, q: &Vec2) -> f64 {
    v[0] * v[0] * q[0] + v[1] * v[1] * q[1]
}

/// (20): J = (h − y_d)ᵀQ₁(h − y_d) + τᵀQ₂τ + tr(Q₄(∇_h P ∇_hᵀ + R)).
fn j_ekf(c: &Case, law: &DualLaw, r: f64, tau: &Wheels) -> f64 {
    let h = Mlp5::h(&c.z, &c.x, tau);
    let jac = Mlp5::jacobian(&c.z, &c.x, tau);
    let pyy = jac * c.p * jac.transpose() + Mat2::identity() * r;
    let q4 = law.q4();
    quad(&(h - c.y_d), &law.q1()) + quad(tau, &law.q2()) + q4[0] * pyy[(0, 0)] + q4[1] * pyy[(1, 1)]
}

/// (27) with (22)–(24) from explicit sigma points of (ẑ, P) and weights.
fn j_ut(c: &Case, law: &DualLaw, params: &UkfParams, r: f64, tau: &Wheels) -> f64 {
    let n = 27.0;
    let lambda = params.alpha * params.alpha * (n + params.kappa) - n;
    let gamma = (n + lambda).sqrt();
    let l = c.p.cholesky().unwrap().unpack();
    let mut pts = vec![c.z];
    for j in 0..27 {
        pts.push(c.z + l.column(j) * gamma);
        pts.push(c.z - l.column(j) * gamma);
    }
    let wm = |i: usize| {
        if i == 0 {
            lambda / (n + lambda)
        } else {
            0.5 / (n + lambda)
        }
    };
    let wc = |i: usize| {
        wm(i)
            + if i == 0 {
                1.0 - params.alpha.powi(2) + params.beta
            } else {
                0.0
            }
    };
    let f: Vec<Vec2> = pts.iter().map(|zi| Mlp5::f(zi, &c.x)).collect();
    let g: Vec<Mat2> = pts.iter().map(Mlp5::g).collect();
    let f_hat: Vec2 = (0..pts.len()).map(|i| f[i] * wm(i)).sum();
    let g_hat = Mlp5::g(&c.z);
    let mut pyy = Mat2::identity() * r;
    for i in 0..pts.len() {
        let d = (f[i] - f_hat) + (g[i] - g_hat) * tau;
        pyy += d * d.transpose() * wc(i);
    }
    let y_hat = f_hat + g_hat * tau;
    let q4 = law.q4();
    quad(&(y_hat - c.y_d), &law.q1())
        + quad(tau, &law.q2())
        + q4[0] * pyy[(0, 0)]
        + q4[1] * pyy[(1, 1)]
}

fn assert_minimiser(j: impl Fn(&Wheels) -> f64, tau: &Wheels, label: &str) {
    let j0 = j(tau);
    let scale = 1e-4 * (1.0 + tau.norm());
    for k in 0..2 {
        let mut e = Wheels::zeros();
        e[k] = scale;
        let grad = (j(&(tau + e)) - j(&(tau - e))) / (2.0 * scale);
        let curv = (j(&(tau + e)) - 2.0 * j0 + j(&(tau - e))) / (scale * scale);
        assert!(
            grad.abs() < 1e-6 * (1.0 + curv * (1.0 + tau.norm())),
            "{label}: dJ/dτ{k} = {grad}, curvature {curv}"
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let n = Normal::new(0.0, 1.0).unwrap();
    for i in 0..50 {
        let d = Wheels::new(n.sample(&mut rng), n.sample(&mut rng)) * (0.01 * (1 + i % 5) as f64);
        assert!(j(&(tau + d)) > j0, "{label}: J(τ + δ) <= J(τ) for δ = {d}");
    }
}

fn modes() -> Vec<(Mode, Vec2)> {
    vec![
        (Mode::Hce, Vec2::new(0.0, 0.0)),
        (Mode::Cautious, Vec2::zeros()),
        (Mode::Dual, Vec2::zeros()),
        (Mode::Dual, Vec2::new(0.3, 0.1)),
        (Mode::Diagonal(-0.3, -0.65), Vec2::new(0.0, 0.02)),
    ]
}

#[test]
fn ekf_law_is_exact_minimiser_of_20() {
    let cfg = EstimatorConfig::default();
    for seed in 0..8 {
        let c = case(seed);
        for (mode, q2) in modes() {
            let law = DualLaw::new(Vec2::new(1.0, 0.7), q2, mode).unwrap();
            let mut ekf = EkfPredictor::<5, 27>::new(cfg, c.z).unwrap();
            ekf.reset(&c.z, &c.p);
            let m = ekf.moments(&c.x, &law.q4());
            let (tau, singular) = law.torque(&m, &c.y_d).unwrap();
            assert!(!singular);
            assert_minimiser(
                |t| j_ekf(&c, &law, cfg.r_eps, t),
                &tau,
                &format!("EKF {mode:?} seed {seed}"),
            );
        }
    }
}

#[test]
fn ut_law_is_exact_minimiser_of_27() {
    let cfg = EstimatorConfig::default();
    for params in [
        UkfParams::SIMULATION,
        UkfParams::new(0.7, 2.0, 1.0, 27).unwrap(),
    ] {
        for seed in 0..8 {
            let c = case(seed);
            for (mode, q2) in modes() {
                let law = DualLaw::new(Vec2::new(1.0, 0.7), q2, mode).unwrap();
                let mut ukf = UkfPredictor::<5, 27>::new(cfg, params, c.z).unwrap();
                ukf.reset(&c.z, &c.p);
                let m = ukf.moments(&c.x, &law.q4());
                let (tau, _) = law.torque(&m, &c.y_d).unwrap();
                assert_minimiser(
                    |t| j_ut(&c, &law, &params, cfg.r_eps, t),
                    &tau,
                    &format!("UT α={} {mode:?} seed {seed}", params.alpha),
                );
            }
        }
    }
}

/// Remark III.5: in HCE mode with Q₁ = I, Q₂ = 0 both laws are computed
/// torque (10) with k_d = 0 and the estimates in place of f and G.
#[test]
fn hce_is_certainty_equivalent_computed_torque() {
    let cfg = EstimatorConfig::default();
    let law = DualLaw::paper(Mode::Hce).unwrap();
    for seed in 0..8 {
        let c = case(seed);
        let mut ekf = EkfPredictor::<5, 27>::new(cfg, c.z).unwrap();
        ekf.reset(&c.z, &c.p);
        let m = ekf.moments(&c.x, &law.q4());
        let (tau, _) = law.torque(&m, &c.y_d).unwrap();
        let g = Mlp5::g(&c.z);
        let ct = g.try_inverse().unwrap() * (c.y_d - Mlp5::f(&c.z, &c.x));
        assert!(
            (tau - ct).norm() < 1e-9 * (1.0 + ct.norm()),
            "EKF seed {seed}"
        );
        let mut ukf = UkfPredictor::<5, 27>::new(cfg, UkfParams::SIMULATION, c.z).unwrap();
        ukf.reset(&c.z, &c.p);
        let m = ukf.moments(&c.x, &law.q4());
        let (tau, _) = law.torque(&m, &c.y_d).unwrap();
        let ct = m.g_hat.try_inverse().unwrap() * (c.y_d - m.f_hat);
        assert!(
            (tau - ct).norm() < 1e-9 * (1.0 + ct.norm()),
            "UT seed {seed}"
        );
        assert_eq!(m.n_gg, Mat2::zeros());
    }
}

/// A singular Ĝᵀ Q₁ Ĝ + Q₂ + N (HCE, Q₂ = 0, ĝ₁ = ĝ₂) gives the finite
/// minimum-norm minimiser, flagged.
#[test]
fn singular_hessian_gives_finite_min_norm_torque() {
    let cfg = EstimatorConfig::default();
    let law = DualLaw::paper(Mode::Hce).unwrap();
    let mut c = case(3);
    c.z[25] = 0.04;
    c.z[26] = 0.04;
    let mut ekf = EkfPredictor::<5, 27>::new(cfg, c.z).unwrap();
    ekf.reset(&c.z, &c.p);
    let m = ekf.moments(&c.x, &law.q4());
    let (tau, singular) = law.torque(&m, &c.y_d).unwrap();
    assert!(singular);
    assert!(tau.iter().all(|v| v.is_finite()));
    // Ĝ = 0.04 [1 1; 1 1]: the null space is [1, −1]; the min-norm minimiser
    // has no component along it and solves the projected problem.
    assert!((tau[0] - tau[1]).abs() < 1e-12);
    let j = |t: &Wheels| j_ekf(&c, &law, cfg.r_eps, t);
    let j0 = j(&tau);
    for d in [
        Wheels::new(0.1, 0.0),
        Wheels::new(0.0, -0.3),
        Wheels::new(0.2, 0.2),
    ] {
        assert!(j(&(tau + d)) >= j0 - 1e-12);
    }
    // Q₃ outside [−Q₁, 0] is rejected.
    assert!(DualLaw::paper(Mode::Diagonal(0.1, 0.0)).is_err());
    assert!(DualLaw::paper(Mode::Diagonal(-1.5, 0.0)).is_err());
    assert!(DualLaw::paper(Mode::Weighted(1.2)).is_err());
    assert!(DualLaw::new(Vec2::new(0.0, 1.0), Vec2::zeros(), Mode::Dual).is_err());
}
