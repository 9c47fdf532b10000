//! The differential-drive robot of Section II-A: kinematics (1), Lagrangian
//! dynamics (2)–(5), the discrete model (6)–(7), and point-mass loading.
//!
//! The reduced dynamics (5) are
//!
//! ```text
//! M̄ ν̇ + V̄(ν) + F̄(ν) = τ,
//! M̄ = [ r²/(4b²)(m b² + I) + I_w     r²/(4b²)(m b² − I)      ]
//!     [ r²/(4b²)(m b² − I)           r²/(4b²)(m b² + I) + I_w ],
//! V̄(ν) = m_c d r³/(4b²) [ν_r ν_l − ν_l²,  ν_r ν_l − ν_r²]ᵀ,
//! F̄(ν) = F_c ν  (viscous wheel friction, F_c diagonal),
//! ```
//!
//! with `m = m_c + 2 m_w` and `I = I_c + m_c d² + 2 (I_m + m_w b²)`. The
//! forward-Euler discretisation (6)–(7) with period `T` is
//! `ν_k − ν_{k−1} = f_{k−1} + G_{k−1} τ_{k−1}`, `f = −T M̄⁻¹ (V̄ + F̄)`,
//! `G = T M̄⁻¹`.

use crate::error::{check, RangeError};
use crate::math::{cos, sin, Mat2, Pose, Wheels};
use nalgebra::{SMatrix, Vector5};

/// The physical parameters of Table I (SI units).
///
/// [`validate`](Self::validate) checks the ranges given on each field (every
/// value also finite); the error's key is the field name (`"r"`, …, `"I_m"`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[allow(non_snake_case)]
pub struct RobotParams {
    /// Wheel radius `r` (m). Range: `r > 0`.
    pub r: f64,
    /// Half the axle length `b`: wheel centre to `P_o` (m). Range: `b > 0`.
    pub b: f64,
    /// Distance `d` from the axle midpoint `P_o` to the platform's centre of
    /// mass `P_c`, signed, positive forward along the longitudinal axis (m).
    /// Range: any finite value.
    pub d: f64,
    /// Platform mass without wheels `m_c` (kg). Range: `m_c > 0`.
    pub m_c: f64,
    /// Mass of each wheel `m_w` (kg). Range: `m_w >= 0`.
    pub m_w: f64,
    /// Platform moment of inertia about `P_c`, `I_c` (kg m²). Range: `I_c > 0`.
    pub I_c: f64,
    /// Wheel moment of inertia about the axle, `I_w` (kg m²). Range: `I_w >= 0`.
    pub I_w: f64,
    /// Wheel moment of inertia about its diameter, `I_m` (kg m²). Range: `I_m >= 0`.
    pub I_m: f64,
}

impl RobotParams {
    /// Neurobot without load, Table I: `d = 0`, `b = 0.2295`, `r = 0.0625`,
    /// `m_c = 21`, `m_w = 1.5`, `I_c = 0.55`, `I_w = 0.0006`, `I_m = 0.01`.
    #[must_use]
    pub const fn neurobot() -> Self {
        Self {
            r: 0.0625,
            b: 0.2295,
            d: 0.0,
            m_c: 21.0,
            m_w: 1.5,
            I_c: 0.55,
            I_w: 0.0006,
            I_m: 0.01,
        }
    }

    /// The nominal parameters of the NTNA controller (Section IV-A):
    /// Table I with `d̄ = 0`, `m̄_c = 26 kg`, `Ī_c = 0.87 kg m²`.
    #[must_use]
    pub const fn nominal() -> Self {
        let mut p = Self::neurobot();
        p.d = 0.0;
        p.m_c = 26.0;
        p.I_c = 0.87;
        p
    }

    /// Validated constructor: every length and inertia positive (`d` any finite
    /// value, `m_w`, `I_w`, `I_m` non-negative). Returns the first bad value
    /// (see [`validate`](Self::validate)).
    ///
    /// Eight positional floats are easy to swap; the fields are public, so
    /// the same robot can be written with named fields and checked with
    /// [`checked`](Self::checked):
    ///
    /// ```
    /// use dualctl_core::RobotParams;
    /// let robot = RobotParams { m_c: 30.0, I_c: 0.8, ..RobotParams::neurobot() }.checked()?;
    /// assert_eq!(robot.r, 0.0625);
    /// assert!(RobotParams { r: -1.0, ..RobotParams::neurobot() }.checked().is_err());
    /// # Ok::<(), dualctl_core::RangeError>(())
    /// ```
    #[allow(clippy::too_many_arguments, non_snake_case)]
    pub fn new(
        r: f64,
        b: f64,
        d: f64,
        m_c: f64,
        m_w: f64,
        I_c: f64,
        I_w: f64,
        I_m: f64,
    ) -> Result<Self, RangeError> {
        let p = Self {
            r,
            b,
            d,
            m_c,
            m_w,
            I_c,
            I_w,
            I_m,
        };
        p.validate()?;
        Ok(p)
    }

