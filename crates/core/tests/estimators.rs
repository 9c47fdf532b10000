//! The estimators of Section III-C against independent reference
//! computations: the unscented transform against Monte Carlo, the UKF
//! against a literal transcription of Algorithm III.2, and both filters
//! against the Kalman filter on a model linear in the estimated parameters.

use dualctl_core::estimator::{unscented_transform, UpdateOutcome};
use dualctl_core::math::{NetInput, ParamCov, ParamVec, Wheels};
use dualctl_core::mlp::Mlp5;
use dualctl_core::{EkfPredictor, EstimatorConfig, ParameterEstimator, UkfParams, UkfPredictor};
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

type Z = ParamVec<27>;
type P = ParamCov<27>;

fn random_z(seed: u64, sd: f64) -> Z {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, sd).unwrap();
    Z::from_fn(|_, _| n.sample(&mut rng))
}

/// A random SPD matrix A Aᵀ / N + ε I.
fn random_spd(seed: u64, scale: f64) -> P {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let a = P::from_fn(|_, _| n.sample(&mut rng));
    (a * a.transpose() / 27.0 + P::identity() * 0.05) * scale
}

fn spd_strategy() -> impl Strategy<Value = SMatrix<f64, 4, 4>> {
    (proptest::collection::vec(-1.0f64..1.0, 16), 0.01f64..1.0).prop_map(|(v, eps)| {
        let a = SMatrix::<f64, 4, 4>::from_column_slice(&v);
        a * a.transpose() + SMatrix::<f64, 4, 4>::identity() * eps
    })
}

proptest! {
    /// Sigma points and weights reproduce the mean and covariance they were
    /// drawn from, for the simulation and the experimental scalings.
    #[test]
    fn sigma_points_reproduce_mean_and_covariance(p in spd_strategy(),
                                                  m in proptest::collection::vec(-3.0f64..3.0, 4),
                                                  small_alpha in proptest::bool::ANY) {
        let mean = SVector::<f64, 4>::from_column_slice(&m);
        let params = if small_alpha { UkfParams::experiment(4) } else { UkfParams::SIMULATION };
        let (y, pyy, pxy) = unscented_transform(&mean, &p, &params, |x| *x).unwrap();
        // With α = 10⁻³ the spread is γ = √(α²(N+κ)) ≈ 1.7e-3 and the mean
        // weights are ~1.7e5: rounding of x̄ ± γ√P_j (one ulp of x̄) is
        // amplified by that factor, so the attainable accuracy is ~1e-10.
        let tol = if small_alpha { 2e-9 } else { 1e-12 };
        prop_assert!((y - mean).norm() < tol * (1.0 + mean.norm()));
        prop_assert!((pyy - p).norm() < 1e-10 * p.norm());
        prop_assert!((pxy - p).norm() < 1e-10 * p.norm());
    }
}

/// The UT of the polar-to-Cartesian map agrees with a 10⁶-sample Monte Carlo
/// and is closer to it than linearisation (the EKF's approximation).
#[test]
fn ut_beats_linearisation_against_monte_carlo() {
    let mean: Vector2<f64> = Vector2::new(1.0, std::f64::consts::FRAC_PI_2);
    let cov: Matrix2<f64> = Matrix2::new(0.02 * 0.02, 0.0, 0.0, 0.35 * 0.35);
    let g = |x: &Vector2<f64>| Vector2::new(x[0] * x[1].cos(), x[0] * x[1].sin());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let nr = Normal::new(mean[0], cov[(0, 0)].sqrt()).unwrap();
    let nt = Normal::new(mean[1], cov[(1, 1)].sqrt()).unwrap();
    let n = 1_000_000;
    let mut s1 = Vector2::zeros();
    let mut s2 = Matrix2::zeros();
    for _ in 0..n {
        let y = g(&Vector2::new(nr.sample(&mut rng), nt.sample(&mut rng)));
        s1 += y;
        s2 += y * y.transpose();
    }
    let mc_mean = s1 / n as f64;
    let mc_cov = s2 / n as f64 - mc_mean * mc_mean.transpose();
    let params = UkfParams::new(1.0, 2.0, 1.0, 2).unwrap();
    let (ut_mean, ut_cov, _) = unscented_transform(&mean, &cov, &params, g).unwrap();
    let jac = Matrix2::new(
        mean[1].cos(),
        -mean[0] * mean[1].sin(),
        mean[1].sin(),
        mean[0] * mean[1].cos(),
    );
    let lin_mean = g(&mean);
    let lin_cov = jac * cov * jac.transpose();
    let ut_err = (ut_mean - mc_mean).norm();
    let lin_err = (lin_mean - mc_mean).norm();
    // MC standard error of the mean is ~ 0.35/1000 = 3.5e-4.
    assert!(ut_err < 5e-3, "UT mean error {ut_err}");
    assert!(
        ut_err < 0.2 * lin_err,
        "UT {ut_err} vs linearised {lin_err}"
    );
    let ut_cerr = (ut_cov - mc_cov).norm();
    let lin_cerr = (lin_cov - mc_cov).norm();
    assert!(
        ut_cerr < lin_cerr,
        "UT cov {ut_cerr} vs linearised {lin_cerr}"
    );
}

