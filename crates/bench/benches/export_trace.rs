//! Exports what the estimator and the dual law of UT-DUA (or EKF-DUA)
//! consumed and produced at every step of a closed-loop run, for the Python
//! peer in `crates/bench/peer/` to replay, and times the same work in Rust.
//!
//! ```sh
//! cargo bench -p dualctl-bench --bench export_trace -- \
//!     [--controller ut-dua|ekf-dua] [--steps 400] [--out peer/out/trace-ut-dua.json] [--time SECONDS]
//! ```
//!
//! (A relative `--out` is taken from `crates/bench`, the folder `cargo bench`
//! runs its targets in; the peers' run.sh pass absolute paths.)
//!
//! (A `harness = false` bench target rather than an example, so that
//! `cargo test` does not build it; the `--bench` flag that `cargo bench`
//! appends is ignored.)
//!
//! The run is trial 0 of the default Monte Carlo study (seed 0) on the
//! demanding trajectory, `k = 0 … steps − 1`. Per step the JSON holds
//! `x_prev` (`x_{k−1}`), `tau_prev` (`τ_{k−1}` as applied), `y` (`y_k`),
//! `x` (`x_k`), `y_d` (`y_{d,k+1}`), `q4`, and the outputs `z_next`
//! (`ẑ_{k+1}`, all `N`), `p_next` (`P_{k+1}`, row-major), `trace_p_next`
//! and `tau` (`τ_k`). Step 0 has no update (`"update": false`, and no
//! `x_prev`, `tau_prev`, `y`). Floats are written with Rust's `{}`, the
//! shortest representation that parses back to the same `f64`.
//!
//! With `--time SECONDS` the trace is then replayed in Rust for about that
//! long (twice: estimator + law only, i.e. the peer's scope, and full
//! controller steps) and one JSON line with the µs per step is printed.

mod common;

use common::{estimator_steps, record, EstimatorStep, Scenario};
use dualctl_core::math::{ParamCov, ParamVec, Vec2, Wheels};
use dualctl_core::{Controller, DualLaw, EkfPredictor, ParameterEstimator, UkfPredictor};
use dualctl_sim::{AnyController, ControllerKind, ControllerSettings};
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

struct Args {
    kind: ControllerKind,
    steps: usize,
    out: Option<PathBuf>,
    time: Option<f64>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        kind: ControllerKind::UtDua,
        steps: 400,
        out: None,
        time: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--controller" => {
                a.kind = value()?
                    .parse()
                    .map_err(|e: dualctl_sim::names::UnknownName| e.to_string())?;
                if !matches!(a.kind, ControllerKind::UtDua | ControllerKind::EkfDua) {
                    return Err(format!("--controller {}: ut-dua or ekf-dua", a.kind));
                }
            }
            "--steps" => {
                a.steps = value()?
                    .parse()
                    .ok()
                    .filter(|n| (2..=801).contains(n))
                    .ok_or("--steps: an integer in [2, 801]")?;
            }
            "--out" => a.out = Some(PathBuf::from(value()?)),
            "--time" => {
                a.time = Some(
                    value()?
                        .parse()
                        .ok()
                        .filter(|s: &f64| *s > 0.0)
                        .ok_or("--time: seconds > 0")?,
                );
            }
            // Appended by `cargo bench`.
            "--bench" => {}
            "-h" | "--help" => return Err(String::new()),
            other => return Err(format!("unknown argument '{other}'")),
        }
    }
    Ok(a)
}

fn list<'a>(out: &mut String, v: impl IntoIterator<Item = &'a f64>) {
    out.push('[');
    for (i, x) in v.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        assert!(x.is_finite(), "non-finite value in the trace");
        write!(out, "{x}").expect("write to String");
    }
    out.push(']');
}

/// `P` row by row (it is symmetric, but say so explicitly).
fn rows<const N: usize>(p: &ParamCov<N>) -> Vec<f64> {
    (0..N)
        .flat_map(|r| (0..N).map(move |c| (r, c)))
        .map(|(r, c)| p[(r, c)])
        .collect()
}

