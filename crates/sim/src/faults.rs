//! Fault injection: scheduled sensor faults, timing faults, plant changes
//! and estimator resets, parsed from `KIND@T[,param=value...]`.
//!
//! | kind | effect from time `T` | parameters (default) |
//! |---|---|---|
//! | `nan` | the wheel-speed reading is NaN | `duration` (one period), `wheel` = `right`\|`left`\|`both` (`right`) |
//! | `spike` | `magnitude` rad/s added to the reading | `magnitude` (50), `duration` (one period), `wheel` (`right`) |
//! | `freeze` | the reading repeats its value at `T` | `duration` (1 s) |
//! | `drop` | no sample: both readings NaN | `duration` (one period) |
//! | `jitter` | the sample timestamps move by `U(−amount, amount)·T`; with `duplicate=1` one sample repeats the previous timestamp | `amount` (0.8), `duration` (1 s), `duplicate` (0) |
//! | `clock` | the timestamps the controller sees jump by `offset` seconds (a clock step: positive into the future, negative into the past) for `duration` (0: one sample), by default for the rest of the run | `offset` (s, required, finite), `duration` (rest of the run) |
//! | `payload` | a point mass joins the robot (plant only); a negative `mass` takes one off | `mass` (5 kg), `offset` (0 m) |
//! | `friction` | the plant's wheel friction changes | `right` (0.5), `left` (0.5) |
//! | `reset` | the estimate is reset to a random `ẑ ~ N(0, 0.025 I)` and `P₀` | — |
//!
//! Each parameter may be given at most once. Random draws (jitter, reset
//! values) come from the run seed's events stream.
//!
//! # Validation against the run
//! The parser knows neither the robot nor the run, so [`check_schedule`]
//! (called by [`Session::new`](crate::Session::new) before the first step)
//! checks what needs them: every fault starts before the end of the run
//! (a fault at or after it would never fire), and the payload changes,
//! applied in time order, keep the robot's platform mass and inertia
//! positive (taking off more mass than the robot carries is an error, not a
//! silently skipped fault).

use std::fmt;
use std::str::FromStr;

/// Which wheel reading a sensor fault corrupts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wheel {
    /// Right wheel.
    Right,
    /// Left wheel.
    Left,
    /// Both wheels.
    Both,
}

/// A fault kind with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// NaN readings.
    Nan {
        /// Duration (s; 0 = one sample).
        duration: f64,
        /// Affected wheel.
        wheel: Wheel,
    },
    /// Outlier spike.
    Spike {
        /// Added value (rad/s).
        magnitude: f64,
        /// Duration (s; 0 = one sample).
        duration: f64,
        /// Affected wheel.
        wheel: Wheel,
    },
    /// Frozen sensor.
    Freeze {
        /// Duration (s).
        duration: f64,
    },
    /// Dropped samples.
    Drop {
        /// Duration (s; 0 = one sample).
        duration: f64,
    },
    /// Timestamp jitter.
    Jitter {
        /// Amplitude as a fraction of `T`.
        amount: f64,
        /// Duration (s).
        duration: f64,
        /// Whether the first affected sample repeats the previous timestamp.
        duplicate: bool,
    },
    /// Payload change (plant).
    Payload {
        /// Mass (kg; negative: a mass of that size is taken off).
        mass: f64,
        /// Offset from `P_o` on the longitudinal axis (m).
        offset: f64,
    },
    /// Friction change (plant).
    Friction {
        /// Right coefficient.
        right: f64,
        /// Left coefficient.
        left: f64,
    },
    /// Estimator reset.
    Reset,
    /// Timestamp jump.
    Clock {
        /// The jump (s) added to the timestamps.
        offset: f64,
        /// Duration (s; 0 = one sample, `+∞` = the rest of the run).
        duration: f64,
    },
}

/// A fault at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Onset time (s).
    pub at: f64,
    /// What happens.
    pub kind: FaultKind,
}