    /// `self` if it passes [`validate`](Self::validate): the named-field
    /// alternative to [`new`](Self::new).
    pub fn checked(self) -> Result<Self, RangeError> {
        self.validate()?;
        Ok(self)
    }

    /// Checks every field against the range in its documentation, in field
    /// order; the first bad value is returned, keyed by its field name.
    pub fn validate(&self) -> Result<(), RangeError> {
        check(self.r > 0.0, "r", "r", self.r, "> 0 m")?;
        check(self.b > 0.0, "b", "b", self.b, "> 0 m")?;
        check(true, "d", "d", self.d, "finite (m)")?;
        check(self.m_c > 0.0, "m_c", "m_c", self.m_c, "> 0 kg")?;
        check(self.m_w >= 0.0, "m_w", "m_w", self.m_w, ">= 0 kg")?;
        check(self.I_c > 0.0, "I_c", "I_c", self.I_c, "> 0 kg m^2")?;
        check(self.I_w >= 0.0, "I_w", "I_w", self.I_w, ">= 0 kg m^2")?;
        check(self.I_m >= 0.0, "I_m", "I_m", self.I_m, ">= 0 kg m^2")?;
        Ok(())
    }

    /// The robot loaded with a point mass `mass` (kg) at signed distance
    /// `offset` (m) from `P_o` on the longitudinal axis (Section IV-A).
    ///
    /// The combined platform has `m_c' = m_c + m_p`, centre of mass
    /// `d' = (m_c d + m_p d_p) / m_c'`, and by the parallel-axis theorem
    /// `I_c' = I_c + m_c (d − d')² + m_p (d_p − d')²` about the new centre.
    /// Returns an error for a negative or non-finite mass (key `load_mass`)
    /// or offset (key `load_offset`), and for parameters (`self` or the
    /// result) that fail [`validate`](Self::validate).
    pub fn with_point_load(&self, mass: f64, offset: f64) -> Result<Self, RangeError> {
        self.check_point_load(mass, "load mass", offset)?;
        let m_new = self.m_c + mass;
        let d_new = (self.m_c * self.d + mass * offset) / m_new;
        let i_new = self.I_c
            + self.m_c * (self.d - d_new) * (self.d - d_new)
            + mass * (offset - d_new) * (offset - d_new);
        self.with_platform(m_new, d_new, i_new)
    }

    /// The robot with a point mass `mass` (kg) at `offset` (m) taken off: the
    /// inverse of [`with_point_load`](Self::with_point_load). Errors if the
    /// remaining platform would have no mass or no inertia (key `load_mass`),
    /// for a non-finite offset (key `load_offset`), and for parameters
    /// (`self` or the result) that fail [`validate`](Self::validate).
    pub fn without_point_load(&self, mass: f64, offset: f64) -> Result<Self, RangeError> {
        self.check_point_load(mass, "removed mass", offset)?;
        let m_new = self.m_c - mass;
        check(
            m_new > 0.0,
            "load_mass",
            "removed mass",
            mass,
            "< the platform mass",
        )?;
        let d_new = (self.m_c * self.d - mass * offset) / m_new;
        let i_new = self.I_c + self.m_c * (self.d - d_new) * (self.d - d_new)
            - mass * (offset - d_new) * (offset - d_new);
        // I about the new centre: I_c' = I_c + m_c (d − d')² − m (d_p − d')².
        check(
            i_new > 0.0,
            "load_mass",
            "removed mass",
            mass,
            "small enough to leave I_c > 0",
        )?;
        self.with_platform(m_new, d_new, i_new)
    }

    /// The checks common to [`with_point_load`](Self::with_point_load) and
    /// [`without_point_load`](Self::without_point_load), in this order:
    /// `mass >= 0` (key `load_mass`, symbol `mass_name`), a finite `offset`
    /// (key `load_offset`), and `self` valid.
    fn check_point_load(
        &self,
        mass: f64,
        mass_name: &'static str,
        offset: f64,
    ) -> Result<(), RangeError> {
        check(mass >= 0.0, "load_mass", mass_name, mass, ">= 0 kg")?;
        check(true, "load_offset", "load offset", offset, "finite (m)")?;
        self.validate()
    }

