//! How well the estimators recover G along the trajectory for several Q_rho and P_0 (backs the README's note on identification): `cargo run --release -p dualctl-sim --example identification`.
use dualctl_core::mlp::Mlp5;
use dualctl_core::{EstimatorConfig, Friction};
use dualctl_sim::controllers::{initial_estimate, loaded_robot};
use dualctl_sim::*;
fn main() {
    let robot = loaded_robot(6.0, 0.2, Friction::new(0.3, 0.2).unwrap()).unwrap();
    let traj = Trajectory::builtin(TrajectoryKind::Demanding);
    for qrho in [1e-8, 1e-6, 1e-4] {
        for p0 in [0.5, 0.05] {
            let settings = ControllerSettings {
                estimator: EstimatorConfig::new(p0, qrho, 1e-4).unwrap(),
                ..Default::default()
            };
            for kind in [
                ControllerKind::UtDua,
                ControllerKind::EkfDua,
                ControllerKind::UtCau,
            ] {
                let z0 = initial_estimate::<27>(3, settings.z0_variance);
                let mut c = AnyController::<5, 27>::build(kind, &settings, &robot, z0).unwrap();
                let r = simulate(
                    &robot,
                    &mut c,
                    &traj,
                    &SimConfig {
                        seed: 3,
                        noise_std: 0.0,
                        ..SimConfig::default()
                    },
                )
                .expect("valid run settings");
                let (z, _) = c.estimate().unwrap();
                let g = Mlp5::g(z);
                let gt = robot.discrete_g(0.05);
                let (mut ei, mut den) = (0.0, 0.0);
                for w in r.records.windows(2).filter(|w| w[0].t > 30.0) {
                    if let Some(i) = w[1].diagnostics.innovation {
                        ei += i.norm_squared();
                    }
                    den += (w[1].nu - w[0].nu).norm_squared();
                }
                println!("qrho {qrho:e} p0 {p0} {kind}: g11 ratio {:.3} g12 {:.3}/{:.3} cost {:.4} innov rel {:.3}", g[(0,0)]/gt[(0,0)], g[(0,1)], gt[(0,1)], r.cost, (ei/den).sqrt());
            }
        }
    }
}
