//! Online estimators of the MLP parameters `z*` of the stochastic model (13):
//!
//! ```text
//! z*_{k+1} = z*_k + ρ_k,                 ρ_k ~ N(0, Q_ρ),
//! y_k      = h(x_{k−1}, τ_{k−1}, z*_k) + ε_k,   ε_k ~ N(0, R_ε),
//! ```
//!
//! run in *prediction mode*: given `(ẑ_k, P_k) = (ẑ_{k|k−1}, P_{k|k−1})` and
//! the measurement `y_k`, each produces `(ẑ_{k+1}, P_{k+1})`.
//!
//! Both estimators also provide the predictive moments of `y_{k+1}` that
//! their scheme's control law needs ([`ParameterEstimator::moments`]), and
//! cache what the next update can reuse: the law at instant `k` evaluates the
//! network at `(x_k, ẑ_{k+1}, P_{k+1})`, exactly where the update at `k + 1`
//! evaluates it. The cache is keyed by the input `x` and invalidated by every
//! change of `(ẑ, P)`, so results are identical with or without it.

/// The [`ParameterEstimator`] methods both predictors implement alike,
/// expanded inside their `impl ParameterEstimator<N>` blocks: they act on the
/// predictor's `state: FilterState<N>` and empty its network cache with its
/// own `invalidate(&mut self)` whenever `(ẑ, P)` change.
macro_rules! shared_estimator_methods {
    () => {
        fn predict_only(&mut self) {
            self.invalidate();
            self.state.predict();
        }

        fn estimate(&self) -> &$crate::math::ParamVec<N> {
            &self.state.z
        }

        fn covariance(&self) -> &$crate::math::ParamCov<N> {
            &self.state.p
        }

        fn reset(&mut self, z: &$crate::math::ParamVec<N>, p: &$crate::math::ParamCov<N>) {
            self.state.reset(z, p);
            self.invalidate();
        }

        fn last_nis(&self) -> Option<f64> {
            self.state.last_nis
        }
        fn add_noise_once(&mut self, r: &$crate::math::Mat2) {
            self.state.extra_noise = Some(*r).filter($crate::math::all_finite);
        }

        fn inflate(&mut self, factor: f64) {
            if self.state.inflate(factor) {
                self.invalidate();
            }
        }

        fn bound_covariance(&mut self, floor: f64, ceiling: f64) -> bool {
            let changed = self.state.bound_covariance(floor, ceiling);
            if changed {
                self.invalidate();
            }
            changed
        }

        fn config(&self) -> &$crate::estimator::EstimatorConfig {
            &self.state.config
        }
    };
}

/// The two [`ParameterEstimator`] methods that run through an AVX2 copy
/// when the CPU has one ([`crate::simd`]), expanded inside both predictors'
/// `impl ParameterEstimator<N>` blocks: `update_gated` runs the predictor's
/// `update_body` (or `update_avx2`), `moments` its `moments_body` (or
/// `moments_avx2`).
macro_rules! dispatched_estimator_methods {
    () => {
        fn update_gated(
            &mut self,
            x_prev: &$crate::math::NetInput,
            tau_prev: &$crate::math::Wheels,
            y: &$crate::math::Wheels,
            gate: Option<$crate::estimator::Gate>,
        ) -> $crate::estimator::UpdateOutcome {
            $crate::simd::dispatch!(self, update_body, update_avx2, (x_prev, tau_prev, y, gate))
        }

        fn moments(
            &mut self,
            x: &$crate::math::NetInput,
            q4: &$crate::math::Vec2,
        ) -> $crate::law::PredictiveMoments {
            $crate::simd::dispatch!(self, moments_body, moments_avx2, (x, q4))
        }
    };
}

/// `update_avx2` and `moments_avx2`: `update_body` and `moments_body`
/// compiled for AVX2 (the same bits, see [`crate::simd`]), expanded inside
/// both predictors' inherent `impl` blocks.
macro_rules! avx2_copies {
    () => {
        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        #[target_feature(enable = "avx2")]
        pub(super) fn update_avx2(
            &mut self,
            x_prev: &$crate::math::NetInput,
            tau_prev: &$crate::math::Wheels,
            y: &$crate::math::Wheels,
            gate: Option<$crate::estimator::Gate>,
        ) -> $crate::estimator::UpdateOutcome {
            self.update_body(x_prev, tau_prev, y, gate)
        }

        #[cfg(all(feature = "std", target_arch = "x86_64"))]
        #[target_feature(enable = "avx2")]
        pub(super) fn moments_avx2(
            &mut self,
            x: &$crate::math::NetInput,
            q4: &$crate::math::Vec2,
        ) -> $crate::law::PredictiveMoments {
            self.moments_body(x, q4)
        }
    };
}