    /// The robot with the platform's `m_c`, `d` and `I_c` replaced, if it
    /// passes [`validate`](Self::validate).
    fn with_platform(&self, m_c: f64, d: f64, i_c: f64) -> Result<Self, RangeError> {
        let out = Self {
            m_c,
            d,
            I_c: i_c,
            ..*self
        };
        out.validate()?;
        Ok(out)
    }

    /// Total mass `m = m_c + 2 m_w`.
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.m_c + 2.0 * self.m_w
    }

    /// Total inertia about `P_o`, `I = I_c + m_c d² + 2 (I_m + m_w b²)`.
    #[must_use]
    pub fn total_inertia(&self) -> f64 {
        self.I_c + self.m_c * self.d * self.d + 2.0 * (self.I_m + self.m_w * self.b * self.b)
    }

    /// The reduced inertia matrix `M̄ = SᵀMS` of (5).
    #[must_use]
    pub fn mass_matrix(&self) -> Mat2 {
        let k = self.r * self.r / (4.0 * self.b * self.b);
        let m = self.total_mass();
        let i = self.total_inertia();
        let diag = k * (m * self.b * self.b + i) + self.I_w;
        let off = k * (m * self.b * self.b - i);
        Mat2::new(diag, off, off, diag)
    }

    /// `M̄⁻¹` in closed form (`M̄` has equal diagonals).
    #[must_use]
    pub fn mass_matrix_inverse(&self) -> Mat2 {
        let m = self.mass_matrix();
        let (a, c) = (m[(0, 0)], m[(0, 1)]);
        let det = a * a - c * c;
        Mat2::new(a / det, -c / det, -c / det, a / det)
    }

    /// The Coriolis/centripetal term `V̄(ν) = m_c d r³/(4b²) [ν_rν_l − ν_l², ν_rν_l − ν_r²]ᵀ`.
    #[must_use]
    pub fn coriolis(&self, nu: &Wheels) -> Wheels {
        coriolis_term(self.coriolis_coefficient(), nu)
    }

    /// The coefficient `m_c d r³/(4b²)` of [`coriolis`](Self::coriolis).
    #[must_use]
    pub fn coriolis_coefficient(&self) -> f64 {
        self.m_c * self.d * self.r * self.r * self.r / (4.0 * self.b * self.b)
    }

    /// The kinematic matrix `S(q)` of (1) (5 × 2), with the corrected first row.
    #[must_use]
    pub fn s_matrix(&self, phi: f64) -> SMatrix<f64, 5, 2> {
        let (r, b) = (self.r, self.b);
        let (c, s) = (cos(phi), sin(phi));
        SMatrix::<f64, 5, 2>::from_row_slice(&[
            0.5 * r * c,
            0.5 * r * c,
            0.5 * r * s,
            0.5 * r * s,
            0.5 * r / b,
            -0.5 * r / b,
            1.0,
            0.0,
            0.0,
            1.0,
        ])
    }

    /// The constraint matrix `A(q)` (3 × 5) of Section II-A1.
    #[must_use]
    pub fn a_matrix(&self, phi: f64) -> SMatrix<f64, 3, 5> {
        let (r, b) = (self.r, self.b);
        let (c, s) = (cos(phi), sin(phi));
        SMatrix::<f64, 3, 5>::from_row_slice(&[
            -s, c, 0.0, 0.0, 0.0, //
            c, s, b, -r, 0.0, //
            c, s, -b, 0.0, -r,
        ])
    }

    /// The full inertia matrix `M(q)` (5 × 5) of (4).
    #[must_use]
    pub fn full_mass_matrix(&self, phi: f64) -> SMatrix<f64, 5, 5> {
        let m = self.total_mass();
        let i = self.total_inertia();
        let md = self.m_c * self.d;
        let (c, s) = (cos(phi), sin(phi));
        let mut mm = SMatrix::<f64, 5, 5>::zeros();
        mm[(0, 0)] = m;
        mm[(1, 1)] = m;
        mm[(0, 2)] = -md * s;
        mm[(2, 0)] = -md * s;
        mm[(1, 2)] = md * c;
        mm[(2, 1)] = md * c;
        mm[(2, 2)] = i;
        mm[(3, 3)] = self.I_w;
        mm[(4, 4)] = self.I_w;
        mm
    }

    /// The velocity term `V(q, q̇)` (5-vector) of (4).
    #[must_use]
    pub fn full_velocity_term(&self, phi: f64, phi_dot: f64) -> Vector5<f64> {
        let md = self.m_c * self.d;
        Vector5::new(
            -md * phi_dot * phi_dot * cos(phi),
            -md * phi_dot * phi_dot * sin(phi),
            0.0,
            0.0,
            0.0,
        )
    }

    /// Body velocities `(v, ω)` from wheel speeds: `v = r(ν_r + ν_l)/2`,
    /// `ω = r(ν_r − ν_l)/(2b)`.
    #[must_use]
    pub fn body_velocity(&self, nu: &Wheels) -> (f64, f64) {
        body_velocity(0.5 * self.r, self.b, nu)
    }

    /// Wheel speeds from body velocities, the inverse of
    /// [`body_velocity`](Self::body_velocity): `ν_r = (v + bω)/r`,
    /// `ν_l = (v − bω)/r`.
    #[must_use]
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> Wheels {
        Wheels::new((v + self.b * omega) / self.r, (v - self.b * omega) / self.r)
    }

    /// Pose rate `ṗ` from (1).
    #[must_use]
    pub fn pose_rate(&self, pose: &Pose, nu: &Wheels) -> Pose {
        pose_rate(0.5 * self.r, self.b, pose[2], nu)
    }
}

