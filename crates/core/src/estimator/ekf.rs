//! The EKF parameter predictor, Algorithm III.1, and the moments of the
//! EKF-based law (Lemma III.2, Definition III.9).

use super::{EstimatorConfig, FilterState, Gate, ParameterEstimator, UpdateOutcome};
use crate::error::RangeError;
use crate::law::PredictiveMoments;
use crate::math::{Jacobian, Mat2, NetInput, ParamCov, ParamVec, Vec2, Wheels};
use crate::mlp::Mlp;
use nalgebra::SMatrix;

/// Algorithm III.1, the EKF in prediction mode:
///
/// ```text
/// ∇_h,k = [∇_f,k  ∇_Γ,k]                         (15), at (x_{k−1}, τ_{k−1}, ẑ_k)
/// K_k   = P_k ∇_hᵀ (∇_h P_k ∇_hᵀ + R_ε)⁻¹
/// i_k   = y_k − h(x_{k−1}, τ_{k−1}, ẑ_k)
/// ẑ_{k+1} = ẑ_k + K_k i_k
/// P_{k+1} = P_k − K_k ∇_h P_k + Q_ρ                (16)
/// ```
///
/// `P_{k+1}` is formed as `P − (P∇ᵀ) S⁻¹ (P∇ᵀ)ᵀ`, which equals (16) and is
/// symmetric by construction; each entry above the diagonal is formed as
/// the value of its mirror image below it, so it is exactly symmetric in
/// floating point too (see `symmetric_downdate`).
///
/// # Reference
/// Bugeja & Fabri, Algorithm III.1; Maybeck (1979) for the EKF.
#[derive(Debug, Clone)]
pub struct EkfPredictor<const L: usize, const N: usize> {
    state: FilterState<N>,
    cache: JacobianCache<N>,
}

impl<const L: usize, const N: usize> EkfPredictor<L, N> {
    /// A predictor starting from `ẑ₀ = z0`, `P₀ = config.p0 · I`.
    ///
    /// # Errors
    /// The first bad setting: [`EstimatorConfig::validate`], then `z0`
    /// ([`check_initial_estimate`](super::check_initial_estimate), key `z0`:
    /// finite, and a gain part `ĝ` not zero).
    pub fn new(config: EstimatorConfig, z0: ParamVec<N>) -> Result<Self, RangeError> {
        Ok(Self {
            state: FilterState::new(config, z0)?,
            cache: JacobianCache {
                valid: false,
                x: NetInput::zeros(),
                f: Vec2::zeros(),
                jac: Jacobian::<N>::zeros(),
            },
        })
    }

    /// Empties the cache (after every change of `(ẑ, P)`).
    fn invalidate(&mut self) {
        self.cache.valid = false;
    }
}

/// `f̃(x, ẑ)` and `∇_f` at the input `x` of the last evaluation, while
/// `valid` (emptied by every change of `(ẑ, P)`).
#[derive(Debug, Clone)]
struct JacobianCache<const N: usize> {
    valid: bool,
    x: NetInput,
    f: Vec2,
    jac: Jacobian<N>,
}

/// `f̃(x, ẑ)` and `∇_f` at `(x, ẑ)`, from `cache` when it is for `x`
/// (in place: the Jacobian's 432 bytes are not copied out).
#[inline(always)]
fn cached_f_jac<'a, const L: usize, const N: usize>(
    cache: &'a mut JacobianCache<N>,
    z: &ParamVec<N>,
    x: &NetInput,
) -> &'a mut JacobianCache<N> {
    if !(cache.valid && cache.x == *x) {
        let (f, jac) = Mlp::<L, N>::f_and_jacobian(z, x);
        *cache = JacobianCache {
            valid: true,
            x: *x,
            f,
            jac,
        };
    }
    cache
}

