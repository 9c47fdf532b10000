//! Certainty-equivalence computed torque with recursive least squares: the
//! `ce-rls` baseline (issue 29), the classic adaptive alternative to the
//! paper's neural estimate. Not in the paper.
//!
//! # The dynamics linear in the physical parameters
//! The reduced dynamics (5), `M̄ ν̇ + V̄(ν) + F̄ ν = τ`, are linear in
//!
//! ```text
//! θ = [m, I, m_c d, F_r, F_l]ᵀ,     m = m_c + 2 m_w,  I = I_c + m_c d² + 2 (I_m + m_w b²),
//! ```
//!
//! once the geometry `r`, `b` and the wheel inertia `I_w` are known (they
//! are measured, as the kinematic law's `r` and `b` are). With the
//! entries of `M̄`, `M̄₁₁ = (r²/4) m + (r²/4b²) I + I_w`,
//! `M̄₁₂ = (r²/4) m − (r²/4b²) I`, and `s = ν̇_r + ν̇_l`, `δ = ν̇_r − ν̇_l`,
//!
//! ```text
//! τ = Y(ν, ν̇) θ + I_w ν̇,
//! Y(ν, ν̇) = [ (r²/4) s    (r²/4b²) δ   (r³/4b²)(ν_r ν_l − ν_l²)   ν_r   0  ]
//!           [ (r²/4) s   −(r²/4b²) δ   (r³/4b²)(ν_r ν_l − ν_r²)   0     ν_l ].
//! ```
//!
//! (`I_w` cannot be estimated beside `m` and `I`: its column
//! `[ν̇_r, ν̇_l]ᵀ` is `(s, δ)`'s combination of the first two.) On the
//! Euler model (6) the same holds with `ν̇ = (ν_k − ν_{k−1})/T` and `ν`,
//! `τ` at `k − 1`: each period gives two equations
//! `Y_k θ = τ_{k−1} − I_w (ν_k − ν_{k−1})/T`, `Y_k = Y(ν_{k−1}, (ν_k − ν_{k−1})/T)`.
//!
//! # Recursive least squares with forgetting
//!
//! ```text
//! ε_k = τ_{k−1} − I_w Δν_k/T − Y_k θ̂_{k−1},
//! S_k = λ R_τ + Y_k P_{k−1} Y_kᵀ,      K_k = P_{k−1} Y_kᵀ S_k⁻¹,
//! θ̂_k = Π(θ̂_{k−1} + K_k ε_k),
//! P_k = (P_{k−1} − K_k Y_k P_{k−1}) / λ   if that keeps tr P_k ≤ tr P₀,
//!       P_{k−1} − K_k Y_k P_{k−1}          otherwise (forgetting suspended),
//! ```
//!
//! the weighted least-squares estimate minimising
//! `Σᵢ λ^{k−i} εᵢᵀ R_τ⁻¹ εᵢ` plus the prior's term. The documented choices
//! (nothing tuned on the Monte Carlo trials):
//!
//! - **θ̂₀** is NTNA's model, the nominal robot of Section IV-A
//!   ([`Robot::nominal`]: `m̄_c = 26 kg`, `Ī_c = 0.87 kg m²`, `d̄ = 0`,
//!   `F̄ = 0.25`): the adaptive controller starts where the nonadaptive one
//!   stays.
//! - **P₀** `= diag(σ²)`, a 100 % prior uncertainty of each nominal value:
//!   `σ = [m̄, Ī, m̄_c b, max(F̄_r, 0.25), max(F̄_l, 0.25)]` (the centre of
//!   mass anywhere within a half axle of `P_o`).
//! - **λ** `= 1 − T / T_mem` with the memory [`RLS_MEMORY`] `= 10 s`
//!   (`1/(1 − λ)` samples: `λ = 0.995` at `T = 50 ms`), floored at 0.5.
//! - **R_τ** `= r_ε M̄₀ M̄₀ᵀ / T²`: the measurement noise `R_ε` the neural
//!   predictors assume on `y = Δν` (`EstimatorConfig::r_eps`, 10⁻⁴ rad²/s²),
//!   mapped into torque units through the nominal model (the regression's
//!   residual is `M̄ ε / T`).
//! - **Against wind-up**: forgetting is suspended while it would take the
//!   trace of `P` above `tr P₀` (bounded-trace RLS; a poorly exciting
//!   stretch cannot blow `P` up), `P` is symmetrised every update, and a
//!   non-finite or non-positive `P` is reset to `P₀` (flagged
//!   `covariance_bounded`).
//! - **Π**, the projection: each entry clamped to `[lo, hi]` with
//!   `lo = [m̄/10, Ī/10, −10 σ₃, 0, 0]`, `hi = [10 m̄, 10 Ī, 10 σ₃, 10 σ₄, 10 σ₅]`;
//!   `m, I > 0` keep the estimated `M̄` positive definite (its eigenvalues
//!   are `(r²/2) m + I_w` and `(r²/2b²) I + I_w`).
//!
//! # The law
//! Computed torque (10) on the estimated model (certainty equivalence):
//!
//! ```text
//! a_k = (ν_{c,k+1} − ν_k + k_d (ν_{c,k} − ν_k)) / T,      τ_k = Y(ν_k, a_k) θ̂_k + I_w a_k,
//! ```
//!
//! which is [`ComputedTorque`](crate::ComputedTorque) on the robot whose
//! parameters are `θ̂` (`G⁻¹ = M̄/T`, `f = −T M̄⁻¹(V̄ + F̄ν)`; tested: with
//! `θ̂ = θ` the torque is PTNA's).
//!
//! # Bad measurements
//! As [`ComputedTorque`](crate::ComputedTorque): a non-finite or
//! out-of-bound `ν_k` is replaced by the estimated model's one-step
//! prediction, flagged `measurement_fault`, and not learned from
//! ([`UpdateStatus::SkippedBadMeasurement`]); neither is the first good
//! reading after it (its `Δν` spans the gap, [`UpdateStatus::Reanchored`]),
//! a sample off the period ([`UpdateStatus::SkippedTiming`]) nor an update
//! whose numbers are not finite ([`UpdateStatus::SkippedNumerical`]: `θ̂`
//! and `P` kept).

