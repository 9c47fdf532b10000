//! The dual adaptive control laws (18) and (25) and their modes (Remark III.4).
//!
//! Both laws minimise the innovation cost (17),
//!
//! ```text
//! J_inn = E{ (y_{k+1} − y_{d,k+1})ᵀ Q₁ (y_{k+1} − y_{d,k+1}) + τ_kᵀ Q₂ τ_k + i_{k+1}ᵀ Q₃ i_{k+1} | Iᵏ },
//! ```
//!
//! with `y_{d,k+1} = ν_{c,k+1} − ν_k` (Definition III.7). Given the
//! predictive mean `ŷ_{k+1} = f̂ + Ĝ τ` and covariance `P_yy(τ)` of
//! `y_{k+1}`, `J_inn = (ŷ − y_d)ᵀQ₁(ŷ − y_d) + τᵀQ₂τ + tr(Q₄ P_yy(τ))` with
//! `Q₄ = Q₁ + Q₃`, and `tr(Q₄ P_yy(τ)) = τᵀ N τ + 2 nᵀ τ + const`. The two
//! schemes differ only in how `(f̂, Ĝ, N, n)` are obtained
//! ([`PredictiveMoments`]): by linearisation for the EKF law (18)
//! (`N = N_{k+1}`, `n = κ_{k+1}`, Definition III.9) or by the unscented
//! transform for the UT law (25) (`N = N_GG`, `n = n_Gf`, (26)). The
//! minimiser is in both cases
//!
//! ```text
//! τ_k = (Ĝᵀ Q₁ Ĝ + Q₂ + N)⁻¹ (Ĝᵀ Q₁ (y_d − f̂) − n).
//! ```

use crate::error::{check, RangeError};
use crate::math::{solve_sym2, Mat2, Vec2, Wheels};

/// The moments of `p(y_{k+1} | Iᵏ)` as functions of `τ_k`:
/// `E{y} = f̂ + Ĝ τ`, `tr(Q₄ Cov{y}) = τᵀ n_gg τ + 2 n_gfᵀ τ + const`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveMoments {
    /// `f̂_k` (`f̃_k` for the EKF law).
    pub f_hat: Vec2,
    /// `Ĝ_k` (`G̃_k` for the EKF law).
    pub g_hat: Mat2,
    /// `N_{k+1}` (EKF) or `N_GG,k+1` (UT): the quadratic uncertainty term.
    pub n_gg: Mat2,
    /// `κ_{k+1}` (EKF) or `n_Gf,k+1` (UT): the linear uncertainty term.
    pub n_gf: Vec2,
    /// Whether the moments were computed as the scheme prescribes (`false`
    /// when the covariance could not be factorised and only the mean was used).
    pub exact: bool,
}

/// The caution–probing setting, `Q₃` of (17).
///
/// With the `serde` feature the variants are spelled in kebab-case: `"hce"`,
/// `"cautious"`, `"dual"`, `{ weighted = c }`, `{ diagonal = [q₁, q₂] }`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Mode {
    /// Heuristic certainty equivalence, `Q₃ = −Q₁`.
    Hce,
    /// Cautious, `Q₃ = 0`.
    Cautious,
    /// Dual, `Q₃ = −0.8 Q₁` (the paper's setting).
    Dual,
    /// `Q₃ = −c Q₁` for a given `c ∈ [0, 1]` (HCE is `c = 1`, cautious `c = 0`).
    Weighted(f64),
    /// An arbitrary diagonal `Q₃ = diag(q₁, q₂)` with `−Q₁ ≤ Q₃ ≤ 0`.
    Diagonal(f64, f64),
}

impl Mode {
    /// The diagonal of `Q₃` for a given diagonal of `Q₁`.
    #[must_use]
    pub fn q3(&self, q1: &Vec2) -> Vec2 {
        match *self {
            Mode::Hce => -q1,
            Mode::Cautious => Vec2::zeros(),
            Mode::Dual => -q1 * 0.8,
            Mode::Weighted(c) => -q1 * c,
            Mode::Diagonal(a, b) => Vec2::new(a, b),
        }
    }

    /// The short name used in the paper's tables (`HCE`, `CAU`, `DUA`).
    #[must_use]
    pub fn short_name(&self) -> &'static str {
        match self {
            Mode::Hce => "HCE",
            Mode::Cautious => "CAU",
            Mode::Dual => "DUA",
            Mode::Weighted(_) | Mode::Diagonal(..) => "Q3",
        }
    }
}

/// The dual control law shared by both schemes, with diagonal weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualLaw {
    q1: Vec2,
    q2: Vec2,
    q3: Vec2,
}