mod ekf;
mod ukf;

pub use ekf::EkfPredictor;
pub use ukf::{unscented_transform, UkfParams, UkfPredictor, UkfWeights};

use crate::error::{check, RangeError};
use crate::law::PredictiveMoments;
use crate::math::{all_finite, sqrt, Mat2, NetInput, ParamCov, ParamVec, Vec2, Wheels};
use nalgebra::SMatrix;

/// Noise and initial-uncertainty settings shared by both estimators
/// (scalar multiples of the identity, as in the paper).
///
/// [`validate`](Self::validate) checks the ranges given on each field (every
/// value also finite); the error's key is the field name.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EstimatorConfig {
    /// `P₀ = p0 · I` (default 0.5). Range: `p0 > 0`.
    pub p0: f64,
    /// `Q_ρ = q_rho · I` (default 1e-8). Range: `q_rho >= 0`.
    pub q_rho: f64,
    /// `R_ε = r_eps · I₂` (default 1e-4). Range: `r_eps > 0`.
    pub r_eps: f64,
}

impl EstimatorConfig {
    /// Validated constructor: `p0 > 0`, `q_rho ≥ 0`, `r_eps > 0` (see
    /// [`validate`](Self::validate)).
    pub fn new(p0: f64, q_rho: f64, r_eps: f64) -> Result<Self, RangeError> {
        let c = Self { p0, q_rho, r_eps };
        c.validate()?;
        Ok(c)
    }

    /// Checks, in field order: `p0 > 0` (key `p0`, symbol `P_0`),
    /// `q_rho >= 0` (`q_rho`, `Q_rho`), `r_eps > 0` (`r_eps`, `R_eps`), all
    /// finite.
    pub fn validate(&self) -> Result<(), RangeError> {
        check(self.p0 > 0.0, "p0", "P_0", self.p0, "> 0")?;
        check(self.q_rho >= 0.0, "q_rho", "Q_rho", self.q_rho, ">= 0")?;
        check(self.r_eps > 0.0, "r_eps", "R_eps", self.r_eps, "> 0")?;
        Ok(())
    }

    /// `P₀ = p0 · I_N`.
    #[must_use]
    pub fn initial_covariance<const N: usize>(&self) -> ParamCov<N> {
        ParamCov::<N>::identity() * self.p0
    }
}

impl Default for EstimatorConfig {
    /// Section IV-A: `P₀ = 0.5 I`, `Q_ρ = 10⁻⁸ I`, `R_ε = 10⁻⁴ I`.
    fn default() -> Self {
        Self {
            p0: 0.5,
            q_rho: 1e-8,
            r_eps: 1e-4,
        }
    }
}

/// An innovation gate on `v = iᵀ (S + extra)⁻¹ i`: up to `threshold` the
/// update runs; up to `clip · threshold` it runs with the innovation scaled
/// by `√(threshold / v)` onto the gate's boundary (a Huber-type,
/// bounded-influence update); beyond, the measurement is rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// The threshold (a χ²₂ quantile).
    pub threshold: f64,
    /// Covariance added to `S` (e.g. the empirical innovation covariance).
    pub extra: nalgebra::Matrix2<f64>,
    /// Multiple of `threshold` up to which an exceedance is clipped rather
    /// than rejected (`<= 1`: every exceedance is rejected).
    pub clip: f64,
}

/// The outcome of one measurement update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// The update ran; the innovation `i_k = y_k − ŷ_k`.
    Ran(Vec2),
    /// The statistic exceeded the gate but not `clip ×` it: the update ran
    /// with the innovation scaled onto the gate's boundary; the raw
    /// innovation.
    Clipped(Vec2),
    /// The normalised innovation squared `iᵀ S⁻¹ i` exceeded the gate: the
    /// measurement was rejected as an outlier (`ẑ` kept, `P ← P + Q_ρ`).
    Gated(Vec2),
    /// The update was refused (non-PD innovation covariance, failed
    /// factorisation or non-finite gain): `ẑ` kept, `P ← P + Q_ρ`.
    Refused,
}

