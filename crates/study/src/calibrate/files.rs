//! The calibration's files: the journal of evaluations
//! (`evaluations.partial.csv`, then `evaluations.csv`), its identity
//! (`calibration.json`), the fitted scenario (`calibrated.toml`),
//! `fit.json` and `report.md`.

use super::*;
use crate::analysis::paper_value;
use crate::output::{write_atomic, write_csv, write_json};
use std::fmt::Write as _;

/// The journal being written while the fit runs.
pub const PARTIAL: &str = "evaluations.partial.csv";
/// Every evaluation of a finished calibration.
pub const EVALUATIONS: &str = "evaluations.csv";
/// The file and base a journal was made with.
pub const IDENTITY: &str = "calibration.json";

/// The journal's columns for a calibration fitting `keys`.
#[must_use]
pub fn header(keys: &[FitKey]) -> Vec<String> {
    let mut h = vec!["evaluation".to_string()];
    h.extend(keys.iter().map(|k| k.key.clone()));
    h.extend(
        [
            "loss",
            "statistics_loss",
            "claims_in_direction",
            "claims_held",
            "rank_distance",
            "peak_speed_m_s",
            "diverged_fraction",
        ]
        .map(String::from),
    );
    h.extend(
        ControllerKind::PAPER
            .iter()
            .map(|k| format!("median_{}", k.name())),
    );
    h
}

fn fields(e: &Evaluation) -> Vec<String> {
    let mut f = vec![e.index.to_string()];
    f.extend(e.values.iter().map(f64::to_string));
    f.extend([
        e.loss.to_string(),
        e.statistics_loss.to_string(),
        e.claims_in_direction.to_string(),
        e.claims_held.to_string(),
        e.rank_distance.to_string(),
        e.peak_speed.to_string(),
        e.diverged_fraction.to_string(),
    ]);
    f.extend(e.medians.iter().map(f64::to_string));
    f
}

fn parse_row(line: &str, keys: usize) -> Option<Evaluation> {
    let f: Vec<&str> = line.split(',').collect();
    if f.len() != 1 + keys + 7 + ControllerKind::PAPER.len() {
        return None;
    }
    let num = |s: &str| s.parse::<f64>().ok();
    let values = f[1..=keys]
        .iter()
        .map(|s| num(s))
        .collect::<Option<Vec<_>>>()?;
    let r = &f[1 + keys..];
    Some(Evaluation {
        index: f[0].parse().ok()?,
        values,
        loss: num(r[0])?,
        statistics_loss: num(r[1])?,
        claims_in_direction: r[2].parse().ok()?,
        claims_held: r[3].parse().ok()?,
        rank_distance: r[4].parse().ok()?,
        peak_speed: num(r[5])?,
        diverged_fraction: num(r[6])?,
        medians: r[7..].iter().map(|s| num(s)).collect::<Option<Vec<_>>>()?,
    })
}

#[derive(Serialize, Deserialize, PartialEq)]
struct Identity {
    dualctl_version: String,
    calibration: serde_json::Value,
    base: serde_json::Value,
}

fn identity(cal: &Calibration) -> Result<Identity> {
    let json = |v: serde_json::Result<serde_json::Value>| {
        v.map_err(|e| config_error("calibration", e, "a file dualctl can record"))
    };
    Ok(Identity {
        dualctl_version: env!("CARGO_PKG_VERSION").into(),
        calibration: json(serde_json::to_value(&cal.file))?,
        base: json(serde_json::to_value(&cal.base))?,
    })
}

#[derive(Default)]
struct State {
    done: Vec<Evaluation>,
    journaled: Vec<Evaluation>,
    replayed: usize,
    runs: usize,
}

/// The journal of a calibration: the evaluations done, saved after each,
/// and those of an interrupted run to replay.
pub struct Journal {
    path: PathBuf,
    header: Vec<String>,
    keys: usize,
    state: Mutex<State>,
}

