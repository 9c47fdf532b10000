//! `dualctl faultbench`: the fault matrix × the adaptive controllers under
//! the robust layers (`dualctl_study::faultbench`).

use crate::error::CliError;
use crate::out::{out, outln};
use crate::progress::Progress;
use clap::Args;
use dualctl_sim::ControllerKind;
use dualctl_study::faultbench::{self, Level};
use dualctl_study::output::prepare_out_dir;
use std::path::PathBuf;

/// Arguments of `dualctl faultbench`.
#[derive(Debug, Clone, Args)]
pub struct FaultbenchArgs {
    /// Controllers, comma-separated: the adaptive ones (ekf-hce, ekf-cau,
    /// ekf-dua, ut-hce, ut-cau, ut-dua) and the baselines (pi, ce-rls),
    /// each once [default: the six adaptive ones].
    #[arg(long, value_delimiter = ',', value_parser = crate::args::named::<ControllerKind>)]
    pub controllers: Vec<ControllerKind>,
    /// Seeds per cell (seed s: simulation.seed = s, the robot `compare --seed s`
    /// draws, its noise and initial estimate) [default: 20].
    #[arg(long, default_value_t = faultbench::SEEDS, value_name = "N")]
    pub seeds: u64,
    /// Scenario file the bench starts from (its safety is set to robust;
    /// it may not have `faults`: the matrix sets every cell's own; nor set
    /// what each seed replaces, simulation.seed, simulation.initial_error,
    /// the robot's load and friction, nor [montecarlo] or [experiment];
    /// its run must outlast the matrix's last fault, which a refusal names)
    /// [default: the built-in defaults: the demanding trajectory].
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Run every controller with a blind stop of S seconds
    /// (`controller.blind_stop`: zero torque after S s without a trusted
    /// sample) [default: the scenario's, off].
    #[arg(long, allow_hyphen_values = true, value_name = "S")]
    pub blind_stop: Option<f64>,
    /// Worker threads [default: all cores]. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output folder (default: `runs/<timestamp>-faultbench`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Allow writing into a non-empty folder (its results are replaced).
    #[arg(long)]
    pub force: bool,
}

/// Runs `faultbench`.
pub fn run(a: &FaultbenchArgs) -> Result<(), CliError> {
    crate::args::threads(a.threads)?;
    let controllers = if a.controllers.is_empty() {
        ControllerKind::ADAPTIVE.to_vec()
    } else {
        a.controllers.clone()
    };
    let mut overrides: crate::args::Overrides = Vec::new();
    if let Some(s) = a.blind_stop {
        overrides.push(("controller.blind_stop", crate::args::f(s), "--blind-stop"));
    }
    let base = crate::args::load(a.scenario.as_deref(), &overrides)?;
    // The whole matrix (faults, plans) is checked before the folder is touched.
    let plan =
        faultbench::prepare(&base, &controllers, a.seeds, a.threads).map_err(|e| match e {
            dualctl_study::StudyError::Config(c) if c.key == "controllers" || c.key == "seeds" => {
                crate::args::flag_error(
                    &c,
                    Some(if c.key == "seeds" {
                        "--seeds"
                    } else {
                        "--controllers"
                    }),
                )
            }
            other => other.into(),
        })?;
    let dir = prepare_out_dir(a.out.as_deref(), "faultbench", a.force)?;
    let progress = Progress::new(plan.runs(), "faultbench", "runs");
    let bench = plan.run(&|d, t| progress.update(d, t))?;
    progress.finish();
    bench.write(&dir)?;
    out!("{}", bench.table_markdown())?;
    let missed = bench
        .cells
        .iter()
        .filter(|c| c.place.level == Level::Moderate && !c.meets_goal())
        .count();
    outln!(
        "moderate cells missing the goal (no divergence, every run flagged): {missed} -> {}",
        dir.display()
    )?;
    Ok(())
}
