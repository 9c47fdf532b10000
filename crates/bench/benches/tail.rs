//! The worst case of one control step (issue 31): what a real-time loop
//! must budget, not the median.
//!
//! For each of the eight controllers, `TAIL_STEPS` (default 10⁷) genuine
//! steps replayed from the recorded closed-loop runs of trials
//! `0..TAIL_TRIALS` (default 5) of the default Monte Carlo study, one after
//! another and over again (each run from its snapshot after step 0, the
//! restore untimed), every step timed on its own with `Instant` (the
//! timer's own cost, two back-to-back reads, is printed and not
//! subtracted). Reported per controller: the median, p99, p99.9, p99.99 and
//! the maximum, and where the tail comes from:
//!
//! - *data*: each recorded step (trial, k) is timed about
//!   `TAIL_STEPS / (TAIL_TRIALS · 800)` times; the median of each step's
//!   own times, at its slowest step, over the median of all. A
//!   data-dependent slow path (a branch, a denormal, a retry, a repair)
//!   shows as a step that is slow every time it runs; a machine's
//!   interruption (a timer tick, a preemption, a page fault) as a step slow
//!   once in thousands of its runs. A ratio near 1 means no step of the
//!   runs is slow by itself: the tail is the machine's.
//! - *slowest*: the (trial, k) of the maximum and its own median.
//!
//! ```sh
//! # as the README's table: pinned to core 1, SCHED_FIFO when permitted
//! cargo bench -p dualctl-bench --bench tail --no-run
//! taskset -c 1 chrt -f 50 cargo bench -p dualctl-bench --bench tail
//! TAIL_OUT=docs/data/perf-tail.csv ...   # also write the table as CSV
//! TAIL_PORTABLE=1 ...   # the estimators' portable copy even with AVX2 (dualctl_core::simd)
//! ```
//!
//! Before the steps, the machine alone: 5 s of back-to-back clock reads on
//! the same core, every gap over 2 µs counted (timer ticks, interrupts,
//! the hypervisor taking the core): the floor under any step's tail.
//!
//! The CSV's columns: `controller,steps,median_ns,p99_ns,p999_ns,p9999_ns,
//! max_ns,p9999_over_median,data_slowest_over_median,slowest_trial,slowest_k`,
//! then one comment line per setting (`# timer_ns`, `# cpu`, `# policy`,
//! `# estimators` (`avx2` or `portable`, see `TAIL_PORTABLE`),
//! `# load`, `# interruptions_per_s`, `# interruption_median_ns`,
//! `# interruption_max_ns`).

mod common;

use common::{record_default, Recording, Scenario};
use dualctl_core::Controller;
use dualctl_sim::{AnyController, ControllerKind};
use std::hint::black_box;
use std::time::Instant;

type C = AnyController<5, 27>;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The `q`-quantile (nearest rank) of sorted `v`.
fn rank(v: &[u32], q: f64) -> u32 {
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[i]
}

/// The median of the timer's own cost: two back-to-back reads.
fn timer_ns() -> u32 {
    let mut t: Vec<u32> = (0..100_000)
        .map(|_| {
            let a = Instant::now();
            black_box(());
            a.elapsed().as_nanos() as u32
        })
        .collect();
    t.sort_unstable();
    rank(&t, 0.5)
}

struct Tail {
    label: &'static str,
    steps: usize,
    sorted: Vec<u32>,
    data_ratio: f64,
    slowest: (usize, usize),
}

/// `steps` timed steps cycling over the recordings; per step its time and
/// (recording, k).
fn run(kind: ControllerKind, recs: &[Recording<C>], steps: usize) -> Tail {
    let mut times: Vec<u32> = Vec::with_capacity(steps);
    let mut at: Vec<(u16, u16)> = Vec::with_capacity(steps);
    let mut r = 0;
    let mut live = recs[0].start.clone();
    let mut k = 1;
    while times.len() < steps {
        if k == recs[r].inputs.len() {
            r = (r + 1) % recs.len();
            live = recs[r].start.clone();
            k = 1;
        }
        let input = &recs[r].inputs[k];
        let t = Instant::now();
        black_box(live.step(black_box(input)));
        let ns = t.elapsed().as_nanos();
        times.push(u32::try_from(ns).unwrap_or(u32::MAX));
        at.push((r as u16, k as u16));
        k += 1;
    }
    // Each recorded step's own median over its runs.
    let mut per: Vec<Vec<Vec<u32>>> = recs
        .iter()
        .map(|rec| vec![Vec::new(); rec.inputs.len()])
        .collect();
    for (&t, &(r, k)) in times.iter().zip(&at) {
        per[r as usize][k as usize].push(t);
    }
    let mut own_max = 0;
    for steps in per.iter_mut() {
        for v in steps.iter_mut().filter(|v| !v.is_empty()) {
            v.sort_unstable();
            own_max = own_max.max(rank(v, 0.5));
        }
    }
    let (imax, _) = times
        .iter()
        .enumerate()
        .max_by_key(|(_, t)| **t)
        .expect("steps > 0");
    let slowest = (at[imax].0 as usize, at[imax].1 as usize);
    let mut sorted = times;
    sorted.sort_unstable();
    let median = f64::from(rank(&sorted, 0.5));
    Tail {
        label: kind.label(),
        steps,
        data_ratio: f64::from(own_max) / median,
        slowest,
        sorted,
    }
}

