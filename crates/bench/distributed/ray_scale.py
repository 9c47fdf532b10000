"""Scale figures of dualctl.distributed (issue 18), printed as Markdown rows.

    .venv/bin/python crates/bench/distributed/ray_scale.py [--trials 120] [--repeats 3]

1. Throughput: trials per second per core of the default scenario (500-trial
   study's trials: eight controllers on the 40 s demanding trajectory) run
   in-process (`_run_trials`, one thread), and through Ray with 1 and 2
   workers (chunks of 20), with the scaling efficiency.
2. Ray overhead per chunk: on 1 worker, 200 one-trial chunks against one
   200-trial chunk of a short (0.5 s) trajectory; and, on the default
   trials, (wall of the Ray run - wall in-process) / chunks for chunk sizes
   1..50 (noisy on a loaded machine); the chunk size that keeps the
   overhead under 5 % of a chunk's work.
3. The driver's journal: appends per second of a chunk (one synced write per
   chunk) and of single trials (one per trial).

Every figure is the median of --repeats runs. Ray runs on 127.0.0.1 only.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import ray

import dualctl
from dualctl import _dualctl, distributed


def median_time(f, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def ray_run(trials, chunk, seed=0, scenario=None):
    with tempfile.TemporaryDirectory() as d:
        distributed.montecarlo(scenario, trials=trials, seed=seed, chunk=chunk, out=os.path.join(d, "mc"))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--trials", type=int, default=120)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    n = a.trials
    idx = list(range(n))
    direct = median_time(lambda: _dualctl._run_trials(None, n, 0, idx, 1), a.repeats)
    per_trial = direct / n
    print(f"in-process, 1 thread: {n / direct:.1f} trials/s ({per_trial * 1e3:.1f} ms per trial)")

    rows = []
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False)
        try:
            ray_run(20, 10)  # warm the workers
            if cpus == 1:
                # The overhead alone: 200 one-trial chunks against one
                # 200-trial chunk of a 0.5 s trajectory (~1/80 of a default
                # trial's work), so the difference is the 199 extra tasks.
                tiny = dualctl.Scenario.default().with_values({"trajectory.duration": 0.5})
                m = 200
                w_many = median_time(lambda: ray_run(m, 1, scenario=tiny), a.repeats)
                w_one = median_time(lambda: ray_run(m, m, scenario=tiny), a.repeats)
                over_tiny = (w_many - w_one) / (m - 1)
                print(f"Ray overhead per chunk (200 one-trial chunks vs one 200-trial chunk of a "
                      f"0.5 s trajectory, 1 worker): {over_tiny * 1e3:.2f} ms; under 5 % of a default "
                      f"trial's work from chunks of {int(over_tiny / (0.05 * per_trial)) + 1} trials")
                print("| chunk | chunks | Ray wall (s) | in-process (s) | overhead per chunk (ms) | overhead |")
                print("|---|---|---|---|---|---|")
                overheads = {}
                for chunk in (1, 2, 5, 10, 20, 50):
                    w = median_time(lambda: ray_run(n, chunk), a.repeats)
                    chunks = -(-n // chunk)
                    per_chunk = (w - direct) / chunks
                    overheads[chunk] = per_chunk
                    print(
                        f"| {chunk} | {chunks} | {w:.2f} | {direct:.2f} | {per_chunk * 1e3:.1f} | "
                        f"{100 * per_chunk / (chunk * per_trial):.1f} % |"
                    )
            # Throughput on `cpus` workers, chunks of 20.
            rows.append((cpus, median_time(lambda: ray_run(n, 20), a.repeats)))
        finally:
            ray.shutdown()
    base = rows[0][1]
    for cpus, wall in rows:
        eff = base / (cpus * wall)
        print(f"Ray, {cpus} worker(s), chunks of 20: {n / wall:.1f} trials/s, "
              f"{n / wall / cpus:.1f} per core, efficiency {100 * eff:.0f} %")
    small = [c for c, o in sorted(overheads.items()) if o > 0]
    over = statistics.median([overheads[c] for c in small]) if small else 0.0
    need = over / (0.05 * per_trial)
    print(f"Ray overhead per chunk (median over chunk sizes): {over * 1e3:.1f} ms "
          f"= {over / per_trial:.2f} trials; under 5 % from chunks of {max(1, int(need) + 1)} trials")

    # The driver's journal: synced appends.
    _, h, text = _dualctl._run_trials(None, 200, 0, list(range(200)), 2)
    lines = text.splitlines(keepends=True)
    for per in (1, 50):
        with tempfile.TemporaryDirectory() as d:
            j = _dualctl.MonteCarloJournal(os.path.join(d, "mc"), None, 200, 0)
            t = time.perf_counter()
            for i in range(0, 200, per):
                j.append(h, "".join(lines[8 * i : 8 * (i + per)]))
            w = time.perf_counter() - t
            j.close()
        print(f"journal: appends of {per} trial(s): {200 / w:.0f} trials/s ({w / (200 / per) * 1e3:.2f} ms per synced write)")


if __name__ == "__main__":
    main()