impl DualLaw {
    /// Validated constructor (Definition III.8): `Q₁ = diag(q1) > 0`,
    /// `Q₂ = diag(q2) ≥ 0`, and `−Q₁ ≤ Q₃ ≤ 0` element-wise (see
    /// [`validate_weights`](Self::validate_weights)).
    pub fn new(q1: Vec2, q2: Vec2, mode: Mode) -> Result<Self, RangeError> {
        Self::validate_weights(q1, q2, mode)?;
        Ok(Self {
            q1,
            q2,
            q3: mode.q3(&q1),
        })
    }

    /// The ranges of the law's inputs (Definition III.8), checked in this
    /// order, all values finite:
    ///
    /// | key | symbol | range |
    /// |---|---|---|
    /// | `q1[0]`, `q1[1]` | `Q_1[i]` | `> 0` |
    /// | `q2[0]`, `q2[1]` | `Q_2[i]` | `>= 0` |
    /// | `mode` | `Q_3/Q_1` | for [`Mode::Weighted`]`(c)`: `c` in `[0, 1]` |
    /// | `q3[0]`, `q3[1]` | `Q_3[i]` | in `[-Q_1[i], 0]` (the diagonal of [`Mode::q3`]) |
    ///
    /// A law with private, always-valid weights needs no `validate(&self)`;
    /// front-ends holding `q1`, `q2` and a mode call this.
    pub fn validate_weights(q1: Vec2, q2: Vec2, mode: Mode) -> Result<(), RangeError> {
        check(q1[0] > 0.0, "q1[0]", "Q_1[0]", q1[0], "> 0")?;
        check(q1[1] > 0.0, "q1[1]", "Q_1[1]", q1[1], "> 0")?;
        check(q2[0] >= 0.0, "q2[0]", "Q_2[0]", q2[0], ">= 0")?;
        check(q2[1] >= 0.0, "q2[1]", "Q_2[1]", q2[1], ">= 0")?;
        if let Mode::Weighted(c) = mode {
            check(
                (0.0..=1.0).contains(&c),
                "mode",
                "Q_3/Q_1",
                c,
                "in [0, 1] (Q_3 = -c Q_1)",
            )?;
        }
        let q3 = mode.q3(&q1);
        check(
            q3[0] >= -q1[0] && q3[0] <= 0.0,
            "q3[0]",
            "Q_3[0]",
            q3[0],
            "in [-Q_1[0], 0]",
        )?;
        check(
            q3[1] >= -q1[1] && q3[1] <= 0.0,
            "q3[1]",
            "Q_3[1]",
            q3[1],
            "in [-Q_1[1], 0]",
        )?;
        Ok(())
    }

    /// The paper's weights `Q₁ = I`, `Q₂ = 0` with the given mode.
    pub fn paper(mode: Mode) -> Result<Self, RangeError> {
        Self::new(Vec2::new(1.0, 1.0), Vec2::zeros(), mode)
    }

    /// Diagonal of `Q₁`.
    #[must_use]
    pub fn q1(&self) -> Vec2 {
        self.q1
    }
    /// Diagonal of `Q₂`.
    #[must_use]
    pub fn q2(&self) -> Vec2 {
        self.q2
    }
    /// Diagonal of `Q₃`.
    #[must_use]
    pub fn q3(&self) -> Vec2 {
        self.q3
    }
    /// Diagonal of `Q₄ = Q₁ + Q₃`.
    #[must_use]
    pub fn q4(&self) -> Vec2 {
        self.q1 + self.q3
    }

    /// The Hessian/2 and right-hand side of the quadratic `J_inn(τ)`:
    /// `H = ĜᵀQ₁Ĝ + Q₂ + N`, `b = ĜᵀQ₁(y_d − f̂) − n`.
    #[must_use]
    pub fn normal_equations(&self, m: &PredictiveMoments, y_d: &Vec2) -> (Mat2, Vec2) {
        let q1 = Mat2::from_diagonal(&self.q1);
        let gt_q1 = m.g_hat.transpose() * q1;
        let h = gt_q1 * m.g_hat + Mat2::from_diagonal(&self.q2) + m.n_gg;
        let b = gt_q1 * (y_d - m.f_hat) - m.n_gf;
        (h, b)
    }

    /// The control law (18)/(25): the exact minimiser of `J_inn`.
    ///
    /// When `H` is singular (possible with `Q₂ = 0` in HCE mode when `Ĝ` is
    /// singular) the minimum-norm minimiser is returned and the flag is set;
    /// non-finite moments give `None`.
    #[must_use]
    pub fn torque(&self, m: &PredictiveMoments, y_d: &Vec2) -> Option<(Wheels, bool)> {
        let (h, b) = self.normal_equations(m, y_d);
        solve_sym2(&h, &b)
    }
}