/// The machine's own interruptions, with no step in the way: `seconds` s
/// of back-to-back clock reads on this thread, every gap over 2 µs counted
/// (a timer tick, an interrupt, the hypervisor taking the core). Returns
/// (gaps per second, their median, their maximum) in ns.
fn interruptions(seconds: f64) -> (f64, u64, u64) {
    let start = Instant::now();
    let mut last = start;
    let mut gaps: Vec<u64> = Vec::new();
    loop {
        let now = Instant::now();
        let gap = now.duration_since(last).as_nanos() as u64;
        if gap > 2_000 {
            gaps.push(gap);
        }
        last = now;
        if now.duration_since(start).as_secs_f64() >= seconds {
            break;
        }
    }
    gaps.sort_unstable();
    let n = gaps.len();
    (
        n as f64 / seconds,
        gaps.get(n / 2).copied().unwrap_or(0),
        gaps.last().copied().unwrap_or(0),
    )
}

fn policy() -> String {
    std::fs::read_to_string("/proc/self/sched")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("policy"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .map_or("unknown".into(), |p| match p.as_str() {
            "0" => "SCHED_OTHER".into(),
            "1" => "SCHED_FIFO".into(),
            "2" => "SCHED_RR".into(),
            other => format!("policy {other}"),
        })
}

fn main() {
    let steps = env("TAIL_STEPS", 10_000_000) as usize;
    let trials = env("TAIL_TRIALS", 5).max(1);
    // TAIL_PORTABLE=1: the estimators' portable copy even on a CPU with
    // AVX2 (dualctl_core::simd; the same bits, so the same runs).
    let portable = match std::env::var("TAIL_PORTABLE").as_deref() {
        Err(_) | Ok("0") => false,
        Ok("1") => true,
        Ok(v) => {
            eprintln!("tail: TAIL_PORTABLE={v:?}: 0 or 1");
            std::process::exit(2);
        }
    };
    dualctl_core::simd::force_portable(portable);
    let timer = timer_ns();
    let cpus = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Cpus_allowed_list"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_default();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let load = load.split_whitespace().next().unwrap_or("?").to_string();
    let (rate, gap_median, gap_max) = interruptions(5.0);
    println!(
        "tail: {steps} steps per controller over trials 0..{trials}, cpus {cpus}, {}, load {load}, timer {timer} ns, estimators {}; the machine alone: {rate:.0} interruptions over 2 us per second, median {gap_median} ns, max {gap_max} ns",
        policy(),
        if dualctl_core::simd::avx2_in_use() { "AVX2 copy" } else { "portable copy" }
    );
    let mut rows = Vec::new();
    for kind in ControllerKind::PAPER {
        let recs: Vec<Recording<C>> = (0..trials)
            .map(|t| {
                let rec = record_default(kind, &Scenario::trial(t));
                assert!(rec.replay_matches(), "{kind}: replay differs from the run");
                rec
            })
            .filter(|r| !r.result.diverged)
            .collect();
        assert!(!recs.is_empty(), "{kind}: every recorded trial diverged");
        let t = run(kind, &recs, steps);
        let s = &t.sorted;
        let median = rank(s, 0.5);
        let line = format!(
            "{},{},{},{},{},{},{},{:.2},{:.2},{},{}",
            t.label,
            t.steps,
            median,
            rank(s, 0.99),
            rank(s, 0.999),
            rank(s, 0.9999),
            s[s.len() - 1],
            f64::from(rank(s, 0.9999)) / f64::from(median),
            t.data_ratio,
            t.slowest.0,
            t.slowest.1,
        );
        println!("{line}");
        rows.push(line);
    }
    if let Some(path) = std::env::var_os("TAIL_OUT") {
        let mut text = String::from("controller,steps,median_ns,p99_ns,p999_ns,p9999_ns,max_ns,p9999_over_median,data_slowest_over_median,slowest_trial,slowest_k\n");
        for r in &rows {
            text.push_str(r);
            text.push('\n');
        }
        text.push_str(&format!(
            "# timer_ns {timer}\n# cpu {cpus}\n# policy {}\n# load {load}\n# interruptions_per_s {rate:.0}\n# interruption_median_ns {gap_median}\n# interruption_max_ns {gap_max}\n# estimators {}\n",
            policy(),
            if dualctl_core::simd::avx2_in_use() { "avx2" } else { "portable" }
        ));
        let tmp = std::path::PathBuf::from(&path).with_extension("csv.tmp");
        std::fs::write(&tmp, text).expect("write the table");
        std::fs::rename(&tmp, &path).expect("rename the table");
    }
}
