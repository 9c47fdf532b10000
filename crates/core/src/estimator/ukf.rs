//! The UKF parameter predictor, Algorithm III.2, and the moments of the
//! UT-based law (Lemma III.4, (26)).

use super::{
    symmetrise_add, EstimatorConfig, FilterState, Gate, ParameterEstimator, UpdateOutcome,
};
use crate::error::{check, RangeError};
use crate::law::PredictiveMoments;
use crate::math::{all_finite, sqrt, Jacobian, Mat2, NetInput, ParamCov, ParamVec, Vec2, Wheels};
use crate::mlp::Mlp;
use nalgebra::{Cholesky, SMatrix};

/// The lower Cholesky factor of `p` into `l` (strict upper triangle zeroed);
/// `false` if `p` is not numerically positive definite. The hand-written
/// factorisation ([`crate::math::cholesky_lower`]) works in place, without
/// the copies of `P` that `nalgebra::Cholesky` makes, and measured faster on
/// the filter's own covariances (1.47 vs 1.61 µs at N = 27).
#[inline(always)]
fn factorise<const N: usize>(p: &ParamCov<N>, l: &mut ParamCov<N>) -> bool {
    crate::math::cholesky_lower(p, l)
}

/// The scaling parameters `(α, β, κ)` of the scaled unscented transform.
///
/// The range of `κ` depends on the state dimension `N`, so
/// [`validate`](Self::validate) takes it as an argument; the error's key is
/// the field name.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct UkfParams {
    /// `α`: spread of the sigma points. Range: `alpha > 0`, finite.
    pub alpha: f64,
    /// `β`: prior knowledge of the distribution (2 is optimal for Gaussians).
    /// Range: `beta >= 0`, finite.
    pub beta: f64,
    /// `κ`: secondary scaling. Range: `N + kappa > 0` (`N` the state
    /// dimension, `5L + 2` for the MLP), finite.
    pub kappa: f64,
}

impl UkfParams {
    /// Section IV-A (simulation): `α = 1`, `β = 2`, `κ = 0`.
    pub const SIMULATION: Self = Self {
        alpha: 1.0,
        beta: 2.0,
        kappa: 0.0,
    };

    /// Section IV-B (experiment): `α = 10⁻³`, `β = 2`, `κ = 3 − N`.
    #[must_use]
    pub fn experiment(n: usize) -> Self {
        Self {
            alpha: 1e-3,
            beta: 2.0,
            kappa: 3.0 - n as f64,
        }
    }

    /// Validated constructor for a state of dimension `n`: `α > 0`, `β ≥ 0`,
    /// `n + κ > 0` (so that `N + λ = α²(N + κ) > 0`).
    /// See [`validate`](Self::validate).
    pub fn new(alpha: f64, beta: f64, kappa: f64, n: usize) -> Result<Self, RangeError> {
        let p = Self { alpha, beta, kappa };
        p.validate(n)?;
        Ok(p)
    }

    /// Checks the parameters for a state of dimension `n`, in field order:
    /// `alpha > 0`, `beta >= 0`, `n + kappa > 0`, all finite (keys `alpha`,
    /// `beta`, `kappa`).
    pub fn validate(&self, n: usize) -> Result<(), RangeError> {
        let Self { alpha, beta, kappa } = *self;
        check(alpha > 0.0, "alpha", "alpha", alpha, "> 0")?;
        check(beta >= 0.0, "beta", "beta", beta, ">= 0")?;
        check(n as f64 + kappa > 0.0, "kappa", "kappa", kappa, "> -N")?;
        Ok(())
    }

    /// The weights for dimension `n`.
    #[must_use]
    pub fn weights(&self, n: usize) -> UkfWeights {
        let nf = n as f64;
        let lambda = self.alpha * self.alpha * (nf + self.kappa) - nf;
        let wm0 = lambda / (nf + lambda);
        UkfWeights {
            lambda,
            gamma: sqrt(nf + lambda),
            wm0,
            wc0: wm0 + 1.0 - self.alpha * self.alpha + self.beta,
            wi: 1.0 / (2.0 * (nf + lambda)),
        }
    }
}