/// Every fault kind by its name, with the parameters it takes (in the
/// order of `KIND@T[,param=value...]`'s documentation): the one list the
/// parser, its messages and the scenario's documentation of `faults` use.
pub const FAULT_KINDS: &[(&str, &[&str])] = &[
    ("nan", &["duration", "wheel"]),
    ("spike", &["magnitude", "duration", "wheel"]),
    ("freeze", &["duration"]),
    ("drop", &["duration"]),
    ("jitter", &["amount", "duration", "duplicate"]),
    ("payload", &["mass", "offset"]),
    ("friction", &["right", "left"]),
    ("reset", &[]),
    ("clock", &["offset", "duration"]),
];

/// The names of [`FAULT_KINDS`] as a message lists them: `nan, spike, …
/// or clock`.
#[must_use]
pub fn fault_kind_names() -> String {
    let names: Vec<&str> = FAULT_KINDS.iter().map(|(n, _)| *n).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

impl FaultKind {
    /// The kind's name (one of [`FAULT_KINDS`]).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Nan { .. } => "nan",
            FaultKind::Spike { .. } => "spike",
            FaultKind::Freeze { .. } => "freeze",
            FaultKind::Drop { .. } => "drop",
            FaultKind::Jitter { .. } => "jitter",
            FaultKind::Payload { .. } => "payload",
            FaultKind::Friction { .. } => "friction",
            FaultKind::Reset => "reset",
            FaultKind::Clock { .. } => "clock",
        }
    }

    /// Duration of a sensor or timing fault (0 for instantaneous ones).
    #[must_use]
    pub fn duration(&self) -> f64 {
        match *self {
            FaultKind::Nan { duration, .. }
            | FaultKind::Spike { duration, .. }
            | FaultKind::Freeze { duration }
            | FaultKind::Drop { duration }
            | FaultKind::Jitter { duration, .. }
            | FaultKind::Clock { duration, .. } => duration,
            _ => 0.0,
        }
    }
}

impl Fault {
    /// Whether the fault acts on the sample at time `t` with period `period`
    /// (a sensor fault of duration 0 acts on exactly one sample).
    #[must_use]
    pub fn active(&self, t: f64, period: f64) -> bool {
        let d = self.kind.duration().max(0.5 * period);
        t >= self.at - 1e-9 && t < self.at + d - 1e-9
    }
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind.name(), self.at)
    }
}

fn parse_wheel(v: &str) -> Result<Wheel, String> {
    match v {
        "right" | "r" => Ok(Wheel::Right),
        "left" | "l" => Ok(Wheel::Left),
        "both" => Ok(Wheel::Both),
        _ => Err(format!("wheel={v} (expected right, left or both)")),
    }
}

/// A fault string that does not parse: the text and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct FaultParseError {
    /// The rejected text.
    pub text: String,
    /// What is wrong, naming the text (`fault 'boom@1': unknown kind …`).
    pub message: String,
}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        parse_fault(s).map_err(|message| FaultParseError {
            text: s.to_string(),
            message,
        })
    }
}

