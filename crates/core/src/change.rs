//! The gradual-change detector ([`SafetyConfig::change_threshold`](crate::SafetyConfig::change_threshold)):
//! a test of the plant's acceleration scale, independent of the network.
//!
//! The wheel dynamics (5) in the sum coordinate (`s = r + l`) are, on the
//! Euler model (6),
//!
//! ```text
//! y_s = g_s (τ_s − F_r ν_r − F_l ν_l + c ν_d²) + ε,   ν_d = ν_r − ν_l,
//! ```
//!
//! with `g_s = 2T / (r² m / 2 + I_w + …)` set by the robot's total mass
//! and `c` the Coriolis coefficient: linear in the parameters. A recursive
//! least-squares fit with forgetting (window [`WINDOW`] updates) of
//! `y_s = θᵀφ`, `φ = [τ_s, ν_r, ν_l, ν_d², ν_d τ_d, 1]` (the product
//! `ν_d τ_d` takes up the Coriolis term's change within the period) gives
//! the model `ŷ = θᵀφ` of the increment and the spread `σ²` of its a-priori
//! residual `e = y_s − ŷ` (an exponentially weighted mean of `e²`, same
//! window). A payload scales every acceleration: the residual becomes
//! `e ≈ δ ŷ` with `δ = −Δm / m'`. A two-sided CUSUM of the log-likelihood
//! ratio of `N(±ρ ŷ, σ²)` against `N(0, σ²)`,
//!
//! ```text
//! ℓ± = min(ℓ_max, (±ρ ŷ ẽ − ½ ρ² ŷ²) / σ²),   g± ← max(0, g± + ℓ±),
//! ```
//!
//! with `ρ =` [`RHO`] (a 20 % change of the acceleration scale), `ẽ` the
//! residual clipped at `±3σ` and each update's ratio capped at
//! `ℓ_max =` [`MAX_LLR`] nats (a violent manoeuvre's model error cannot
//! raise an alarm in a few samples), alarms when `max(g+, g−) > h`. It
//! accumulates only while the robot accelerates (`ŷ ≠ 0`): at constant
//! speed a payload changes nothing measurable, and nothing is counted. It
//! uses the readings and the applied torque only, never the network's
//! estimate, so the estimator's adaptation cannot hide a change (the
//! network absorbs a payload into `f̂` within a few samples: its innovations
//! move by about one noise σ while the residual of the fit above moves by
//! ten).
//!
//! Why this signal (measured on the fault bench's 20 seeds × the six
//! adaptive controllers, robust, before it was chosen): a CUSUM on the
//! gate's NIS flagged 0 of 240 payload runs at a threshold with no false
//! alarm; a regression of the innovations on `τ` reached 155 on the
//! fault-free row and detected nothing at a false-alarm-free threshold; a
//! residual against the nominal model's torque coefficient detected at
//! most 3 of 20 runs at +100 kg; the fit above on both wheel coordinates
//! doubled the fault-free tail (the turning coordinate's model error); a
//! short-window normalisation of the residual lost the +100 kg detection.
//! The threshold's rule is in
//! [`SafetyConfig::change_threshold`](crate::SafetyConfig::change_threshold)
//! (1.5 × the largest value of 600 held-out fault-free runs).
//!
//! Fixed-size, allocation-free; any non-finite input is skipped, and a
//! non-finite fit restarts the detector.

/// The forgetting window (updates) of the least-squares fit and of `σ²`.
pub const WINDOW: f64 = 400.0;
/// Updates before the CUSUM is armed (the fit and `σ²` settle first).
pub const WARMUP: u32 = 200;
/// Updates before `σ²` is tracked (the fit's first residuals are its
/// transient, not its spread).
const SPREAD_AFTER: u32 = 50;
/// The relative change of the acceleration scale the CUSUM tests for.
pub const RHO: f64 = 0.2;
/// Cap of one update's log-likelihood ratio (nats).
pub const MAX_LLR: f64 = 2.0;
/// Once armed, the residual is clipped at this many `σ` (in the fit, the
/// spread and the ratio).
const CLIP: f64 = 3.0;
/// Initial covariance of the fit (per parameter).
const P0: f64 = 1e3;
/// Largest diagonal of the fit's covariance: without excitation (the robot
/// at rest) forgetting would let it grow without bound.
const P_MAX: f64 = 1e6;