/// The weights of Algorithm III.2: `λ = α²(N + κ) − N`, `γ = √(N + λ)`,
/// `W_m0 = λ/(N + λ)`, `W_c0 = W_m0 + 1 − α² + β`,
/// `W_mi = W_ci = 1/(2(N + λ))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UkfWeights {
    /// `λ`.
    pub lambda: f64,
    /// `γ`.
    pub gamma: f64,
    /// `W_m0`.
    pub wm0: f64,
    /// `W_c0`.
    pub wc0: f64,
    /// `W_mi = W_ci`, `i ≥ 1`.
    pub wi: f64,
}

/// The sigma points of `(ẑ, P)` evaluated at one input `x`: the Cholesky
/// factor `√P` (lower) and `f̃` at the centre and at `ẑ ± γ √P_j`.
#[derive(Debug, Clone)]
struct SigmaCache<const N: usize> {
    valid: bool,
    x: NetInput,
    sqrt_p: ParamCov<N>,
    f0: Vec2,
    f_plus: Jacobian<N>,
    f_minus: Jacobian<N>,
}

impl<const N: usize> SigmaCache<N> {
    fn empty() -> Self {
        Self {
            valid: false,
            x: NetInput::zeros(),
            sqrt_p: ParamCov::<N>::zeros(),
            f0: Vec2::zeros(),
            f_plus: Jacobian::<N>::zeros(),
            f_minus: Jacobian::<N>::zeros(),
        }
    }
}

/// Algorithm III.2, the UKF in prediction mode (measurement update first,
/// then the time update advanced one step):
///
/// ```text
/// 𝒵 = [ẑ_k, ẑ_k + γ√P_k, ẑ_k − γ√P_k]
/// 𝕐_i = f̃(x_{k−1}, ℛ_i) + G̃(𝒢_i) τ_{k−1},   ŷ_k = Σ W_mi 𝕐_i          (21)
/// P_yy = Σ W_ci (𝕐_i − ŷ)(𝕐_i − ŷ)ᵀ + R_ε,  P_zy = Σ W_ci (𝒵_i − ẑ)(𝕐_i − ŷ)ᵀ
/// K = P_zy P_yy⁻¹,  ẑ_{k+1} = ẑ_k + K (y_k − ŷ_k),  P_{k+1} = P_k − K P_yy Kᵀ + Q_ρ
/// ```
///
/// # Numerical form
/// The sums are evaluated in centred-difference form, algebraically
/// identical to the above: with `d_i = 𝕐_i − 𝕐_0` and `δ = Σ_{i≥1} W_i d_i`,
/// `ŷ = 𝕐_0 + δ`, `P_yy = Σ_{i≥1} W_i d_i d_iᵀ + (β − α²) δδᵀ + R_ε` and
/// `P_zy = W γ Σ_j √P_j (d_j⁺ − d_j⁻)ᵀ`. The large, cancelling centre weights
/// of small `α` (`W_m0 ≈ −9·10⁶` at `α = 10⁻³`, `κ = 3 − N`) never multiply a
/// value directly, and `P_yy` is positive semi-definite by construction
/// whenever `β ≥ α²`; `P_{k+1}` is then the Schur complement of a PSD joint
/// covariance, symmetrised after each update.
///
/// # Reference
/// Bugeja & Fabri, Algorithm III.2; Wan & van der Merwe, "The unscented
/// Kalman filter" (2001), for the scaled UT.
#[derive(Debug, Clone)]
pub struct UkfPredictor<const L: usize, const N: usize> {
    state: FilterState<N>,
    params: UkfParams,
    weights: UkfWeights,
    cache: SigmaCache<N>,
    repairs: u64,
}

