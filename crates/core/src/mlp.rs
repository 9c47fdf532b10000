//! The sigmoidal MLP of (11)–(12) and the measurement function (14)–(15).
//!
//! With `L` hidden neurons and input `x = [ν_r, ν_l, 1]ᵀ`,
//!
//! ```text
//! φ_i = 1 / (1 + exp(−ŝ_iᵀ x)),          i = 1..L          (Definition III.2)
//! f̃ = [ φᵀ ŵ₁,  φᵀ ŵ₂ ]ᵀ                                   (11)
//! G̃ = [ ĝ₁  ĝ₂ ; ĝ₂  ĝ₁ ]                                  (12)
//! h(x, τ, z) = f̃(x, r) + G̃(g) τ                            (14)
//! ```
//!
//! and the parameter vector is laid out as
//! `z = [ŵ₁ (L), ŵ₂ (L), â = [ŝ₁ᵀ … ŝ_Lᵀ]ᵀ (3L), ĝ₁, ĝ₂]`, of length
//! `N = 5L + 2`. Since stable Rust cannot write `5L + 2` in a type, both `L`
//! and `N` are const parameters and a compile-time assertion ties them.

use crate::math::{sigmoid, Jacobian, Mat2, NetInput, ParamVec, Vec2, Wheels};
use nalgebra::SVector;

/// The MLP estimate with `L` neurons and `N = 5L + 2` parameters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Mlp<const L: usize, const N: usize>;

/// The paper's network, `L = 5`, `N = 27`.
pub type Mlp5 = Mlp<5, 27>;

impl<const L: usize, const N: usize> Mlp<L, N> {
    /// Compile-time check that `N = 5L + 2` (evaluated by every method).
    const SHAPE_OK: () = assert!(N == 5 * L + 2 && L > 0, "Mlp<L, N> needs N = 5L + 2");

    /// Number of parameters of `f̃`, `5L` (the `r` part of `z`).
    pub const F_PARAMS: usize = 5 * L;
    /// Index of `ĝ₁` in `z`.
    pub const G1: usize = 5 * L;
    /// Index of `ĝ₂` in `z`.
    pub const G2: usize = 5 * L + 1;

    /// Index of `ŵ_{j,i}` (output `j ∈ {0, 1}`, neuron `i`).
    #[must_use]
    pub const fn w_index(j: usize, i: usize) -> usize {
        j * L + i
    }

    /// Index of the first entry of `ŝ_i`.
    #[must_use]
    pub const fn s_index(i: usize) -> usize {
        2 * L + 3 * i
    }

    /// The network input `x = [ν_r, ν_l, 1]ᵀ` (Definition III.1).
    #[must_use]
    pub fn input(nu: &Wheels) -> NetInput {
        NetInput::new(nu[0], nu[1], 1.0)
    }

    /// The hidden activations `φ(x, â)`.
    #[must_use]
    #[inline(always)]
    pub fn activations(z: &ParamVec<N>, x: &NetInput) -> SVector<f64, L> {
        let () = Self::SHAPE_OK;
        SVector::<f64, L>::from_fn(|i, _| {
            let s = Self::s_index(i);
            sigmoid(z[s] * x[0] + z[s + 1] * x[1] + z[s + 2] * x[2])
        })
    }

    /// `f̃(x, r)` of (11).
    #[must_use]
    pub fn f(z: &ParamVec<N>, x: &NetInput) -> Vec2 {
        let phi = Self::activations(z, x);
        let mut out = Vec2::zeros();
        for i in 0..L {
            out[0] += phi[i] * z[Self::w_index(0, i)];
            out[1] += phi[i] * z[Self::w_index(1, i)];
        }
        out
    }

    /// `G̃(g)` of (12).
    #[must_use]
    pub fn g(z: &ParamVec<N>) -> Mat2 {
        let () = Self::SHAPE_OK;
        Self::g_of(z[Self::G1], z[Self::G2])
    }

    /// `G̃` built from its two entries.
    #[must_use]
    pub fn g_of(g1: f64, g2: f64) -> Mat2 {
        Mat2::new(g1, g2, g2, g1)
    }

    /// `h(x, τ, z) = f̃(x, r) + G̃(g) τ` of (14).
    #[must_use]
    pub fn h(z: &ParamVec<N>, x: &NetInput, tau: &Wheels) -> Vec2 {
        Self::f(z, x) + Self::g(z) * tau
    }

