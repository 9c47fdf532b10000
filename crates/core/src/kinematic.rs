//! The Kanayama kinematic controller (9) of Section III-A.

use crate::error::{check, RangeError};
use crate::math::{cos, sin, Pose, Wheels};
use crate::robot::RobotParams;

/// Gains `k₁` (1/s), `k₂` (1/m²), `k₃` (1/m) of the kinematic law (9).
///
/// The paper does not give them. The defaults `k₁ = 3 s⁻¹`, `k₂ = 16 m⁻²`,
/// `k₃ = 8 m⁻¹` make the linearised lateral/heading error dynamics
/// `ë₂ + k₃ v ė₂ + k₂ v² e₂ = 0` critically damped (`k₃ = 2√k₂`) with natural
/// frequency `4 v` rad/s, i.e. 4 rad/s at 1 m/s: fast against the demanding
/// trajectory yet slow against the 20 Hz control rate (`ω_n T = 0.2`).
///
/// [`validate`](Self::validate) checks the ranges given on each field; the
/// error's key is the field name.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KinematicGains {
    /// `k₁`: longitudinal error gain (1/s). Range: `k1 > 0`, finite.
    pub k1: f64,
    /// `k₂`: lateral error gain (1/m²). Range: `k2 > 0`, finite.
    pub k2: f64,
    /// `k₃`: heading error gain (1/m). Range: `k3 > 0`, finite.
    pub k3: f64,
}

impl KinematicGains {
    /// Validated constructor: all three gains finite and positive (see
    /// [`validate`](Self::validate)).
    pub fn new(k1: f64, k2: f64, k3: f64) -> Result<Self, RangeError> {
        let g = Self { k1, k2, k3 };
        g.validate()?;
        Ok(g)
    }

    /// Checks, in field order: `k1 > 0`, `k2 > 0`, `k3 > 0`, all finite.
    pub fn validate(&self) -> Result<(), RangeError> {
        check(self.k1 > 0.0, "k1", "k1", self.k1, "> 0 1/s")?;
        check(self.k2 > 0.0, "k2", "k2", self.k2, "> 0 1/m^2")?;
        check(self.k3 > 0.0, "k3", "k3", self.k3, "> 0 1/m")?;
        Ok(())
    }
}

impl Default for KinematicGains {
    fn default() -> Self {
        Self {
            k1: 3.0,
            k2: 16.0,
            k3: 8.0,
        }
    }
}

/// The discrete-time Kanayama law (9):
///
/// ```text
/// ν_c = C [ v_r cos e₃ + k₁ e₁                  ],   C = [ 1/r   b/r ]
///         [ ω_r + k₂ v_r e₂ + k₃ v_r sin e₃     ]        [ 1/r  −b/r ].
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicController {
    /// The gains (see [`KinematicGains::validate`]).
    pub gains: KinematicGains,
    /// Wheel radius `r` used by `C` (m). Range: `r > 0`, finite.
    pub r: f64,
    /// Half axle `b` used by `C` (m). Range: `b > 0`, finite.
    pub b: f64,
}

impl KinematicController {
    /// A law for a robot with the given geometry (only its wheel radius
    /// `r` and half axle `b` are used; see [`with_geometry`](Self::with_geometry)
    /// to give them alone).
    #[must_use]
    pub fn new(gains: KinematicGains, geometry: &RobotParams) -> Self {
        Self {
            gains,
            r: geometry.r,
            b: geometry.b,
        }
    }

    /// A law for wheel radius `r` and half axle `b` (m), validated
    /// ([`validate`](Self::validate): keys `k1`…`k3`, `r`, `b`).
    pub fn with_geometry(gains: KinematicGains, r: f64, b: f64) -> Result<Self, RangeError> {
        let law = Self { gains, r, b };
        law.validate()?;
        Ok(law)
    }

    /// Checks the gains ([`KinematicGains::validate`]), then `r > 0` and
    /// `b > 0` (keys `r`, `b`, as for [`RobotParams`]).
    pub fn validate(&self) -> Result<(), RangeError> {
        self.gains.validate()?;
        check(self.r > 0.0, "r", "r", self.r, "> 0 m")?;
        check(self.b > 0.0, "b", "b", self.b, "> 0 m")?;
        Ok(())
    }

    /// The body-velocity command `[v_c, ω_c]` of (9) before conversion by `C`.
    #[must_use]
    pub fn body_command(&self, v_r: f64, omega_r: f64, e: &Pose) -> (f64, f64) {
        let g = &self.gains;
        (
            v_r * cos(e[2]) + g.k1 * e[0],
            omega_r + g.k2 * v_r * e[1] + g.k3 * v_r * sin(e[2]),
        )
    }

    /// The wheel-speed command `ν_c` of (9) (rad/s).
    #[must_use]
    pub fn command(&self, v_r: f64, omega_r: f64, e: &Pose) -> Wheels {
        let (v, w) = self.body_command(v_r, omega_r, e);
        Wheels::new((v + self.b * w) / self.r, (v - self.b * w) / self.r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::tracking_error;

    /// Under perfect velocity tracking the pose obeys (1) with the commanded
    /// speeds. From a 0.5 m / 0.3 rad error on a circle the error must decay.
    #[test]
    fn converges_under_perfect_velocity_tracking() {
        let geom = RobotParams::neurobot();
        let kin = KinematicController::new(KinematicGains::default(), &geom);
        let (v_r, w_r) = (0.5, 0.25); // circle of radius 2 m
        let reference = |t: f64| {
            let a = w_r * t;
            Pose::new(2.0 * libm::sin(a), 2.0 - 2.0 * libm::cos(a), a)
        };
        let mut p = Pose::new(-0.3, 0.4, -0.3); // |xy| = 0.5 m, 0.3 rad
        let dt = 1e-3;
        let mut t = 0.0;
        let e0 = tracking_error(&reference(0.0), &p).norm();
        let mut max_late = 0.0f64;
        while t < 30.0 {
            let e = tracking_error(&reference(t), &p);
            let nu = kin.command(v_r, w_r, &e);
            p += geom.pose_rate(&p, &nu) * dt;
            t += dt;
            if t > 20.0 {
                max_late = max_late.max(tracking_error(&reference(t), &p).norm());
            }
        }
        assert!(e0 > 0.5);
        assert!(max_late < 1e-3, "late error {max_late}");
    }

    #[test]
    fn command_is_inverse_of_body_velocity() {
        let geom = RobotParams::neurobot();
        let kin = KinematicController::new(KinematicGains::default(), &geom);
        let nu = kin.command(0.8, -0.4, &Pose::zeros());
        let (v, w) = geom.body_velocity(&nu);
        assert!((v - 0.8).abs() < 1e-14 && (w + 0.4).abs() < 1e-14);
        assert!(KinematicGains::new(0.0, 1.0, 1.0).is_err());
    }
}
