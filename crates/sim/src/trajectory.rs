//! Reference (virtual-vehicle) trajectories: smooth, time-indexed, with
//! `v_r`, `ω_r` known at any time (so one step ahead, Remark III.1).
//!
//! | name | definition | duration |
//! |---|---|---|
//! | `demanding` | unicycle with speed `v(t)` and curvature `κ(t)` below | 40 s |
//! | `line` | `x = v t`, `y = 0`, `φ = 0`, `v = 0.1 m/s` | 20 s |
//! | `circle` | radius 1.5 m, 0.5 m/s, counter-clockwise from the origin | 30 s |
//! | `figure-eight` | Gerono lemniscate `x = a sin Ωt`, `y = (a/2) sin 2Ωt`, `a = 2 m`, `2π/Ω = 30 s` | 30 s |
//!
//! The **demanding** trajectory (the paper's Fig. 5a is not specified) is the
//! path of a virtual unicycle starting at the origin heading along `+x`, with
//!
//! ```text
//! v(t) = v₀ + (v_c(t) − v₀) s(t / t_r),   v_c(t) = v_max (0.8 + 0.2 cos(2π t / P_v)),
//! κ(t) = κ_max sin(2π t / P_κ),           ω(t) = v(t) κ(t),
//! ```
//!
//! where `s(u) = 10u³ − 15u⁴ + 6u⁵` (clamped to `[0, 1]`) is the C² smoothstep.
//! Defaults: `v₀ = 0` (start from rest), `v_max = 1 m/s`, `t_r = 5 s`,
//! `P_v = 12 s`, `κ_max = 1.2 m⁻¹`, `P_κ = 16 s`, 40 s: it accelerates from
//! rest to about 1 m/s and curves left and right (2.5 times each way).
//! Its pose is integrated once at construction (RK4, 10 ms nodes, up to
//! 2 s past its duration) and sampled by a final RK4 step from the nearest
//! node, to about 1e-10 m. Past the nodes it is integrated on for at most
//! [`EXTRAPOLATION_LIMIT`]; later than that the reference is at rest where
//! that left it (`v = ω = 0`), so one sample costs a bounded time whatever
//! `t` a caller passes (a clock in ms or in epoch seconds cannot hang a loop).

use dualctl_core::math::{atan2, cos, sin, wrap_angle, Pose, PI};
use dualctl_core::{RefSample, ReferenceTrajectory};

/// How far past its stored nodes the demanding trajectory is integrated
/// on when sampled (s); later samples are at rest (module docs).
pub const EXTRAPOLATION_LIMIT: f64 = 60.0;

/// The shortest time scale of a trajectory (s): the demanding
/// trajectory's ramp, speed and curvature periods and the figure-eight's
/// period. Ten of the demanding trajectory's 10 ms integration nodes: at
/// 0.1 s its poses are still within 5e-7 m of a 1 ms integration over
/// 10 s (measured at the default speed and curvature), while much shorter
/// periods are aliased on the nodes, and a period of a few ulps
/// (`speed_period = 5e-324`) makes `2πt/P` infinite and the reference NaN.
pub const MIN_TIME_SCALE: f64 = 0.1;

/// The smallest circle radius and figure-eight half width (m): 1 cm. A
/// radius of a few ulps makes `ω = v/R` infinite (the reference NaN), a
/// half width of a few ulps makes the figure-eight's speed underflow to 0
/// (its `ω = …/v²` NaN).
pub const MIN_SIZE: f64 = 0.01;

/// The smallest time between consecutive waypoints (s): 1 ms. With
/// `|x|, |y| <= 1e5` m the spline's coefficients then stay finite over any
/// run (waypoints `1e-300` s apart make them infinite).
pub const MIN_WAYPOINT_SPACING: f64 = 1e-3;

crate::named_enum! {
    /// The kinds of reference trajectory: four built in, and a spline
    /// through waypoints (which needs its points, so it has no
    /// [`Trajectory::builtin`]).
    pub enum TrajectoryKind ("trajectory") {
        /// The demanding default (accelerates from rest to ~1 m/s, curves both ways).
        Demanding = "demanding",
        /// Straight line along x at 0.1 m/s (the line test of Section IV-B).
        Line = "line",
        /// Circle of radius 1.5 m at 0.5 m/s.
        Circle = "circle",
        /// Figure-eight (Gerono lemniscate).
        FigureEight = "figure-eight",
        /// Natural cubic spline through waypoints `[t, x, y]`.
        Waypoints = "waypoints",
    }
}

