//! A *realistic* Neurobot plant for Section IV-B in simulation: the plant
//! (1)+(5) of [`crate::plant`] with the effects a real drive train adds,
//! each of which can be switched off ([`RealisticEffects`]).
//!
//! # The drive train the paper describes
//! Each wheel (125 mm diameter, so `r = 0.0625 m`) is driven by a 70 W, 24 V
//! maxon permanent-magnet DC motor through a 113:1 planetary gearbox, with a
//! 500 pulses-per-revolution optical encoder on the motor shaft; an inner
//! torque (current) loop runs at 10 kHz, the outer loop at 200 Hz, and the
//! requested torque is limited by a saturation function "so as not to damage
//! the electronic circuitry driving the motors".
//!
//! The paper names neither the motor nor the gearbox. The figures below are
//! those of a **plausible** match, a maxon RE 36 (Ø36 mm, graphite brushes,
//! 70 W) with the 24 V winding and a GP 42 C three-stage planetary gearhead
//! (113:1 is one of its standard ratios), as listed in the maxon catalogue
//! (quoted from the catalogue's data-sheet format; check them against the
//! current data sheet before relying on them): see [`MotorData::RE36_24V`]
//! and [`DriveTrain::NEUROBOT`].
//!
//! # The model
//! The state is `[x, y, φ, ν_r, ν_l, θ_r, θ_l, τ_a,r, τ_a,l]` (pose, wheel
//! speeds, wheel angles, torque delivered at each wheel), integrated with
//! RK4 over the *inner-loop ticks* of the period (default 50 ticks of 0.1 ms
//! at `T = 5 ms`, the 10 kHz inner loop), more substeps when the state is
//! stiff (see [`RealisticPlant::advance`]):
//!
//! ```text
//! ẋ = (r/2)(ν_r+ν_l) cos φ,  ẏ = (r/2)(ν_r+ν_l) sin φ,  φ̇ = (r/2b)(ν_r−ν_l),        (1)
//! M̄ ν̇ = τ_a − V̄(ν) − F_v ν − F_C tanh(ν / ν_s),                                   (5) + Coulomb
//! θ̇ = ν,
//! τ̇_a = (sat(τ_req; ν) − τ_a) / τ_lag,
//! ```
//!
//! with the *true* robot's `M̄`, `V̄`, `F_v` (Table I changed by a stated
//! [`ParameterMismatch`]), and per wheel and per tick
//! `sat(τ; ν) = clamp(τ, lo(ν), hi(ν))`:
//!
//! * **torque saturation** (`±τ_max`, default [`DriveTrain::continuous_wheel_torque`]
//!   = 0.0767 N m × 113 × 0.72 = 6.24 N m): the motor's maximum continuous
//!   torque through the gearbox. This is the figure used because a current
//!   limit that protects the drive electronics for an unbounded time must
//!   not exceed the motor's continuous (thermal) current, 2.08 A, which is
//!   also below the 3 A continuous rating of the LMD18200 H-bridge the paper
//!   names; the 6 A peak rating of the bridge (≈ 18 N m at the wheel) and the
//!   motor's stall torque (≈ 0.76 N m, ≈ 62 N m at the wheel) are far above
//!   what a cautious designer would allow.
//! * **back-EMF (voltage) limit**: with supply `V = 24 V`, winding resistance
//!   `R` and torque constant `k_t` (= back-EMF constant in SI), the motor
//!   current is confined to `[(−V − k_t N ν)/R, (V − k_t N ν)/R]`, so the
//!   wheel torque to `N η k_t` times that interval. Near the no-load speed
//!   (`V / (k_t N)` = 5.76 rad/s at the wheel, 0.36 m/s at the rim) no more
//!   driving torque is available: Neurobot cannot reach the 1 m/s of the
//!   simulated trajectory of Fig. 5, which is why the tracking experiment
//!   uses a slower trajectory.
//! * **inner torque loop** as a first-order lag with time constant
//!   `τ_lag = 1 ms` (default): a pole-placement current loop with integral
//!   action sampled at 10 kHz is typically designed for a closed-loop time
//!   constant of about ten samples, and the 2 kHz fourth-order Bessel
//!   anti-aliasing filter of the current measurement adds about 0.2 ms of
//!   group delay. `τ_a` is a convex combination of past saturated commands,
//!   so it never leaves `[−τ_max, τ_max]` either.
//! * **Coulomb friction** `F_C tanh(ν/ν_s)`, `F_C = (0.35, 0.30) N m`,
//!   `ν_s = 0.02 rad/s` (default): brush and gearbox friction (a no-load
//!   current of ~0.1 A is 3.7 mN m at the motor, ~0.4 N m at the wheel
//!   before efficiency) plus rolling resistance of solid rubber wheels
//!   (`c_rr ≈ 0.02`: 0.15 N m per wheel for a 24 kg robot), split unequally
//!   between the wheels. The tanh regularisation replaces stiction by a steep
//!   viscous law below ~`ν_s`; viscous friction `F_v` is part of
//!   [`ParameterMismatch`].
//! * **encoder**: the counts `c = ⌊θ · C / 2π⌋`, with `C = 500 · m · 113`
//!   counts per wheel revolution for counting mode `m` ([`EncoderMode`],
//!   default ×4 quadrature decoding, `C = 226 000`), differenced over the
//!   period: `ν_meas,k = (c_k − c_{k−1}) · 2π / (C T)`, an exact multiple of
//!   the quantum `2π/(C T)` (5.56·10⁻³ rad/s at ×4 and `T = 5 ms`,
//!   2.22·10⁻² rad/s at ×1). It is the *mean* speed over the last period,
//!   i.e. delayed by `T/2`, which the controller's model (6) does not know.
//! * **parameter mismatch** ([`ParameterMismatch`]): `m_c` +10 %, `I_c`
//!   +20 %, `d = +1 cm`, true viscous friction `F_v = (0.08, 0.10) N m s/rad`
//!   instead of the nominal guess 0.25, and the motor rotor's inertia
//!   reflected through the gearbox, `N² J_rotor = 113² · 67.7 g cm²
//!   = 0.0864 kg m²` per wheel, added to `I_w` — Table I's
//!   `I_w = 0.0006 kg m²` is the wheel alone, but at the wheel the rotor
//!   weighs in 140 times more.
//!
//! With every effect off the plant is (1)+(5) on the nominal model
//! ([`RealisticConfig::nominal`]) with exact wheel speeds, so the nominal
//! computed-torque controller is then perfectly tuned.