/// A literal transcription of Algorithm III.2 with explicit sigma points and
/// weights (the naive sums, no centred differences).
fn naive_ukf_update(
    z: &Z,
    p: &P,
    params: &UkfParams,
    cfg: &EstimatorConfig,
    x: &NetInput,
    tau: &Wheels,
    y: &Wheels,
) -> (Z, P) {
    let n = 27.0;
    let lambda = params.alpha * params.alpha * (n + params.kappa) - n;
    let gamma = (n + lambda).sqrt();
    let sqrt_p = p.cholesky().unwrap().unpack();
    let mut pts = vec![*z];
    for j in 0..27 {
        pts.push(z + sqrt_p.column(j) * gamma);
    }
    for j in 0..27 {
        pts.push(z - sqrt_p.column(j) * gamma);
    }
    let wm: Vec<f64> = (0..55)
        .map(|i| {
            if i == 0 {
                lambda / (n + lambda)
            } else {
                0.5 / (n + lambda)
            }
        })
        .collect();
    let mut wc = wm.clone();
    wc[0] += 1.0 - params.alpha * params.alpha + params.beta;
    let ys: Vec<Wheels> = pts.iter().map(|zi| Mlp5::h(zi, x, tau)).collect();
    let y_hat: Wheels = ys.iter().zip(&wm).map(|(yi, w)| yi * *w).sum();
    let mut pyy = Matrix2::identity() * cfg.r_eps;
    let mut pzy = SMatrix::<f64, 27, 2>::zeros();
    for i in 0..55 {
        let dy = ys[i] - y_hat;
        pyy += dy * dy.transpose() * wc[i];
        pzy += (pts[i] - z) * dy.transpose() * wc[i];
    }
    let k = pzy * pyy.try_inverse().unwrap();
    let z_new = z + k * (y - y_hat);
    let p_new = p - k * pyy * k.transpose() + P::identity() * cfg.q_rho;
    (z_new, p_new)
}

#[test]
fn ukf_matches_literal_algorithm() {
    let cfg = EstimatorConfig::default();
    for (seed, params) in [
        (1u64, UkfParams::SIMULATION),
        (2, UkfParams::new(0.5, 2.0, 1.0, 27).unwrap()),
    ] {
        let z0 = random_z(seed, 0.5);
        let p0 = random_spd(seed + 10, 0.3);
        let mut ukf = UkfPredictor::<5, 27>::new(cfg, params, z0).unwrap();
        ukf.reset(&z0, &p0);
        let x = Mlp5::input(&Wheels::new(3.0, -1.5));
        let tau = Wheels::new(0.7, -0.2);
        let y = Wheels::new(0.05, -0.02);
        let (z_ref, p_ref) = naive_ukf_update(&z0, &p0, &params, &cfg, &x, &tau, &y);
        assert!(matches!(ukf.update(&x, &tau, &y), UpdateOutcome::Ran(_)));
        let dz = (ukf.estimate() - z_ref).norm() / z_ref.norm();
        let dp = (ukf.covariance() - p_ref).norm() / p_ref.norm();
        assert!(
            dz < 1e-12 && dp < 1e-12,
            "alpha {}: dz {dz}, dp {dp}",
            params.alpha
        );
    }
}