impl<const L: usize, const N: usize> UkfPredictor<L, N> {
    /// A predictor starting from `ẑ₀ = z0`, `P₀ = config.p0 · I`.
    ///
    /// # Errors
    /// The first bad setting: [`EstimatorConfig::validate`],
    /// [`UkfParams::validate`] for dimension `N`, then `z0`
    /// ([`check_initial_estimate`](super::check_initial_estimate), key `z0`:
    /// finite, and a gain part `ĝ` not zero).
    pub fn new(
        config: EstimatorConfig,
        params: UkfParams,
        z0: ParamVec<N>,
    ) -> Result<Self, RangeError> {
        config.validate()?;
        params.validate(N)?;
        Ok(Self {
            state: FilterState::new(config, z0)?,
            params,
            weights: params.weights(N),
            cache: SigmaCache::empty(),
            repairs: 0,
        })
    }

    /// The UT weights in use.
    #[must_use]
    pub fn weights(&self) -> &UkfWeights {
        &self.weights
    }

    /// The scaling parameters.
    #[must_use]
    pub fn params(&self) -> &UkfParams {
        &self.params
    }

    /// Makes the sigma cache valid for input `x`; `false` if `P` could not
    /// be factorised.
    ///
    /// The `2N` network evaluations share work: with `u_i = ŝ_iᵀx` and
    /// `E_i = e^{−u_i}` at the centre, the sigma point `ẑ ± γ√P_j` has
    /// pre-activations `u_i ± δ_ij`, `δ_ij = γ (√P_j)[ŝ_i]ᵀ x`, so both of its
    /// activations need the single exponential `e^{δ_ij}`:
    /// `φ_i^± = 1 / (1 + E_i e^{∓δ_ij})`. Since `√P` is lower triangular,
    /// `δ_ij = 0` exactly for the neurons whose rows precede column `j`, and
    /// for the two `g` columns; those give `e^0 = 1` exactly and `φ_i`
    /// unchanged (95 nontrivial exponentials at `L = 5` besides the
    /// centre's 5; all are [`crate::vexp::exp`], the vectorised batch form
    /// over the directions where `δ_ij` can be nonzero). (Should
    /// a product overflow, the sigmoid is evaluated directly.) The pass is
    /// laid out over the sigma directions (structure of arrays) so that the
    /// divisions and sums vectorise; every `f̃` value is the per-point
    /// evaluation's, bit for bit.
    #[inline(always)]
    fn prepare(&mut self, x: &NetInput) -> bool {
        if self.cache.valid && self.cache.x == *x {
            return true;
        }
        self.cache.valid = false;
        if !factorise(&self.state.p, &mut self.cache.sqrt_p) && !self.repair() {
            return false;
        }
        let gamma = self.weights.gamma;
        let z = &self.state.z;
        let mut u = [0.0; L];
        let mut e = [0.0; L];
        let mut phi = [0.0; L];
        let mut f0 = Vec2::zeros();
        for i in 0..L {
            let s = Mlp::<L, N>::s_index(i);
            u[i] = z[s] * x[0] + z[s + 1] * x[1] + z[s + 2] * x[2];
            e[i] = crate::vexp::exp(-u[i]);
            phi[i] = 1.0 / (1.0 + e[i]);
            f0[0] += phi[i] * z[Mlp::<L, N>::w_index(0, i)];
            f0[1] += phi[i] * z[Mlp::<L, N>::w_index(1, i)];
        }
        // Structure of arrays over the sigma directions j, so that the
        // divisions and sums below run on all directions at once (SIMD):
        // per neuron i, du[j] = δ_ij and dw[o][j] = γ (√P_j)[ŵ_{o,i}]
        // (formed per neuron: no zeroed 3 kB arrays for all of them).
        let c = &mut self.cache;
        let sp = c.sqrt_p.as_slice();
        // Per neuron, in order (each sum over i keeps the order of the
        // per-point evaluation): e^{δ_ij} for all directions at once (the
        // vectorised exp; it gives exactly 1 where δ_ij = ±0, so that
        // φ_i^± = φ_i bit for bit there), then φ_i^± and the sums.
        let (mut fp, mut fm) = ([[0.0; N]; 2], [[0.0; N]; 2]);
        let (mut pp, mut pm) = ([0.0; N], [0.0; N]);
        for i in 0..L {
            let s = Mlp::<L, N>::s_index(i);
            let mut du = [0.0; N];
            let mut dw = [[0.0; N]; 2];
            for (j, col) in sp.chunks_exact(N).enumerate() {
                du[j] = gamma * (col[s] * x[0] + col[s + 1] * x[1] + col[s + 2] * x[2]);
                for (o, dwo) in dw.iter_mut().enumerate() {
                    dwo[j] = gamma * col[Mlp::<L, N>::w_index(o, i)];
                }
            }
            // δ_ij = 0 exactly for j > s + 2 (√P is lower triangular, its
            // rows s..s+3 of those columns are zero): e^0 = 1 there, and
            // the exponentials of the first s + 3 directions in one batch
            // (the same bits as the batch over all N, which gives exactly 1
            // at δ = ±0).
            let nz = s + 3;
            // Only the first nz entries are read.
            let mut ed = du;
            crate::vexp::exp_in_place(&mut ed[..nz]);
            let ei = e[i];
            let mut finite = true;
            for ((a, b), &d) in pp[..nz].iter_mut().zip(pm[..nz].iter_mut()).zip(&ed[..nz]) {
                let (ep, em) = (ei / d, ei * d);
                finite &= ep.is_finite() & em.is_finite();
                *a = 1.0 / (1.0 + ep);
                *b = 1.0 / (1.0 + em);
            }
            // Where δ_ij = 0 the activations are φ_i itself: `1 / (1 + E_i / 1)`
            // and `1 / (1 + E_i · 1)` are `1 / (1 + E_i)` bit for bit, and so
            // is the direct sigmoid of the fallback below, `σ(u_i ± 0)`; no
            // divisions (270 of the 405 of a step at L = 5).
            pp[nz..].fill(phi[i]);
            pm[nz..].fill(phi[i]);
            if !finite {
                for j in 0..nz {
                    let (ep, em) = (ei / ed[j], ei * ed[j]);
                    if !(ep.is_finite() && em.is_finite()) {
                        pp[j] = crate::math::sigmoid(u[i] + du[j]);
                        pm[j] = crate::math::sigmoid(u[i] - du[j]);
                    }
                }
            }
            for (o, dwi) in dw.iter().enumerate() {
                let zw = z[Mlp::<L, N>::w_index(o, i)];
                for j in 0..N {
                    fp[o][j] += pp[j] * (zw + dwi[j]);
                    fm[o][j] += pm[j] * (zw - dwi[j]);
                }
            }
        }
        for j in 0..N {
            c.f_plus[(0, j)] = fp[0][j];
            c.f_plus[(1, j)] = fp[1][j];
            c.f_minus[(0, j)] = fm[0][j];
            c.f_minus[(1, j)] = fm[1][j];
        }
        c.f0 = f0;
        c.x = *x;
        c.valid = all_finite(&c.f_plus) && all_finite(&c.f_minus) && all_finite(&c.f0);
        c.valid
    }