use crate::plant::{Integrator, PlantState};
use dualctl_core::math::{sigmoid, wrap_angle, Pose, Wheels, PI};
use dualctl_core::{Friction, RangeError, Robot, RobotParams};

/// Electrical and mechanical data of one drive motor (at the motor shaft, SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MotorData {
    /// Torque constant `k_t` (N m/A), equal to the back-EMF constant (V s/rad).
    pub torque_constant: f64,
    /// Terminal resistance `R` (Ω).
    pub terminal_resistance: f64,
    /// Supply voltage `V` available to the H-bridge (V).
    pub supply_voltage: f64,
    /// Maximum continuous torque (N m).
    pub continuous_torque: f64,
    /// Rotor inertia `J_rotor` (kg m²).
    pub rotor_inertia: f64,
}

impl MotorData {
    /// A maxon RE 36, 70 W, 24 V winding (graphite brushes), catalogue-style
    /// values: `k_t = 36.9 mN m/A` (speed constant 259 rpm/V, no-load speed
    /// ≈ 6200 rpm at 24 V), `R = 1.16 Ω`, maximum continuous torque
    /// 76.7 mN m (continuous current 2.08 A), rotor inertia 67.7 g cm².
    pub const RE36_24V: Self = Self {
        torque_constant: 0.0369,
        terminal_resistance: 1.16,
        supply_voltage: 24.0,
        continuous_torque: 0.0767,
        rotor_inertia: 67.7e-7,
    };
}

/// The drive train of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DriveTrain {
    /// The motor.
    pub motor: MotorData,
    /// Gear reduction `N` (motor revolutions per wheel revolution).
    pub gear_ratio: f64,
    /// Gearbox efficiency `η` (only used for the torque limits; the losses
    /// themselves are the wheel friction).
    pub gear_efficiency: f64,
    /// Encoder pulses per motor revolution (per channel).
    pub encoder_ppr: u32,
}

