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
/// symmetric by construction; its lower triangle is formed and mirrored, so
/// it is exactly symmetric in floating point too (see `downdate_lower`).
///
/// # Reference
/// Bugeja & Fabri, Algorithm III.1; Maybeck (1979) for the EKF.
#[derive(Debug, Clone)]
pub struct EkfPredictor<const L: usize, const N: usize> {
    state: FilterState<N>,
    cache: Option<(NetInput, Vec2, Jacobian<N>)>,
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
            cache: None,
        })
    }

    /// Empties the cache (after every change of `(ẑ, P)`).
    fn invalidate(&mut self) {
        self.cache = None;
    }

    /// `f̃(x, ẑ)` and `∇_f` at `(x, ẑ)`, from the cache when it is for `x`.
    fn f_jac(&mut self, x: &NetInput) -> (Vec2, Jacobian<N>) {
        if let Some((cx, f, j)) = &self.cache {
            if cx == x {
                return (*f, *j);
            }
        }
        let (f, j) = Mlp::<L, N>::f_and_jacobian(&self.state.z, x);
        self.cache = Some((*x, f, j));
        (f, j)
    }
}

/// `P ← P − K Hᵀ + Q_ρ` with `H = P∇ᵀ` (`N × 2`) on the lower triangle,
/// mirrored to the upper one.
///
/// `K Hᵀ = H S⁻¹ Hᵀ` is symmetric, so the update keeps `P` symmetric in
/// exact arithmetic; in floating point the two triangles of `P − K Hᵀ`
/// differ by rounding. The lower triangle is formed column by column in
/// place (contiguous, two entries per SSE2 instruction; each entry
/// `p_ij − (k_i0 h_j0 + k_i1 h_j1)`, as nalgebra's product forms it) and
/// copied to the upper one, so `P` stays exactly symmetric, as the UKF's
/// update does. (Until issue 19 the full product was formed and the two
/// triangles averaged, `sym(A) = (A + Aᵀ)/2`: twice the multiply–adds and a
/// second pass; the two differ by rounding only, tested.)
fn downdate_lower<const N: usize>(
    p: &mut ParamCov<N>,
    k: &SMatrix<f64, N, 2>,
    h: &SMatrix<f64, N, 2>,
    q: f64,
) {
    let (k0, k1) = k.as_slice().split_at(N);
    let (h0, h1) = h.as_slice().split_at(N);
    let s = p.as_mut_slice();
    for j in 0..N {
        let (a, b) = (h0[j], h1[j]);
        let col = &mut s[j * N + j..(j + 1) * N];
        for ((v, &x0), &x1) in col.iter_mut().zip(&k0[j..]).zip(&k1[j..]) {
            *v -= x0 * a + x1 * b;
        }
        col[0] += q;
    }
    super::mirror_lower(p);
}

impl<const L: usize, const N: usize> ParameterEstimator<N> for EkfPredictor<L, N> {
    fn update_gated(
        &mut self,
        x_prev: &NetInput,
        tau_prev: &Wheels,
        y: &Wheels,
        gate: Option<Gate>,
    ) -> UpdateOutcome {
        let (f, mut jac) = self.f_jac(x_prev);
        self.invalidate();
        Mlp::<L, N>::set_gamma_columns(&mut jac, tau_prev);
        let innovation = y - (f + Mlp::<L, N>::g(&self.state.z) * tau_prev);
        // `mul_to` reads P in place (`P * ∇ᵀ` by value copied its 5.8 kB).
        let mut pht = SMatrix::<f64, N, 2>::zeros();
        self.state.p.mul_to(&jac.transpose(), &mut pht);
        let mut s = jac * pht;
        self.state.add_measurement_noise(&mut s);
        self.state
            .correct(innovation, &s, &pht, gate, |p, k, q_rho| {
                downdate_lower(p, k, &pht, q_rho);
            })
    }

    /// Lemma III.2 and Definition III.9 at `(x_k, ẑ_{k+1}, P_{k+1})`:
    /// `f̂ = f̃(x_k, ẑ)`, `Ĝ = G̃(ĝ)`, `B = P_Gf ∇_fᵀ Q₄`,
    /// `κ = [b₁₁ + b₂₂, b₁₂ + b₂₁]ᵀ`, and
    /// `n₁₁ = q₄₁₁ p_GG₁₁ + q₄₂₂ p_GG₂₂`, `n₂₂ = q₄₁₁ p_GG₂₂ + q₄₂₂ p_GG₁₁`,
    /// `n₁₂ = n₂₁ = ½ (q₄₁₁ + q₄₂₂)(p_GG₁₂ + p_GG₂₁)`.
    fn moments(&mut self, x: &NetInput, q4: &Vec2) -> PredictiveMoments {
        let (f, jac) = self.f_jac(x);
        let nf = Mlp::<L, N>::F_PARAMS;
        let g1 = Mlp::<L, N>::G1;
        // M = P_Gf ∇_fᵀ (2 × 2), then B = M Q₄.
        let mut m = Mat2::zeros();
        for a in 0..2 {
            for b in 0..2 {
                let mut acc = 0.0;
                for c in 0..nf {
                    acc += self.state.p[(g1 + a, c)] * jac[(b, c)];
                }
                m[(a, b)] = acc;
            }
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
            f_hat: f,
            g_hat: Mlp::<L, N>::g(&self.state.z),
            n_gg: Mat2::new(n11, n12, n12, n22),
            n_gf: kappa,
            exact: true,
        }
    }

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
            downdate_lower(&mut lower, &k, &h, q);
            prop_assert_eq!(lower, lower.transpose());
            let scale = p0.amax();
            for (a, b) in lower.iter().zip(reference.iter()) {
                prop_assert!((a - b).abs() <= 64.0 * f64::EPSILON * scale, "{a} vs {b}");
            }
        }
    }
}