/// Step by step along a run of 60 updates with the moments and law in
/// between (so that every update reuses the sigma points the moments cached,
/// as in a control step): each update agrees with the literal Algorithm III.2
/// started from the predictor's own `(ẑ_k, P_k)` to 1e-10 (relative).
#[test]
fn ukf_matches_literal_algorithm_step_by_step() {
    let cfg = EstimatorConfig::default();
    let params = UkfParams::SIMULATION;
    let law = dualctl_core::DualLaw::paper(dualctl_core::Mode::Dual).unwrap();
    let z0 = random_z(21, 0.3);
    let mut ukf = UkfPredictor::<5, 27>::new(cfg, params, z0).unwrap();
    ukf.reset(&z0, &random_spd(22, 0.2));
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let n = Normal::new(0.0, 1.0).unwrap();
    let mut x = Mlp5::input(&Wheels::new(1.0, 0.5));
    let mut worst = (0.0f64, 0.0f64);
    for _ in 0..60 {
        let _ = ukf.moments(&x, &law.q4());
        let tau = Wheels::new(n.sample(&mut rng), n.sample(&mut rng));
        let y = Wheels::new(0.05 * n.sample(&mut rng), 0.05 * n.sample(&mut rng));
        let (z, p) = (*ukf.estimate(), *ukf.covariance());
        let (z_ref, p_ref) = naive_ukf_update(&z, &p, &params, &cfg, &x, &tau, &y);
        assert!(matches!(ukf.update(&x, &tau, &y), UpdateOutcome::Ran(_)));
        worst.0 = worst.0.max((ukf.estimate() - z_ref).amax() / z_ref.amax());
        worst.1 = worst
            .1
            .max((ukf.covariance() - p_ref).amax() / p_ref.amax());
        x = Mlp5::input(&Wheels::new(
            2.0 * n.sample(&mut rng),
            2.0 * n.sample(&mut rng),
        ));
    }
    assert!(
        worst.0 < 1e-10 && worst.1 < 1e-10,
        "worst relative difference z {}, P {}",
        worst.0,
        worst.1
    );
}

/// The experimental weights (α = 10⁻³, κ = 3 − N: W_m0 ≈ −9·10⁶): the
/// centred form still agrees with the literal algorithm (which itself loses
/// about seven digits to cancellation), and keeps P symmetric PSD.
#[test]
fn ukf_experimental_weights_sound() {
    let cfg = EstimatorConfig::default();
    let params = UkfParams::experiment(27);
    let w = params.weights(27);
    assert!(w.wm0 < -8.9e6 && w.wm0 > -9.1e6, "W_m0 = {}", w.wm0);
    let z0 = random_z(3, 0.16);
    let mut ukf = UkfPredictor::<5, 27>::new(cfg, params, z0).unwrap();
    let x = Mlp5::input(&Wheels::new(2.0, 1.0));
    let tau = Wheels::new(0.5, 0.4);
    let y = Wheels::new(0.01, 0.02);
    let (z_ref, _) = naive_ukf_update(&z0, &cfg.initial_covariance(), &params, &cfg, &x, &tau, &y);
    ukf.update(&x, &tau, &y);
    let dz = (ukf.estimate() - z_ref).norm() / (z_ref - z0).norm();
    assert!(dz < 1e-4, "relative difference of the update {dz}");
    let p = ukf.covariance();
    assert_eq!(*p, p.transpose());
    let min_eig = p.symmetric_eigenvalues().min();
    assert!(min_eig > 0.0, "min eigenvalue {min_eig}");
}