impl DriveTrain {
    /// Neurobot (Section IV-B): [`MotorData::RE36_24V`], 113:1 gearbox with
    /// the 72 % efficiency of a three-stage maxon GP 42 C, 500 pulses per
    /// revolution encoder.
    pub const NEUROBOT: Self = Self {
        motor: MotorData::RE36_24V,
        gear_ratio: 113.0,
        gear_efficiency: 0.72,
        encoder_ppr: 500,
    };

    /// The motor's continuous torque at the wheel, `τ_cont N η`
    /// (6.24 N m for [`NEUROBOT`](Self::NEUROBOT)).
    #[must_use]
    pub fn continuous_wheel_torque(&self) -> f64 {
        self.motor.continuous_torque * self.gear_ratio * self.gear_efficiency
    }

    /// The rotor inertia reflected to the wheel, `N² J_rotor` (kg m²).
    #[must_use]
    pub fn reflected_rotor_inertia(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.motor.rotor_inertia
    }

    /// The wheel speed at which the back-EMF equals the supply voltage,
    /// `V / (k_t N)` (rad/s).
    #[must_use]
    pub fn no_load_wheel_speed(&self) -> f64 {
        self.motor.supply_voltage / (self.motor.torque_constant * self.gear_ratio)
    }

    /// The wheel torque interval the voltage allows at wheel speed `nu`:
    /// `N η k_t [(−V − k_t N ν)/R, (V − k_t N ν)/R]`.
    #[must_use]
    pub fn voltage_torque_bounds(&self, nu: f64) -> (f64, f64) {
        let m = &self.motor;
        let k = self.gear_ratio * self.gear_efficiency * m.torque_constant / m.terminal_resistance;
        let emf = m.torque_constant * self.gear_ratio * nu;
        (k * (-m.supply_voltage - emf), k * (m.supply_voltage - emf))
    }
}

impl Default for DriveTrain {
    fn default() -> Self {
        Self::NEUROBOT
    }
}

crate::named_enum! {
    /// How the encoder interface counts the two quadrature channels.
    #[derive(Default)]
    pub enum EncoderMode ("encoder mode") {
        /// Rising edges of channel A only: 500 counts per motor revolution.
        X1 = "x1",
        /// Both edges of channel A: 1000 counts per motor revolution.
        X2 = "x2",
        /// Both edges of both channels (quadrature ×4 decoding, as incremental
        /// encoder interfaces such as the MicroAutoBox's do): 2000 counts per
        /// motor revolution (default).
        #[default]
        X4 = "x4",
    }
}

impl EncoderMode {
    /// Counts per encoder pulse.
    #[must_use]
    pub fn multiplier(&self) -> u32 {
        match self {
            EncoderMode::X1 => 1,
            EncoderMode::X2 => 2,
            EncoderMode::X4 => 4,
        }
    }
}

/// Which realistic effects are active (all on by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct RealisticEffects {
    /// The inner torque loop's first-order lag (off: the saturated command
    /// is delivered instantly).
    pub torque_lag: bool,
    /// The `±τ_max` torque saturation.
    pub saturation: bool,
    /// The speed-dependent back-EMF (supply voltage) limit.
    pub back_emf: bool,
    /// Coulomb wheel friction.
    pub coulomb_friction: bool,
    /// Quantised encoder speeds (off: the exact instantaneous `ν_k`).
    pub encoder: bool,
    /// The true robot differs from the nominal one (off: the true robot is
    /// the nominal model).
    pub parameter_mismatch: bool,
}

impl RealisticEffects {
    /// Every effect on.
    pub const ALL: Self = Self {
        torque_lag: true,
        saturation: true,
        back_emf: true,
        coulomb_friction: true,
        encoder: true,
        parameter_mismatch: true,
    };
    /// Every effect off: the ideal plant (1)+(5) on the nominal model.
    pub const NONE: Self = Self {
        torque_lag: false,
        saturation: false,
        back_emf: false,
        coulomb_friction: false,
        encoder: false,
        parameter_mismatch: false,
    };
}

impl Default for RealisticEffects {
    fn default() -> Self {
        Self::ALL
    }
}

