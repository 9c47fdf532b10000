//! The cost of the `robust` protections with no fault (issue 13, item 15):
//! a Monte Carlo of the six adaptive controllers under
//! [`SafetyConfig::paper`] and [`SafetyConfig::robust`] on the same trials
//! (Section IV-A: random load and friction, one noise sequence and one `ẑ₀`
//! per trial, the demanding trajectory, [`TrialSetup`]), reporting per
//! controller the median cost of each, their ratio, the gate's false-alarm
//! rate (`alarm %`: rejected samples per gate-armed sample; the gate's
//! nominal rate is 0.1 %, χ²₂ at 99.9 %), the rate of moderate exceedances
//! learned from with a clipped innovation (`clip %`), the steps with a
//! suspect gain estimate (`gsusp`) and the diverged runs (paper/robust).
//!
//! Measured (seed 0, 100 trials): ratios 0.71 (EKF-HCE) to 1.06 (UT-DUA),
//! rejections 0–0.01 %, exceedances 0.2–0.5 %, no divergence.
//!
//! ```text
//! cargo run -p dualctl-sim --example robust_overhead [TRIALS] [SEED]
//! ```
//! (defaults: 100 trials, seed 0). The fast check of the same property is
//! the test `robust_costs_at_most_the_paper_setting_with_no_fault` in
//! `crates/sim/tests/reliability.rs`.

use dualctl_core::SafetyConfig;
use dualctl_sim::overhead::safety_tally;
use dualctl_sim::ControllerKind;

fn main() {
    let mut args = std::env::args().skip(1);
    let trials: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(100);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0);
    println!("{trials} trials, seed {seed}, no fault, demanding trajectory, T = 0.05 s");
    println!(
        "{:<8} {:>10} {:>10} {:>6} {:>7} {:>8} {:>8} {:>7} {:>7} {:>5}",
        "", "paper", "robust", "ratio", "gated", "armed", "alarm %", "clip %", "gsusp", "div"
    );
    let mut robust = SafetyConfig::robust();
    if std::env::var("NOFLOOR").is_ok() {
        robust.gain_floor = None;
    }
    for kind in ControllerKind::ADAPTIVE {
        let p = safety_tally(kind, SafetyConfig::paper(), seed, trials).expect("valid runs");
        let r = safety_tally(kind, robust, seed, trials).expect("valid runs");
        let (mp, mr) = (p.median_cost(), r.median_cost());
        println!(
            "{:<8} {:>10.6} {:>10.6} {:>6.3} {:>7} {:>8} {:>8.4} {:>7.3} {:>7} {:>2}/{:<2}",
            kind.label(),
            mp,
            mr,
            mr / mp,
            r.gated,
            r.armed,
            100.0 * r.rejected_rate(),
            100.0 * r.clipped_rate(),
            r.gain_suspect,
            p.diverged,
            r.diverged,
        );
    }
}