/// `H = P ∇_hᵀ` (`N × 2`), reading `P` in place and each of its columns
/// once for both columns of `H`, and skipping the structural zeros of (15):
/// `∂f̃₁/∂ŵ₂ = ∂f̃₂/∂ŵ₁ = 0` (the first row of `∇_h` is zero on the `ŵ₂`
/// block, the second on the `ŵ₁` block; 5L of the 2N products, 19 % at
/// `L = 5`).
///
/// Every remaining term is taken in the order of nalgebra's `P * ∇ᵀ`
/// (`gemv`: `h = P_{:,c₀} v_{c₀}`, then `h ← P_{:,c} v_c + h` for
/// `c = c₀ + 1, …`), and adding a product `P_ic · 0 = ±0` leaves a sum
/// unchanged, so `H` equals the dense product bit for bit up to the sign of
/// an exact zero (tested).
#[inline(always)]
fn p_jac_t<const L: usize, const N: usize>(
    p: &ParamCov<N>,
    jac: &Jacobian<N>,
) -> SMatrix<f64, N, 2> {
    let ps = p.as_slice();
    let col = |c: usize| &ps[c * N..(c + 1) * N];
    let mut h = SMatrix::<f64, N, 2>::zeros();
    let (h0, h1) = h.as_mut_slice().split_at_mut(N);
    // `ŵ₁` (columns 0..L): only the first row of `∇_h` is nonzero; `ŵ₂`
    // (L..2L): only the second.
    for (out, first) in [(&mut *h0, 0), (&mut *h1, L)] {
        let row = first / L;
        let v = jac[(row, first)];
        for (y, &pc) in out.iter_mut().zip(col(first)) {
            *y = pc * v;
        }
        for c in first + 1..first + L {
            let v = jac[(row, c)];
            for (y, &pc) in out.iter_mut().zip(col(c)) {
                *y += pc * v;
            }
        }
    }
    // `ŝ_i` and `ĝ` (2L..N): both rows.
    for c in 2 * L..N {
        let (a, b) = (jac[(0, c)], jac[(1, c)]);
        for ((y0, y1), &pc) in h0.iter_mut().zip(h1.iter_mut()).zip(col(c)) {
            *y0 += pc * a;
            *y1 += pc * b;
        }
    }
    h
}

/// The bodies of [`ParameterEstimator::update_gated`] and
/// [`ParameterEstimator::moments`], and their copies compiled for AVX2
/// (the same bits; see [`crate::simd`]).
impl<const L: usize, const N: usize> EkfPredictor<L, N> {
    #[inline(always)]
    pub(super) fn update_body(
        &mut self,
        x_prev: &NetInput,
        tau_prev: &Wheels,
        y: &Wheels,
        gate: Option<Gate>,
    ) -> UpdateOutcome {
        let JacobianCache { f, jac, .. } =
            cached_f_jac::<L, N>(&mut self.cache, &self.state.z, x_prev);
        Mlp::<L, N>::set_gamma_columns(jac, tau_prev);
        let (f, jac) = (*f, &*jac);
        let innovation = y - (f + Mlp::<L, N>::g(&self.state.z) * tau_prev);
        let pht = p_jac_t::<L, N>(&self.state.p, jac);
        let mut s = jac * pht;
        // The cache holds ∇_h at the old ẑ: emptied before (ẑ, P) change.
        self.cache.valid = false;
        self.state.add_measurement_noise(&mut s);
        self.state.correct(
            innovation,
            &s,
            &pht,
            gate,
            #[inline(always)]
            |p, k, q_rho| super::symmetric_downdate::<N, false>(p, k, &pht, q_rho),
        )
    }

    /// Lemma III.2 and Definition III.9 at `(x_k, ẑ_{k+1}, P_{k+1})`:
    /// `f̂ = f̃(x_k, ẑ)`, `Ĝ = G̃(ĝ)`, `B = P_Gf ∇_fᵀ Q₄`,
    /// `κ = [b₁₁ + b₂₂, b₁₂ + b₂₁]ᵀ`, and
    /// `n₁₁ = q₄₁₁ p_GG₁₁ + q₄₂₂ p_GG₂₂`, `n₂₂ = q₄₁₁ p_GG₂₂ + q₄₂₂ p_GG₁₁`,
    /// `n₁₂ = n₂₁ = ½ (q₄₁₁ + q₄₂₂)(p_GG₁₂ + p_GG₂₁)`.
    #[inline(always)]
    pub(super) fn moments_body(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments {
        let p = &self.state.p;
        let JacobianCache { f, jac, .. } = cached_f_jac::<L, N>(&mut self.cache, &self.state.z, x);
        let g1 = Mlp::<L, N>::G1;
        // M = P_Gf ∇_fᵀ (2 × 2), m_ab = Σ_c p_{g_a, c} (∇_f)_{b c} over the
        // `f̃` parameters c in order, read down columns `g_a` of `P` (its
        // rows, as `P` is exactly symmetric) and skipping the structural
        // zeros of (15) (row 1 of `∇_f` is zero on `ŵ₂`, row 2 on `ŵ₁`):
        // the same value bit for bit up to the sign of an exact zero.
        let mut m = Mat2::zeros();
        for a in 0..2 {
            let pg = &p.as_slice()[(g1 + a) * N..(g1 + a + 1) * N];
            let (mut m0, mut m1) = (0.0, 0.0);
            for c in 0..L {
                m0 += pg[c] * jac[(0, c)];
            }
            for c in L..2 * L {
                m1 += pg[c] * jac[(1, c)];
            }
            for c in 2 * L..Mlp::<L, N>::F_PARAMS {
                m0 += pg[c] * jac[(0, c)];
                m1 += pg[c] * jac[(1, c)];
            }
            m[(a, 0)] = m0;
            m[(a, 1)] = m1;
        }
        let bm = Mat2::new(
            m[(0, 0)] * q4[0],
            m[(0, 1)] * q4[1],
            m[(1, 0)] * q4[0],
            m[(1, 1)] * q4[1],
        );
        let kappa = Vec2::new(bm[(0, 0)] + bm[(1, 1)], bm[(0, 1)] + bm[(1, 0)]);
        let pgg = self.state.p.fixed_view::<2, 2>(g1, g1);
        let n11 = q4[0] * pgg[(0, 0)] + q4[1] * pgg[(1, 1)];
        let n22 = q4[0] * pgg[(1, 1)] + q4[1] * pgg[(0, 0)];
        let n12 = 0.5 * (q4[0] + q4[1]) * (pgg[(0, 1)] + pgg[(1, 0)]);
        PredictiveMoments {
            f_hat: *f,
            g_hat: Mlp::<L, N>::g(&self.state.z),
            n_gg: Mat2::new(n11, n12, n12, n22),
            n_gf: kappa,
            exact: true,
        }
    }

    avx2_copies!();
}

impl<const L: usize, const N: usize> ParameterEstimator<N> for EkfPredictor<L, N> {
    dispatched_estimator_methods!();