/// How the true robot differs from Table I (applied when
/// [`RealisticEffects::parameter_mismatch`] is on).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ParameterMismatch {
    /// True `m_c` / Table I `m_c` (default 1.10: 23.1 kg; cabling, fixings).
    pub m_c_scale: f64,
    /// True `I_c` / Table I `I_c` (default 1.20: 0.66 kg m²).
    pub i_c_scale: f64,
    /// True `d` (m; default +0.01: the centre of mass 1 cm ahead of the axle).
    pub d: f64,
    /// True viscous friction `F_v` (N m s/rad; default right 0.08, left 0.10).
    pub viscous_r: f64,
    /// See [`viscous_r`](Self::viscous_r).
    pub viscous_l: f64,
    /// Add the rotor inertia reflected through the gearbox to `I_w`
    /// (default true: +0.0864 kg m²).
    pub reflected_rotor_inertia: bool,
}

impl Default for ParameterMismatch {
    fn default() -> Self {
        Self {
            m_c_scale: 1.10,
            i_c_scale: 1.20,
            d: 0.01,
            viscous_r: 0.08,
            viscous_l: 0.10,
            reflected_rotor_inertia: true,
        }
    }
}

/// Every setting of the realistic plant (defaults documented per field and
/// in the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealisticConfig {
    /// Which effects are on.
    pub effects: RealisticEffects,
    /// The drive train.
    pub drive: DriveTrain,
    /// Torque saturation `τ_max` at each wheel (N m; default
    /// [`DriveTrain::continuous_wheel_torque`] = 6.24).
    pub torque_limit: f64,
    /// Time constant of the inner torque loop (s; default 1e-3).
    pub lag_time_constant: f64,
    /// Inner-loop rate (Hz; default 10 000): the saturation and the back-EMF
    /// limit are re-evaluated at this rate.
    pub inner_rate: f64,
    /// Coulomb friction `F_C` of the right and left wheels (N m; default
    /// 0.35, 0.30).
    pub coulomb: (f64, f64),
    /// Regularisation speed `ν_s` of the Coulomb law (rad/s; default 0.02).
    pub coulomb_smoothing: f64,
    /// Encoder counting mode (default ×4).
    pub encoder_mode: EncoderMode,
    /// How the true robot differs from the nominal one.
    pub mismatch: ParameterMismatch,
    /// The nominal model: Table I with the nominal viscous guess
    /// `F̄_c = diag(0.25, 0.25)` N m s/rad (the Monte Carlo nominal of
    /// Section IV-A; the paper gives no friction figure for Neurobot). This
    /// is what the non-adaptive computed-torque controller is tuned to.
    pub nominal: Robot,
}

impl RealisticConfig {
    /// The nominal robot: [`RobotParams::neurobot`] (Table I) with
    /// [`Friction::nominal`] (0.25, 0.25). Not the Monte Carlo NTNA model,
    /// which uses `m_c = 26 kg`, `I_c = 0.87 kg m²`.
    #[must_use]
    pub const fn nominal() -> Robot {
        Robot {
            params: RobotParams::neurobot(),
            friction: Friction::nominal(),
        }
    }

    /// The true robot the plant integrates: the nominal model, changed by
    /// the [`ParameterMismatch`] when that effect is on.
    pub fn true_robot(&self) -> Result<Robot, RangeError> {
        if !self.effects.parameter_mismatch {
            return Ok(self.nominal);
        }
        let m = &self.mismatch;
        let p = &self.nominal.params;
        let i_w = p.I_w
            + if m.reflected_rotor_inertia {
                self.drive.reflected_rotor_inertia()
            } else {
                0.0
            };
        Ok(Robot {
            params: RobotParams::new(
                p.r,
                p.b,
                m.d,
                p.m_c * m.m_c_scale,
                p.m_w,
                p.I_c * m.i_c_scale,
                i_w,
                p.I_m,
            )?,
            friction: Friction::new(m.viscous_r, m.viscous_l)?,
        })
    }
}

impl Default for RealisticConfig {
    fn default() -> Self {
        let drive = DriveTrain::NEUROBOT;
        Self {
            effects: RealisticEffects::ALL,
            drive,
            torque_limit: drive.continuous_wheel_torque(),
            lag_time_constant: 1e-3,
            inner_rate: 10_000.0,
            coulomb: (0.35, 0.30),
            coulomb_smoothing: 0.02,
            encoder_mode: EncoderMode::X4,
            mismatch: ParameterMismatch::default(),
            nominal: Self::nominal(),
        }
    }
}