/// An estimator of `z*` in prediction mode.
pub trait ParameterEstimator<const N: usize> {
    /// The measurement update and one-step prediction with `y_k`, the input
    /// `x_{k−1}` and the torque `τ_{k−1}` applied over the last period.
    fn update(&mut self, x_prev: &NetInput, tau_prev: &Wheels, y: &Wheels) -> UpdateOutcome {
        self.update_gated(x_prev, tau_prev, y, None)
    }
    /// [`update`](Self::update) with an innovation gate: when
    /// `iᵀ (S + C)⁻¹ i` (`S` the innovation covariance, `P_yy` for the UKF;
    /// `C` the gate's extra covariance) exceeds the gate's threshold, the
    /// measurement is rejected.
    fn update_gated(
        &mut self,
        x_prev: &NetInput,
        tau_prev: &Wheels,
        y: &Wheels,
        gate: Option<Gate>,
    ) -> UpdateOutcome;
    /// Adds `r` (symmetric PSD) to `R_ε` for the next update only: a
    /// measurement less certain than the model assumes (a sample off its
    /// period, see [`SafetyConfig::timing_noise`](crate::SafetyConfig::timing_noise)).
    /// A non-finite `r` is ignored.
    fn add_noise_once(&mut self, r: &Mat2);
    /// The normalised innovation squared of the last update attempt,
    /// `iᵀ (S + C)⁻¹ i` with the gate's `C` (0 without a gate); `None`
    /// before the first.
    fn last_nis(&self) -> Option<f64>;
    /// The smallest pivot `min_j L_jj²` of the last Cholesky factorisation of
    /// `P` (UKF; `None` for estimators that do not factorise `P`).
    fn min_pivot(&self) -> Option<f64> {
        None
    }
    /// How many times `P` had to be repaired (diagonal loading after a
    /// failed factorisation, or reset after becoming non-finite).
    fn covariance_repairs(&self) -> u64 {
        0
    }
    /// Multiplies `P` by `factor` (≥ 1): the relearning step after a run of
    /// rejected measurements.
    fn inflate(&mut self, factor: f64);
    /// Keeps `P` within bounds: if its largest diagonal entry exceeds
    /// `ceiling`, `P` is scaled down as a whole (which keeps it PSD); diagonal
    /// entries below `floor` are raised to it (adding a PSD diagonal). Returns
    /// whether anything changed.
    fn bound_covariance(&mut self, floor: f64, ceiling: f64) -> bool;
    /// A step without measurement: `ẑ_{k+1} = ẑ_k`, `P_{k+1} = P_k + Q_ρ`.
    fn predict_only(&mut self);
    /// The moments of `p(y_{k+1} | Iᵏ)` at input `x_k` for the weight
    /// `Q₄ = diag(q4)` (Lemma III.2 / Definition III.9 for the EKF, Lemma
    /// III.4 / (26) for the UKF).
    fn moments(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments;
    /// The current prediction `ẑ_{k+1}`.
    fn estimate(&self) -> &ParamVec<N>;
    /// Its covariance `P_{k+1}`.
    fn covariance(&self) -> &ParamCov<N>;
    /// Replaces `(ẑ, P)` (the line test of Section IV-B resets them). `P`
    /// is a covariance, so symmetric: its lower triangle is taken, and the
    /// strict upper one is replaced by its mirror (the filters keep `P`
    /// exactly symmetric and rely on it).
    fn reset(&mut self, z: &ParamVec<N>, p: &ParamCov<N>);
    /// The noise settings.
    fn config(&self) -> &EstimatorConfig;
}

/// What both predictors hold and do alike: the noise settings, `(ẑ, P)`
/// and the last NIS, with the filter-independent steps of
/// [`ParameterEstimator`]. Each predictor keeps its own network cache and
/// invalidates it whenever `(ẑ, P)` change here (the methods that may leave
/// them unchanged say whether they did).
#[derive(Debug, Clone)]
pub(crate) struct FilterState<const N: usize> {
    pub(crate) config: EstimatorConfig,
    pub(crate) z: ParamVec<N>,
    pub(crate) p: ParamCov<N>,
    pub(crate) last_nis: Option<f64>,
    /// Measurement noise added to `R_ε` for the next update only
    /// ([`ParameterEstimator::add_noise_once`]).
    pub(crate) extra_noise: Option<Mat2>,
}

impl<const N: usize> FilterState<N> {
    /// `ẑ₀ = z0`, `P₀ = config.p0 · I`, after [`EstimatorConfig::validate`]
    /// and [`check_initial_estimate`].
    pub(crate) fn new(config: EstimatorConfig, z0: ParamVec<N>) -> Result<Self, RangeError> {
        config.validate()?;
        check_initial_estimate(&z0)?;
        Ok(Self {
            config,
            z: z0,
            p: config.initial_covariance(),
            last_nis: None,
            extra_noise: None,
        })
    }

