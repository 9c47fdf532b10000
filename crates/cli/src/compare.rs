//! `dualctl compare`: one trial of the eight controllers and the paper's Fig. 5.

use crate::args::{apply, floats, parse_triple, LoadArgs, LoadHelp, RunArgs, COMPARE_LOAD_HELP};
use crate::error::CliError;
use crate::out::{out, outln};
use clap::Args;
use dualctl_core::math::Pose;
use dualctl_study::output::prepare_out_dir;

/// Arguments of `dualctl compare`.
#[derive(Debug, Clone, Args)]
#[command(load_help(COMPARE_LOAD_HELP))]
pub struct CompareArgs {
    #[command(flatten)]
    pub load: LoadArgs,
    /// Initial tracking error of the Fig. 5a runs (UT-DUA and EKF-DUA), world
    /// frame (the other runs start on the trajectory).
    #[arg(long, default_value = "0.3,0.3,0.3", value_parser = parse_triple, allow_hyphen_values = true, value_name = "DX,DY,DPHI")]
    pub initial_error: (f64, f64, f64),
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `compare`.
pub fn run(a: &CompareArgs) -> Result<(), CliError> {
    // The robot is a Monte Carlo trial's draw (the scenario's randomisation
    // ranges, the run seed) unless the load and friction flags are given.
    let sc = a.run.resolve(Vec::new())?;
    let sc = dualctl_study::compare::trial_scenario(&sc)?;
    let sc = apply(&sc, None, &a.load.overrides())?;
    let plan = sc.build()?;
    let e = a.initial_error;
    // The Fig. 5 a runs' initial error has the range of
    // `simulation.initial_error` (the other runs start on the trajectory).
    apply(
        &sc,
        None,
        &vec![(
            "simulation.initial_error",
            floats(&[e.0, e.1, e.2]),
            "--initial-error",
        )],
    )?;
    let dir = prepare_out_dir(a.run.out.as_deref(), "compare", a.run.force)?;
    let c = dualctl_study::compare::run(
        &plan,
        Pose::new(e.0, e.1, e.2),
        a.run.scenario.as_deref(),
        &dir,
    )?;
    let r = &plan.scenario.robot;
    outln!(
        "Fig. 5 trial (seed {}): load {:.3} kg at {:+.3} m, friction ({:.3}, {:.3})",
        plan.sim().seed,
        r.load_mass,
        r.load_offset,
        r.friction[0],
        r.friction[1]
    )?;
    if !plan.scenario.faults.is_empty() {
        outln!("faults (every run): {}", plan.scenario.faults.join(" "))?;
    }
    out!("{}", c.table_text())?;
    outln!("wrote {}", dir.display())?;
    Ok(())
}
