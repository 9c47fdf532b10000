//! `dualctl simulate`.

use crate::args::{floats, parse_triple, LoadArgs, LoadHelp, RunArgs, SIMULATE_LOAD_HELP};
use crate::error::CliError;
use crate::out::outln;
use clap::Args;
use dualctl_sim::{ControllerKind, Fault};
use dualctl_study::output::prepare_out_dir;

/// Arguments of `dualctl simulate`.
#[derive(Debug, Clone, Args)]
#[command(load_help(SIMULATE_LOAD_HELP))]
pub struct SimulateArgs {
    /// Controller: ekf-hce, ekf-cau, ekf-dua, ut-hce, ut-cau, ut-dua (adaptive),
    /// ntna (computed torque on the nominal model) or ptna (on the exact model).
    #[arg(long, value_parser = crate::args::named::<ControllerKind>)]
    pub controller: ControllerKind,
    #[command(flatten)]
    pub load: LoadArgs,
    /// Initial tracking error p_r(0) − p(0) in the world frame: Δx,Δy in m,
    /// Δφ in rad [default: 0,0,0].
    #[arg(long, value_parser = parse_triple, allow_hyphen_values = true, value_name = "DX,DY,DPHI")]
    pub initial_error: Option<(f64, f64, f64)>,
    /// Inject a fault: KIND@T[,param=value...], repeatable (added to the
    /// scenario's). Kinds: nan, spike, freeze, drop, jitter, payload,
    /// friction, reset, clock (docs/reliability.md), e.g.
    /// `--fault spike@10,magnitude=40 --fault reset@20`.
    #[arg(long = "fault", value_name = "KIND@T[,..]")]
    pub faults: Vec<Fault>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `simulate`.
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    // Validate everything before touching the file system.
    let mut extra = a.load.overrides();
    if let Some(e) = a.initial_error {
        extra.push((
            "simulation.initial_error",
            floats(&[e.0, e.1, e.2]),
            "--initial-error",
        ));
    }
    let plan = a.run.plan(extra)?;
    let mut faults = plan.faults.clone();
    faults.extend(a.faults.iter().copied());
    plan.scenario
        .check_faults_within(&faults, plan.sim().duration)
        .map_err(|e| crate::args::flag_error(&e, Some("--fault")))?;
    dualctl_study::simulate::check(&plan, a.controller)?;
    let steps = dualctl_sim::session::step_count(plan.sim().period, plan.sim().duration)
        .map_err(dualctl_study::StudyError::from)?;
    dualctl_study::design::space::check_space(
        a.run.out.as_deref().unwrap_or(std::path::Path::new("runs")),
        "timeseries.csv",
        dualctl_study::design::space::timeseries_bytes(steps),
    )?;
    let dir = prepare_out_dir(a.run.out.as_deref(), a.controller.name(), a.run.force)?;
    let run = dualctl_study::simulate::run_into(
        &dir,
        &plan,
        a.run.scenario.as_deref(),
        a.controller,
        &faults,
    )?;
    outln!(
        "{} -> {}",
        dualctl_study::simulate::summary_line(
            a.controller.label(),
            &run,
            plan.settings.torque_limit
        ),
        dir.display()
    )?;
    Ok(())
}