    /// Adds `R_ε = r_eps · I₂` to the innovation covariance `s`, and the
    /// one-update extra noise if any (consumed).
    pub(crate) fn add_measurement_noise(&mut self, s: &mut Mat2) {
        s[(0, 0)] += self.config.r_eps;
        s[(1, 1)] += self.config.r_eps;
        if let Some(e) = self.extra_noise.take() {
            *s += e;
        }
    }

    /// The time update without measurement: `P ← sym(P) + Q_ρ`.
    pub(crate) fn predict(&mut self) {
        symmetrise_add(&mut self.p, self.config.q_rho);
    }

    /// The measurement update from the innovation `i`, its covariance `s`
    /// (with `R_ε`) and the cross covariance `c = P_zy`: the gate test
    /// (recorded in `last_nis`), then `K = c s⁻¹` and `ẑ ← ẑ + K i`, with
    /// `update_p(P, K, q_rho)` forming the filter's `P_{k+1}`. A gated or
    /// refused measurement leaves `ẑ` and takes the time update only.
    #[inline(always)]
    pub(crate) fn correct(
        &mut self,
        innovation: Vec2,
        s: &Mat2,
        cross: &SMatrix<f64, N, 2>,
        gate: Option<Gate>,
        update_p: impl FnOnce(&mut ParamCov<N>, &SMatrix<f64, N, 2>, f64),
    ) -> UpdateOutcome {
        let (nis_value, rejected, s_inv) = gate_test(&innovation, s, gate);
        self.last_nis = nis_value;
        let mut used = innovation;
        if rejected {
            match (gate, nis_value) {
                (Some(g), Some(v)) if v <= g.clip * g.threshold => {
                    used = innovation * sqrt(g.threshold / v);
                }
                _ => {
                    self.predict();
                    return UpdateOutcome::Gated(innovation);
                }
            }
        }
        // Without a gate, the test inverted `s` itself: the same inverse.
        let s_inv = if gate.is_none() {
            s_inv
        } else {
            spd_inverse2(s)
        };
        match s_inv.map(|si| cross * si) {
            Some(k) if all_finite(&k) && all_finite(&used) => {
                self.z += k * used;
                update_p(&mut self.p, &k, self.config.q_rho);
                if rejected {
                    UpdateOutcome::Clipped(innovation)
                } else {
                    UpdateOutcome::Ran(innovation)
                }
            }
            _ => {
                self.predict();
                UpdateOutcome::Refused
            }
        }
    }

    /// See [`ParameterEstimator::reset`]: `P` is taken as symmetric, its
    /// strict upper triangle replaced by the mirror of the lower one, so that
    /// `P` is exactly symmetric from here on, as every update keeps it.
    pub(crate) fn reset(&mut self, z: &ParamVec<N>, p: &ParamCov<N>) {
        self.z = *z;
        self.p = *p;
        mirror_lower(&mut self.p);
    }

    /// See [`ParameterEstimator::inflate`]; whether `P` changed.
    pub(crate) fn inflate(&mut self, factor: f64) -> bool {
        let inflate = factor.is_finite() && factor > 1.0;
        if inflate {
            self.p *= factor;
        }
        inflate
    }