/// The plant state at a control instant (the lag state and the encoder
/// counts are plant state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealisticState {
    /// Pose `[x, y, φ]` (φ wrapped to (−π, π]).
    pub pose: Pose,
    /// True wheel speeds `ν` (rad/s).
    pub nu: Wheels,
    /// Wheel angles `θ` since the start (rad, not wrapped).
    pub theta: Wheels,
    /// Torque being delivered at each wheel, `τ_a` (N m).
    pub torque: Wheels,
    /// Encoder counts at this instant.
    pub counts: [i64; 2],
    /// Encoder counts at the previous instant.
    pub counts_prev: [i64; 2],
}

impl RealisticState {
    /// The pose and wheel speeds as a [`PlantState`].
    #[must_use]
    pub fn plant_state(&self) -> PlantState {
        PlantState {
            pose: self.pose,
            nu: self.nu,
        }
    }

    /// Whether the state is finite and plausible ([`PlantState::is_sane`]
    /// plus a finite delivered torque).
    #[must_use]
    pub fn is_sane(&self) -> bool {
        self.is_sane_below(crate::plant::MAX_WHEEL_SPEED)
    }

    /// [`is_sane`](Self::is_sane) with the wheel-speed threshold
    /// `max_wheel_speed` (rad/s).
    #[must_use]
    pub fn is_sane_below(&self, max_wheel_speed: f64) -> bool {
        self.plant_state().is_sane_below(max_wheel_speed)
            && self.torque.iter().all(|v| v.is_finite())
    }
}

/// What happened to the torque over one period `[t_k, t_{k+1})`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodTorque {
    /// The torque the controller requested (N m).
    pub requested: Wheels,
    /// The mean over the period of the saturated command
    /// `sat(τ_req; ν)` fed to the inner loop (N m).
    pub command: Wheels,
    /// The mean torque actually delivered at the wheels,
    /// `(1/T) ∫ τ_a dt` (N m).
    pub applied: Wheels,
    /// Whether the request was clipped at any inner-loop tick of the period.
    pub saturated: bool,
}

type S11 = nalgebra::SVector<f64, 11>;

/// The realistic plant: a validated [`RealisticConfig`], the true robot it
/// implies, and the control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealisticPlant {
    config: RealisticConfig,
    robot: Robot,
    period: f64,
    ticks: usize,
    counts_per_rev: f64,
}

fn check(ok: bool, name: &'static str, v: f64, allowed: &'static str) -> Result<f64, RangeError> {
    if ok && v.is_finite() {
        Ok(v)
    } else {
        Err(RangeError::new(name, v, allowed))
    }
}

/// `tanh(u)` from the core's libm sigmoid (bit-reproducible across platforms).
fn tanh(u: f64) -> f64 {
    2.0 * sigmoid(2.0 * u) - 1.0
}

