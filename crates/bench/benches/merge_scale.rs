//! The cost of `dualctl merge` and of the statistics at scale (issue 18): a
//! synthetic study of `MERGE_TRIALS` trials (default 10⁶, eight rows each:
//! lognormal costs, random robots) written as `MERGE_SHARDS` (default 4)
//! finished shards, then timed: the checks and parsing
//! (`merge::check`), the statistics alone (`analysis::analyse`), and the
//! whole write (costs.csv, summary.csv, stats.json, figures, report.md),
//! `MERGE_RUNS` times (default 3) on the same shards: the median of each
//! phase over the runs is reported (the host's speed drifts), with each
//! run's total. A setting outside its range is refused with exit 2.
//!
//! ```sh
//! MERGE_KEEP=/tmp/merge1e6 cargo bench -p dualctl-bench --bench merge_scale
//! # the shards stay in $MERGE_KEEP/shard-*; time the CLI on them:
//! /usr/bin/time -v target/release/dualctl merge /tmp/merge1e6/shard-* --out /tmp/merge1e6/out
//! ```

use dualctl_sim::montecarlo::CostRow;
use dualctl_sim::trial::TrialParams;
use dualctl_sim::ControllerKind;
use dualctl_study::journal::{costs_csv, settings_hash};
use dualctl_study::montecarlo::shard::{Shard, ShardRecord, SHARD_FILE};
use std::path::PathBuf;
use std::time::Instant;

/// A small deterministic generator (SplitMix64) for the synthetic costs.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-300), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// The setting `name` from the environment (`default` when unset), in
/// `range`; anything else is refused with exit 2, naming the value.
fn env(name: &str, default: u64, range: std::ops::RangeInclusive<u64>) -> u64 {
    let Some(v) = std::env::var_os(name) else {
        return default;
    };
    let v = v.to_string_lossy();
    match v.parse::<u64>() {
        Ok(n) if range.contains(&n) => n,
        _ => {
            eprintln!(
                "merge_scale: {name} = '{v}' is not allowed: an integer in {}..={}",
                range.start(),
                range.end()
            );
            std::process::exit(2);
        }
    }
}

/// The median of the runs' times (the stats crate's type-7 quantile).
fn median(v: &[f64]) -> f64 {
    dualctl_stats::quantile(v, 0.5).expect("at least one finite run time")
}

fn main() {
    let trials = env("MERGE_TRIALS", 1_000_000, 1..=1_000_000);
    let count = env("MERGE_SHARDS", 4, 1..=64);
    let runs = env("MERGE_RUNS", 3, 1..=20) as usize;
    let keep = std::env::var_os("MERGE_KEEP").map(PathBuf::from);
    let tmp = tempfile::tempdir().expect("temporary folder");
    let root = keep.clone().unwrap_or_else(|| tmp.path().to_path_buf());
    let meta = format!(
        "{{\n  \"command\": \"montecarlo\",\n  \"synthetic\": true,\n  \"trials\": {trials}\n}}"
    );
    let hash = settings_hash(&meta);
    let started = Instant::now();
    let mut dirs = Vec::new();
    let mut bytes = 0;
    for i in 0..count {
        let shard = Shard::new(i, count).expect("shard");
        let mut mix = Mix(i + 1);
        let mut rows = Vec::new();
        for t in shard.trials(trials) {
            let params = TrialParams {
                load_mass: 0.1 * mix.next(),
                load_offset: 0.01 * mix.next(),
                friction_r: 0.1 + 0.05 * mix.next(),
                friction_l: 0.1 + 0.05 * mix.next(),
            };
            for (k, c) in ControllerKind::PAPER.into_iter().enumerate() {
                let cost = (-4.0 + 0.3 * k as f64 + mix.normal()).exp();
                rows.push(CostRow {
                    trial: t,
                    controller: c.into(),
                    cost,
                    params,
                    max_torque: 2.0 + mix.next(),
                    diverged: false,
                    diverged_at: None,
                    partial_cost: cost,
                });
            }
        }
        let dir = root.join(format!("shard-{i}"));
        std::fs::create_dir_all(&dir).expect("shard folder");
        let text = costs_csv(&rows);
        bytes += text.len();
        // Synced: the timed merge does not share the disk with the
        // write-back of a gigabyte of shards (as `sync` before timing the
        // CLI).
        let mut f = std::fs::File::create(dir.join("costs.csv")).expect("costs.csv");
        std::io::Write::write_all(&mut f, text.as_bytes()).expect("costs.csv");
        f.sync_all().expect("costs.csv synced");
        std::fs::write(dir.join("montecarlo.json"), format!("{meta}\n")).expect("montecarlo.json");
        let record = ShardRecord::new(hash, shard, trials, &rows);
        std::fs::write(
            dir.join(SHARD_FILE),
            serde_json::to_string_pretty(&record).expect("record"),
        )
        .expect("shard.json");
        dirs.push(dir);
    }
    println!(
        "synthetic: {trials} trials in {count} shards, {:.0} MB of costs.csv, written in {:.1} s",
        bytes as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );
    // The merge `runs` times on the same shards (the host's speed drifts:
    // the median of the runs is reported, and each run's total).
    let (mut check, mut stats, mut write, mut total) = (vec![], vec![], vec![], vec![]);
    for run in 0..runs {
        let t = Instant::now();
        let merged = dualctl_study::montecarlo::merge::check(&dirs).expect("check");
        let check_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let analysis = dualctl_study::analysis::analyse(merged.rows()).expect("analyse");
        let stats_s = t.elapsed().as_secs_f64();
        drop(analysis);
        // Each run into a fresh folder; the last run's is kept.
        let out = root.join("merged");
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).expect("out");
        let t = Instant::now();
        let rows = merged.rows().len();
        merged.write(&out).expect("write");
        let write_s = t.elapsed().as_secs_f64();
        println!(
            "run {}/{runs}: read + check {rows} rows {check_s:.2} s; statistics (analyse: Table II, Levene, \
             Welch, Brown-Forsythe, Kruskal-Wallis, Games-Howell) {stats_s:.2} s; write (costs.csv, \
             statistics, figures, report.md) {write_s:.2} s; read + check + write {:.2} s",
            run + 1,
            check_s + write_s
        );
        check.push(check_s);
        stats.push(stats_s);
        write.push(write_s);
        total.push(check_s + write_s);
    }
    let (check_s, stats_s, write_s) = (median(&check), median(&stats), median(&write));
    println!(
        "median of {runs} runs: read + check {check_s:.2} s, statistics {stats_s:.2} s, write {write_s:.2} s; \
         read + check + write {:.2} s",
        median(&total)
    );
    // MERGE_OUT=FILE: the timings as JSON (docs/data/perf-merge.json).
    if let Some(path) = std::env::var_os("MERGE_OUT") {
        let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
        let json = serde_json::json!({
            "trials": trials,
            "shards": count,
            "costs_mb": bytes as f64 / 1e6,
            "read_check_s": check_s,
            "statistics_s": stats_s,
            "write_s": write_s,
            "total_s": median(&total),
            "runs": runs,
            "total_s_runs": total,
            "threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
            "load": load.split_whitespace().next().unwrap_or("?"),
        });
        let tmp = std::path::PathBuf::from(&path).with_extension("json.tmp");
        std::fs::write(&tmp, format!("{json:#}\n")).expect("write the timings");
        std::fs::rename(&tmp, &path).expect("rename the timings");
    }
    if keep.is_none() {
        drop(tmp);
    }
}