/// `ṗ = [v cos φ, v sin φ, ω]` of (1) with `half_r = r/2` given: the one
/// formula behind [`RobotParams::pose_rate`] and [`Dynamics::pose_rate`]
/// (`libm::sincos`, one argument reduction; the bits of `sin` and `cos`).
#[inline]
fn pose_rate(half_r: f64, b: f64, phi: f64, nu: &Wheels) -> Pose {
    let (v, w) = body_velocity(half_r, b, nu);
    let (s, c) = libm::sincos(phi);
    Pose::new(v * c, v * s, w)
}

/// `V̄(ν)` of (5) with its coefficient `k = m_c d r³/(4b²)` given: the one
/// formula behind [`RobotParams::coriolis`] and [`Dynamics::coriolis`].
#[inline]
fn coriolis_term(k: f64, nu: &Wheels) -> Wheels {
    Wheels::new(
        k * (nu[0] * nu[1] - nu[1] * nu[1]),
        k * (nu[0] * nu[1] - nu[0] * nu[0]),
    )
}

/// `(v, ω)` of (1) with `half_r = r/2` given: the one formula behind
/// [`RobotParams::body_velocity`] and [`Dynamics::pose_rate`].
#[inline]
fn body_velocity(half_r: f64, b: f64, nu: &Wheels) -> (f64, f64) {
    (half_r * (nu[0] + nu[1]), half_r * (nu[0] - nu[1]) / b)
}

impl Default for RobotParams {
    fn default() -> Self {
        Self::neurobot()
    }
}

/// Viscous wheel friction `F̄(ν) = F_c ν`, `F_c = diag(F_r, F_l)` (N m s/rad).
///
/// Front-ends spell the pair `friction = [F_r, F_l]`, so the keys of
/// [`validate`](Self::validate)'s errors are `"friction[0]"` (right) and
/// `"friction[1]"` (left).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Friction {
    /// Right-wheel coefficient `F_r`. Range: `right >= 0`, finite.
    pub right: f64,
    /// Left-wheel coefficient `F_l`. Range: `left >= 0`, finite.
    pub left: f64,
}

impl Friction {
    /// Validated constructor: both coefficients finite and non-negative (see
    /// [`validate`](Self::validate)).
    pub fn new(right: f64, left: f64) -> Result<Self, RangeError> {
        let f = Self { right, left };
        f.validate()?;
        Ok(f)
    }

    /// Checks both coefficients: finite and `>= 0` (keys `friction[0]` for
    /// `right`, `friction[1]` for `left`).
    pub fn validate(&self) -> Result<(), RangeError> {
        check(
            self.right >= 0.0,
            "friction[0]",
            "friction_r",
            self.right,
            ">= 0 N m s/rad",
        )?;
        check(
            self.left >= 0.0,
            "friction[1]",
            "friction_l",
            self.left,
            ">= 0 N m s/rad",
        )?;
        Ok(())
    }

    /// The nominal friction of the NTNA controller, `F̄_c = diag(0.25, 0.25)`.
    #[must_use]
    pub const fn nominal() -> Self {
        Self {
            right: 0.25,
            left: 0.25,
        }
    }