impl TrajectoryKind {
    /// The four kinds with a [`Trajectory::builtin`].
    pub const BUILTIN: [TrajectoryKind; 4] = [
        TrajectoryKind::Demanding,
        TrajectoryKind::Line,
        TrajectoryKind::Circle,
        TrajectoryKind::FigureEight,
    ];
}

/// Parameters of the demanding trajectory (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DemandingParams {
    /// Initial speed `v₀` (m/s).
    pub v0: f64,
    /// Peak speed `v_max` (m/s).
    pub v_max: f64,
    /// Ramp time `t_r` (s).
    pub ramp: f64,
    /// Speed modulation period `P_v` (s).
    pub speed_period: f64,
    /// Peak curvature `κ_max` (1/m).
    pub kappa_max: f64,
    /// Curvature period `P_κ` (s).
    pub curvature_period: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Default for DemandingParams {
    fn default() -> Self {
        Self {
            v0: 0.0,
            v_max: 1.0,
            ramp: 5.0,
            speed_period: 12.0,
            kappa_max: 1.2,
            curvature_period: 16.0,
            duration: 40.0,
        }
    }
}

impl DemandingParams {
    fn smoothstep(u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    }

    /// `(v(t), ω(t))`.
    #[must_use]
    pub fn velocities(&self, t: f64) -> (f64, f64) {
        let vc = self.v_max * (0.8 + 0.2 * cos(2.0 * PI * t / self.speed_period));
        let v = self.v0 + (vc - self.v0) * Self::smoothstep(t / self.ramp);
        let kappa = self.kappa_max * sin(2.0 * PI * t / self.curvature_period);
        (v, v * kappa)
    }
}

/// A reference trajectory.
#[derive(Debug, Clone)]
pub enum Trajectory {
    /// A unicycle path integrated from `(v(t), ω(t))`.
    Demanding {
        /// Its parameters.
        params: DemandingParams,
        /// Node spacing (s).
        h: f64,
        /// Integrated poses (heading unwrapped) at `t = i h`.
        nodes: Vec<Pose>,
    },
    /// Straight line along x.
    Line {
        /// Speed (m/s).
        speed: f64,
        /// Duration (s).
        duration: f64,
    },
    /// Circle starting at the origin heading +x, centre (0, R).
    Circle {
        /// Radius (m).
        radius: f64,
        /// Speed (m/s).
        speed: f64,
        /// Duration (s).
        duration: f64,
    },
    /// A natural cubic spline through time-indexed waypoints `(t_i, x_i, y_i)`
    /// (see [`Spline`]).
    Waypoints(Spline),
    /// Gerono lemniscate.
    FigureEight {
        /// Half width `a` (m).
        a: f64,
        /// Period (s).
        period: f64,
        /// Duration (s).
        duration: f64,
    },
}

impl Trajectory {
    /// The built-in trajectory `kind` with its default parameters.
    #[must_use]
    ///
    /// # Panics
    /// For [`TrajectoryKind::Waypoints`], which has no built-in points (a
    /// scenario's `trajectory.waypoints` gives them).
    pub fn builtin(kind: TrajectoryKind) -> Self {
        match kind {
            TrajectoryKind::Waypoints => {
                panic!("the waypoints trajectory has no built-in points")
            }
            TrajectoryKind::Demanding => Self::demanding(DemandingParams::default()),
            TrajectoryKind::Line => Trajectory::Line {
                speed: 0.1,
                duration: 20.0,
            },
            TrajectoryKind::Circle => Trajectory::Circle {
                radius: 1.5,
                speed: 0.5,
                duration: 30.0,
            },
            TrajectoryKind::FigureEight => Trajectory::FigureEight {
                a: 2.0,
                period: 30.0,
                duration: 30.0,
            },
        }
    }