const D: usize = 6;

/// The detector's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChangeDetector {
    theta: [f64; D],
    p: [[f64; D]; D],
    spread: f64,
    n: u32,
    up: f64,
    down: f64,
}

impl Default for ChangeDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl ChangeDetector {
    /// A fresh detector (no fit, CUSUM at 0).
    #[must_use]
    pub const fn new() -> Self {
        let mut p = [[0.0; D]; D];
        let mut i = 0;
        while i < D {
            p[i][i] = P0;
            i += 1;
        }
        Self {
            theta: [0.0; D],
            p,
            spread: 0.0,
            n: 0,
            up: 0.0,
            down: 0.0,
        }
    }

    /// The CUSUM `max(g+, g−)` (nats).
    #[must_use]
    pub fn statistic(&self) -> f64 {
        self.up.max(self.down)
    }

    /// Folds one period: `nu` the wheel speeds `ν_{k−1}` (a reading),
    /// `tau` the torque applied over the period, `y` the increment
    /// `ν_k − ν_{k−1}`. Returns whether the CUSUM exceeded `h` (it then
    /// restarts from 0). `h = +∞` or a non-finite input: no alarm.
    pub fn update(&mut self, nu: [f64; 2], tau: [f64; 2], y: [f64; 2], h: f64) -> bool {
        if !nu.iter().chain(&tau).chain(&y).all(|v| v.is_finite()) {
            return false;
        }
        let nd = nu[0] - nu[1];
        let td = tau[0] - tau[1];
        let phi = [tau[0] + tau[1], nu[0], nu[1], nd * nd, nd * td, 1.0];
        if !phi.iter().all(|v| v.is_finite()) {
            return false;
        }
        let target = y[0] + y[1];
        let pred: f64 = (0..D).map(|i| self.theta[i] * phi[i]).sum();
        let e = target - pred;
        let sd = libm::sqrt(self.spread);
        let armed = self.n >= WARMUP && sd > 0.0;
        let ec = if armed {
            e.clamp(-CLIP * sd, CLIP * sd)
        } else {
            e
        };
        let mut alarm = false;
        if armed && h.is_finite() {
            let var = self.spread;
            let d = RHO;
            let quad = 0.5 * d * d * pred * pred / var;
            let lin = d * pred * ec / var;
            let up = (lin - quad).min(MAX_LLR);
            let down = (-lin - quad).min(MAX_LLR);
            self.up = (self.up + up).max(0.0);
            self.down = (self.down + down).max(0.0);
            if !(self.up.is_finite() && self.down.is_finite()) {
                *self = Self::new();
                return false;
            }
            if self.up > h || self.down > h {
                self.up = 0.0;
                self.down = 0.0;
                alarm = true;
            }
        }
        self.fit(&phi, ec);
        if self.n >= SPREAD_AFTER {
            let w = 1.0 / f64::from((self.n - SPREAD_AFTER + 1).min(WINDOW as u32));
            self.spread = (1.0 - w) * self.spread + w * ec * ec;
        }
        self.n = self.n.saturating_add(1);
        let sane = self.theta.iter().all(|v| v.is_finite())
            && self.p.iter().flatten().all(|v| v.is_finite())
            && self.spread.is_finite();
        if !sane {
            *self = Self::new();
        }
        alarm
    }