impl Journal {
    /// Opens the journal in `dir`: a fresh one (and `calibration.json`),
    /// or, with `resume`, the interrupted run's, which must have been made
    /// with `cal`'s file and base.
    pub fn open(cal: &Calibration, dir: &Path, resume: bool) -> Result<Self> {
        let id = identity(cal)?;
        let path = dir.join(PARTIAL);
        let mut state = State::default();
        let keys = cal.file.fit.len();
        let id_path = dir.join(IDENTITY);
        if resume && id_path.is_file() {
            let text = crate::output::read::read_text(
                &id_path,
                crate::output::read::SETTINGS_CAP,
                "calibration identity",
            )?;
            let theirs: Option<Identity> = serde_json::from_str(&text).ok();
            if theirs.as_ref() != Some(&id) {
                return Err(config_error(
                    "calibration",
                    id_path.display(),
                    "the calibration file and base scenario this folder's journal was made with (resume it with those, or use another folder)",
                ));
            }
            for name in [PARTIAL, EVALUATIONS] {
                let p = dir.join(name);
                if p.is_file() {
                    let text = crate::output::read::read_text(
                        &p,
                        crate::output::read::SETTINGS_CAP,
                        "calibration journal",
                    )?;
                    // A line cut by a kill is not an evaluation: it runs again.
                    state.journaled = text
                        .lines()
                        .skip(1)
                        .map_while(|l| parse_row(l, keys))
                        .collect();
                    break;
                }
            }
        } else {
            write_json(&id_path, &id)?;
        }
        Ok(Self {
            path,
            header: header(&cal.file.fit),
            keys,
            state: Mutex::new(state),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The evaluation at `x`: the journal's, when it holds one at exactly
    /// `x`, else `run`'s, judged by `cal`, saved.
    pub(super) fn evaluate(
        &self,
        x: &[f64],
        run: &dyn Fn() -> Result<(Plan, Analysis)>,
        cal: &Calibration,
    ) -> Result<Evaluation> {
        let same = |e: &Evaluation| {
            e.values.len() == x.len()
                && e.values
                    .iter()
                    .zip(x)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        // A point evaluated already in this run (Nelder-Mead may return to
        // one) is not run again, nor is one the journal holds.
        let (repeat, journaled) = {
            let s = self.lock();
            (
                s.done.iter().find(|e| same(e)).cloned(),
                s.journaled.iter().find(|e| same(e)).cloned(),
            )
        };
        let index = self.lock().done.len();
        let e = match (repeat, journaled) {
            (Some(mut e), _) => {
                e.index = index;
                e
            }
            (None, Some(mut e)) => {
                e.index = index;
                self.lock().replayed += 1;
                e
            }
            (None, None) => {
                let (plan, a) = run()?;
                self.lock().runs += 1;
                cal.judge(&plan, &a, index, x)
            }
        };
        let mut s = self.lock();
        s.done.push(e.clone());
        let h: Vec<&str> = self.header.iter().map(String::as_str).collect();
        write_csv(&self.path, &h, s.done.iter().map(fields))?;
        debug_assert!(s.done.iter().all(|d| d.values.len() == self.keys));
        Ok(e)
    }

    /// The evaluations done, in order.
    #[must_use]
    pub fn evaluations(&self) -> Vec<Evaluation> {
        self.lock().done.clone()
    }

    /// How many points were taken from the journal.
    #[must_use]
    pub fn replayed(&self) -> usize {
        self.lock().replayed
    }

    /// How many Monte Carlo studies were run.
    #[must_use]
    pub fn runs(&self) -> usize {
        self.lock().runs
    }

    /// Writes `evaluations.csv` and removes the partial journal.
    pub fn finish(&self) -> Result<()> {
        let s = self.lock();
        let h: Vec<&str> = self.header.iter().map(String::as_str).collect();
        write_csv(
            &self.path.with_file_name(EVALUATIONS),
            &h,
            s.done.iter().map(fields),
        )?;
        crate::output::remove(&self.path)
    }
}

#[derive(Serialize)]
struct Row {
    controller: &'static str,
    paper: [Option<f64>; 4],
    paper_rank: Option<u32>,
    fit: [f64; 4],
    fit_rank: Option<usize>,
    fit_diverged: usize,
    confirmation: [f64; 4],
    confirmation_rank: Option<usize>,
    confirmation_diverged: usize,
}

#[derive(Serialize)]
struct ClaimRow {
    claim: String,
    fit: &'static str,
    fit_in_direction: bool,
    confirmation: &'static str,
    confirmation_in_direction: bool,
}

#[derive(Serialize)]
struct FitJson<'a> {
    dualctl_version: &'static str,
    command: &'static str,
    keys: Vec<&'a str>,
    bounds: Vec<[f64; 2]>,
    start: &'a [f64],
    fitted: &'a [f64],
    iterations: u64,
    evaluations: usize,
    runs: usize,
    replayed: usize,
    trials: u64,
    seed: u64,
    confirm_trials: u64,
    confirm_seed: u64,
    fit: &'a Evaluation,
    confirmation: &'a Evaluation,
    table_ii: Vec<Row>,
    claims: Vec<ClaimRow>,
}

fn stats(a: &Analysis, k: ControllerKind) -> ([f64; 4], Option<usize>, usize) {
    let s = [
        Statistic::Median,
        Statistic::Iqr,
        Statistic::Mean,
        Statistic::Variance,
    ]
    .map(|st| st.of(a, k).unwrap_or(f64::NAN));
    let c = a.controllers.iter().find(|c| c.kind == id(k));
    (s, c.and_then(|c| c.rank), c.map_or(0, |c| c.n_diverged))
}

fn table_ii(o: &Outcome) -> Vec<Row> {
    PAPER_TABLE_II
        .iter()
        .map(|&(k, m, i, mean, v, rank)| {
            let (fit, fit_rank, fit_diverged) = stats(&o.fit, k);
            let (confirmation, confirmation_rank, confirmation_diverged) =
                stats(&o.confirmation_analysis, k);
            Row {
                controller: k.label(),
                paper: [Some(m), Some(i), Some(mean), Some(v)],
                paper_rank: rank,
                fit,
                fit_rank,
                fit_diverged,
                confirmation,
                confirmation_rank,
                confirmation_diverged,
            }
        })
        .collect()
}

fn claim_rows(o: &Outcome) -> Vec<ClaimRow> {
    let (fd, cd) = (
        o.fit.claim_directions(),
        o.confirmation_analysis.claim_directions(),
    );
    o.fit
        .claims()
        .into_iter()
        .zip(o.confirmation_analysis.claims())
        .enumerate()
        .map(|(i, (f, c))| ClaimRow {
            claim: f.claim,
            fit: f.verdict.name(),
            fit_in_direction: fd[i],
            confirmation: c.verdict.name(),
            confirmation_in_direction: cd[i],
        })
        .collect()
}

fn num(x: f64) -> String {
    if !x.is_finite() {
        return "inf".into();
    }
    if x != 0.0 && (x.abs() < 0.01 || x.abs() >= 1000.0) {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

fn rank(r: Option<usize>) -> String {
    r.map_or("-".into(), |r| r.to_string())
}

/// `report.md`: the fitted values, Table II of the fit and of the
/// confirmation beside the paper's, the claims, the constraints.
#[must_use]
pub fn report(cal: &Calibration, o: &Outcome) -> String {
    let mut s = String::from("# Calibration\n\n");
    let _ = writeln!(
        s,
        "{} evaluations in {} Nelder-Mead iterations ({} points run, {} taken from the journal{}), each a Monte Carlo of {} trials at seed {}; the confirmation: {} fresh trials at seed {}.\n",
        o.evaluations.len(),
        o.iterations,
        o.runs,
        o.replayed,
        if o.runs + o.replayed < o.evaluations.len() {
            ", the rest repeats of a point evaluated already"
        } else {
            ""
        },
        cal.file.trials,
        cal.file.seed,
        cal.confirm_trials(),
        cal.file.confirm_seed
    );
    s.push_str("| key | bounds | start | fitted |\n|---|---|---|---|\n");
    for ((f, x0), x) in cal.file.fit.iter().zip(&cal.start).zip(&o.best.values) {
        let _ = writeln!(
            s,
            "| `{}` | [{}, {}] | {} | {} |",
            f.key, f.bounds[0], f.bounds[1], x0, x
        );
    }
    s.push_str("\nTable II: the paper, the fit (in sample) and the confirmation (out of sample); diverged runs in brackets.\n\n");
    s.push_str("| controller | paper median | fit median | confirmation median | paper IQR | fit IQR | confirmation IQR | paper mean | fit mean | confirmation mean | paper rank | fit rank | confirmation rank |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in table_ii(o) {
        let p = |i: usize| r.paper[i].map_or("-".into(), paper_value);
        let _ = writeln!(
            s,
            "| {} | {} | {} [{}] | {} [{}] | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.controller,
            p(0),
            num(r.fit[0]),
            r.fit_diverged,
            num(r.confirmation[0]),
            r.confirmation_diverged,
            p(1),
            num(r.fit[1]),
            num(r.confirmation[1]),
            p(2),
            num(r.fit[2]),
            num(r.confirmation[2]),
            r.paper_rank.map_or("-".into(), |x| x.to_string()),
            rank(r.fit_rank),
            rank(r.confirmation_rank),
        );
    }
    s.push_str("\n| claim | fit | confirmation |\n|---|---|---|\n");
    for c in claim_rows(o) {
        let d = |ok: bool| if ok { "the paper's way" } else { "against" };
        let _ = writeln!(
            s,
            "| {} | {} ({}) | {} ({}) |",
            c.claim,
            c.fit,
            d(c.fit_in_direction),
            c.confirmation,
            d(c.confirmation_in_direction)
        );
    }
    let (f, c) = (&o.best, &o.confirmation);
    s.push_str("\n| | fit | confirmation |\n|---|---|---|\n");
    let _ = writeln!(s, "| loss | {} | {} |", num(f.loss), num(c.loss));
    let _ = writeln!(
        s,
        "| statistics' part | {} | {} |",
        num(f.statistics_loss),
        num(c.statistics_loss)
    );
    let _ = writeln!(
        s,
        "| claims the paper's way, of 6 | {} | {} |",
        f.claims_in_direction, c.claims_in_direction
    );
    let _ = writeln!(
        s,
        "| claims that hold, of 6 | {} | {} |",
        f.claims_held, c.claims_held
    );
    let _ = writeln!(
        s,
        "| rank distance | {} | {} |",
        f.rank_distance, c.rank_distance
    );
    let _ = writeln!(
        s,
        "| reference peak speed (m/s) | {} | {} |",
        num(f.peak_speed),
        num(c.peak_speed)
    );
    let _ = writeln!(
        s,
        "| largest diverged fraction | {} | {} |",
        num(f.diverged_fraction),
        num(c.diverged_fraction)
    );
    for k in &cal.file.constraints {
        let q = |e: &Evaluation| match k.quantity {
            Quantity::ReferencePeakSpeed => e.peak_speed,
            Quantity::DivergedFraction => e.diverged_fraction,
        };
        let ok = |e: &Evaluation| {
            if constraint_penalty(q(e), k.bounds) == 0.0 {
                "met"
            } else {
                "missed"
            }
        };
        let _ = writeln!(
            s,
            "| constraint {} in [{}, {}] | {} | {} |",
            k.quantity.name(),
            k.bounds[0],
            k.bounds[1],
            ok(f),
            ok(c)
        );
    }
    s
}

/// The fitted scenario file: a header naming the calibration, then the
/// whole scenario.
fn scenario_text(cal: &Calibration, o: &Outcome) -> Result<String> {
    let mut s =
        String::from("# Fitted by dualctl calibrate (calibrated.toml): the base scenario with\n");
    for (f, x) in cal.file.fit.iter().zip(&o.best.values) {
        let _ = writeln!(s, "#   {} = {x}", f.key);
    }
    let _ = writeln!(
        s,
        "# loss {} in sample, {} out of sample (report.md).",
        num(o.best.loss),
        num(o.confirmation.loss)
    );
    let body = toml::to_string(&o.scenario)
        .map_err(|e| config_error("calibrated.toml", e, "a scenario dualctl can write"))?;
    s.push_str(&body);
    Ok(s)
}

/// Writes `calibrated.toml`, `fit.json` and `report.md` into `dir`.
pub fn write_outputs(cal: &Calibration, dir: &Path, o: &Outcome) -> Result<()> {
    write_atomic(
        &dir.join("calibrated.toml"),
        scenario_text(cal, o)?.as_bytes(),
    )?;
    let j = FitJson {
        dualctl_version: env!("CARGO_PKG_VERSION"),
        command: "calibrate",
        keys: cal.file.fit.iter().map(|f| f.key.as_str()).collect(),
        bounds: cal.file.fit.iter().map(|f| f.bounds).collect(),
        start: &cal.start,
        fitted: &o.best.values,
        iterations: o.iterations,
        evaluations: o.evaluations.len(),
        runs: o.runs,
        replayed: o.replayed,
        trials: cal.file.trials,
        seed: cal.file.seed,
        confirm_trials: cal.confirm_trials(),
        confirm_seed: cal.file.confirm_seed,
        fit: &o.best,
        confirmation: &o.confirmation,
        table_ii: table_ii(o),
        claims: claim_rows(o),
    };
    write_json(&dir.join("fit.json"), &j)?;
    write_atomic(&dir.join("report.md"), report(cal, o).as_bytes())?;
    Ok(())
}