    shared_estimator_methods!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::symmetrise_add;
    use proptest::prelude::*;

    /// The blocked mirror equals the entry-by-entry copy, for odd and even
    /// sizes (the lower triangle and diagonal untouched).
    #[test]
    fn mirror_lower_copies_every_lower_entry() {
        fn check<const N: usize>() {
            let mut p = ParamCov::<N>::from_fn(|i, j| (j * N + i) as f64 + 0.5);
            let mut reference = p;
            for j in 0..N {
                for i in j + 1..N {
                    reference[(j, i)] = reference[(i, j)];
                }
            }
            crate::estimator::mirror_lower(&mut p);
            assert_eq!(p, reference, "N = {N}");
        }
        check::<1>();
        check::<2>();
        check::<5>();
        check::<6>();
        check::<27>();
    }

    proptest! {
        /// `P ∇ᵀ` with the structural zeros skipped is nalgebra's dense
        /// product bit for bit, for a symmetric `P` and a Jacobian of (15).
        #[test]
        fn sparse_p_jac_t_is_the_dense_product(
            v in proptest::collection::vec(-1.0f64..1.0, 27 * 27 + 27 + 5),
            nr in -2.0f64..2.0, nl in -2.0f64..2.0) {
            let b = ParamCov::<27>::from_column_slice(&v[..27 * 27]);
            let p = b * b.transpose() + ParamCov::<27>::identity();
            let z = ParamVec::<27>::from_column_slice(&v[27 * 27..27 * 28]);
            let x = NetInput::new(nr, nl, 1.0);
            let tau = Wheels::new(v[27 * 28], v[27 * 28 + 1]);
            let jac = Mlp::<5, 27>::jacobian(&z, &x, &tau);
            let dense = p * jac.transpose();
            let sparse = p_jac_t::<5, 27>(&p, &jac);
            for (a, b) in sparse.iter().zip(dense.iter()) {
                prop_assert_eq!(a.to_bits(), b.to_bits());
            }
        }
    }

    proptest! {
        /// Exactly symmetric, and `sym(P − K Hᵀ) + q I` (the previous
        /// update) up to rounding, for `K = H S⁻¹` as the filter forms it
        /// from a symmetric `P`.
        #[test]
        fn lower_downdate_is_the_symmetrised_update_to_rounding(
            v in proptest::collection::vec(-1.0f64..1.0, 27 * 27 + 2 * 27),
            q in 0.0f64..1e-6, r in 1e-4f64..1.0) {
            let b = ParamCov::<27>::from_column_slice(&v[..27 * 27]);
            let p0 = b * b.transpose() + ParamCov::<27>::identity();
            let jac = SMatrix::<f64, 2, 27>::from_column_slice(&v[27 * 27..]);
            let h = p0 * jac.transpose();
            let s = jac * h + Mat2::identity() * r;
            let k = h * crate::estimator::spd_inverse2(&s).unwrap();
            let mut reference = p0;
            reference -= k * h.transpose();
            symmetrise_add(&mut reference, q);
            let mut lower = p0;
            crate::estimator::symmetric_downdate::<27, false>(&mut lower, &k, &h, q);
            prop_assert_eq!(lower, lower.transpose());
            let scale = p0.amax();
            for (a, b) in lower.iter().zip(reference.iter()) {
                prop_assert!((a - b).abs() <= 64.0 * f64::EPSILON * scale, "{a} vs {b}");
            }
        }
    }
}