    /// Restores a factorisable `P` after a failed Cholesky factorisation:
    /// `P` is symmetrised and loaded on its diagonal with `δ I`, `δ` starting
    /// at `10⁻¹²` of its mean diagonal and growing tenfold up to twelve
    /// times; a non-finite `P` is replaced by `P₀`. The estimate `ẑ` is kept.
    /// Counted in [`ParameterEstimator::covariance_repairs`].
    fn repair(&mut self) -> bool {
        self.repairs += 1;
        let p = &mut self.state.p;
        if !all_finite(p) {
            *p = self.state.config.initial_covariance();
        }
        symmetrise_add(p, 0.0);
        let mean_diag = (p.trace() / N as f64).abs().max(f64::MIN_POSITIVE);
        let mut delta = 1e-12 * mean_diag;
        for _ in 0..12 {
            for i in 0..N {
                p[(i, i)] += delta;
            }
            if factorise(p, &mut self.cache.sqrt_p) {
                return true;
            }
            delta *= 10.0;
        }
        *p = self.state.config.initial_covariance();
        factorise(p, &mut self.cache.sqrt_p)
    }

    /// Empties the sigma cache (after every change of `(ẑ, P)`).
    fn invalidate(&mut self) {
        self.cache.valid = false;
    }

    /// `G̃(γ √P_j[g])`, the deviation of the gain matrix along sigma direction `j`.
    fn dg(sqrt_p: &ParamCov<N>, gamma: f64, j: usize) -> Mat2 {
        Mlp::<L, N>::g_of(
            gamma * sqrt_p[(Mlp::<L, N>::G1, j)],
            gamma * sqrt_p[(Mlp::<L, N>::G2, j)],
        )
    }
}