use nalgebra::{SMatrix, SVector};

use crate::computed_torque::measurement_ok;
use crate::controller::{DynamicController, DynamicInput, StepDiagnostics, UpdateStatus};
use crate::error::{check, check_period, RangeError};
use crate::math::{all_finite, Mat2, Wheels};
use crate::robot::{Robot, RobotParams};
use crate::safety::check_max_wheel_speed;

/// The physical parameters `θ = [m, I, m_c d, F_r, F_l]`.
pub type Theta = SVector<f64, 5>;
/// A 5 × 5 covariance of `θ`.
pub type ThetaCov = SMatrix<f64, 5, 5>;
/// The regressor `Y(ν, ν̇)` (2 × 5).
pub type Regressor = SMatrix<f64, 2, 5>;

/// The memory `T_mem` (s) of the RLS estimate: `λ = 1 − T / T_mem`.
pub const RLS_MEMORY: f64 = 10.0;

/// The known part of the model: `r`, `b`, `I_w` (see the [module](self) text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidRegressor {
    /// Wheel radius `r` (m).
    pub r: f64,
    /// Half axle `b` (m).
    pub b: f64,
    /// Wheel inertia about the axle `I_w` (kg m²).
    pub i_w: f64,
}

impl RigidRegressor {
    /// The known geometry of `params`.
    #[must_use]
    pub fn of(params: &RobotParams) -> Self {
        Self {
            r: params.r,
            b: params.b,
            i_w: params.I_w,
        }
    }

    /// The regressor `Y(ν, ν̇)`.
    #[must_use]
    pub fn regressor(&self, nu: &Wheels, acc: &Wheels) -> Regressor {
        let (r, b) = (self.r, self.b);
        let q = r * r / 4.0;
        let qi = q / (b * b);
        let kc = r * r * r / (4.0 * b * b);
        let s = acc[0] + acc[1];
        let d = acc[0] - acc[1];
        let cross = nu[0] * nu[1];
        Regressor::new(
            q * s,
            qi * d,
            kc * (cross - nu[1] * nu[1]),
            nu[0],
            0.0,
            q * s,
            -qi * d,
            kc * (cross - nu[0] * nu[0]),
            0.0,
            nu[1],
        )
    }

    /// `τ = Y(ν, ν̇) θ + I_w ν̇`.
    #[must_use]
    pub fn torque(&self, theta: &Theta, nu: &Wheels, acc: &Wheels) -> Wheels {
        self.regressor(nu, acc) * theta + acc * self.i_w
    }

    /// The parameters `θ` of `robot`.
    #[must_use]
    pub fn theta_of(robot: &Robot) -> Theta {
        let p = &robot.params;
        Theta::new(
            p.total_mass(),
            p.total_inertia(),
            p.m_c * p.d,
            robot.friction.right,
            robot.friction.left,
        )
    }