    /// One recursive least-squares step with forgetting on the residual
    /// `e`; the covariance's diagonal is kept below [`P_MAX`].
    fn fit(&mut self, phi: &[f64; D], e: f64) {
        let lambda = 1.0 - 1.0 / WINDOW;
        let mut pp = [0.0; D];
        for (i, v) in pp.iter_mut().enumerate() {
            *v = (0..D).map(|j| self.p[i][j] * phi[j]).sum();
        }
        let den = lambda + (0..D).map(|i| phi[i] * pp[i]).sum::<f64>();
        if !(den > 0.0 && den.is_finite()) {
            return;
        }
        for (t, v) in self.theta.iter_mut().zip(&pp) {
            *t += v / den * e;
        }
        let mut top: f64 = 0.0;
        for (i, row) in self.p.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (*v - pp[i] * pp[j] / den) / lambda;
            }
            top = top.max(row[i]);
        }
        if top > P_MAX {
            let s = P_MAX / top;
            self.p.iter_mut().flatten().for_each(|v| *v *= s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic noise in about `[-1, 1]` (sum of golden-ratio
    /// sequences, roughly normal).
    fn noise(k: u32) -> f64 {
        let g = 0.618_033_988_749_895_f64;
        let u = |m: f64| (f64::from(k) * g * m + 0.37 * m).fract();
        (u(1.0) + u(2.0) + u(3.0) + u(5.0) - 2.0) * 0.9
    }

    /// A plant `y_s = g (τ_s − F ν_s)` driven by a torque that speeds up
    /// and slows down; the gain `g` drops by `1 − scale` at `change`.
    fn run(scale: f64, change: u32, steps: u32) -> (Vec<u32>, ChangeDetector) {
        let mut d = ChangeDetector::new();
        let (mut nu, f, t) = ([5.0, 5.0], 0.25, 0.05);
        let mut alarms = Vec::new();
        for k in 0..steps {
            let g = if k >= change { scale } else { 1.0 } * t / 0.05;
            let a = 6.0 * libm::sin(f64::from(k) * 0.07) + 3.0 * libm::sin(f64::from(k) * 0.011);
            let tau = [f * nu[0] + a, f * nu[1] + 0.8 * a];
            let mut y = [0.0; 2];
            for j in 0..2 {
                y[j] = g * (tau[j] - f * nu[j]) * 0.5 + 0.014 * noise(2 * k + j as u32);
            }
            if d.update(nu, tau, y, 120.0) {
                alarms.push(k);
            }
            nu = [nu[0] + y[0], nu[1] + y[1]];
        }
        (alarms, d)
    }

    /// Fault bench (b): no alarm in 20 000 updates of an unchanged plant;
    /// an alarm within 400 updates (20 s at 50 ms) of a payload step that
    /// lowers the acceleration scale by a quarter, and of its removal.
    #[test]
    fn alarms_on_a_payload_step_and_not_on_an_unchanged_plant() {
        let (alarms, d) = run(1.0, u32::MAX, 20_000);
        assert!(alarms.is_empty(), "false alarms at {alarms:?}");
        assert!(d.statistic() < 120.0);
        for scale in [0.75, 1.0 / 0.75] {
            let (alarms, _) = run(scale, 2_000, 4_000);
            let first = alarms.first().copied();
            assert!(
                first.is_some_and(|k| (2_000..2_400).contains(&k)),
                "scale {scale}: alarms {alarms:?}"
            );
        }
    }

    #[test]
    fn non_finite_inputs_and_an_infinite_threshold_never_alarm() {
        let mut d = ChangeDetector::new();
        for k in 0..5_000 {
            let x = f64::from(k);
            let bad = [f64::NAN, f64::INFINITY, -1e308, 1e308][k as usize % 4];
            assert!(!d.update([bad, x], [1.0, bad], [x, 1.0], 1.0));
            let _ = d.update([1e200, -1e200], [1e300, 1e-300], [1e300, -1e300], 1.0);
            assert!(d.statistic().is_finite());
            assert!(!d.update([1.0, 2.0], [x, -x], [1e3 * x, 0.0], f64::INFINITY));
        }
        assert!(d.statistic().is_finite());
    }
}