    /// See [`ParameterEstimator::bound_covariance`], with `P₀` as the
    /// fallback for a non-finite `P`.
    #[inline(always)]
    pub(crate) fn bound_covariance(&mut self, floor: f64, ceiling: f64) -> bool {
        let config = self.config;
        bound_cov(&mut self.p, floor, ceiling, || config.initial_covariance())
    }
}

/// Checks an initial estimate `ẑ₀` (key `z0`): every entry finite, and the
/// gain parameters `ĝ₁, ĝ₂` (the last two entries) not both zero. A zero
/// `ĝ` makes `Ĝ = 0`: the law's torque is then zero, the Jacobian of the
/// output in `ĝ` is the torque (zero), so `ĝ` never learns and the law stays
/// inert for good (e.g. `ParamVec::zeros()`).
pub fn check_initial_estimate<const N: usize>(z0: &ParamVec<N>) -> Result<(), RangeError> {
    if let Some(v) = z0.iter().find(|v| !v.is_finite()) {
        return Err(RangeError::keyed("z0", "z_0", *v, "finite entries"));
    }
    if N >= 2 && z0[N - 2] == 0.0 && z0[N - 1] == 0.0 {
        return Err(RangeError::keyed(
            "z0",
            "z_0 gain entries (g_1, g_2)",
            0.0,
            "not both zero: a zero z_0 gain makes G = 0 and the law inert (zero torque, nothing learned)",
        ));
    }
    Ok(())
}

/// See [`ParameterEstimator::bound_covariance`]. A non-finite `P` is
/// replaced by `fallback()` (built only then: it is `N²` stores).
pub(crate) fn bound_cov<const N: usize>(
    p: &mut ParamCov<N>,
    floor: f64,
    ceiling: f64,
    fallback: impl FnOnce() -> ParamCov<N>,
) -> bool {
    // A non-finite entry cannot appear off the diagonal alone: every update
    // is refused unless its gain is finite, so checking the diagonal suffices
    // (and keeps this O(N) per step).
    //
    // The extremes over four interleaved accumulators rather than one chain
    // of `max`/`min`: both are exact and, on finite values, associative and
    // commutative, so any order gives the same numbers (the finiteness test
    // is one sum: finite iff the sum of `d · 0` is 0, NaN otherwise).
    let mut max_d = [f64::NEG_INFINITY; 4];
    let mut min_d = [f64::INFINITY; 4];
    let mut nan = [0.0f64; 4];
    let s = p.as_slice();
    let mut lanes = |i: usize, lane: usize| {
        let d = s[i * (N + 1)];
        nan[lane] += d * 0.0;
        max_d[lane] = max_d[lane].max(d);
        min_d[lane] = min_d[lane].min(d);
    };
    for block in 0..N / 4 {
        for lane in 0..4 {
            lanes(4 * block + lane, lane);
        }
    }
    for i in N / 4 * 4..N {
        lanes(i, i % 4);
    }
    if nan.iter().sum::<f64>() != 0.0 {
        *p = fallback();
        return true;
    }
    let max_d = max_d[0].max(max_d[1]).max(max_d[2].max(max_d[3]));
    let mut min_d = min_d[0].min(min_d[1]).min(min_d[2].min(min_d[3]));
    let mut changed = false;
    if max_d > ceiling && ceiling > 0.0 {
        *p *= ceiling / max_d;
        changed = true;
        min_d *= ceiling / max_d;
    }
    if min_d < floor {
        for i in 0..N {
            if p[(i, i)] < floor {
                p[(i, i)] = floor;
            }
        }
        changed = true;
    }
    changed
}

/// The gate test of [`ParameterEstimator::update_gated`]: the normalised
/// innovation squared against `S` (or `S + C` under a gate), whether the
/// gate rejects the measurement, and the inverse the test used (of `S`
/// without a gate, of `S + C` with one).
#[inline(always)]
pub(crate) fn gate_test(
    innovation: &Vec2,
    s: &nalgebra::Matrix2<f64>,
    gate: Option<Gate>,
) -> (Option<f64>, bool, Option<nalgebra::Matrix2<f64>>) {
    match gate {
        None => {
            let si = spd_inverse2(s);
            (si.map(|si| nis(innovation, &si)), false, si)
        }
        Some(g) => {
            let si = spd_inverse2(&(s + g.extra));
            let v = si.map(|si| nis(innovation, &si));
            (v, v.is_some_and(|x| x > g.threshold), si)
        }
    }
}

/// The normalised innovation squared `iᵀ S⁻¹ i`.
pub(crate) fn nis(i: &Vec2, s_inv: &nalgebra::Matrix2<f64>) -> f64 {
    i.dot(&(s_inv * i))
}

/// Makes `P` exactly symmetric and adds `Q_ρ = q · I`.
pub(crate) fn symmetrise_add<const N: usize>(p: &mut ParamCov<N>, q: f64) {
    for i in 0..N {
        for j in 0..i {
            let v = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
        p[(i, i)] += q;
    }
}

/// `P ← P − K Cᵀ + Q_ρ` for a gain `K = C S⁻¹` and cross covariance `C`
/// (`N × 2`; the EKF's `P∇ᵀ`, the UKF's `P_zy`), kept exactly symmetric.
///
/// `K Cᵀ = C S⁻¹ Cᵀ` is symmetric, so the update keeps `P` symmetric in
/// exact arithmetic; in floating point the two triangles of `P − K Cᵀ`
/// differ by rounding. Every entry on and below the diagonal is
/// `p_ij − (k_i0 c_j0 + k_i1 c_j1)` (`i ≥ j`, as nalgebra's product forms
/// it; `+ q` on the diagonal), and every entry above it the value of its
/// mirror image, `p_ij − (k_j0 c_i0 + k_j1 c_i1)` (`i < j`; `p_ij = p_ji`
/// since `P` is exactly symmetric on entry). Both parts of a column are
/// contiguous (one pass over `P`, vectorised). Until issue 31 the lower
/// triangle was formed and then copied to the upper one: the same bits,
/// tested. `PLUS_ZERO` adds `+ 0` to every off-diagonal entry, the UKF's
/// form since issue 19 (it turns a `−0` into `+0`; the EKF's form has no
/// such term), so that each filter keeps its bits.
#[inline(always)]
pub(crate) fn symmetric_downdate<const N: usize, const PLUS_ZERO: bool>(
    p: &mut ParamCov<N>,
    k: &SMatrix<f64, N, 2>,
    c: &SMatrix<f64, N, 2>,
    q: f64,
) {
    let zero = |v: f64| if PLUS_ZERO { v + 0.0 } else { v };
    let (k0, k1) = k.as_slice().split_at(N);
    let (c0, c1) = c.as_slice().split_at(N);
    let s = p.as_mut_slice();
    for j in 0..N {
        let (upper, lower) = s[j * N..(j + 1) * N].split_at_mut(j);
        // Rows i < j: entry (j, i) of the lower triangle.
        let (a, b) = (k0[j], k1[j]);
        for ((v, &y0), &y1) in upper.iter_mut().zip(&c0[..j]).zip(&c1[..j]) {
            *v = zero(*v - (a * y0 + b * y1));
        }
        // Rows i ≥ j.
        let (a, b) = (c0[j], c1[j]);
        lower[0] = lower[0] - (k0[j] * a + k1[j] * b) + q;
        for ((v, &x0), &x1) in lower[1..].iter_mut().zip(&k0[j + 1..]).zip(&k1[j + 1..]) {
            *v = zero(*v - (x0 * a + x1 * b));
        }
    }
}

/// Copies the strict lower triangle of the column-major `N × N` matrix `p`
/// to its upper one, on 2 × 2 blocks (two contiguous entries of two
/// columns are read and written transposed) and the diagonal blocks'
/// single entries.
#[inline]
pub(crate) fn mirror_lower<const N: usize>(p: &mut ParamCov<N>) {
    let n = N;
    let s = p.as_mut_slice();
    let mut j = 0;
    while j + 1 < n {
        // The diagonal block's one off-diagonal entry.
        s[(j + 1) * n + j] = s[j * n + j + 1];
        let mut i = j + 2;
        while i + 1 < n {
            let (a, b) = (s[j * n + i], s[j * n + i + 1]);
            let (c, d) = (s[(j + 1) * n + i], s[(j + 1) * n + i + 1]);
            s[i * n + j] = a;
            s[i * n + j + 1] = c;
            s[(i + 1) * n + j] = b;
            s[(i + 1) * n + j + 1] = d;
            i += 2;
        }
        if i < n {
            s[i * n + j] = s[j * n + i];
            s[i * n + j + 1] = s[(j + 1) * n + i];
        }
        j += 2;
    }
}

/// Inverse of a 2 × 2 symmetric positive-definite matrix, or `None`.
pub(crate) fn spd_inverse2(s: &nalgebra::Matrix2<f64>) -> Option<nalgebra::Matrix2<f64>> {
    let a = s[(0, 0)];
    let d = s[(1, 1)];
    let c = 0.5 * (s[(0, 1)] + s[(1, 0)]);
    let det = a * d - c * c;
    if !(a > 0.0 && d > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    Some(nalgebra::Matrix2::new(d / det, -c / det, -c / det, a / det))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Issue 19's bound: one chain of `max`/`min`, returning at the first
    /// non-finite diagonal entry.
    fn bound_cov_chain<const N: usize>(p: &mut ParamCov<N>, floor: f64, ceiling: f64) -> bool {
        let mut max_d = f64::NEG_INFINITY;
        let mut min_d = f64::INFINITY;
        for i in 0..N {
            let d = p[(i, i)];
            if !d.is_finite() {
                *p = ParamCov::<N>::identity() * 0.5;
                return true;
            }
            max_d = max_d.max(d);
            min_d = min_d.min(d);
        }
        let mut changed = false;
        if max_d > ceiling && ceiling > 0.0 {
            *p *= ceiling / max_d;
            changed = true;
            min_d *= ceiling / max_d;
        }
        if min_d < floor {
            for i in 0..N {
                if p[(i, i)] < floor {
                    p[(i, i)] = floor;
                }
            }
            changed = true;
        }
        changed
    }

    proptest! {
        /// The interleaved extremes give the chain's result bit for bit,
        /// with a non-finite entry (NaN, ±∞) anywhere on the diagonal or none.
        #[test]
        fn bound_cov_is_the_chain(diag in proptest::collection::vec(1e-12f64..10.0, 27),
                                  bad in 0usize..40, kind in 0usize..3,
                                  floor in 0.0f64..1e-3, ceiling in -1.0f64..8.0) {
            let mut p = ParamCov::<27>::from_fn(|i, j| if i == j { diag[i] } else { 1e-3 * (i + j) as f64 });
            if bad < 27 {
                p[(bad, bad)] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][kind];
            }
            let mut a = p;
            let mut b = p;
            let ca = bound_cov(&mut a, floor, ceiling, || ParamCov::<27>::identity() * 0.5);
            let cb = bound_cov_chain(&mut b, floor, ceiling);
            prop_assert_eq!(ca, cb);
            for (x, y) in a.iter().zip(b.iter()) {
                prop_assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }

    /// The AVX2 copies of both estimators' update and moments
    /// ([`crate::simd`]) give the portable copies' results bit for bit,
    /// along 400 steps of inputs, torques and noisy measurements of a random
    /// network, in the controller's order (the moments at `x_k`, then the
    /// update at `x_k` with the next measurement: the cache hit), with and
    /// without the gate.
    #[cfg(all(feature = "std", target_arch = "x86_64"))]
    #[test]
    #[allow(unsafe_code)]
    fn avx2_copies_compute_the_same_bits() {
        use crate::mlp::Mlp5;
        use rand::SeedableRng;
        if !std::is_x86_feature_detected!("avx2") {
            eprintln!("this CPU has no AVX2: there is no second copy to compare");
            return;
        }
        fn bits<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> [u64; 729] {
            let mut out = [0; 729];
            for (o, v) in out.iter_mut().zip(m.iter()) {
                *o = v.to_bits();
            }
            out
        }
        fn same_moments(a: &PredictiveMoments, b: &PredictiveMoments) {
            assert_eq!(bits(&a.f_hat), bits(&b.f_hat));
            assert_eq!(bits(&a.g_hat), bits(&b.g_hat));
            assert_eq!(bits(&a.n_gg), bits(&b.n_gg));
            assert_eq!(bits(&a.n_gf), bits(&b.n_gf));
            assert_eq!(a.exact, b.exact);
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2026);
        let z_true = ParamVec::<27>::from_fn(|_, _| rng.random_range(-1.5..1.5));
        let z0 = ParamVec::<27>::from_fn(|i, _| z_true[i] + rng.random_range(-0.5..0.5));
        let config = EstimatorConfig::default();
        let mut ekf = EkfPredictor::<5, 27>::new(config, z0).unwrap();
        let mut ekf_avx = ekf.clone();
        let mut ukf = UkfPredictor::<5, 27>::new(config, UkfParams::SIMULATION, z0).unwrap();
        let mut ukf_avx = ukf.clone();
        let q4 = Vec2::new(0.3, 0.7);
        let mut x = NetInput::new(0.0, 0.0, 1.0);
        for k in 0..400 {
            let ma = ekf.moments_body(&x, &q4);
            let mb = unsafe { ekf_avx.moments_avx2(&x, &q4) };
            same_moments(&ma, &mb);
            let ma = ukf.moments_body(&x, &q4);
            let mb = unsafe { ukf_avx.moments_avx2(&x, &q4) };
            same_moments(&ma, &mb);
            let tau = Wheels::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
            let y = Mlp5::h(&z_true, &x, &tau)
                + Wheels::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01));
            let gate = (k % 3 == 0).then_some(Gate {
                threshold: 6.0,
                extra: Mat2::identity() * 1e-4,
                clip: 4.0,
            });
            assert_eq!(ekf.update_body(&x, &tau, &y, gate), unsafe {
                ekf_avx.update_avx2(&x, &tau, &y, gate)
            });
            assert_eq!(ukf.update_body(&x, &tau, &y, gate), unsafe {
                ukf_avx.update_avx2(&x, &tau, &y, gate)
            });
            for (a, b) in [
                (ekf.estimate(), ekf_avx.estimate()),
                (ukf.estimate(), ukf_avx.estimate()),
            ] {
                assert_eq!(bits(a), bits(b), "z at step {k}");
            }
            for (a, b) in [
                (ekf.covariance(), ekf_avx.covariance()),
                (ukf.covariance(), ukf_avx.covariance()),
            ] {
                assert_eq!(bits(a), bits(b), "P at step {k}");
            }
            let nu = Wheels::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
            x = NetInput::new(nu[0], nu[1], 1.0);
        }
    }

    proptest! {
        /// The one-pass downdate is the lower triangle mirrored, bit for
        /// bit, for an exactly symmetric `P`, in both filters' forms (odd
        /// and even sizes).
        #[test]
        fn one_pass_downdate_is_the_mirrored_lower_triangle(
            v in proptest::collection::vec(-1.0f64..1.0, 27 * 27 + 4 * 27),
            q in 0.0f64..1e-6) {
            fn check<const N: usize, const PLUS_ZERO: bool>(v: &[f64], q: f64) -> Result<(), TestCaseError> {
                let b = ParamCov::<N>::from_column_slice(&v[..N * N]);
                let p0 = b * b.transpose() + ParamCov::<N>::identity();
                let k = SMatrix::<f64, N, 2>::from_column_slice(&v[N * N..N * N + 2 * N]);
                let c = SMatrix::<f64, N, 2>::from_column_slice(&v[N * N + 2 * N..N * N + 4 * N]);
                let mut a = p0;
                symmetric_downdate::<N, PLUS_ZERO>(&mut a, &k, &c, q);
                // Issue 19's forms: the lower triangle, then the mirror.
                let mut r = p0;
                for j in 0..N {
                    for i in j..N {
                        let d = k[(i, 0)] * c[(j, 0)] + k[(i, 1)] * c[(j, 1)];
                        r[(i, j)] = if i == j {
                            r[(i, j)] - d + q
                        } else if PLUS_ZERO {
                            r[(i, j)] - d + 0.0
                        } else {
                            r[(i, j)] - d
                        };
                    }
                }
                mirror_lower(&mut r);
                for (x, y) in a.iter().zip(r.iter()) {
                    prop_assert_eq!(x.to_bits(), y.to_bits());
                }
                Ok(())
            }
            check::<27, false>(&v, q)?;
            check::<27, true>(&v, q)?;
            check::<12, false>(&v, q)?;
            check::<7, true>(&v, q)?;
        }
    }
}
