//! The per-step cost through the C ABI against the Rust step, in the same
//! run (issue 17; goal: within 5 %): UT-DUA and EKF-DUA at `L = 5` of the
//! default scenario, replaying the inputs recorded from a closed-loop run
//! (400 steps of the demanding trajectory, 20 s), each pass from a reset
//! controller:
//!
//! - `ffi/<kind>/rust`: `DynController::step_at` on the core's `StepInput`s;
//! - `ffi/<kind>/c_abi`: `dualctl_controller_step` on the C structs (size
//!   checks, conversion in and out, the panic guard included).
//!
//! ```sh
//! cargo bench -p dualctl-bench --bench ffi -- --warm-up-time 1 --measurement-time 3
//! ```
#![allow(unsafe_code)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use dualctl_core::math::{Pose, Wheels};
use dualctl_core::{Controller as _, Measurement, ReferenceTrajectory, StepInput};
use dualctl_ffi::*;
use dualctl_sim::{ControllerKind, DynController};
use dualctl_study::Scenario;
use std::hint::black_box;

const STEPS: usize = 400;

/// The inputs of a closed-loop run of `kind` on the default scenario's
/// robot (the discrete model (6), 5 substeps).
fn trace(kind: ControllerKind) -> Vec<(f64, StepInput)> {
    let plan = Scenario::default().build().expect("default scenario");
    let mut c = DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim().seed)
        .expect("valid settings");
    let period = plan.settings.period;
    let (mut pose, mut nu) = (Pose::new(0.0, -0.05, 0.0), Wheels::zeros());
    (0..STEPS)
        .map(|k| {
            let t = k as f64 * period;
            let input = StepInput {
                measurement: Measurement { pose, nu, y: None },
                reference_now: plan.trajectory.sample(t),
                reference_next: plan.trajectory.sample(t + period),
                applied_torque: None,
            };
            let tau = c.step_at(t, &input).torque;
            for _ in 0..5 {
                pose += plan.robot.params.pose_rate(&pose, &nu) * (period / 5.0);
                nu = plan.robot.discrete_step(&nu, &tau, period / 5.0);
            }
            (t, input)
        })
        .collect()
}

fn c_structs(input: &StepInput) -> (dualctl_measurement, dualctl_reference) {
    let m = &input.measurement;
    let s = |r: &dualctl_core::RefSample| dualctl_ref_sample {
        pose: [r.pose[0], r.pose[1], r.pose[2]],
        v: r.v,
        omega: r.omega,
    };
    (
        dualctl_measurement {
            size: std::mem::size_of::<dualctl_measurement>(),
            pose: [m.pose[0], m.pose[1], m.pose[2]],
            nu: [m.nu[0], m.nu[1]],
            y: [0.0; 2],
            applied_torque: [0.0; 2],
            has_y: 0,
            has_applied_torque: 0,
        },
        dualctl_reference {
            size: std::mem::size_of::<dualctl_reference>(),
            now: s(&input.reference_now),
            next: s(&input.reference_next),
        },
    )
}

fn ffi_step(c: &mut Criterion) {
    for (kind, code) in [
        (ControllerKind::UtDua, dualctl_kind::DUALCTL_KIND_UT_DUA),
        (ControllerKind::EkfDua, dualctl_kind::DUALCTL_KIND_EKF_DUA),
    ] {
        let trace = trace(kind);
        let ctrace: Vec<_> = trace.iter().map(|(t, i)| (*t, c_structs(i))).collect();
        let plan = Scenario::default().build().expect("default scenario");
        let mut rust =
            DynController::build_seeded(kind, &plan.settings, &plan.robot, plan.sim().seed)
                .expect("valid settings");
        let (z0, p0) = rust
            .estimate()
            .map(|(z, p)| (z.to_vec(), p.to_vec()))
            .expect("adaptive");
        // SAFETY (this block and the loop's): valid pointers, sizes set; the
        // handle is used by this thread only and freed once at the end.
        let (handle, mut out) = unsafe {
            let mut cfg: dualctl_config = std::mem::zeroed();
            cfg.size = std::mem::size_of::<dualctl_config>();
            assert_eq!(dualctl_config_default(&mut cfg), dualctl_status::DUALCTL_OK);
            cfg.kind = code as u32;
            let mut h = std::ptr::null_mut();
            assert_eq!(
                dualctl_controller_new(&cfg, &mut h),
                dualctl_status::DUALCTL_OK
            );
            let mut out: dualctl_output = std::mem::zeroed();
            out.size = std::mem::size_of::<dualctl_output>();
            (h, out)
        };
        let mut group = c.benchmark_group(format!("ffi/{}", kind.name()));
        group.throughput(Throughput::Elements(STEPS as u64));
        group.bench_function("rust", |b| {
            b.iter(|| {
                rust.reset();
                let _ = rust.reset_estimate(&z0, &p0);
                for (t, input) in &trace {
                    black_box(rust.step_at(black_box(*t), black_box(input)));
                }
            })
        });
        group.bench_function("c_abi", |b| {
            b.iter(|| {
                // SAFETY: see above.
                unsafe {
                    dualctl_controller_reset(handle);
                    for (t, (m, r)) in &ctrace {
                        dualctl_controller_step(
                            handle,
                            black_box(*t),
                            black_box(m),
                            black_box(r),
                            &mut out,
                        );
                        black_box(&out);
                    }
                }
            })
        });
        group.finish();
        let mut handle = handle;
        // SAFETY: the handle of dualctl_controller_new, freed once.
        unsafe { dualctl_controller_free(&mut handle) };
    }
}

criterion_group!(benches, ffi_step);
criterion_main!(benches);