    /// `F̄(ν) = F_c ν`.
    #[must_use]
    pub fn torque(&self, nu: &Wheels) -> Wheels {
        Wheels::new(self.right * nu[0], self.left * nu[1])
    }
}

/// A robot: physical parameters plus wheel friction. This is what the plant
/// integrates and what a computed-torque controller models.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Robot {
    /// Physical parameters (after any loading).
    pub params: RobotParams,
    /// Wheel friction.
    pub friction: Friction,
}

impl Robot {
    /// The nominal model of the NTNA controller (Section IV-A).
    #[must_use]
    pub const fn nominal() -> Self {
        Self {
            params: RobotParams::nominal(),
            friction: Friction::nominal(),
        }
    }

    /// [`RobotParams::validate`] then [`Friction::validate`] (keys as there:
    /// `"r"`, …, `"I_m"`, `"friction[0]"`, `"friction[1]"`).
    pub fn validate(&self) -> Result<(), RangeError> {
        self.params.validate()?;
        self.friction.validate()
    }

    /// Wheel acceleration from (5): `ν̇ = M̄⁻¹ (τ − V̄(ν) − F̄(ν))`.
    ///
    /// This recomputes `M̄⁻¹` on every call; a loop that evaluates (5) many
    /// times for one robot should use [`dynamics`](Self::dynamics) once and
    /// [`Dynamics::wheel_acceleration`] (bit-identical).
    #[must_use]
    pub fn wheel_acceleration(&self, nu: &Wheels, tau: &Wheels) -> Wheels {
        self.dynamics().wheel_acceleration(nu, tau)
    }

    /// The robot's right-hand side of (1) and (5) with the coefficients
    /// precomputed ([`Dynamics`]).
    #[must_use]
    pub fn dynamics(&self) -> Dynamics {
        Dynamics::new(self)
    }

    /// `f(ν) = −T M̄⁻¹ (V̄(ν) + F̄(ν))` of (7).
    #[must_use]
    pub fn discrete_f(&self, nu: &Wheels, period: f64) -> Wheels {
        -(self.params.mass_matrix_inverse() * (self.params.coriolis(nu) + self.friction.torque(nu)))
            * period
    }

    /// `G = T M̄⁻¹` of (7).
    #[must_use]
    pub fn discrete_g(&self, period: f64) -> Mat2 {
        self.params.mass_matrix_inverse() * period
    }

    /// One step of the Euler model (6): `ν_{k+1} = ν_k + f(ν_k) + G τ_k`.
    #[must_use]
    pub fn discrete_step(&self, nu: &Wheels, tau: &Wheels, period: f64) -> Wheels {
        nu + self.discrete_f(nu, period) + self.discrete_g(period) * tau
    }

    /// Kinetic energy `½ νᵀ M̄ ν` (J).
    #[must_use]
    pub fn kinetic_energy(&self, nu: &Wheels) -> f64 {
        0.5 * nu.dot(&(self.params.mass_matrix() * nu))
    }
}

/// The continuous-time model (1)+(5) of one [`Robot`] with its
/// state-independent coefficients computed once: `r/2` and `b` of the
/// kinematics (1), `M̄⁻¹` and the Coriolis coefficient `m_c d r³/(4b²)` of
/// the dynamics (5), and the friction `F_c`.
///
/// [`pose_rate`](Self::pose_rate) and
/// [`wheel_acceleration`](Self::wheel_acceleration) are bit-identical to
/// [`RobotParams::pose_rate`] and [`Robot::wheel_acceleration`]: every
/// coefficient is computed by the same expression, and every operation on
/// the state is the same, in the same order (tested). They save the
/// divisions of `M̄⁻¹` and of the Coriolis coefficient, and one argument
/// reduction (`libm::sincos` in place of `sin` and `cos`, which return the
/// same bits; tested), on each evaluation.
///
/// A plain value (`Copy`, no allocation); rebuild it when the robot changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// `r/2` (m).
    half_r: f64,
    /// `b` (m).
    b: f64,
    /// `M̄⁻¹` ([`RobotParams::mass_matrix_inverse`]).
    mass_inverse: Mat2,
    /// `m_c d r³/(4b²)` ([`RobotParams::coriolis_coefficient`]).
    coriolis: f64,
    /// `F_c`.
    friction: Friction,
}