    /// `M̄(θ)` of (5).
    #[must_use]
    pub fn mass_matrix(&self, theta: &Theta) -> Mat2 {
        let q = self.r * self.r / 4.0;
        let qi = q / (self.b * self.b);
        let diag = q * theta[0] + qi * theta[1] + self.i_w;
        let off = q * theta[0] - qi * theta[1];
        Mat2::new(diag, off, off, diag)
    }

    /// The wheel acceleration of the model `θ`: `M̄(θ)⁻¹ (τ − V̄ − F̄ν)`
    /// (`None` when `M̄(θ)` is singular or the result not finite).
    #[must_use]
    pub fn acceleration(&self, theta: &Theta, nu: &Wheels, tau: &Wheels) -> Option<Wheels> {
        let rest = tau - self.regressor(nu, &Wheels::zeros()) * theta;
        let a = self.mass_matrix(theta).try_inverse()? * rest;
        Some(a).filter(all_finite)
    }
}

/// The RLS estimator of `θ` (see the [module](self) text for the update).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rls {
    /// Forgetting factor `λ`. Range: `(0, 1]`.
    pub forgetting: f64,
    /// The prior `θ̂₀` (also what [`reset`](Self::reset) restores).
    pub theta0: Theta,
    /// `P₀`. Range: symmetric positive definite (diagonal by the rule).
    pub p0: ThetaCov,
    /// Noise covariance `R_τ` of the regression (N² m²). Range: positive definite.
    pub noise: Mat2,
    /// Lower bounds of the projection `Π`.
    pub lower: Theta,
    /// Upper bounds of the projection `Π`.
    pub upper: Theta,
    theta: Theta,
    p: ThetaCov,
}

/// What one RLS update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsUpdate {
    /// The prediction error `ε_k` before the update.
    pub error: Wheels,
    /// Whether `P` was reset to `P₀` (non-finite or non-positive).
    pub covariance_reset: bool,
}

impl Rls {
    /// The rule of the [module](self) text: prior `nominal`, period `T`,
    /// measurement noise `r_eps` on `Δν` (rad²/s²).
    pub fn rule(nominal: &Robot, period: f64, r_eps: f64) -> Result<Self, RangeError> {
        check_period(period)?;
        nominal.validate()?;
        check(r_eps > 0.0, "r_eps", "R_eps", r_eps, "> 0")?;
        let theta0 = RigidRegressor::theta_of(nominal);
        let sigma = Theta::new(
            theta0[0],
            theta0[1],
            nominal.params.m_c * nominal.params.b,
            theta0[3].max(0.25),
            theta0[4].max(0.25),
        );
        let p0 = ThetaCov::from_diagonal(&sigma.component_mul(&sigma));
        let lower = Theta::new(
            theta0[0] / 10.0,
            theta0[1] / 10.0,
            -10.0 * sigma[2],
            0.0,
            0.0,
        );
        let upper = Theta::new(
            10.0 * theta0[0],
            10.0 * theta0[1],
            10.0 * sigma[2],
            10.0 * sigma[3],
            10.0 * sigma[4],
        );
        let m0 = nominal.params.mass_matrix();
        let noise = m0 * m0.transpose() * (r_eps / (period * period));
        let forgetting = (1.0 - period / RLS_MEMORY).max(0.5);
        Ok(Self {
            forgetting,
            theta0,
            p0,
            noise,
            lower,
            upper,
            theta: theta0,
            p: p0,
        })
    }

    /// Checks `λ ∈ (0, 1]` (key `forgetting`), finite prior and noise, and
    /// `lower ≤ θ̂₀ ≤ upper`.
    pub fn validate(&self) -> Result<(), RangeError> {
        check(
            self.forgetting > 0.0 && self.forgetting <= 1.0,
            "forgetting",
            "lambda",
            self.forgetting,
            "in (0, 1]",
        )?;
        let ok = all_finite(&self.theta0)
            && all_finite(&self.p0)
            && all_finite(&self.noise)
            && (0..5).all(|i| {
                self.lower[i] <= self.theta0[i]
                    && self.theta0[i] <= self.upper[i]
                    && self.p0[(i, i)] > 0.0
            })
            && self.noise[(0, 0)] > 0.0
            && self.noise.determinant() > 0.0;
        check(
            ok,
            "rls_prior",
            "theta_0",
            self.theta0[0],
            "finite, within its bounds, P_0 and R positive",
        )?;
        Ok(())
    }