/// One step of the peer's scope: the update (`k ≥ 1`), the moments at
/// `x_k`, the law.
fn estimator_and_law<E: ParameterEstimator<27>>(
    e: &mut E,
    law: &DualLaw,
    first: (&dualctl_core::math::NetInput, &Wheels),
    step: Option<&EstimatorStep>,
) -> Wheels {
    let (x, y_d) = match step {
        Some(s) => {
            e.update(&s.x_prev, &s.tau_prev, &s.y);
            (&s.x, &s.y_d)
        }
        None => first,
    };
    let m = e.moments(x, &law.q4());
    law.torque(&m, y_d).map_or(Wheels::zeros(), |t| t.0)
}

fn run<E: ParameterEstimator<27> + Clone>(args: &Args, fresh: E) -> Result<(), String> {
    let scenario = {
        let mut s = Scenario::trial(0);
        s.sim.duration = (args.steps - 1) as f64 * s.sim.period;
        s
    };
    let settings = ControllerSettings::default();
    let z0: ParamVec<27> = scenario.z0::<27>();
    let controller = AnyController::<5, 27>::build(args.kind, &settings, &scenario.robot, z0)
        .map_err(|e| e.to_string())?;
    let law = DualLaw::new(
        settings.q1,
        settings.q2,
        args.kind.mode().expect("adaptive"),
    )
    .map_err(|e| e.to_string())?;
    let rec = record(controller.clone(), &scenario);
    if rec.result.diverged || rec.inputs.len() != args.steps {
        return Err(format!("the run stopped after {} steps", rec.inputs.len()));
    }
    let steps = estimator_steps(&rec.inputs, &rec.outputs);
    let x0 = {
        let nu = rec.inputs[0].measurement.nu;
        dualctl_core::math::NetInput::new(nu[0], nu[1], 1.0)
    };
    let y_d0: Vec2 = rec.outputs[0].nu_command - rec.inputs[0].measurement.nu;

    // The controller's own (ẑ_{k+1}, P_{k+1}) after each step (a replay of the
    // deterministic run), and the same from the estimator and law alone,
    // which must agree bit for bit.
    let pristine = controller.clone();
    let mut live = controller;
    let mut alone = fresh.clone();
    let mut states = Vec::with_capacity(args.steps);
    for k in 0..args.steps {
        let out = live.step(&rec.inputs[k]);
        if out != rec.outputs[k] {
            return Err(format!("step {k}: the replay differs from the run"));
        }
        let (z, p) = live.estimate().expect("adaptive");
        let tau = estimator_and_law(
            &mut alone,
            &law,
            (&x0, &y_d0),
            k.checked_sub(1).map(|i| &steps[i]),
        );
        if tau != out.torque || alone.estimate() != z || alone.covariance() != p {
            return Err(format!(
                "step {k}: estimator + law alone differ from the controller"
            ));
        }
        states.push((*z, *p));
    }

    if let Some(path) = &args.out {
        let mut s = String::with_capacity(8 << 20);
        let w = settings.ukf;
        write!(
            s,
            "{{\"controller\":\"{}\",\"L\":5,\"N\":27,\"period\":{},\"alpha\":{},\"beta\":{},\"kappa\":{},\"q_rho\":{},\"r_eps\":{},\"p0\":{},",
            args.kind.label(),
            scenario.sim.period,
            w.alpha,
            w.beta,
            w.kappa,
            settings.estimator.q_rho,
            settings.estimator.r_eps,
            settings.estimator.p0
        )
        .expect("write");
        s.push_str("\"q1\":");
        list(&mut s, &law.q1());
        s.push_str(",\"q2\":");
        list(&mut s, &law.q2());
        s.push_str(",\"z0\":");
        list(&mut s, &z0);
        s.push_str(",\"p0_matrix\":");
        list(
            &mut s,
            &rows(&settings.estimator.initial_covariance::<27>()),
        );
        s.push_str(",\"steps\":[\n");
        for k in 0..args.steps {
            if k > 0 {
                s.push_str(",\n");
            }
            write!(s, "{{\"k\":{k},\"update\":{}", k > 0).expect("write");
            let (x, y_d) = if k == 0 {
                (x0, y_d0)
            } else {
                let st = &steps[k - 1];
                s.push_str(",\"x_prev\":");
                list(&mut s, &st.x_prev);
                s.push_str(",\"tau_prev\":");
                list(&mut s, &st.tau_prev);
                s.push_str(",\"y\":");
                list(&mut s, &st.y);
                (st.x, st.y_d)
            };
            s.push_str(",\"x\":");
            list(&mut s, &x);
            s.push_str(",\"y_d\":");
            list(&mut s, &y_d);
            s.push_str(",\"q4\":");
            list(&mut s, &law.q4());
            let (z, p) = &states[k];
            s.push_str(",\"z_next\":");
            list(&mut s, z);
            s.push_str(",\"p_next\":");
            list(&mut s, &rows(p));
            write!(s, ",\"trace_p_next\":{}", p.trace()).expect("write");
            s.push_str(",\"tau\":");
            list(&mut s, &rec.outputs[k].torque);
            s.push('}');
        }
        s.push_str("\n]}\n");
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))?;
        eprintln!("wrote {} ({} steps)", path.display(), args.steps);
    }

    if let Some(seconds) = args.time {
        let budget = Duration::from_secs_f64(seconds / 2.0);
        // Passes over the whole trace from its start; the fastest pass
        // (least disturbed) and the median are reported.
        let passes = |mut pass: Box<dyn FnMut() -> Duration + '_>| {
            let mut times = Vec::new();
            let started = Instant::now();
            while started.elapsed() < budget || times.len() < 5 {
                times.push(pass().as_secs_f64() * 1e6 / args.steps as f64);
            }
            times.sort_by(f64::total_cmp);
            (times[0], times[times.len() / 2], times.len())
        };
        let (est_min, est_med, est_n) = passes(Box::new(|| {
            let mut e = fresh.clone();
            let t = Instant::now();
            for k in 0..args.steps {
                black_box(estimator_and_law(
                    &mut e,
                    &law,
                    (&x0, &y_d0),
                    k.checked_sub(1).map(|i| &steps[i]),
                ));
            }
            t.elapsed()
        }));
        let (full_min, full_med, full_n) = passes(Box::new(|| {
            let mut c = pristine.clone();
            let t = Instant::now();
            for input in &rec.inputs {
                black_box(c.step(black_box(input)));
            }
            t.elapsed()
        }));
        println!(
            "{{\"controller\":\"{}\",\"steps\":{},\"estimator_law_us_per_step\":{est_med},\"estimator_law_us_per_step_min\":{est_min},\"estimator_law_passes\":{est_n},\"full_step_us_per_step\":{full_med},\"full_step_us_per_step_min\":{full_min},\"full_step_passes\":{full_n}}}",
            args.kind.label(),
            args.steps
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("export_trace: {e}");
            }
            eprintln!("usage: export_trace [--controller ut-dua|ekf-dua] [--steps N] [--out PATH] [--time SECONDS]");
            return ExitCode::from(2);
        }
    };
    let s = ControllerSettings::default();
    let z0 = Scenario::trial(0).z0::<27>();
    let result = match args.kind {
        ControllerKind::EkfDua => run(
            &args,
            EkfPredictor::<5, 27>::new(s.estimator, z0).expect("valid estimator"),
        ),
        _ => run(
            &args,
            UkfPredictor::<5, 27>::new(s.estimator, s.ukf, z0).expect("valid estimator"),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("export_trace: {e}");
            ExitCode::FAILURE
        }
    }
}