impl Dynamics {
    /// The coefficients of `robot`.
    #[must_use]
    pub fn new(robot: &Robot) -> Self {
        let p = &robot.params;
        Self {
            half_r: 0.5 * p.r,
            b: p.b,
            mass_inverse: p.mass_matrix_inverse(),
            coriolis: p.coriolis_coefficient(),
            friction: robot.friction,
        }
    }

    /// `M̄⁻¹`.
    #[must_use]
    pub fn mass_matrix_inverse(&self) -> &Mat2 {
        &self.mass_inverse
    }

    /// `V̄(ν)` of (5), as [`RobotParams::coriolis`].
    #[must_use]
    #[inline]
    pub fn coriolis(&self, nu: &Wheels) -> Wheels {
        coriolis_term(self.coriolis, nu)
    }

    /// Pose rate `ṗ = [v cos φ, v sin φ, ω]` of (1) at heading `phi`, as
    /// [`RobotParams::pose_rate`].
    #[must_use]
    #[inline]
    pub fn pose_rate(&self, phi: f64, nu: &Wheels) -> Pose {
        pose_rate(self.half_r, self.b, phi, nu)
    }

    /// Wheel acceleration `ν̇ = M̄⁻¹ (τ − V̄(ν) − F̄(ν))` of (5), as
    /// [`Robot::wheel_acceleration`].
    #[must_use]
    #[inline]
    pub fn wheel_acceleration(&self, nu: &Wheels, tau: &Wheels) -> Wheels {
        self.mass_inverse * (tau - self.coriolis(nu) - self.friction.torque(nu))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn loaded(mass: f64, off: f64) -> RobotParams {
        RobotParams::neurobot().with_point_load(mass, off).unwrap()
    }

    proptest! {
        #[test]
        fn a_times_s_is_zero(phi in -10.0f64..10.0, mass in 0.0f64..10.0, off in -0.5f64..0.5) {
            let p = loaded(mass, off);
            let prod = p.a_matrix(phi) * p.s_matrix(phi);
            prop_assert!(prod.norm() < 1e-14);
        }

        #[test]
        fn mbar_spd_and_equals_stms(phi in -10.0f64..10.0, mass in 0.0f64..10.0, off in -0.5f64..0.5) {
            let p = loaded(mass, off);
            let m = p.mass_matrix();
            prop_assert_eq!(m[(0, 1)], m[(1, 0)]);
            prop_assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0);
            let s = p.s_matrix(phi);
            let stms = s.transpose() * p.full_mass_matrix(phi) * s;
            prop_assert!((stms - m).norm() < 1e-12 * m.norm());
        }

        /// V̄(ν) = SᵀMṠν + SᵀV (5), with Ṡ computed by central differences in φ.
        #[test]
        fn vbar_matches_lagrangian_reduction(phi in -3.0f64..3.0, nr in -20.0f64..20.0, nl in -20.0f64..20.0,
                                              mass in 0.0f64..10.0, off in -0.5f64..0.5) {
            let p = loaded(mass, off);
            let nu = Wheels::new(nr, nl);
            let (_, w) = p.body_velocity(&nu);
            let h = 1e-6;
            let s_dot = (p.s_matrix(phi + h) - p.s_matrix(phi - h)) * (w / (2.0 * h));
            let s = p.s_matrix(phi);
            let v = s.transpose() * p.full_mass_matrix(phi) * s_dot * nu
                + s.transpose() * p.full_velocity_term(phi, w);
            let vb = p.coriolis(&nu);
            prop_assert!((v - vb).norm() < 1e-6 * (1.0 + vb.norm()), "{v} vs {vb}");
        }

        #[test]
        fn g_symmetric_equal_diagonals(mass in 0.0f64..10.0, off in -0.5f64..0.5, t in 1e-3f64..0.1) {
            let r = Robot { params: loaded(mass, off), friction: Friction::nominal() };
            let g = r.discrete_g(t);
            prop_assert!((g[(0, 1)] - g[(1, 0)]).abs() <= 1e-15 * g.norm());
            prop_assert!((g[(0, 0)] - g[(1, 1)]).abs() <= 1e-15 * g.norm());
            let m = r.params.mass_matrix();
            prop_assert!((g * m / t - Mat2::identity()).norm() < 1e-12);
        }

        #[test]
        fn coriolis_does_no_work(nr in -30.0f64..30.0, nl in -30.0f64..30.0, off in -0.5f64..0.5) {
            let p = loaded(5.0, off);
            let nu = Wheels::new(nr, nl);
            prop_assert!(nu.dot(&p.coriolis(&nu)).abs() < 1e-12 * (1.0 + nu.norm_squared() * nu.norm()));
        }
    }

