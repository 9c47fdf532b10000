//! The EKF parameter predictor, Algorithm III.1, and the moments of the
//! EKF-based law (Lemma III.2, Definition III.9).

use super::{
    symmetrise_add, EstimatorConfig, FilterState, Gate, ParameterEstimator, UpdateOutcome,
};
use crate::error::ConfigError;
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
/// symmetric by construction; it is then explicitly symmetrised.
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
    pub fn new(config: EstimatorConfig, z0: ParamVec<N>) -> Result<Self, ConfigError> {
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

/// `P ← sym(P − K Hᵀ) + Q_ρ` with `H = P∇ᵀ` (`N × 2`), `sym(A) = (A + Aᵀ)/2`
/// off the diagonal: `P − K Hᵀ` column by column in place (without forming
/// `K Hᵀ`; each entry `p − (k_r0 h_c0 + k_r1 h_c1)`, as nalgebra's product),
/// then [`symmetrise_add`]; bit-identical to `P −= K Hᵀ` followed by
/// `symmetrise_add` (tested).
fn downdate_symmetrise<const N: usize>(
    p: &mut ParamCov<N>,
    k: &SMatrix<f64, N, 2>,
    h: &SMatrix<f64, N, 2>,
    q: f64,
) {
    let (k0, k1) = k.as_slice().split_at(N);
    let (h0, h1) = h.as_slice().split_at(N);
    for (pc, (&a, &b)) in p.as_mut_slice().chunks_exact_mut(N).zip(h0.iter().zip(h1)) {
        for ((v, &x0), &x1) in pc.iter_mut().zip(k0).zip(k1) {
            *v -= x0 * a + x1 * b;
        }
    }
    symmetrise_add(p, q);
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
        let pht: SMatrix<f64, N, 2> = self.state.p * jac.transpose();
        let mut s = jac * pht;
        self.state.add_measurement_noise(&mut s);
        self.state
            .correct(innovation, &s, &pht, gate, |p, k, q_rho| {
                downdate_symmetrise(p, k, &pht, q_rho);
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
    use proptest::prelude::*;

    proptest! {
        /// Bit for bit `P −= K Hᵀ` then `symmetrise_add`.
        #[test]
        fn fused_downdate_is_bit_identical(v in proptest::collection::vec(-1.0f64..1.0, 27 * 27 + 4 * 27),
                                           q in 0.0f64..1e-6) {
            let p0 = ParamCov::<27>::from_column_slice(&v[..27 * 27]);
            let k = SMatrix::<f64, 27, 2>::from_column_slice(&v[27 * 27..27 * 29]);
            let h = SMatrix::<f64, 27, 2>::from_column_slice(&v[27 * 29..]);
            let mut reference = p0;
            reference -= k * h.transpose();
            symmetrise_add(&mut reference, q);
            let mut fused = p0;
            downdate_symmetrise(&mut fused, &k, &h, q);
            let bits = |m: &ParamCov<27>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            prop_assert_eq!(bits(&fused), bits(&reference));
        }
    }
}