    /// The demanding trajectory with the given parameters.
    #[must_use]
    pub fn demanding(params: DemandingParams) -> Self {
        let h = 1e-2;
        let n = ((params.duration + 2.0) / h).ceil() as usize + 1;
        let mut nodes = Vec::with_capacity(n);
        let mut p = Pose::zeros();
        nodes.push(p);
        for i in 1..n {
            p = unicycle_rk4(&params, &p, (i - 1) as f64 * h, h);
            nodes.push(p);
        }
        Trajectory::Demanding { params, h, nodes }
    }

    /// Returns a copy with a different duration (the demanding trajectory is
    /// re-integrated).
    #[must_use]
    pub fn with_duration(&self, duration: f64) -> Self {
        match self {
            Trajectory::Demanding { params, .. } => Self::demanding(DemandingParams {
                duration,
                ..*params
            }),
            Trajectory::Line { speed, .. } => Trajectory::Line {
                speed: *speed,
                duration,
            },
            Trajectory::Circle { radius, speed, .. } => Trajectory::Circle {
                radius: *radius,
                speed: *speed,
                duration,
            },
            Trajectory::FigureEight { a, period, .. } => Trajectory::FigureEight {
                a: *a,
                period: *period,
                duration,
            },
            Trajectory::Waypoints(s) => Trajectory::Waypoints(Spline {
                duration,
                ..s.clone()
            }),
        }
    }
}

/// A natural cubic spline `x(t)`, `y(t)` through waypoints `(t_i, x_i, y_i)`
/// (increasing `t_i` at least [`MIN_WAYPOINT_SPACING`] apart, at least 3
/// points), C² in time. The pose is
/// `(x, y, atan2(ẏ, ẋ))`, `v = √(ẋ² + ẏ²)`, `ω = (ẋÿ − ẏẍ)/v²`; beyond the
/// last waypoint the last cubic piece is extrapolated. Where `v = 0` the
/// heading of the nearest moving instant is held.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    t: Vec<f64>,
    x: Vec<[f64; 4]>,
    y: Vec<[f64; 4]>,
    /// Duration (s).
    pub duration: f64,
}

/// Why waypoints cannot be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SplineError {
    /// Fewer than three waypoints.
    #[error("waypoints: need at least 3, got {0}")]
    TooFew(usize),
    /// A waypoint with a non-finite entry.
    #[error("waypoint {index} = {point:?} is not finite")]
    NotFinite {
        /// Its index.
        index: usize,
        /// The waypoint `[t, x, y]`.
        point: [f64; 3],
    },
    /// Times not strictly increasing.
    #[error("waypoint {index}: t = {t} must exceed the previous t = {previous}")]
    NotIncreasing {
        /// Its index.
        index: usize,
        /// Its time.
        t: f64,
        /// The previous waypoint's time.
        previous: f64,
    },
    /// Two waypoints closer in time than [`MIN_WAYPOINT_SPACING`].
    #[error(
        "waypoint {index}: t = {t} must be at least {MIN_WAYPOINT_SPACING} s after the previous t = {previous}"
    )]
    TooClose {
        /// Its index.
        index: usize,
        /// Its time.
        t: f64,
        /// The previous waypoint's time.
        previous: f64,
    },
}

impl Spline {
    /// Fits the spline; the error names the first bad waypoint.
    pub fn new(points: &[[f64; 3]], duration: Option<f64>) -> Result<Self, SplineError> {
        if points.len() < 3 {
            return Err(SplineError::TooFew(points.len()));
        }
        for (i, p) in points.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(SplineError::NotFinite {
                    index: i,
                    point: *p,
                });
            }
            if i > 0 && p[0] <= points[i - 1][0] {
                return Err(SplineError::NotIncreasing {
                    index: i,
                    t: p[0],
                    previous: points[i - 1][0],
                });
            }
            if i > 0 && p[0] - points[i - 1][0] < MIN_WAYPOINT_SPACING {
                return Err(SplineError::TooClose {
                    index: i,
                    t: p[0],
                    previous: points[i - 1][0],
                });
            }
        }
        let t: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let fit = |vals: Vec<f64>| natural_cubic(&t, &vals);
        let last = t[t.len() - 1];
        Ok(Self {
            x: fit(points.iter().map(|p| p[1]).collect()),
            y: fit(points.iter().map(|p| p[2]).collect()),
            duration: duration.unwrap_or(last - t[0]),
            t,
        })
    }

    /// Value, first and second derivative of `x` and `y` at `t`.
    fn eval(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let i = match self.t.iter().rposition(|&ti| ti <= t) {
            Some(i) => i.min(self.t.len() - 2),
            None => 0,
        };
        let h = t - self.t[i];
        let e = |c: &[f64; 4]| {
            [
                c[0] + h * (c[1] + h * (c[2] + h * c[3])),
                c[1] + h * (2.0 * c[2] + 3.0 * h * c[3]),
                2.0 * c[2] + 6.0 * h * c[3],
            ]
        };
        (e(&self.x[i]), e(&self.y[i]))
    }
}