/// The bodies of [`ParameterEstimator::update_gated`] and
/// [`ParameterEstimator::moments`], and their copies compiled for AVX2
/// (the same bits; see [`crate::simd`]).
impl<const L: usize, const N: usize> UkfPredictor<L, N> {
    #[inline(always)]
    pub(super) fn update_body(
        &mut self,
        x_prev: &NetInput,
        tau_prev: &Wheels,
        y: &Wheels,
        gate: Option<Gate>,
    ) -> UpdateOutcome {
        if !self.prepare(x_prev) {
            self.predict_only();
            return UpdateOutcome::Refused;
        }
        self.invalidate();
        let c = &self.cache;
        let w = self.weights;
        let g_hat = Mlp::<L, N>::g(&self.state.z);
        let y0 = c.f0 + g_hat * tau_prev;
        // Differences d_j± = 𝕐_j± − 𝕐_0 and their sum / difference.
        let mut delta = Vec2::zeros();
        let mut syy = Mat2::zeros();
        let mut diff = SMatrix::<f64, N, 2>::zeros();
        for j in 0..N {
            let dgt = Self::dg(&c.sqrt_p, w.gamma, j) * tau_prev;
            let dp = c.f_plus.column(j) - c.f0 + dgt;
            let dm = c.f_minus.column(j) - c.f0 - dgt;
            delta += dp + dm;
            syy += dp * dp.transpose() + dm * dm.transpose();
            let dd = dp - dm;
            diff[(j, 0)] = dd[0];
            diff[(j, 1)] = dd[1];
        }
        delta *= w.wi;
        let y_hat = y0 + delta;
        let ab = self.params.beta - self.params.alpha * self.params.alpha;
        let mut pyy = syy * w.wi + delta * delta.transpose() * ab;
        self.state.add_measurement_noise(&mut pyy);
        // P_zy = W γ √P D, with √P lower triangular.
        let scale = w.wi * w.gamma;
        let mut pzy = SMatrix::<f64, N, 2>::zeros();
        for j in 0..N {
            let (d0, d1) = (diff[(j, 0)] * scale, diff[(j, 1)] * scale);
            let col = c.sqrt_p.column(j);
            for r in j..N {
                pzy[(r, 0)] += col[r] * d0;
                pzy[(r, 1)] += col[r] * d1;
            }
        }
        let innovation = y - y_hat;
        self.state.correct(
            innovation,
            &pyy,
            &pzy,
            gate,
            #[inline(always)]
            |p, k, q| super::symmetric_downdate::<N, true>(p, k, &pzy, q),
        )
    }