    /// The estimate `θ̂`.
    #[must_use]
    pub fn estimate(&self) -> &Theta {
        &self.theta
    }

    /// The covariance `P`.
    #[must_use]
    pub fn covariance(&self) -> &ThetaCov {
        &self.p
    }

    /// Back to the prior `(θ̂₀, P₀)`.
    pub fn reset(&mut self) {
        self.theta = self.theta0;
        self.p = self.p0;
    }

    /// Sets `(θ̂, P)` (not checked beyond the projection of `θ̂`).
    pub fn set(&mut self, theta: &Theta, p: &ThetaCov) {
        self.theta = self.project(theta);
        self.p = *p;
    }

    fn project(&self, theta: &Theta) -> Theta {
        Theta::from_fn(|i, _| {
            let v = theta[i];
            if v < self.lower[i] {
                self.lower[i]
            } else if v > self.upper[i] {
                self.upper[i]
            } else {
                v
            }
        })
    }

    /// One update with the regressor `y` and target `t` (`y θ ≈ t`).
    /// `None` (and `θ̂`, `P` unchanged) when the numbers are not finite or
    /// `S` is not positive definite.
    pub fn update(&mut self, y: &Regressor, t: &Wheels) -> Option<RlsUpdate> {
        if !all_finite(y) || !all_finite(t) {
            return None;
        }
        let lambda = self.forgetting;
        let error = t - y * self.theta;
        let py = self.p * y.transpose();
        let s = self.noise * lambda + y * py;
        if !all_finite(&s) || s[(0, 0)] <= 0.0 || s.determinant() <= 0.0 {
            return None;
        }
        let k = py * s.try_inverse()?;
        let theta = self.project(&(self.theta + k * error));
        let mut p = self.p - k * py.transpose();
        p = (p + p.transpose()) * 0.5;
        if p.trace() / lambda <= self.p0.trace() {
            p /= lambda;
        }
        if !all_finite(&theta) || !all_finite(&error) {
            return None;
        }
        let covariance_reset = !all_finite(&p) || (0..5).any(|i| p[(i, i)] <= 0.0);
        if covariance_reset {
            p = self.p0;
        }
        self.theta = theta;
        self.p = p;
        Some(RlsUpdate {
            error,
            covariance_reset,
        })
    }
}

/// The `ce-rls` dynamic stage: computed torque on the RLS estimate (see
/// the [module](self) text).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CeRls {
    /// The known geometry `r`, `b`, `I_w`.
    pub geometry: RigidRegressor,
    /// The estimator.
    pub rls: Rls,
    /// Control period `T` (s). Range: `> 0`, finite.
    pub period: f64,
    /// `k_d` of (10). Range: `(−1, 1)`.
    pub k_d: f64,
    /// Measurements with `|ν| >` this bound (rad/s) are rejected (default:
    /// no bound). Range: `> 0`, `+∞` allowed.
    pub max_wheel_speed: f64,
    /// `(ν_{k−1}, τ_{k−1})`.
    previous: Option<(Wheels, Wheels)>,
    /// The last reading was replaced: the next `Δν` spans the gap.
    gap: bool,
}