fn parse_fault(s: &str) -> Result<Fault, String> {
    {
        let mut parts = s.split(',');
        let head = parts.next().unwrap_or_default();
        let (kind, at) = head
            .split_once('@')
            .ok_or_else(|| format!("fault '{s}': expected KIND@T[,param=value...]"))?;
        let at: f64 = at
            .parse()
            .ok()
            .filter(|t: &f64| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| format!("fault '{s}': time '{at}' must be a finite number >= 0 (s)"))?;
        let mut params: Vec<(&str, &str)> = Vec::new();
        for p in parts {
            let (k, v) = p
                .split_once('=')
                .ok_or_else(|| format!("fault '{s}': parameter '{p}' must be name=value"))?;
            let (k, v) = (k.trim(), v.trim());
            if let Some((_, first)) = params.iter().find(|(name, _)| *name == k) {
                return Err(format!(
                    "fault '{s}': parameter '{k}' given twice ({k}={first}, {k}={v}); each parameter at most once"
                ));
            }
            params.push((k, v));
        }
        let allowed: &[&str] = match FAULT_KINDS.iter().find(|(name, _)| *name == kind) {
            Some((_, allowed)) => allowed,
            None => {
                return Err(format!(
                    "fault '{s}': unknown kind '{kind}' (expected {})",
                    fault_kind_names()
                ))
            }
        };
        for (k, _) in &params {
            if !allowed.contains(k) {
                return Err(format!(
                    "fault '{s}': unknown parameter '{k}' for {kind} (allowed: {})",
                    if allowed.is_empty() {
                        "none".to_string()
                    } else {
                        allowed.join(", ")
                    }
                ));
            }
        }
        let num = |name: &str,
                   default: f64,
                   ok: &dyn Fn(f64) -> bool,
                   range: &str|
         -> Result<f64, String> {
            match params.iter().find(|(k, _)| *k == name) {
                None => Ok(default),
                Some((_, v)) => v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && ok(*x))
                    .ok_or_else(|| format!("fault '{s}': {name}={v} must be {range}")),
            }
        };
        let wheel = match params.iter().find(|(k, _)| *k == "wheel") {
            None => Wheel::Right,
            Some((_, v)) => parse_wheel(v).map_err(|e| format!("fault '{s}': {e}"))?,
        };
        let nonneg = |x: f64| x >= 0.0;
        let kind = match kind {
            "nan" => FaultKind::Nan {
                duration: num("duration", 0.0, &nonneg, ">= 0 s")?,
                wheel,
            },
            "spike" => FaultKind::Spike {
                magnitude: num("magnitude", 50.0, &|_| true, "finite (rad/s)")?,
                duration: num("duration", 0.0, &nonneg, ">= 0 s")?,
                wheel,
            },
            "freeze" => FaultKind::Freeze {
                duration: num("duration", 1.0, &nonneg, ">= 0 s")?,
            },
            "drop" => FaultKind::Drop {
                duration: num("duration", 0.0, &nonneg, ">= 0 s")?,
            },
            "jitter" => FaultKind::Jitter {
                amount: num(
                    "amount",
                    0.8,
                    &|x| (0.0..=10.0).contains(&x),
                    "in [0, 10] (fraction of T)",
                )?,
                duration: num("duration", 1.0, &nonneg, ">= 0 s")?,
                duplicate: num("duplicate", 0.0, &|x| x == 0.0 || x == 1.0, "0 or 1")? == 1.0,
            },
            "payload" => FaultKind::Payload {
                mass: num(
                    "mass",
                    5.0,
                    &|x| (-1000.0..=1000.0).contains(&x),
                    "in [-1000, 1000] kg (negative: removed)",
                )?,
                offset: num("offset", 0.0, &|x| x.abs() <= 10.0, "in [-10, 10] m")?,
            },
            "friction" => FaultKind::Friction {
                right: num("right", 0.5, &nonneg, ">= 0 N m s/rad")?,
                left: num("left", 0.5, &nonneg, ">= 0 N m s/rad")?,
            },
            "clock" => {
                if !params.iter().any(|(k, _)| *k == "offset") {
                    return Err(format!(
                        "fault '{s}': clock needs offset=S (the jump in s, finite, nonzero)"
                    ));
                }
                FaultKind::Clock {
                    offset: num("offset", 0.0, &|x| x != 0.0, "finite and nonzero (s)")?,
                    duration: num("duration", f64::INFINITY, &nonneg, ">= 0 s")?,
                }
            }
            _ => FaultKind::Reset,
        };
        Ok(Fault { at, kind })
    }
}

/// Applies a fault schedule sample by sample (shared by the ideal and the
/// realistic run loops).
#[derive(Debug, Clone)]
pub struct FaultInjector<'a> {
    faults: &'a [Fault],
    period: f64,
    fired: Vec<bool>,
    frozen: Vec<Option<dualctl_core::math::Wheels>>,
    last_t_ctrl: f64,
}

impl<'a> FaultInjector<'a> {
    /// An injector for `faults` at control period `period`.
    #[must_use]
    pub fn new(faults: &'a [Fault], period: f64) -> Self {
        Self {
            faults,
            period,
            fired: vec![false; faults.len()],
            frozen: vec![None; faults.len()],
            last_t_ctrl: f64::NEG_INFINITY,
        }
    }