/// Coefficients `[a, b, c, d]` of `a + b h + c h² + d h³` per interval of a
/// natural cubic spline (tridiagonal solve, Thomas algorithm).
fn natural_cubic(t: &[f64], v: &[f64]) -> Vec<[f64; 4]> {
    let n = t.len();
    let h: Vec<f64> = (0..n - 1).map(|i| t[i + 1] - t[i]).collect();
    // Second-derivative unknowns m_1..m_{n-2} (m_0 = m_{n-1} = 0).
    let mut m = vec![0.0; n];
    if n > 2 {
        let k = n - 2;
        let mut diag = vec![0.0; k];
        let mut rhs = vec![0.0; k];
        for j in 0..k {
            let i = j + 1;
            diag[j] = 2.0 * (h[i - 1] + h[i]);
            rhs[j] = 6.0 * ((v[i + 1] - v[i]) / h[i] - (v[i] - v[i - 1]) / h[i - 1]);
        }
        for j in 1..k {
            let w = h[j] / diag[j - 1];
            diag[j] -= w * h[j];
            rhs[j] -= w * rhs[j - 1];
        }
        m[k] = rhs[k - 1] / diag[k - 1];
        for j in (0..k - 1).rev() {
            m[j + 1] = (rhs[j] - h[j + 1] * m[j + 2]) / diag[j];
        }
    }
    (0..n - 1)
        .map(|i| {
            let b = (v[i + 1] - v[i]) / h[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
            [v[i], b, m[i] / 2.0, (m[i + 1] - m[i]) / (6.0 * h[i])]
        })
        .collect()
}

fn unicycle_rk4(params: &DemandingParams, p: &Pose, t: f64, h: f64) -> Pose {
    let f = |t: f64, p: &Pose| {
        let (v, w) = params.velocities(t);
        Pose::new(v * cos(p[2]), v * sin(p[2]), w)
    };
    let k1 = f(t, p);
    let k2 = f(t + 0.5 * h, &(p + k1 * (0.5 * h)));
    let k3 = f(t + 0.5 * h, &(p + k2 * (0.5 * h)));
    let k4 = f(t + h, &(p + k3 * h));
    p + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

impl ReferenceTrajectory for Trajectory {
    fn sample(&self, t: f64) -> RefSample {
        let t = t.max(0.0);
        match self {
            Trajectory::Demanding { params, h, nodes } => {
                let last = (nodes.len() - 1) as f64 * h;
                let at_rest = t > last + EXTRAPOLATION_LIMIT;
                let t = t.min(last + EXTRAPOLATION_LIMIT);
                let i = ((t / h).floor() as usize).min(nodes.len() - 1);
                let mut p = nodes[i];
                let mut ti = i as f64 * h;
                // Beyond the stored nodes, keep integrating in node-sized steps.
                while t - ti > *h {
                    p = unicycle_rk4(params, &p, ti, *h);
                    ti += h;
                }
                if t > ti {
                    p = unicycle_rk4(params, &p, ti, t - ti);
                }
                let (v, w) = if at_rest {
                    (0.0, 0.0)
                } else {
                    params.velocities(t)
                };
                RefSample {
                    pose: Pose::new(p[0], p[1], wrap_angle(p[2])),
                    v,
                    omega: w,
                }
            }
            Trajectory::Line { speed, .. } => RefSample {
                pose: Pose::new(speed * t, 0.0, 0.0),
                v: *speed,
                omega: 0.0,
            },
            Trajectory::Circle { radius, speed, .. } => {
                let w = speed / radius;
                let a = w * t;
                RefSample {
                    pose: Pose::new(radius * sin(a), radius * (1.0 - cos(a)), wrap_angle(a)),
                    v: *speed,
                    omega: w,
                }
            }
            Trajectory::Waypoints(sp) => {
                let t = t + sp.t[0];
                let (x, y) = sp.eval(t);
                let v2 = x[1] * x[1] + y[1] * y[1];
                if v2 > 1e-18 {
                    RefSample {
                        pose: Pose::new(x[0], y[0], atan2(y[1], x[1])),
                        v: v2.sqrt(),
                        omega: (x[1] * y[2] - y[1] * x[2]) / v2,
                    }
                } else {
                    // At rest: hold the heading of a nearby moving instant.
                    let (xa, ya) = sp.eval(t + 1e-3);
                    RefSample {
                        pose: Pose::new(x[0], y[0], atan2(ya[1], xa[1])),
                        v: 0.0,
                        omega: 0.0,
                    }
                }
            }
            Trajectory::FigureEight { a, period, .. } => {
                let om = 2.0 * PI / period;
                let s = om * t;
                let (xd, yd) = (a * om * cos(s), a * om * cos(2.0 * s));
                let (xdd, ydd) = (-a * om * om * sin(s), -2.0 * a * om * om * sin(2.0 * s));
                let v2 = xd * xd + yd * yd;
                RefSample {
                    pose: Pose::new(a * sin(s), 0.5 * a * sin(2.0 * s), atan2(yd, xd)),
                    v: v2.sqrt(),
                    omega: (xd * ydd - yd * xdd) / v2,
                }
            }
        }
    }

    fn duration(&self) -> f64 {
        match self {
            Trajectory::Demanding { params, .. } => params.duration,
            Trajectory::Waypoints(s) => s.duration,
            Trajectory::Line { duration, .. }
            | Trajectory::Circle { duration, .. }
            | Trajectory::FigureEight { duration, .. } => *duration,
        }
    }
}

/// A reference sampled in advance at the instants a run on the closed-loop
/// driver ([`Session`](crate::Session)) reads it: `t = kT` and `t = kT + T`
/// for `k = 0..=k_end`, the two sums as the driver forms them. Runs that
/// share a reference and a period (the eight controllers of a Monte Carlo
/// trial) then sample it once instead of once each.
///
/// [`sample`](ReferenceTrajectory::sample) returns the stored sample when
/// `t` has the bits of a stored instant, and otherwise samples the
/// reference itself: since a reference is a function of `t`, results are
/// bit-identical to running on the reference directly (tested).
pub struct SampledReference<'a> {
    reference: &'a dyn ReferenceTrajectory,
    period: f64,
    /// `[(kT, p_r(kT)), (kT + T, p_r(kT + T))]` for `k = 0..=k_end`.
    samples: Vec<[(f64, RefSample); 2]>,
}

impl<'a> SampledReference<'a> {
    /// `reference` sampled for a run of `duration` seconds at period
    /// `period` (`k_end = round(duration / T)`); a bad period or duration
    /// is the error of [`step_count`](crate::record::step_count).
    pub fn new(
        reference: &'a dyn ReferenceTrajectory,
        period: f64,
        duration: f64,
    ) -> Result<Self, dualctl_core::RangeError> {
        let steps = crate::record::step_count(period, duration)?;
        let samples = (0..=steps)
            .map(|k| {
                let t = k as f64 * period;
                let next = t + period;
                [(t, reference.sample(t)), (next, reference.sample(next))]
            })
            .collect();
        Ok(Self {
            reference,
            period,
            samples,
        })
    }

    fn stored(&self, t: f64) -> Option<RefSample> {
        let j = (t / self.period).round();
        if !(j >= 0.0 && j <= self.samples.len() as f64) {
            return None;
        }
        let j = j as usize;
        let now = self.samples.get(j).map(|s| s[0]);
        let next = j
            .checked_sub(1)
            .and_then(|i| self.samples.get(i))
            .map(|s| s[1]);
        [now, next]
            .into_iter()
            .flatten()
            .find(|(ts, _)| ts.to_bits() == t.to_bits())
            .map(|(_, sample)| sample)
    }
}

impl ReferenceTrajectory for SampledReference<'_> {
    fn sample(&self, t: f64) -> RefSample {
        self.stored(t).unwrap_or_else(|| self.reference.sample(t))
    }

    fn duration(&self) -> f64 {
        self.reference.duration()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reference that counts its samples.
    struct Counted<'a>(&'a Trajectory, core::cell::Cell<usize>);

    impl ReferenceTrajectory for Counted<'_> {
        fn sample(&self, t: f64) -> RefSample {
            self.1.set(self.1.get() + 1);
            self.0.sample(t)
        }
        fn duration(&self) -> f64 {
            self.0.duration()
        }
    }

    /// A pre-sampled reference returns the reference's own bits everywhere,
    /// and a run on it never samples the reference again and gives the
    /// same result as a run on the reference.
    #[test]
    fn sampled_reference_is_the_reference() {
        use crate::{simulate, AnyController, ControllerKind, ControllerSettings, SimConfig};
        let bits = |s: RefSample| [s.pose[0], s.pose[1], s.pose[2], s.v, s.omega].map(f64::to_bits);
        for kind in TrajectoryKind::BUILTIN {
            let tr = Trajectory::builtin(kind).with_duration(4.0);
            // 0.05 and 0.03 both have instants where kT + T ≠ (k + 1)T.
            for period in [0.05, 0.03, 0.1] {
                let sampled = SampledReference::new(&tr, period, tr.duration()).unwrap();
                assert!(
                    sampled
                        .samples
                        .iter()
                        .enumerate()
                        .any(|(k, s)| { s[1].0 != (k + 1) as f64 * period })
                        || period == 0.1
                );
                for k in 0..=(tr.duration() / period).round() as usize + 1 {
                    let t = k as f64 * period;
                    for t in [t, t + period, t + 0.4 * period, -t, t * (1.0 + 1e-15)] {
                        assert_eq!(
                            bits(sampled.sample(t)),
                            bits(tr.sample(t)),
                            "{kind} t = {t}"
                        );
                    }
                }
                for t in [f64::NAN, f64::INFINITY, -1.0, 1e9] {
                    assert_eq!(
                        bits(sampled.sample(t)),
                        bits(tr.sample(t)),
                        "{kind} t = {t}"
                    );
                }
            }
        }
        let tr = Trajectory::builtin(TrajectoryKind::Demanding).with_duration(3.0);
        let counted = Counted(&tr, core::cell::Cell::new(0));
        let sim = SimConfig {
            duration: 3.0,
            ..SimConfig::default()
        };
        let sampled = SampledReference::new(&counted, sim.period, sim.duration).unwrap();
        let robot = dualctl_core::Robot::nominal();
        let settings = ControllerSettings::default();
        for kind in [ControllerKind::UtDua, ControllerKind::Ntna] {
            let build = || {
                AnyController::<5, 27>::build(kind, &settings, &robot, settings.prior_draw(7))
                    .unwrap()
            };
            let before = counted.1.get();
            let on_sampled = simulate(&robot, &mut build(), &sampled, &sim).unwrap();
            assert_eq!(
                counted.1.get(),
                before,
                "{kind}: the run sampled the reference"
            );
            let direct = simulate(&robot, &mut build(), &tr, &sim).unwrap();
            assert_eq!(on_sampled.cost.to_bits(), direct.cost.to_bits());
            assert_eq!(on_sampled.records, direct.records);
        }
        assert!(SampledReference::new(&tr, 0.0, 3.0).is_err());
    }

    /// Every trajectory is kinematically consistent: the pose derivative by
    /// central differences equals (v cos φ, v sin φ, ω).
    #[test]
    fn kinematically_consistent() {
        for kind in TrajectoryKind::BUILTIN {
            let tr = Trajectory::builtin(kind);
            for i in 1..60 {
                let t = i as f64 * tr.duration() / 60.0;
                let h = 1e-4;
                let a = tr.sample(t - h);
                let b = tr.sample(t + h);
                let s = tr.sample(t);
                let dx = (b.pose[0] - a.pose[0]) / (2.0 * h);
                let dy = (b.pose[1] - a.pose[1]) / (2.0 * h);
                let dphi = wrap_angle(b.pose[2] - a.pose[2]) / (2.0 * h);
                assert!((dx - s.v * cos(s.pose[2])).abs() < 1e-6, "{kind} x at {t}");
                assert!((dy - s.v * sin(s.pose[2])).abs() < 1e-6, "{kind} y at {t}");
                assert!((dphi - s.omega).abs() < 1e-5, "{kind} phi at {t}");
            }
        }
    }

    #[test]
    fn spline_interpolates_and_is_consistent() {
        let pts = [
            [0.0, 0.0, 0.0],
            [4.0, 2.0, 1.0],
            [8.0, 4.0, -1.0],
            [12.0, 6.0, 0.5],
            [16.0, 8.0, 0.0],
        ];
        let tr = Trajectory::Waypoints(Spline::new(&pts, None).unwrap());
        for p in &pts {
            let s = tr.sample(p[0]);
            assert!((s.pose[0] - p[1]).abs() < 1e-12 && (s.pose[1] - p[2]).abs() < 1e-12);
        }
        assert_eq!(tr.duration(), 16.0);
        for i in 1..50 {
            let t = i as f64 * 0.3;
            let h = 1e-5;
            let (a, b, s) = (tr.sample(t - h), tr.sample(t + h), tr.sample(t));
            assert!(((b.pose[0] - a.pose[0]) / (2.0 * h) - s.v * cos(s.pose[2])).abs() < 1e-6);
            assert!((wrap_angle(b.pose[2] - a.pose[2]) / (2.0 * h) - s.omega).abs() < 1e-4);
        }
        // A natural spline: zero curvature of x(t) at the ends.
        let (x0, _) = match &tr {
            Trajectory::Waypoints(s) => s.eval(0.0),
            _ => unreachable!(),
        };
        assert!(x0[2].abs() < 1e-12);
        assert!(Spline::new(&pts[..2], None).is_err());
        assert!(Spline::new(&[[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [1.0, 2.0, 2.0]], None).is_err());
    }

    #[test]
    fn demanding_profile() {
        let tr = Trajectory::builtin(TrajectoryKind::Demanding);
        let s0 = tr.sample(0.0);
        assert_eq!(s0.v, 0.0);
        assert_eq!(s0.pose, Pose::zeros());
        let mut vmax = 0.0f64;
        let (mut left, mut right) = (false, false);
        for i in 0..4000 {
            let s = tr.sample(i as f64 * 0.01);
            vmax = vmax.max(s.v);
            left |= s.omega > 0.5;
            right |= s.omega < -0.5;
        }
        assert!((0.95..=1.05).contains(&vmax), "peak speed {vmax}");
        assert!(left && right);
        // Sampling past the stored nodes continues smoothly.
        let a = tr.sample(45.0);
        assert!(a.pose.iter().all(|v| v.is_finite()));
        assert!(a.v > 0.5, "still moving 3 s past the nodes: {}", a.v);
        // Far past them (a clock in epoch seconds) the reference is at rest
        // where the extrapolation limit left it, and a sample is cheap
        // (before, sampling at 1.7e9 s integrated 1.7e11 RK4 steps).
        let end = 42.0 + EXTRAPOLATION_LIMIT;
        let far = tr.sample(1.7e9);
        assert_eq!((far.v, far.omega), (0.0, 0.0));
        assert_eq!(far.pose, tr.sample(end + 1.0).pose);
        let near = tr.sample(end);
        assert!(near.v > 0.5);
        assert!((far.pose - near.pose).norm() < 1e-9);
        assert_eq!(
            "figure-eight".parse::<TrajectoryKind>(),
            Ok(TrajectoryKind::FigureEight)
        );
        assert!("spiral".parse::<TrajectoryKind>().is_err());
    }
}