impl RealisticPlant {
    /// Validates `config` for control period `period` (s).
    pub fn new(config: RealisticConfig, period: f64) -> Result<Self, RangeError> {
        dualctl_core::error::check_period(period)?;
        let (d, mm) = (&config.drive, &config.mismatch);
        let m = &d.motor;
        // (condition, name, value, allowed range), checked in order: the
        // first failing one is the error.
        #[rustfmt::skip]
        let checks = [
            (config.torque_limit > 0.0, "torque limit", config.torque_limit, "> 0 N m"),
            (config.lag_time_constant > 0.0, "lag time constant", config.lag_time_constant, "> 0 s"),
            (config.inner_rate > 0.0 && config.inner_rate * period <= 10_000.0, "inner-loop rate", config.inner_rate, "> 0 Hz and at most 10000 ticks per period"),
            (config.coulomb.0 >= 0.0, "Coulomb friction (right)", config.coulomb.0, ">= 0 N m"),
            (config.coulomb.1 >= 0.0, "Coulomb friction (left)", config.coulomb.1, ">= 0 N m"),
            (config.coulomb_smoothing > 0.0, "Coulomb smoothing speed", config.coulomb_smoothing, "> 0 rad/s"),
            (d.gear_ratio > 0.0, "gear ratio", d.gear_ratio, "> 0"),
            (d.gear_efficiency > 0.0 && d.gear_efficiency <= 1.0, "gear efficiency", d.gear_efficiency, "in (0, 1]"),
            (d.encoder_ppr > 0, "encoder pulses per revolution", f64::from(d.encoder_ppr), "> 0"),
            (m.torque_constant > 0.0, "torque constant", m.torque_constant, "> 0 N m/A"),
            (m.terminal_resistance > 0.0, "terminal resistance", m.terminal_resistance, "> 0 Ohm"),
            (m.supply_voltage > 0.0, "supply voltage", m.supply_voltage, "> 0 V"),
            (m.rotor_inertia >= 0.0, "rotor inertia", m.rotor_inertia, ">= 0 kg m^2"),
            (mm.m_c_scale > 0.0, "m_c scale", mm.m_c_scale, "> 0"),
            (mm.i_c_scale > 0.0, "I_c scale", mm.i_c_scale, "> 0"),
        ];
        for (ok, name, v, allowed) in checks {
            check(ok, name, v, allowed)?;
        }
        let robot = config.true_robot()?;
        let ticks = ((config.inner_rate * period).round() as usize).max(1);
        let counts_per_rev =
            f64::from(d.encoder_ppr) * f64::from(config.encoder_mode.multiplier()) * d.gear_ratio;
        Ok(Self {
            config,
            robot,
            period,
            ticks,
            counts_per_rev,
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &RealisticConfig {
        &self.config
    }

    /// The true robot being integrated, mutable (plant faults change it).
    pub fn true_robot_mut(&mut self) -> &mut Robot {
        &mut self.robot
    }

    /// The true robot being integrated.
    #[must_use]
    pub fn true_robot(&self) -> &Robot {
        &self.robot
    }

    /// The control period `T` (s).
    #[must_use]
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Inner-loop ticks per control period.
    #[must_use]
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// Encoder counts per wheel revolution, `ppr · m · N`
    /// (226 000 at ×4).
    #[must_use]
    pub fn counts_per_wheel_rev(&self) -> f64 {
        self.counts_per_rev
    }

    /// The speed quantum of the encoder measurement, `2π / (C T)` (rad/s),
    /// with `C` = [`counts_per_wheel_rev`](Self::counts_per_wheel_rev).
    #[must_use]
    pub fn speed_quantum(&self) -> f64 {
        2.0 * PI / (self.counts_per_rev * self.period)
    }

    /// The torque interval `[lo, hi]` the inner loop can deliver at wheel
    /// speed `nu`: `±τ_max` (saturation on) intersected with the back-EMF
    /// interval (back-EMF on); unbounded with both off.
    #[must_use]
    pub fn torque_bounds(&self, nu: f64) -> (f64, f64) {
        let e = &self.config.effects;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        if e.saturation {
            lo = -self.config.torque_limit;
            hi = self.config.torque_limit;
        }
        if e.back_emf {
            let (vlo, vhi) = self.config.drive.voltage_torque_bounds(nu);
            lo = lo.max(vlo);
            hi = hi.min(vhi);
        }
        if lo > hi {
            // Beyond the no-load speed with saturation on: only braking, at
            // most τ_max (the interval collapses onto its nearer end).
            let v = hi.max(-self.config.torque_limit);
            return (v, v);
        }
        (lo, hi)
    }

    /// The robot at rest at `pose`, encoder counts zero, no torque.
    #[must_use]
    pub fn initial_state(&self, pose: Pose) -> RealisticState {
        let mut pose = pose;
        pose[2] = wrap_angle(pose[2]);
        RealisticState {
            pose,
            nu: Wheels::zeros(),
            theta: Wheels::zeros(),
            torque: Wheels::zeros(),
            counts: [0, 0],
            counts_prev: [0, 0],
        }
    }

    /// The wheel speeds the controller measures at this instant: the
    /// encoder counts differenced over the last period times the quantum
    /// (encoder on), or the exact `ν` (encoder off). At the first instant
    /// `c_{−1} = c_0` (the robot starts at rest).
    #[must_use]
    pub fn measure(&self, state: &RealisticState) -> Wheels {
        if self.config.effects.encoder {
            let q = self.speed_quantum();
            Wheels::new(
                (state.counts[0] - state.counts_prev[0]) as f64 * q,
                (state.counts[1] - state.counts_prev[1]) as f64 * q,
            )
        } else {
            state.nu
        }
    }

    fn rate(&self, s: &S11, command: &Wheels) -> S11 {
        let nu = Wheels::new(s[3], s[4]);
        let tau_a = Wheels::new(s[7], s[8]);
        let pose = Pose::new(s[0], s[1], s[2]);
        let pr = self.robot.params.pose_rate(&pose, &nu);
        let mut drive = tau_a;
        if self.config.effects.coulomb_friction {
            let vs = self.config.coulomb_smoothing;
            drive -= Wheels::new(
                self.config.coulomb.0 * tanh(nu[0] / vs),
                self.config.coulomb.1 * tanh(nu[1] / vs),
            );
        }
        let acc = self.robot.wheel_acceleration(&nu, &drive);
        let dtau = if self.config.effects.torque_lag {
            (command - tau_a) / self.config.lag_time_constant
        } else {
            Wheels::zeros()
        };
        S11::from_column_slice(&[
            pr[0], pr[1], pr[2], acc[0], acc[1], nu[0], nu[1], dtau[0], dtau[1], tau_a[0], tau_a[1],
        ])
    }

    /// RK4 steps per inner tick: enough that `h λ ≤ 0.2` for the fastest of
    /// the plant's own modes ([`Integrator::stiffness_steps`]), the lag
    /// (`1/τ_lag`) and the regularised Coulomb law
    /// (`F_C / (ν_s λ_min(M̄))`).
    fn substeps_per_tick(&self, state: &RealisticState) -> usize {
        let h_tick = self.period / self.ticks as f64;
        let plant = Integrator::stiffness_steps(&self.robot, &state.plant_state(), self.period)
            .div_ceil(self.ticks);
        let m = self.robot.params.mass_matrix();
        let lambda_min = m[(0, 0)] - m[(0, 1)].abs();
        let mut rate = 0.0f64;
        if self.config.effects.torque_lag {
            rate += 1.0 / self.config.lag_time_constant;
        }
        if self.config.effects.coulomb_friction {
            let fc = self.config.coulomb.0.max(self.config.coulomb.1);
            rate += fc / (self.config.coulomb_smoothing * lambda_min);
        }
        let own = ((h_tick * rate / 0.2).ceil() as usize).max(1);
        plant.max(own).clamp(1, 1000)
    }

    /// Advances the plant over one control period with the controller's
    /// request `requested` held: at each inner-loop tick the request is
    /// saturated to [`torque_bounds`](Self::torque_bounds) at the current
    /// wheel speeds and held over the tick, the lag, the dynamics and the
    /// wheel angles are integrated with RK4, and at the end the encoder is
    /// read. A non-finite request is treated as zero.
    pub fn advance(&self, state: &mut RealisticState, requested: &Wheels) -> PeriodTorque {
        let request = if requested.iter().all(|v| v.is_finite()) {
            *requested
        } else {
            Wheels::zeros()
        };
        let n_sub = self.substeps_per_tick(state);
        let h_tick = self.period / self.ticks as f64;
        let h = h_tick / n_sub as f64;
        let mut s = S11::from_column_slice(&[
            state.pose[0],
            state.pose[1],
            state.pose[2],
            state.nu[0],
            state.nu[1],
            state.theta[0],
            state.theta[1],
            state.torque[0],
            state.torque[1],
            0.0,
            0.0,
        ]);
        let mut command_sum = Wheels::zeros();
        let mut saturated = false;
        for _ in 0..self.ticks {
            let mut command = Wheels::zeros();
            for w in 0..2 {
                let (lo, hi) = self.torque_bounds(s[3 + w]);
                let c = request[w].clamp(lo, hi);
                saturated |= c != request[w];
                command[w] = c;
            }
            command_sum += command;
            if !self.config.effects.torque_lag {
                s[7] = command[0];
                s[8] = command[1];
            }
            for _ in 0..n_sub {
                let k1 = self.rate(&s, &command);
                let k2 = self.rate(&(s + k1 * (0.5 * h)), &command);
                let k3 = self.rate(&(s + k2 * (0.5 * h)), &command);
                let k4 = self.rate(&(s + k3 * h), &command);
                s += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
            }
        }
        state.pose = Pose::new(s[0], s[1], wrap_angle(s[2]));
        state.nu = Wheels::new(s[3], s[4]);
        state.theta = Wheels::new(s[5], s[6]);
        state.torque = Wheels::new(s[7], s[8]);
        state.counts_prev = state.counts;
        for w in 0..2 {
            let c = (state.theta[w] * self.counts_per_rev / (2.0 * PI)).floor();
            state.counts[w] = if c.is_finite() { c as i64 } else { 0 };
        }
        PeriodTorque {
            requested: request,
            command: command_sum / self.ticks as f64,
            applied: Wheels::new(s[9], s[10]) / self.period,
            saturated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_figures() {
        let d = DriveTrain::NEUROBOT;
        assert!((d.continuous_wheel_torque() - 6.2403).abs() < 1e-3);
        assert!((d.reflected_rotor_inertia() - 0.08645).abs() < 1e-4);
        assert!((d.no_load_wheel_speed() - 5.756).abs() < 1e-2);
        let p = RealisticPlant::new(RealisticConfig::default(), 0.005).unwrap();
        assert_eq!(p.ticks(), 50);
        assert_eq!(p.counts_per_wheel_rev(), 226_000.0);
        assert!((p.speed_quantum() - 5.5603e-3).abs() < 1e-6);
    }

    /// The default plant (`T = 5 ms`) with only `effects` on, and its state
    /// at rest at the origin.
    fn plant_with(effects: RealisticEffects) -> (RealisticPlant, RealisticState) {
        let cfg = RealisticConfig {
            effects,
            ..RealisticConfig::default()
        };
        let p = RealisticPlant::new(cfg, 0.005).unwrap();
        let s = p.initial_state(Pose::zeros());
        (p, s)
    }

    #[test]
    fn everything_off_is_the_nominal_plant() {
        let (p, mut s) = plant_with(RealisticEffects::NONE);
        assert_eq!(*p.true_robot(), RealisticConfig::nominal());
        let tau = Wheels::new(1.0, 0.5);
        let mut reference = PlantState {
            pose: Pose::zeros(),
            nu: Wheels::zeros(),
        };
        for _ in 0..100 {
            let out = p.advance(&mut s, &tau);
            assert_eq!(out.applied, tau);
            reference =
                Integrator { substeps: 50 }.advance(p.true_robot(), &reference, &tau, 0.005);
        }
        assert!((s.nu - reference.nu).norm() < 1e-9);
        assert!((s.pose - reference.pose).norm() < 1e-9);
        assert_eq!(p.measure(&s), s.nu);
    }

    #[test]
    fn lag_mean_matches_closed_form() {
        // Only the lag on: from τ_a = 0 with a constant command u, the mean
        // over T is u (1 − (τ_lag/T)(1 − e^{−T/τ_lag})).
        let (p, mut s) = plant_with(RealisticEffects {
            torque_lag: true,
            ..RealisticEffects::NONE
        });
        let u = Wheels::new(2.0, -1.0);
        let out = p.advance(&mut s, &u);
        let f = 1.0 - (1e-3 / 0.005) * (1.0 - (-5.0f64).exp());
        assert!((out.applied - u * f).norm() < 1e-6, "{}", out.applied);
        assert!((s.torque - u * (1.0 - (-5.0f64).exp())).norm() < 1e-6);
    }

    #[test]
    fn back_emf_stops_the_wheels_near_no_load_speed() {
        let (p, mut s) = plant_with(RealisticEffects {
            back_emf: true,
            ..RealisticEffects::NONE
        });
        for _ in 0..2000 {
            p.advance(&mut s, &Wheels::new(100.0, 100.0));
        }
        let v0 = p.config().drive.no_load_wheel_speed();
        assert!(s.nu.amax() < v0, "{} vs {v0}", s.nu);
        assert!(s.nu.amin() > 0.9 * v0, "{} vs {v0}", s.nu);
    }
}
