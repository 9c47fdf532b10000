//! Writing a custom reference trajectory: implement `ReferenceTrajectory`
//! (pose, v and ω at any time; smooth, so that ω = dφ/dt) and hand it to the
//! simulator. Here: a "racetrack" of two straights joined by half circles,
//! with the speed ramped up smoothly from rest.
//!
//! `cargo run -p dualctl-sim --example custom_trajectory`

use dualctl_core::math::Pose;
use dualctl_core::{RefSample, ReferenceTrajectory};
use dualctl_sim::controllers::initial_estimate;
use dualctl_sim::{
    simulate, AnyController, ControllerKind, ControllerSettings, SimConfig, TrialParams,
    TrialRanges,
};

/// A stadium of straights of length `l` and half circles of radius `r`,
/// run counter-clockwise at speed `v(t) = v_max · min(1, t / ramp)²`-like smooth ramp.
struct Racetrack {
    l: f64,
    r: f64,
    v_max: f64,
    ramp: f64,
    duration: f64,
}

impl Racetrack {
    /// Arc length travelled by time t (integral of the speed profile).
    fn s(&self, t: f64) -> (f64, f64) {
        // v = v_max (3u² − 2u³) for u = t/ramp < 1, then v_max.
        let u = (t / self.ramp).min(1.0);
        let v = self.v_max * (3.0 * u * u - 2.0 * u * u * u);
        let s_ramp = self.v_max * self.ramp * (u.powi(3) - 0.5 * u.powi(4));
        let s = if t <= self.ramp {
            s_ramp
        } else {
            s_ramp + self.v_max * (t - self.ramp)
        };
        (s, v)
    }
}

impl ReferenceTrajectory for Racetrack {
    fn sample(&self, t: f64) -> RefSample {
        let (s, v) = self.s(t.max(0.0));
        let lap = 2.0 * self.l + 2.0 * std::f64::consts::PI * self.r;
        let q = s.rem_euclid(lap);
        let half = std::f64::consts::PI * self.r;
        let (pose, kappa) = if q < self.l {
            (Pose::new(q, 0.0, 0.0), 0.0)
        } else if q < self.l + half {
            let a = (q - self.l) / self.r;
            (
                Pose::new(self.l + self.r * a.sin(), self.r * (1.0 - a.cos()), a),
                1.0 / self.r,
            )
        } else if q < 2.0 * self.l + half {
            let d = q - self.l - half;
            (
                Pose::new(self.l - d, 2.0 * self.r, std::f64::consts::PI),
                0.0,
            )
        } else {
            let a = (q - 2.0 * self.l - half) / self.r;
            (
                Pose::new(
                    -self.r * a.sin(),
                    self.r * (1.0 + a.cos()),
                    std::f64::consts::PI + a,
                ),
                1.0 / self.r,
            )
        };
        RefSample {
            pose: Pose::new(pose[0], pose[1], dualctl_core::math::wrap_angle(pose[2])),
            v,
            omega: v * kappa,
        }
    }

    fn duration(&self) -> f64 {
        self.duration
    }
}

fn main() {
    let track = Racetrack {
        l: 2.0,
        r: 0.8,
        v_max: 0.6,
        ramp: 4.0,
        duration: 40.0,
    };
    let robot = TrialParams::draw(3, &TrialRanges::default())
        .robot()
        .expect("valid robot");
    let settings = ControllerSettings::default();
    let cfg = SimConfig {
        duration: track.duration(),
        seed: 3,
        ..SimConfig::default()
    };
    for kind in [
        ControllerKind::UtDua,
        ControllerKind::EkfDua,
        ControllerKind::Ntna,
    ] {
        let mut c = AnyController::<5, 27>::build(
            kind,
            &settings,
            &robot,
            initial_estimate::<27>(3, 0.025),
        )
        .expect("valid settings");
        let r = simulate(&robot, &mut c, &track, &cfg).expect("valid run settings");
        println!(
            "{kind}: cost {:.4}, max pose error {:.4} m",
            r.cost, r.max_pose_error
        );
        assert!(!r.diverged && r.max_pose_error < 0.5);
    }
}