    /// Lemma III.4 and (26) at `(x_k, ẑ_{k+1}, P_{k+1})`:
    /// `f̂ = Σ W_mi 𝔽_i`, `Ĝ = G̃(ĝ)`, `N_GG = Σ W_ci D_Giᵀ Q₄ D_Gi`,
    /// `n_Gf = Σ W_ci D_Giᵀ Q₄ D_fi`, evaluated in centred-difference form
    /// (`D_G0 = 0` since `G̃` is linear in `g`).
    #[inline(always)]
    pub(super) fn moments_body(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments {
        let g_hat = Mlp::<L, N>::g(&self.state.z);
        if !self.prepare(x) {
            return PredictiveMoments {
                f_hat: Mlp::<L, N>::f(&self.state.z, x),
                g_hat,
                n_gg: Mat2::zeros(),
                n_gf: Vec2::zeros(),
                exact: false,
            };
        }
        let c = &self.cache;
        let w = self.weights;
        let q4m = Mat2::from_diagonal(q4);
        let mut sum_f = Vec2::zeros();
        let mut n_gg = Mat2::zeros();
        let mut n_gf = Vec2::zeros();
        for j in 0..N {
            let fp = c.f_plus.column(j) - c.f0;
            let fm = c.f_minus.column(j) - c.f0;
            sum_f += fp + fm;
            let dg = Self::dg(&c.sqrt_p, w.gamma, j);
            let dgt_q4 = dg.transpose() * q4m;
            n_gg += dgt_q4 * dg;
            n_gf += dgt_q4 * (fp - fm);
        }
        PredictiveMoments {
            f_hat: c.f0 + sum_f * w.wi,
            g_hat,
            n_gg: n_gg * (2.0 * w.wi),
            n_gf: n_gf * w.wi,
            exact: true,
        }
    }

    avx2_copies!();
}

impl<const L: usize, const N: usize> ParameterEstimator<N> for UkfPredictor<L, N> {
    dispatched_estimator_methods!();

    fn min_pivot(&self) -> Option<f64> {
        let l = &self.cache.sqrt_p;
        let m = (0..N)
            .map(|j| l[(j, j)] * l[(j, j)])
            .fold(f64::INFINITY, f64::min);
        (m.is_finite() && m > 0.0).then_some(m)
    }

    fn covariance_repairs(&self) -> u64 {
        self.repairs
    }

    shared_estimator_methods!();
}

/// The scaled unscented transform of `(mean, cov)` through `g`, in the
/// centred-difference form used by [`UkfPredictor`]: returns `(ȳ, P_yy, P_xy)`
/// with `ȳ = Σ W_mi g(𝒳_i)`, `P_yy = Σ W_ci (g(𝒳_i) − ȳ)(…)ᵀ`,
/// `P_xy = Σ W_ci (𝒳_i − x̄)(g(𝒳_i) − ȳ)ᵀ`, the `2N + 1` sigma points being
/// `𝒳 = [x̄, x̄ + γ√P_j, x̄ − γ√P_j]` with `√P` the lower Cholesky factor.
/// `None` if `cov` is not positive definite.
pub fn unscented_transform<const N: usize, const M: usize>(
    mean: &SMatrix<f64, N, 1>,
    cov: &SMatrix<f64, N, N>,
    params: &UkfParams,
    g: impl Fn(&SMatrix<f64, N, 1>) -> SMatrix<f64, M, 1>,
) -> Option<(SMatrix<f64, M, 1>, SMatrix<f64, M, M>, SMatrix<f64, N, M>)> {
    let w = params.weights(N);
    let sqrt_p = Cholesky::new(*cov)?.unpack();
    let y0 = g(mean);
    let mut delta = SMatrix::<f64, M, 1>::zeros();
    let mut syy = SMatrix::<f64, M, M>::zeros();
    let mut pxy = SMatrix::<f64, N, M>::zeros();
    for j in 0..N {
        let col = sqrt_p.column(j) * w.gamma;
        let dp = g(&(mean + col)) - y0;
        let dm = g(&(mean - col)) - y0;
        delta += dp + dm;
        syy += dp * dp.transpose() + dm * dm.transpose();
        pxy += col * (dp - dm).transpose();
    }
    delta *= w.wi;
    let pyy = syy * w.wi + delta * delta.transpose() * (params.beta - params.alpha * params.alpha);
    Some((y0 + delta, pyy, pxy * w.wi))
}