impl CeRls {
    /// The stage with the rule's estimator ([`Rls::rule`]) on the prior
    /// `nominal`, the geometry of `plant` (`r`, `b`, `I_w`), period `T`,
    /// `k_d` and the measurement noise `r_eps`.
    pub fn new(
        nominal: &Robot,
        plant: &RobotParams,
        period: f64,
        k_d: f64,
        r_eps: f64,
    ) -> Result<Self, RangeError> {
        let c = Self {
            geometry: RigidRegressor::of(plant),
            rls: Rls::rule(nominal, period, r_eps)?,
            period,
            k_d,
            max_wheel_speed: f64::INFINITY,
            previous: None,
            gap: false,
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks the period, `k_d`, the geometry (`r, b > 0`, `I_w ≥ 0`), the
    /// estimator and the wheel-speed bound.
    pub fn validate(&self) -> Result<(), RangeError> {
        check_period(self.period)?;
        crate::ComputedTorque::validate_k_d(self.k_d)?;
        let g = &self.geometry;
        check(g.r > 0.0, "r", "r", g.r, "> 0")?;
        check(g.b > 0.0, "b", "b", g.b, "> 0")?;
        check(g.i_w >= 0.0, "I_w", "I_w", g.i_w, ">= 0")?;
        self.rls.validate()?;
        check_max_wheel_speed(self.max_wheel_speed)?;
        Ok(())
    }
}

impl DynamicController for CeRls {
    fn torque(&mut self, input: &DynamicInput) -> (Wheels, StepDiagnostics) {
        let mut diag = StepDiagnostics::not_adaptive();
        let t = self.period;
        let good = measurement_ok(&input.nu, self.max_wheel_speed);
        let applied = |tau_p: Wheels| input.applied_torque.filter(all_finite).unwrap_or(tau_p);
        let nu = if good {
            input.nu
        } else {
            diag.measurement_fault = true;
            match self.previous {
                Some((nu_p, tau_p)) => self
                    .geometry
                    .acceleration(self.rls.estimate(), &nu_p, &applied(tau_p))
                    .map(|a| nu_p + a * t)
                    .filter(all_finite)
                    .unwrap_or(nu_p),
                None => Wheels::zeros(),
            }
        };
        diag.update = match self.previous {
            None => UpdateStatus::FirstStep,
            Some(_) if !good => UpdateStatus::SkippedBadMeasurement,
            Some(_) if self.gap => UpdateStatus::Reanchored,
            Some(_) if !input.timing_ok => UpdateStatus::SkippedTiming,
            Some((nu_p, tau_p)) => {
                let dnu = input.y.filter(all_finite).unwrap_or(nu - nu_p);
                let acc = dnu / t;
                let y = self.geometry.regressor(&nu_p, &acc);
                let target = applied(tau_p) - acc * self.geometry.i_w;
                match self.rls.update(&y, &target) {
                    Some(u) => {
                        diag.innovation = Some(u.error);
                        diag.covariance_bounded = u.covariance_reset;
                        UpdateStatus::Ran
                    }
                    None => UpdateStatus::SkippedNumerical,
                }
            }
        };
        self.gap = !good;
        diag.trace_p = Some(self.rls.covariance().trace());
        let a = (input.nu_c_next - nu + (input.nu_c_now - nu) * self.k_d) / t;
        let tau = self.geometry.torque(self.rls.estimate(), &nu, &a);
        self.previous = Some((nu, tau));
        (tau, diag)
    }

    fn reset(&mut self) {
        self.rls.reset();
        self.previous = None;
        self.gap = false;
    }
}

impl crate::controller::TrackingController<CeRls> {
    /// Sends the estimate back to its prior `(θ̂₀, P₀)` mid-run (the
    /// `reset` fault), counted in the fault counters' `resets` as the
    /// adaptive controllers' estimate resets are.
    pub fn reset_estimate_to_prior(&mut self) {
        self.dynamic.rls.reset();
        self.count_reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Friction;

    fn loaded() -> Robot {
        Robot {
            params: RobotParams::neurobot().with_point_load(6.0, 0.2).unwrap(),
            friction: Friction::new(0.3, 0.05).unwrap(),
        }
    }

    /// `Y(ν, ν̇) θ + I_w ν̇` is `M̄ ν̇ + V̄(ν) + F̄ ν` of (5) for the robot's θ.
    #[test]
    fn regressor_is_the_model() {
        let robot = loaded();
        let g = RigidRegressor::of(&robot.params);
        let theta = RigidRegressor::theta_of(&robot);
        let (nu, acc) = (Wheels::new(5.0, -3.0), Wheels::new(2.0, 7.0));
        let direct = robot.params.mass_matrix() * acc
            + robot.params.coriolis(&nu)
            + robot.friction.torque(&nu);
        assert!((g.torque(&theta, &nu, &acc) - direct).norm() < 1e-12);
        assert!((g.mass_matrix(&theta) - robot.params.mass_matrix()).norm() < 1e-14);
    }

    /// With `θ̂ = θ` the law is PTNA's computed torque (10).
    #[test]
    fn true_parameters_give_ptna() {
        let robot = loaded();
        let mut ce = CeRls::new(&robot, &robot.params, 0.05, 0.3, 1e-4).unwrap();
        let mut ct = crate::ComputedTorque::new(robot, 0.05, 0.3).unwrap();
        let input = DynamicInput {
            nu: Wheels::new(5.0, 7.0),
            y: None,
            nu_c_now: Wheels::new(6.0, 6.5),
            nu_c_next: Wheels::new(8.0, 4.0),
            applied_torque: None,
            timing_ok: true,
            dt_ratio: None,
            pose_nu: None,
        };
        let (a, _) = ce.torque(&input);
        let (b, _) = ct.torque(&input);
        assert!((a - b).norm() < 1e-10 * (1.0 + b.norm()), "{a} {b}");
    }
}