    /// The sample at time `t`: calls `on_onset` for each plant or reset fault
    /// whose onset this is, corrupts the reading `nu_meas` by the active
    /// sensor faults, and returns the timestamp the controller sees.
    pub fn sample(
        &mut self,
        t: f64,
        nu_meas: &mut dualctl_core::math::Wheels,
        rng: &mut rand_chacha::ChaCha8Rng,
        on_onset: &mut dyn FnMut(&FaultKind),
    ) -> f64 {
        use rand::RngExt;
        let mut t_ctrl = t;
        for (i, f) in self.faults.iter().enumerate() {
            let onset = !self.fired[i] && t >= f.at - 1e-9;
            if onset {
                self.fired[i] = true;
                match f.kind {
                    FaultKind::Freeze { .. } => self.frozen[i] = Some(*nu_meas),
                    FaultKind::Payload { .. } | FaultKind::Friction { .. } | FaultKind::Reset => {
                        on_onset(&f.kind);
                    }
                    _ => {}
                }
            }
            if !f.active(t, self.period) {
                continue;
            }
            let set = |v: &mut dualctl_core::math::Wheels,
                       wheel: Wheel,
                       val: &dyn Fn(f64) -> f64| match wheel {
                Wheel::Right => v[0] = val(v[0]),
                Wheel::Left => v[1] = val(v[1]),
                Wheel::Both => *v = v.map(val),
            };
            match f.kind {
                FaultKind::Nan { wheel, .. } => set(nu_meas, wheel, &|_| f64::NAN),
                FaultKind::Spike {
                    magnitude, wheel, ..
                } => set(nu_meas, wheel, &|v| v + magnitude),
                FaultKind::Freeze { .. } => {
                    if let Some(v) = self.frozen[i] {
                        *nu_meas = v;
                    }
                }
                FaultKind::Drop { .. } => {
                    *nu_meas = dualctl_core::math::Wheels::new(f64::NAN, f64::NAN)
                }
                FaultKind::Clock { offset, .. } => t_ctrl += offset,
                FaultKind::Jitter {
                    amount, duplicate, ..
                } => {
                    if duplicate && onset {
                        t_ctrl = self.last_t_ctrl;
                    } else {
                        t_ctrl += amount * self.period * (2.0 * rng.random::<f64>() - 1.0);
                    }
                }
                _ => {}
            }
        }
        self.last_t_ctrl = t_ctrl;
        t_ctrl
    }
}

/// A fault schedule that cannot run on this robot or within this run: the
/// fault and what is wrong, naming the value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct FaultScheduleError {
    /// The fault, as `KIND@T`.
    pub fault: String,
    /// What is wrong (one line).
    pub message: String,
    /// The fault as an error shows it (`payload@5 (mass = -21 kg)`).
    pub value: String,
    /// What is allowed, phrased to follow "must be" (`before the end of
    /// the run (t < 40 s)`).
    pub allowed: String,
    /// The same as a [`RangeError`](dualctl_core::RangeError) (key
    /// `faults`), for callers that report those (boxed: the error stays
    /// small on the `Ok` path).
    pub config: Box<dualctl_core::RangeError>,
}