    /// `libm::sincos(x)` returns the bits of `(libm::sin(x), libm::cos(x))`
    /// ([`Dynamics::pose_rate`] relies on it). By the source of libm 0.2:
    /// the same `rem_pio2`, `k_sin`, `k_cos` and quadrant table; below
    /// `|x| < 2^-27 √2` `(x, 1)`; between that and `2^-26`, where `sin`
    /// returns `x` and `sincos` `k_sin(x, 0, 0)`, the correction `x³/6` is
    /// below half an ulp of `x`, so both are `x`.
    fn assert_sincos_bits(x: f64) {
        let (s, c) = libm::sincos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (libm::sin(x).to_bits(), libm::cos(x).to_bits()),
            "x = {x:e} ({:#018x})",
            x.to_bits()
        );
    }

    /// `x` and its neighbours within `ulps` representable values.
    fn around(x: f64, ulps: u64, mut f: impl FnMut(f64)) {
        let b = x.to_bits();
        for d in 0..=ulps {
            f(f64::from_bits(b.wrapping_add(d)));
            f(f64::from_bits(b.wrapping_sub(d)));
        }
    }

    #[test]
    fn sincos_is_bitwise_sin_and_cos_at_the_edges() {
        for x in [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1e6,
            -1e6,
        ] {
            assert_sincos_bits(x);
        }
        // Subnormals and every binade below 2^-26, both signs.
        around(f64::from_bits(1), 1000, assert_sincos_bits);
        for e in 26..=1074 {
            let x = libm::ldexp(1.0, -e);
            around(x, 64, assert_sincos_bits);
            around(-x, 64, assert_sincos_bits);
        }
        // The branch thresholds of sin, cos and sincos (high words
        // 0x3e46a09e = 2^-27 √2, 0x3e500000 = 2^-26, 0x3fe921fb ≈ π/4,
        // 0x7ff00000 = inf), crossed from below and above.
        for hi in [
            0x3e46_a09e_u64,
            0x3e50_0000,
            0x3fe9_21fb,
            0x3fe9_21fc,
            0x7fef_ffff,
        ] {
            for sign in [0, 1u64 << 63] {
                let x = f64::from_bits(sign | hi << 32);
                around(x, 4096, assert_sincos_bits);
                around(
                    f64::from_bits(sign | hi << 32 | 0xffff_ffff),
                    4096,
                    assert_sincos_bits,
                );
            }
        }
        // Multiples of π/4 (every quadrant and octant boundary of the
        // reduction) up to |x| ≈ 1.6e6, and beyond where rem_pio2 switches
        // to its large-argument path (|x| ≥ 2^20 π/2).
        for k in -20_000..=20_000 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_4;
            around(x, 8, assert_sincos_bits);
        }
        for k in 0..2000 {
            let x = 1e6 * libm::pow(1.01, f64::from(k));
            around(x, 2, assert_sincos_bits);
            around(-x, 2, assert_sincos_bits);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn sincos_is_bitwise_sin_and_cos_on_any_bits(bits in any::<u64>()) {
            assert_sincos_bits(f64::from_bits(bits));
        }

        #[test]
        fn sincos_is_bitwise_sin_and_cos_up_to_1e6(x in -1e6f64..1e6) {
            assert_sincos_bits(x);
        }

        #[test]
        fn sincos_is_bitwise_sin_and_cos_near_zero(x in -1e-7f64..1e-7) {
            assert_sincos_bits(x);
        }
    }

    proptest! {
        /// [`Dynamics`] gives the bits of the formulas of (1) and (5)
        /// evaluated as they were before it existed (written out here),
        /// for heavy loads, any friction and wheel speeds up to the
        /// divergence threshold.
        #[test]
        fn dynamics_is_bitwise_the_direct_formulas(
            mass in 0.0f64..50.0, off in -0.5f64..0.5, fr in 0.0f64..1.0, fl in 0.0f64..1.0,
            phi in -1e4f64..1e4, nr in -2500.0f64..2500.0, nl in -2500.0f64..2500.0,
            tr in -50.0f64..50.0, tl in -50.0f64..50.0,
        ) {
            let robot = Robot { params: loaded(mass, off), friction: Friction::new(fr, fl).unwrap() };
            let p = &robot.params;
            let (nu, tau) = (Wheels::new(nr, nl), Wheels::new(tr, tl));
            // The pose rate (1) and ν̇ of (5) as written before `Dynamics`.
            let v = 0.5 * p.r * (nu[0] + nu[1]);
            let w = 0.5 * p.r * (nu[0] - nu[1]) / p.b;
            let pose_rate = Pose::new(v * cos(phi), v * sin(phi), w);
            let m = p.mass_matrix();
            let (a, c) = (m[(0, 0)], m[(0, 1)]);
            let det = a * a - c * c;
            let m_inv = Mat2::new(a / det, -c / det, -c / det, a / det);
            let k = p.m_c * p.d * p.r * p.r * p.r / (4.0 * p.b * p.b);
            let coriolis = Wheels::new(
                k * (nu[0] * nu[1] - nu[1] * nu[1]),
                k * (nu[0] * nu[1] - nu[0] * nu[0]),
            );
            let friction = Wheels::new(fr * nu[0], fl * nu[1]);
            let acc = m_inv * (tau - coriolis - friction);

            let same = |a: &[f64], b: &[f64]| {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
            };
            let d = robot.dynamics();
            let rate = d.pose_rate(phi, &nu);
            prop_assert!(same(rate.as_slice(), pose_rate.as_slice()), "{rate} vs {pose_rate}");
            let rate = p.pose_rate(&Pose::new(1.0, 2.0, phi), &nu);
            prop_assert!(same(rate.as_slice(), pose_rate.as_slice()), "{rate} vs {pose_rate}");
            let a = d.wheel_acceleration(&nu, &tau);
            prop_assert!(same(a.as_slice(), acc.as_slice()), "{a} vs {acc}");
            let a = robot.wheel_acceleration(&nu, &tau);
            prop_assert!(same(a.as_slice(), acc.as_slice()), "{a} vs {acc}");
            let v = p.coriolis(&nu);
            prop_assert!(same(v.as_slice(), coriolis.as_slice()), "{v} vs {coriolis}");
            prop_assert!(same(d.mass_matrix_inverse().as_slice(), m_inv.as_slice()));
        }
    }

    #[test]
    fn load_at_axle_changes_mass_only() {
        let p = RobotParams::neurobot();
        let q = p.with_point_load(4.0, 0.0).unwrap();
        assert_eq!(q.m_c, 25.0);
        assert_eq!(q.d, 0.0);
        assert_eq!(q.I_c, p.I_c);
    }

    #[test]
    fn parallel_axis_hand_computation() {
        // 21 kg platform with P_c at P_o plus 10 kg at +0.42 m:
        // d' = 10·0.42/31 = 0.135483870967..., I' = 0.55 + 21 d'² + 10 (0.42 − d')².
        let q = RobotParams::neurobot().with_point_load(10.0, 0.42).unwrap();
        let d = 4.2 / 31.0;
        assert!((q.d - d).abs() < 1e-15);
        assert!((q.m_c - 31.0).abs() < 1e-15);
        let i = 0.55 + 21.0 * d * d + 10.0 * (0.42 - d) * (0.42 - d);
        assert!((q.I_c - i).abs() < 1e-14);
        // Equivalently: I about P_o is conserved: I_c' + m_c' d'² = I_c + m_p d_p².
        assert!((q.I_c + q.m_c * q.d * q.d - (0.55 + 10.0 * 0.42 * 0.42)).abs() < 1e-14);
        assert!(RobotParams::neurobot().with_point_load(-1.0, 0.0).is_err());
        assert!(RobotParams::neurobot()
            .with_point_load(1.0, f64::NAN)
            .is_err());
    }

    #[test]
    fn removing_a_load_undoes_adding_it() {
        let p = RobotParams::neurobot();
        let q = p
            .with_point_load(6.0, 0.35)
            .unwrap()
            .without_point_load(6.0, 0.35)
            .unwrap();
        assert!(
            (q.m_c - p.m_c).abs() < 1e-12 && q.d.abs() < 1e-12 && (q.I_c - p.I_c).abs() < 1e-12
        );
        assert!(p.without_point_load(30.0, 0.0).is_err());
    }

    #[test]
    fn deadbeat_identity_discrete() {
        let r = Robot {
            params: loaded(7.0, -0.3),
            friction: Friction::new(0.4, 0.1).unwrap(),
        };
        let nu = Wheels::new(3.0, -2.0);
        let target = Wheels::new(4.0, 1.0);
        let t = 0.05;
        let tau = r.discrete_g(t).try_inverse().unwrap() * (target - nu - r.discrete_f(&nu, t));
        assert!((r.discrete_step(&nu, &tau, t) - target).norm() < 1e-12);
    }
}
