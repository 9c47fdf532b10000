//! Bring your own controller (issue 29, docs/own-controller.md): a
//! controller written outside dualctl — the Kanayama kinematic law (9)
//! followed by a PD law on the wheel speeds through the nominal mass
//! matrix — registered by name and run in a small Monte Carlo study beside
//! the eight, on the same robot, noise, reference and ẑ₀ in every trial;
//! then its Table II row; its column of the fault bench
//! ([`faultbench_part`]); then a short tracking test of Section IV-B
//! (`dualctl experiment tracking`) on the realistic Neurobot plant with it
//! beside UT-DUA, EKF-DUA and NTNA ([`experiment_part`]).
//!
//! Run: `cargo run -p dualctl-example-own-controller [TRIALS]`.

use dualctl_core::math::{Mat2, Wheels};
use dualctl_core::tracking::tracking_error;
use dualctl_core::{Controller, KinematicController, StepDiagnostics, StepInput, StepOutput};
use dualctl_sim::custom::{ControllerFactory, TrialContext};
use dualctl_sim::CustomControllers;
use dualctl_study::analysis::analyse;
use dualctl_study::experiment::{self, Which};
use dualctl_study::montecarlo::run_rows_with;
use dualctl_study::Scenario;
use std::sync::atomic::AtomicBool;

// docs/own-controller.md shows the code from here to `docs: end` (a test
// checks that it is this text).
/// Kanayama (9) + PD torque: `τ = M̄ (k_p (ν_c − ν) + k_d (e − e_prev)) / T`,
/// `M̄` the nominal model's mass matrix.
struct KanayamaPd {
    kinematic: KinematicController,
    mass: Mat2,
    period: f64,
    kp: f64,
    kd: f64,
    last_error: Option<Wheels>,
}

impl Controller for KanayamaPd {
    fn step(&mut self, input: &StepInput) -> StepOutput {
        let m = &input.measurement;
        let r = &input.reference_next;
        // The command for k + 1 from the pose error at k (Remark III.1).
        let e = tracking_error(&input.reference_now.pose, &m.pose);
        let nu_c = self.kinematic.command(r.v, r.omega, &e);
        let err = nu_c - m.nu;
        let d = self.last_error.map_or(Wheels::zeros(), |p| err - p);
        self.last_error = Some(err);
        let torque = self.mass * (self.kp * err + self.kd * d) / self.period;
        StepOutput {
            torque,
            nu_command: nu_c,
            diagnostics: StepDiagnostics::not_adaptive(),
        }
    }

    fn reset(&mut self) {
        self.last_error = None;
    }
}

/// Builds one [`KanayamaPd`] per run: the trial's measured geometry
/// (`r`, `b`, as the built-in kinematic law), the nominal mass matrix.
struct KanayamaPdFactory;

impl ControllerFactory for KanayamaPdFactory {
    fn name(&self) -> &str {
        "kanayama-pd"
    }

    fn build(&self, t: &TrialContext<'_>) -> Box<dyn Controller + Send> {
        Box::new(KanayamaPd {
            kinematic: KinematicController::new(t.settings.gains, &t.robot.params),
            mass: t.nominal.params.mass_matrix(),
            period: t.period,
            kp: 0.5,
            kd: 0.1,
            last_error: None,
        })
    }
}

// docs: end

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let trials: i64 = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(20);
    let plan = Scenario::default()
        .with_values([
            ("montecarlo.trials", toml::Value::Integer(trials)),
            ("trajectory.duration", toml::Value::Float(10.0)),
        ])?
        .build()?;
    let custom = CustomControllers::new().with(KanayamaPdFactory)?;
    let cancel = AtomicBool::new(false);
    let rows = run_rows_with(&plan, &custom, None, &cancel, &|_, _| {})?.expect("not cancelled");
    let analysis = analyse(&rows)?;
    let table = analysis.table_text();
    // The table's title and header, two built-ins for comparison, and our
    // row (after the eight's, no paper value, no rank).
    for (i, line) in table.lines().enumerate() {
        if i < 2
            || ["UT-DUA ", "PTNA ", "kanayama-pd "]
                .iter()
                .any(|p| line.starts_with(p))
        {
            println!("{line}");
        }
    }
    let ours = analysis
        .controllers
        .iter()
        .find(|c| c.kind.label() == "kanayama-pd")
        .expect("its row");
    assert_eq!(ours.n, trials as usize);
    assert_eq!(ours.rank, None);
    println!(
        "kanayama-pd: {} trials, median cost {:.4}, {} diverged",
        ours.n, ours.median, ours.n_diverged
    );
    faultbench_part(&custom)?;
    experiment_part(&custom)?;
    Ok(())
}

/// The fault bench on one seed: UT-DUA and kanayama-pd under every fault
/// of the matrix, on the same robot, noise and `ẑ₀`; the table's rows
/// of two faults. kanayama-pd reports no health counter, so its cells say
/// `flag 0/1`: the bench shows what the faults cost it.
fn faultbench_part(custom: &CustomControllers) -> Result<(), Box<dyn std::error::Error>> {
    use dualctl_sim::ControllerKind;
    use dualctl_study::faultbench::{prepare_with, Level};
    let bench = prepare_with(
        &Scenario::default(),
        &[ControllerKind::UtDua],
        custom,
        1,
        None,
    )?
    .run(&|_, _| {})?;
    assert_eq!(bench.controllers, ["ut-dua", "kanayama-pd"]);
    for line in bench.table_markdown().lines() {
        if line.starts_with("| fault ")
            || line.starts_with("| spike ")
            || line.starts_with("| payload ")
        {
            println!("{line}");
        }
    }
    let cell = bench
        .cell("payload", Level::Extreme, "kanayama-pd")
        .expect("its payload cell");
    println!(
        "kanayama-pd under a 100 kg payload: {} of {} runs diverged",
        cell.diverged, cell.seeds
    );
    Ok(())
}

/// The tracking test of Section IV-B (Fig. 9 a, b) on the realistic plant,
/// 10 s, with `custom` beside UT-DUA, EKF-DUA and NTNA on the same plant,
/// seed and streams: its table, written with the test's files into a
/// temporary folder (removed after).
fn experiment_part(custom: &CustomControllers) -> Result<(), Box<dyn std::error::Error>> {
    let plan = Scenario::default()
        .with_values([("experiment.duration", toml::Value::Float(10.0))])?
        .build()?;
    let dir = std::env::temp_dir().join(format!("dualctl-own-controller-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let out = experiment::run_with(
        Which::Tracking,
        &plan,
        &dir,
        &experiment::RunOptions {
            custom,
            ..experiment::RunOptions::default()
        },
    );
    let summary = std::fs::read_to_string(dir.join("summary.json"));
    std::fs::remove_dir_all(&dir)?;
    print!("{}", out?.text);
    assert!(summary?.contains("\"controller\": \"kanayama-pd\""));
    Ok(())
}