/// Checks a fault schedule against the run it is for (see the module
/// docs): every fault starts before `duration` (s), and the payload
/// changes, applied to `robot` in time order, leave a valid robot.
pub fn check_schedule(
    faults: &[Fault],
    robot: &dualctl_core::Robot,
    duration: f64,
) -> Result<(), FaultScheduleError> {
    for f in faults {
        if f.at >= duration - 1e-9 {
            return Err(FaultScheduleError {
                fault: f.to_string(),
                message: format!(
                    "fault '{f}': time {} s is at or after the end of the run ({duration} s); a fault must start before the end (t < {duration} s)",
                    f.at
                ),
                value: f.to_string(),
                allowed: format!(
                    "before the end of the run (t < {duration} s; a fault at or after the end never fires)"
                ),
                config: Box::new(dualctl_core::RangeError::keyed(
                    "faults",
                    "fault time (s)",
                    f.at,
                    "< the run's duration (a fault at or after the end never fires)",
                )),
            });
        }
    }
    let mut order: Vec<&Fault> = faults.iter().collect();
    order.sort_by(|a, b| a.at.total_cmp(&b.at));
    let mut r = *robot;
    for f in order {
        if let FaultKind::Payload { mass, offset } = f.kind {
            let changed = if mass >= 0.0 {
                r.params.with_point_load(mass, offset)
            } else {
                r.params.without_point_load(-mass, offset)
            };
            match changed {
                Ok(p) => r.params = p,
                Err(e) => {
                    let (value, allowed) = if mass >= 0.0 {
                        (
                            format!("{f} (mass = {mass} kg)"),
                            format!("a load that leaves a valid robot ({e})"),
                        )
                    } else {
                        let most = removable_mass(&r.params, offset);
                        (
                            format!("{f} (mass = {mass} kg at offset {offset} m)"),
                            format!(
                                "mass > -{} kg here: taking a mass off at offset {offset} m must leave the platform's mass and its inertia I_c positive (the platform then has m_c = {} kg, d = {} m, I_c = {} kg m^2; the nearer the offset to d, the more can be taken off)",
                                show(most),
                                show(r.params.m_c),
                                show(r.params.d),
                                show(r.params.I_c)
                            ),
                        )
                    };
                    return Err(FaultScheduleError {
                        fault: f.to_string(),
                        message: format!("fault '{f}': mass={mass} kg cannot be applied: {allowed}"),
                        value,
                        allowed,
                        config: Box::new(dualctl_core::RangeError::keyed(
                            "faults",
                            "payload mass (kg)",
                            mass,
                            "> -(the largest mass that can be taken off at that offset): the platform's mass and inertia must stay positive",
                        )),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The largest point mass (kg) that can be taken off `params` at `offset`
/// (m) leaving its platform a positive mass and inertia: removing `m`
/// leaves `I_c' = I_c - m m_c (offset - d)^2 / (m_c - m)`, positive for
/// `m < m_c I_c / (I_c + m_c (offset - d)^2)` (at most `m_c`, at `offset = d`).
#[must_use]
pub fn removable_mass(params: &dualctl_core::RobotParams, offset: f64) -> f64 {
    let a = offset - params.d;
    params.m_c * params.I_c / (params.I_c + params.m_c * a * a)
}

/// A number of an error message, to four significant digits.
fn show(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Applies a plant fault to a robot (payload added or removed, friction set).
pub fn apply_to_robot(kind: &FaultKind, robot: &mut dualctl_core::Robot) {
    match *kind {
        FaultKind::Payload { mass, offset } => {
            let changed = if mass >= 0.0 {
                robot.params.with_point_load(mass, offset)
            } else {
                robot.params.without_point_load(-mass, offset)
            };
            if let Ok(p) = changed {
                robot.params = p;
            }
        }
        FaultKind::Friction { right, left } => {
            if let Ok(fr) = dualctl_core::Friction::new(right, left) {
                robot.friction = fr;
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {

    /// Every kind of [`FAULT_KINDS`] parses with its defaults and names
    /// itself as listed; a kind not in the list is refused naming them all.
    #[test]
    fn the_list_of_fault_kinds_is_the_parsers() {
        for (name, _) in FAULT_KINDS {
            // `clock` has no default jump: it needs its offset.
            let text = if *name == "clock" {
                "clock@1,offset=0.5".to_string()
            } else {
                format!("{name}@1")
            };
            let f: Fault = text.parse().unwrap_or_else(|e| panic!("{name}: {e:?}"));
            assert_eq!(f.kind.name(), *name);
        }
        let e = "boom@1".parse::<Fault>().unwrap_err();
        assert!(e.message.contains(&fault_kind_names()), "{}", e.message);
        assert!(fault_kind_names().ends_with("reset or clock"));
    }

    use super::*;
    use proptest::prelude::*;

    #[test]
    fn parses_every_kind() {
        assert_eq!(
            "nan@3".parse::<Fault>(),
            Ok(Fault {
                at: 3.0,
                kind: FaultKind::Nan {
                    duration: 0.0,
                    wheel: Wheel::Right
                }
            })
        );
        assert_eq!(
            "spike@4.5,magnitude=-20,wheel=both"
                .parse::<Fault>()
                .unwrap()
                .kind,
            FaultKind::Spike {
                magnitude: -20.0,
                duration: 0.0,
                wheel: Wheel::Both
            }
        );
        assert!(
            matches!("freeze@1,duration=2".parse::<Fault>().unwrap().kind, FaultKind::Freeze { duration } if duration == 2.0)
        );
        assert!(matches!(
            "drop@1".parse::<Fault>().unwrap().kind,
            FaultKind::Drop { .. }
        ));
        assert!(matches!(
            "jitter@1,amount=0.6,duplicate=1"
                .parse::<Fault>()
                .unwrap()
                .kind,
            FaultKind::Jitter {
                duplicate: true,
                ..
            }
        ));
        assert!(
            matches!("payload@10,mass=8,offset=-0.3".parse::<Fault>().unwrap().kind, FaultKind::Payload { mass, offset } if mass == 8.0 && offset == -0.3)
        );
        assert!(
            matches!("friction@2,right=0.1".parse::<Fault>().unwrap().kind, FaultKind::Friction { right, left } if right == 0.1 && left == 0.5)
        );
        assert_eq!("reset@5".parse::<Fault>().unwrap().kind, FaultKind::Reset);
    }

    /// Each fault string of `cases` is rejected with a one-line message
    /// containing its needle.
    fn rejected(cases: &[(&str, &str)]) {
        for (s, needle) in cases {
            let e = s.parse::<Fault>().unwrap_err();
            assert!(e.message.contains(needle), "{s}: {e}");
            assert!(!e.message.contains('\n'));
        }
    }

    #[test]
    fn rejections_name_the_bad_token() {
        rejected(&[
            ("boom@1", "'boom'"),
            ("nan", "KIND@T"),
            ("nan@x", "'x'"),
            ("nan@-1", "'-1'"),
            ("nan@1,foo=2", "'foo'"),
            ("nan@1,wheel=middle", "wheel=middle"),
            ("payload@1,mass=-3000", "mass=-3000"),
            ("spike@1,magnitude", "'magnitude'"),
            ("reset@1,x=1", "'x'"),
        ]);
    }

    /// Issue 13, items 10 and 16: the clock kind, and a parameter given twice.
    #[test]
    fn clock_faults_and_repeated_parameters() {
        assert_eq!(
            "clock@3,offset=1e9".parse::<Fault>().unwrap().kind,
            FaultKind::Clock {
                offset: 1e9,
                duration: f64::INFINITY
            }
        );
        assert_eq!(
            "clock@3,offset=-10,duration=0"
                .parse::<Fault>()
                .unwrap()
                .kind,
            FaultKind::Clock {
                offset: -10.0,
                duration: 0.0
            }
        );
        rejected(&[
            ("clock@3", "offset=S"),
            ("clock@3,offset=0", "offset=0"),
            ("clock@3,offset=inf", "offset=inf"),
            ("clock@3,amount=1", "'amount'"),
            ("freeze@1,duration=1,duration=2", "'duration' given twice"),
            ("nan@1,wheel=left,wheel=right", "wheel=left, wheel=right"),
        ]);
        // The jump acts on the timestamps, from its onset, for its duration.
        let faults = ["clock@1,offset=1e9,duration=0".parse::<Fault>().unwrap()];
        let mut inj = FaultInjector::new(&faults, 0.5);
        let mut rng = crate::rng::stream(0, crate::rng::Stream::Events);
        let mut nu = dualctl_core::math::Wheels::zeros();
        let seen: Vec<f64> = [0.0, 0.5, 1.0, 1.5, 2.0]
            .iter()
            .map(|&t| inj.sample(t, &mut nu, &mut rng, &mut |_| {}))
            .collect();
        assert_eq!(seen, vec![0.0, 0.5, 1.0 + 1e9, 1.5, 2.0]);
        let faults = ["clock@1,offset=-10".parse::<Fault>().unwrap()];
        let mut inj = FaultInjector::new(&faults, 0.5);
        let late: Vec<f64> = [0.5, 1.0, 1.5]
            .iter()
            .map(|&t| inj.sample(t, &mut nu, &mut rng, &mut |_| {}))
            .collect();
        assert_eq!(late, vec![0.5, -9.0, -8.5]);
    }

    /// Issue 13, item 16: a fault at or after the end of the run and a payload
    /// removal larger than the robot can take are errors before the run,
    /// naming the value and what is allowed.
    #[test]
    fn schedules_are_checked_against_the_run() {
        let robot = dualctl_core::Robot {
            params: dualctl_core::RobotParams::neurobot(),
            friction: dualctl_core::Friction::nominal(),
        };
        let m_c = robot.params.m_c;
        assert_eq!(m_c, 21.0);
        let f = |s: &str| vec![s.parse::<Fault>().unwrap()];
        check_schedule(&f("payload@5,mass=-1"), &robot, 40.0).unwrap();
        check_schedule(&f("nan@39.9"), &robot, 40.0).unwrap();
        let e = check_schedule(&f("nan@40"), &robot, 40.0).unwrap_err();
        assert!(
            e.message.contains("40 s") && e.message.contains("t < 40"),
            "{e}"
        );
        assert_eq!((e.config.key, e.config.value), ("faults", 40.0));
        let e = check_schedule(&f("reset@50"), &robot, 40.0).unwrap_err();
        assert!(e.message.contains("time 50 s"), "{e}");
        let e = check_schedule(&f("payload@5,mass=-21"), &robot, 40.0).unwrap_err();
        assert!(e.message.contains("mass=-21"), "{e}");
        assert!(e.message.contains(&format!("> -{m_c} kg")), "{e}");
        assert_eq!((e.config.key, e.config.value), ("faults", -21.0));
        assert!(!e.message.contains('\n'));
        // Issue 25, item 14: off the centre of mass less can be taken off
        // (the inertia, not the mass, runs out first), and the message says
        // the real limit: -1 kg at 1 m is refused with a bound above -1.
        let most = removable_mass(&robot.params, 1.0);
        assert!(most < 1.0 && most > 0.0, "{most}");
        let e = check_schedule(&f("payload@10,mass=-1,offset=1"), &robot, 40.0).unwrap_err();
        assert!(!e.message.contains("-21 kg"), "{e}");
        assert!(
            e.message.contains(&format!("mass > -{} kg", show(most))),
            "{e}"
        );
        assert!(e.message.contains("inertia"), "{e}");
        let bound: f64 = e.allowed["mass > -".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(-1.0 < -bound, "the stated bound {bound} must exclude -1");
        let just_inside = format!("payload@10,mass=-{},offset=1", most * 0.999);
        check_schedule(&f(&just_inside), &robot, 40.0).unwrap();
        let just_outside = format!("payload@10,mass=-{},offset=1", most * 1.001);
        check_schedule(&f(&just_outside), &robot, 40.0).unwrap_err();
        // In time order: a load added first can be taken off again, but not
        // more than the robot then carries.
        let both = vec![
            "payload@10,mass=-8".parse::<Fault>().unwrap(),
            "payload@5,mass=8".parse::<Fault>().unwrap(),
        ];
        check_schedule(&both, &robot, 40.0).unwrap();
        let too_much = vec![
            "payload@5,mass=8".parse::<Fault>().unwrap(),
            format!("payload@10,mass=-{}", m_c + 8.0).parse().unwrap(),
        ];
        assert!(check_schedule(&too_much, &robot, 40.0).is_err());
    }

    proptest! {
        /// Any input at all parses or is rejected with a one-line message; never panics.
        #[test]
        fn never_panics(s in "\\\\PC{0,40}") {
            match s.parse::<Fault>() {
                Ok(f) => prop_assert!(f.at.is_finite()),
                Err(e) => prop_assert!(!e.message.is_empty() && !e.message.contains('\n')),
            }
        }

        #[test]
        fn structured_inputs_never_panic(kind in "(nan|spike|freeze|drop|jitter|payload|friction|reset|x)",
                                         t in "(-?[0-9]{0,3}(\\\\.[0-9]{0,2})?|inf|nan)",
                                         params in proptest::collection::vec("(duration|wheel|magnitude|mass|offset|right|left|amount|duplicate|zz)=(-?[0-9.]{0,4}|both|left|inf)", 0..4)) {
            let s = format!("{kind}@{t}{}", params.iter().map(|p| format!(",{p}")).collect::<String>());
            let _ = s.parse::<Fault>();
        }
    }
}