    /// `f̃(x, r)` and its Jacobian `∇_f = ∂f̃/∂r` of (15), returned as a
    /// `2 × N` matrix whose last two (`g`) columns are zero:
    ///
    /// ```text
    /// ∇_f = [ φᵀ  0ᵀ  … ŵ_{1,i} (φ_i − φ_i²) xᵀ … ]
    ///       [ 0ᵀ  φᵀ  … ŵ_{2,i} (φ_i − φ_i²) xᵀ … ]
    /// ```
    #[must_use]
    #[inline(always)]
    pub fn f_and_jacobian(z: &ParamVec<N>, x: &NetInput) -> (Vec2, Jacobian<N>) {
        let phi = Self::activations(z, x);
        let mut jac = Jacobian::<N>::zeros();
        let mut f = Vec2::zeros();
        for i in 0..L {
            let (w1, w2) = (z[Self::w_index(0, i)], z[Self::w_index(1, i)]);
            f[0] += phi[i] * w1;
            f[1] += phi[i] * w2;
            jac[(0, Self::w_index(0, i))] = phi[i];
            jac[(1, Self::w_index(1, i))] = phi[i];
            let dphi = phi[i] - phi[i] * phi[i];
            let s = Self::s_index(i);
            for c in 0..3 {
                jac[(0, s + c)] = w1 * dphi * x[c];
                jac[(1, s + c)] = w2 * dphi * x[c];
            }
        }
        (f, jac)
    }

    /// Fills the `g` columns of a Jacobian with `∇_Γ = [τ_r τ_l; τ_l τ_r]` of (15).
    pub fn set_gamma_columns(jac: &mut Jacobian<N>, tau: &Wheels) {
        jac[(0, Self::G1)] = tau[0];
        jac[(0, Self::G2)] = tau[1];
        jac[(1, Self::G1)] = tau[1];
        jac[(1, Self::G2)] = tau[0];
    }

    /// The full Jacobian `∇_h = [∇_f ∇_Γ]` of `h` with respect to `z` (15).
    #[must_use]
    pub fn jacobian(z: &ParamVec<N>, x: &NetInput, tau: &Wheels) -> Jacobian<N> {
        let (_, mut jac) = Self::f_and_jacobian(z, x);
        Self::set_gamma_columns(&mut jac, tau);
        jac
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn z_strategy() -> impl Strategy<Value = ParamVec<27>> {
        proptest::collection::vec(-2.0f64..2.0, 27)
            .prop_map(|v| ParamVec::<27>::from_column_slice(&v))
    }

    proptest! {
        /// (15) against central finite differences of h (relative 1e-6).
        #[test]
        fn jacobian_matches_finite_differences(z in z_strategy(), nr in -20.0f64..20.0, nl in -20.0f64..20.0,
                                               tr in -5.0f64..5.0, tl in -5.0f64..5.0) {
            let x = Mlp5::input(&Wheels::new(nr / 10.0, nl / 10.0));
            let tau = Wheels::new(tr, tl);
            let jac = Mlp5::jacobian(&z, &x, &tau);
            for c in 0..27 {
                let h = 1e-6 * (1.0 + z[c].abs());
                let mut zp = z; zp[c] += h;
                let mut zm = z; zm[c] -= h;
                let fd = (Mlp5::h(&zp, &x, &tau) - Mlp5::h(&zm, &x, &tau)) / (2.0 * h);
                for r in 0..2 {
                    let a = jac[(r, c)];
                    prop_assert!((a - fd[r]).abs() <= 1e-6 * (1.0 + a.abs()), "({r},{c}) {a} vs {}", fd[r]);
                }
            }
        }
    }

    #[test]
    fn other_network_sizes_build() {
        let z = ParamVec::<12>::from_fn(|i, _| 0.1 * i as f64);
        let x = Mlp::<2, 12>::input(&Wheels::new(1.0, 2.0));
        let (f, j) = Mlp::<2, 12>::f_and_jacobian(&z, &x);
        assert_eq!(f, Mlp::<2, 12>::f(&z, &x));
        assert_eq!(j[(0, 0)], Mlp::<2, 12>::activations(&z, &x)[0]);
        let g = Mlp::<2, 12>::g(&z);
        assert_eq!(g, Mat2::new(1.0, 1.1, 1.1, 1.0));
    }
}
