"""The MuJoCo part of docs/baselines.md ("## On MuJoCo"), generated outside
CI: MuJoCo Monte Carlos are too slow for it (about 20 minutes on one core).

    .venv/bin/python scripts/mujoco-docs.py [--trials N] [--out RUNS]

runs, for each setting, the command users run,

    python -m dualctl.mujoco montecarlo --scenario S.toml --trials N --threads 1 --out RUNS/SETTING

where S.toml is examples/scenarios/baselines.toml (the paper's eight, `pi`
and `ce-rls`; T = 50 ms, the paper's randomised loads, from rest, the
demanding trajectory's 40 s) with `trajectory.ramp` = 5.0 s (a smooth
start) or 0.1 s (a step in the reference speed), and reduces the runs'
costs.csv into three small files committed under docs/data/:

    mujoco-baselines.csv        per setting and controller: trials, diverged,
                                the median cost with its distribution-free
                                95 % interval (a diverged run's cost +inf, the
                                worst), and the wheel slip (costs.csv's
                                slip_peak, slip_time, slip_first): the runs
                                that slip, the medians over them of the peak
                                slip speed, the time slipping, the first slip
                                and the reference speed then; the largest
                                peak of any run
    mujoco-baselines-pairs.csv  per setting, UT-DUA and EKF-DUA against each
                                of PI, CE-RLS, NTNA and PTNA: paired wins,
                                untied trials, sign-test p, median ratio
    mujoco-baselines.json       the date, the runs' commit, commands, sizes,
                                wall times (the runs' timing.json), and the
                                reference's peak accelerations against
                                friction x g

`--reduce-only` reduces the runs already in RUNS again (the commit they ran
at is in each RUNS/SETTING/generator.json, written before the run).

scripts/docs-tables.py fills docs/baselines.md's "## On MuJoCo" blocks from
those files (`bash scripts/docs.sh --check` checks them without MuJoCo).

    .venv/bin/python scripts/mujoco-docs.py --part mujoco-md [--out RUNS]

runs docs/mujoco.md's two MuJoCo columns instead (about 25 minutes on one
core): `python -m dualctl.mujoco experiment all` on 20 seeds (Section IV-B)
and `python -m dualctl.mujoco montecarlo --trials 200 --threads 1` (Section
IV-A), reduced to docs/data/mujoco-section4b.csv (per test and controller:
runs, medians of the peak error after the event, steady error, cost and
slip, lost runs) and docs/data/mujoco-mc200.csv (per controller: runs,
diverged, median C and mean ln C over the runs that did not diverge, the
slip: the runs that slip and, over them, the medians of the peak slip
speed, the time slipping and the first slip), with docs/data/mujoco-md.json
(`--reduce-only` reduces its runs again). The other columns of those tables (the
realistic plant, the ideal plant) are docs.sh's own runs (`dualctl
experiment all --seeds 20`; `dualctl montecarlo`'s first 200 trials, which
are `--trials 200`'s), so CI keeps them current.

Every file is written to a temporary name and renamed.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import io
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "docs", "data")
BASE = "examples/scenarios/baselines.toml"
#: (name, trajectory.ramp in s)
SETTINGS = (("smooth", 5.0), ("step", 0.1))
CONTROLLERS = ("EKF-HCE", "EKF-CAU", "EKF-DUA", "UT-HCE", "UT-CAU", "UT-DUA", "NTNA", "PTNA", "PI", "CE-RLS")
DUALS = ("UT-DUA", "EKF-DUA")
OPPONENTS = ("PI", "CE-RLS", "NTNA", "PTNA")
LEVEL = 0.95


def write_atomic(path: str, text: str) -> None:
    os.makedirs(os.path.dirname(path), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix=".tmp-")
    with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
        f.write(text)
    os.replace(tmp, path)


def csv_text(header, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def binom_cdf(k: int, n: int) -> float:
    """P(X <= k), X ~ Bin(n, 1/2)."""
    return sum(math.comb(n, i) for i in range(k + 1)) / 2**n if k >= 0 else 0.0


def median_ci(values, level=LEVEL):
    """dualctl_stats::median_ci: the order statistics x_(l), x_(u) with l the
    largest rank such that P(X <= l - 1) <= (1 - level)/2, u = n + 1 - l;
    None when n is too small."""
    n = len(values)
    tail = (1 - level) / 2
    l = 0
    while l < (n + 1) // 2 and binom_cdf(l, n) <= tail:
        l += 1
    if l < 1:
        return None
    s = sorted(values)
    return s[l - 1], s[n - l]


def sign_p(wins: int, n: int) -> float:
    """The study's two-sided sign test (crates/study/src/design/paired.rs)."""
    if n == 0:
        return 1.0
    return min(1.0, 2 * binom_cdf(min(wins, n - wins), n))