/// On a model linear in z both filters equal the Kalman filter. The hidden
/// weights â are frozen (prior variance 1e-24, no process noise on them), so
/// h = Φ(x) [w; g] is linear in the remaining parameters.
#[test]
fn linear_model_reduces_to_kalman_filter() {
    let cfg = EstimatorConfig::new(0.5, 1e-8, 1e-4).unwrap();
    let z0 = random_z(11, 0.3);
    let mut p0 = P::identity() * 0.5;
    for i in 10..25 {
        p0[(i, i)] = 1e-24;
    }
    // Reference KF on the 12 linear parameters [w1, w2, g1, g2].
    let lin_idx: Vec<usize> = (0..10).chain(25..27).collect();
    let mut zk = SVector::<f64, 12>::from_fn(|i, _| z0[lin_idx[i]]);
    let mut pk = SMatrix::<f64, 12, 12>::identity() * 0.5;
    let mut ekf = EkfPredictor::<5, 27>::new(cfg, z0).unwrap();
    ekf.reset(&z0, &p0);
    let mut ukf = UkfPredictor::<5, 27>::new(cfg, UkfParams::SIMULATION, z0).unwrap();
    ukf.reset(&z0, &p0);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let u = Normal::new(0.0, 2.0).unwrap();
    for _ in 0..25 {
        let x = Mlp5::input(&Wheels::new(u.sample(&mut rng), u.sample(&mut rng)));
        let tau = Wheels::new(u.sample(&mut rng), u.sample(&mut rng));
        let y = Wheels::new(0.1 * u.sample(&mut rng), 0.1 * u.sample(&mut rng));
        let phi = Mlp5::activations(&z0, &x);
        let mut h = SMatrix::<f64, 2, 12>::zeros();
        for i in 0..5 {
            h[(0, i)] = phi[i];
            h[(1, 5 + i)] = phi[i];
        }
        h[(0, 10)] = tau[0];
        h[(0, 11)] = tau[1];
        h[(1, 10)] = tau[1];
        h[(1, 11)] = tau[0];
        let s = h * pk * h.transpose() + Matrix2::identity() * cfg.r_eps;
        let k = pk * h.transpose() * s.try_inverse().unwrap();
        zk += k * (y - h * zk);
        pk = pk - k * h * pk;
        for i in 0..12 {
            pk[(i, i)] += cfg.q_rho;
        }
        ekf.update(&x, &tau, &y);
        ukf.update(&x, &tau, &y);
        // The frozen block gets Q_ρ too; restore it so the models stay linear.
        for f in [&mut ekf as &mut dyn ParameterEstimator<27>, &mut ukf] {
            let (mut z, mut p) = (*f.estimate(), *f.covariance());
            for i in 10..25 {
                z[i] = z0[i];
                for j in 0..27 {
                    if i != j {
                        p[(i, j)] = 0.0;
                        p[(j, i)] = 0.0;
                    }
                }
                p[(i, i)] = 1e-24;
            }
            f.reset(&z, &p);
        }
    }
    for (name, f) in [("EKF", &ekf as &dyn ParameterEstimator<27>), ("UKF", &ukf)] {
        for (a, &i) in lin_idx.iter().enumerate() {
            assert!((f.estimate()[i] - zk[a]).abs() < 1e-9, "{name} z[{i}]");
            for (b, &j) in lin_idx.iter().enumerate() {
                assert!(
                    (f.covariance()[(i, j)] - pk[(a, b)]).abs() < 1e-9,
                    "{name} P[{i},{j}]"
                );
            }
        }
    }
}

/// The UKF's cached sigma points (shared by the law at k and the update at
/// k + 1) give exactly the same result as a fresh evaluation.
#[test]
fn sigma_cache_is_exact() {
    let cfg = EstimatorConfig::default();
    let z0 = random_z(4, 0.16);
    let mut a = UkfPredictor::<5, 27>::new(cfg, UkfParams::SIMULATION, z0).unwrap();
    let mut b = a.clone();
    let x = Mlp5::input(&Wheels::new(4.0, 3.0));
    let q4 = Vector2::new(0.2, 0.2);
    let _ = a.moments(&x, &q4); // fills the cache at x
    let tau = Wheels::new(1.0, 0.5);
    let y = Wheels::new(0.02, 0.01);
    a.update(&x, &tau, &y);
    b.update(&x, &tau, &y);
    assert_eq!(a.estimate(), b.estimate());
    assert_eq!(a.covariance(), b.covariance());
}