def g(v: float) -> str:
    """A number in six significant digits (inf as inf; None/NaN empty)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if math.isinf(v):
        return "inf"
    return f"{v:.6g}"


def read_costs(folder):
    with open(os.path.join(folder, "costs.csv"), encoding="utf-8", newline="") as f:
        return list(csv.DictReader(f))


def reference_kinematics(scenario, duration):
    """The reference's speed (m/s) on a 1 ms grid, and its peak tangential and
    centripetal accelerations (m/s^2), by central differences."""
    import numpy as np

    ts = np.arange(0.0, duration + 5e-4, 0.001)
    ref = np.array(scenario.references(list(ts)))
    v = np.hypot(np.gradient(ref[:, 0], ts), np.gradient(ref[:, 1], ts))
    w = np.gradient(np.unwrap(ref[:, 2]), ts)
    return v, float(np.max(np.abs(np.gradient(v, ts)))), float(np.max(v * np.abs(w)))


def reduce(setting, rows, threshold, speed=None):
    """The two tables' rows of one setting; ``speed``: the reference speed on
    a 1 ms grid (for the speed at each first slip)."""
    by = {}
    for r in rows:
        by.setdefault(r["controller"], {})[int(r["trial"])] = r
    med_rows, pair_rows = [], []
    for k in CONTROLLERS:
        rs = list(by[k].values())
        cost = [float(r["cost"]) for r in rs]
        ci = median_ci(cost)
        peak = [float(r["slip_peak"]) for r in rs]
        slipping = [r for r in rs if r["slip_first"] != ""]
        # The medians of the peak and of the time slipping over the runs that slip.
        speak = [float(r["slip_peak"]) for r in slipping]
        stime = [float(r["slip_time"]) for r in slipping]
        first = [float(r["slip_first"]) for r in slipping]
        med_rows.append([
            setting, k, len(rs), sum(r["diverged"] == "true" for r in rs),
            g(statistics.median(cost)), g(ci[0]) if ci else "", g(ci[1]) if ci else "",
            g(statistics.median(speak)) if speak else "", g(max(peak)), len(first),
            g(statistics.median(stime)) if stime else "", g(max(stime)) if stime else "",
            g(statistics.median(first)) if first else "", g(min(first)) if first else "",
            g(max(first)) if first else "",
            g(statistics.median(float(speed[min(int(round(t / 0.001)), len(speed) - 1)]) for t in first))
            if first and speed is not None else "",
        ])
    for a in DUALS:
        for b in OPPONENTS:
            wins = n = 0
            ratios = []
            for t, ra in by[a].items():
                x, y = float(ra["cost"]), float(by[b][t]["cost"])
                if x != y:
                    n += 1
                    wins += x < y
                if math.isfinite(x) and math.isfinite(y) and y > 0:
                    ratios.append(x / y)
            pair_rows.append([setting, a, b, wins, n, g(sign_p(wins, n)),
                              g(statistics.median(ratios)) if ratios else ""])
    return med_rows, pair_rows


def _median(xs):
    return statistics.median(xs) if xs else math.nan


def mujoco_md(args, meta_base) -> None:
    """docs/mujoco.md's MuJoCo columns (see the module docs)."""
    import dualctl

    base = dualctl.Scenario.default()
    runs = []
    sc = os.path.join(args.out, "seeds20.toml")
    if not args.reduce_only:
        write_atomic(sc, base.with_values({"experiment.seeds": args.seeds}).to_toml())
    ex = os.path.join(args.out, "mj20")
    mc = os.path.join(args.out, "mc200")
    if args.reduce_only:  # the runs of an earlier call, as its mujoco-md.json records them
        with open(os.path.join(args.data, "mujoco-md.json"), encoding="utf-8") as f:
            old = json.load(f)
        runs = old["runs"]
        meta_base = dict(meta_base, commit=old["commit"], reduced_at=meta_base["commit"])
    for cmd, out in (
        (["experiment", "all", "--scenario", sc, "--out", ex], ex),
        (["montecarlo", "--trials", str(args.mc_trials), "--threads", "1", "--out", mc], mc),
    ):
        if args.reduce_only:
            break
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "dualctl.mujoco", *cmd], cwd=ROOT, check=True,
                       stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        runs.append({"wall_seconds": round(wall, 1), "command": "python -m dualctl.mujoco " + " ".join(
            os.path.relpath(c, ROOT) if os.path.isabs(c) else c for c in cmd)})
        print(f"{cmd[0]}: {wall:.0f} s", file=sys.stderr, flush=True)
    rows4b = []
    for test in ("tracking", "line-reset"):
        with open(os.path.join(ex, test, "seeds.csv"), encoding="utf-8", newline="") as f:
            per = {}
            for r in csv.DictReader(f):
                per.setdefault(r["controller"], []).append(r)
        for k, rs in per.items():
            num = lambda key: [float(r[key]) for r in rs if r[key] not in ("", "inf")]  # noqa: E731
            lost = sum(r["diverged"] == "True" or r["diverged"] == "yes" or not (
                r["steady err [m, rad]"] not in ("", "nan") and float(r["steady err [m, rad]"]) <= 0.01)
                for r in rs)
            rows4b.append([test, k, len(rs), g(_median(num("peak err [m, rad]"))),
                           g(_median(num("steady err [m, rad]"))), g(_median(num("cost [m², rad²]"))), lost,
                           g(_median(num("peak slip [m/s]"))), g(_median(num("slipping [s]")))])
    by = {}
    for r in read_costs(mc):
        by.setdefault(r["controller"], []).append(r)
    rows_mc = []
    for k in CONTROLLERS[:8]:
        rs = by[k]
        fin = [float(r["cost"]) for r in rs if r["diverged"] != "true"]
        slipping = [r for r in rs if r["slip_first"] != ""]
        # The slip's medians over the runs that slip (empty: none does).
        rows_mc.append([k, len(rs), len(rs) - len(fin), g(_median(fin)),
                        g(statistics.fmean(math.log(c) for c in fin) if fin else math.nan),
                        g(_median([float(r["slip_peak"]) for r in slipping])), len(slipping),
                        g(_median([float(r["slip_time"]) for r in slipping])),
                        g(_median([float(r["slip_first"]) for r in slipping]))])
    meta = dict(meta_base, generator="python scripts/mujoco-docs.py --part mujoco-md"
                + (f" --seeds {args.seeds}" if args.seeds != 20 else "")
                + (f" --mc-trials {args.mc_trials}" if args.mc_trials != 200 else ""),
                seeds=args.seeds, trials=args.mc_trials, runs=runs)
    write_atomic(os.path.join(args.data, "mujoco-section4b.csv"), csv_text(
        ["test", "controller", "runs", "peak_error_median", "steady_error_median", "cost_median", "lost",
         "slip_peak_median", "slip_time_median"], rows4b))
    write_atomic(os.path.join(args.data, "mujoco-mc200.csv"), csv_text(
        ["controller", "trials", "diverged", "median", "mean_log", "slip_peak_median", "runs_slipping",
         "slip_time_median", "slip_first_median"], rows_mc))
    write_atomic(os.path.join(args.data, "mujoco-md.json"), json.dumps(meta, indent=2) + "\n")
    print(f"wrote {os.path.relpath(args.data, ROOT)}/mujoco-{{section4b,mc200}}.csv, mujoco-md.json",
          file=sys.stderr)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--part", choices=["baselines", "mujoco-md"], default="baselines")
    p.add_argument("--reduce-only", action="store_true",
                   help="reduce the runs already in --out (their commit from their generator.json)")
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--seeds", type=int, default=20, help="--part mujoco-md: the experiments' seeds")
    p.add_argument("--mc-trials", type=int, default=200, help="--part mujoco-md: the Monte Carlo's trials")
    p.add_argument("--out", default=os.path.join(ROOT, "runs", "mujoco-baselines"))
    p.add_argument("--duration", type=float, help="the runs' duration (s; default the trajectory's 40 s)")
    p.add_argument("--data", default=DATA, help="where the three files go (default docs/data)")
    args = p.parse_args()
    if args.trials < 6:
        print(f"error: --trials = {args.trials}: must be at least 6 (the median's 95 % interval)", file=sys.stderr)
        return 2
    import dualctl
    from dualctl.mujoco.plant import SLIP_THRESHOLD

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.strip()
    # Uncommitted changes to what the runs execute (not to the pages they fill).
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", "crates", "scripts", "examples"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.strip()
    if args.part == "mujoco-md":
        mujoco_md(args, {
            "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
            "commit": commit + ("+uncommitted" if dirty else ""),
            "dualctl_version": dualctl.__version__,
            "mujoco_version": __import__("mujoco").__version__,
            "slip_threshold": SLIP_THRESHOLD,
        })
        return 0
    base = dualctl.Scenario.from_toml(os.path.join(ROOT, BASE))
    meds, pairs, runs = [], [], []
    for name, ramp in SETTINGS:
        folder = os.path.join(args.out, name)
        os.makedirs(folder, exist_ok=True)
        sc = os.path.join(args.out, f"{name}.toml")
        write_atomic(sc, base.with_values({"trajectory.ramp": ramp}).to_toml())
        dur = [] if args.duration is None else ["--duration", str(args.duration)]
        cmd = [sys.executable, "-m", "dualctl.mujoco", "montecarlo", "--scenario", sc,
               "--trials", str(args.trials), "--threads", "1", *dur, "--out", folder]
        record = os.path.join(folder, "generator.json")
        if args.reduce_only:  # the runs of an earlier call, their commit in generator.json
            with open(record, encoding="utf-8") as f:
                run_commit = json.load(f)["commit"]
        else:
            run_commit = commit + ("+uncommitted" if dirty else "")
            write_atomic(record, json.dumps({"commit": run_commit}) + "\n")
            subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(folder, "timing.json"), encoding="utf-8") as f:
            wall = json.load(f)["wall_seconds"]
        sce = dualctl.Scenario.from_toml(sc)
        speed, acc, cen = reference_kinematics(sce, sce.duration if args.duration is None else args.duration)
        m, pr = reduce(name, read_costs(folder), SLIP_THRESHOLD, speed)
        meds += m
        pairs += pr
        rel = os.path.relpath(sc, ROOT)
        runs.append({"setting": name, "trajectory.ramp": ramp, "wall_seconds": round(wall, 1),
                     "commit": run_commit,
                     "reference_peak_acceleration": round(acc, 3),
                     "reference_peak_centripetal": round(cen, 3),
                     "floor_friction_times_g": round(sce.mujoco["floor_friction"] * 9.81, 3),
                     "command": f"python -m dualctl.mujoco montecarlo --scenario {rel} --trials "
                                f"{args.trials} --threads 1 {' '.join(dur) + ' ' if dur else ''}"
                                f"--out {os.path.relpath(folder, ROOT)}"})
        print(f"{name}: {args.trials} trials in {wall:.0f} s", file=sys.stderr, flush=True)
    s = base.to_dict()
    meta = {
        "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
        "commit": runs[0]["commit"],
        "reduced_at": commit + ("+uncommitted" if dirty else ""),
        "dualctl_version": dualctl.__version__,
        "mujoco_version": __import__("mujoco").__version__,
        "generator": f"python scripts/mujoco-docs.py --trials {args.trials}"
                     + (f" --duration {args.duration}" if args.duration is not None else ""),
        "base": BASE,
        "trials": args.trials,
        "seed": s["simulation"]["seed"],
        "period": s["controller"]["period"],
        "duration": base.duration if args.duration is None else args.duration,
        "slip_threshold": SLIP_THRESHOLD,
        "level": LEVEL,
        "runs": runs,
    }
    write_atomic(os.path.join(args.data, "mujoco-baselines.csv"), csv_text(
        ["setting", "controller", "trials", "diverged", "median", "median_lo", "median_hi",
         "slip_peak_median", "slip_peak_max", "runs_slipping", "slip_time_median", "slip_time_max",
         "slip_first_median", "slip_first_min", "slip_first_max", "ref_speed_at_first_slip_median"], meds))
    write_atomic(os.path.join(args.data, "mujoco-baselines-pairs.csv"), csv_text(
        ["setting", "first", "second", "wins_first", "n", "p_sign", "median_ratio"], pairs))
    write_atomic(os.path.join(args.data, "mujoco-baselines.json"), json.dumps(meta, indent=2) + "\n")
    print(f"wrote {os.path.relpath(args.data, ROOT)}/mujoco-baselines*.{{csv,json}}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
