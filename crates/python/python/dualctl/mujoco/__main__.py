"""``python -m dualctl.mujoco``: the CLI's ``experiment`` and ``montecarlo``
on the MuJoCo plant.

    python -m dualctl.mujoco experiment tracking|line-reset|all --out DIR
           [--scenario FILE] [--seed S] [--seeds N] [--duration S] [--controllers a,b]
           [--controller NAME=module:attr ...]
    python -m dualctl.mujoco montecarlo --trials N --out DIR [--scenario FILE]
           [--seed S] [--duration S] [--threads N] [--controller NAME=module:attr ...]
    python -m dualctl.mujoco model [--scenario FILE] --out neurobot.xml

``--controller NAME=module:attr`` (repeatable) runs your own controller
(docs/own-controller.md) beside the built-ins under NAME: ``module`` is
imported (the current directory first, as ``python -m`` does), its ``attr``
is the factory (a class or a callable returning an object with
``reset(scenario, seed)`` and ``step(t, pose, nu, reference) -> torque``).
A controller that raises fails its run only; the outputs are written, then
the first failure is printed and the exit code is 1.

Bad settings print the scenario layer's one-line message and exit with 2,
writing nothing.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import dualctl

from . import report
from .mjcf import neurobot_xml, write_atomic
from .plant import SLIP_THRESHOLD
from .run import aggregate, check_names, experiment_runs, montecarlo_trial

_SPEC_FORM = "NAME=module:attr (e.g. mine=my_controllers:Mine)"


def _load(spec: str) -> Tuple[str, Callable[[], Any]]:
    """``NAME=module:attr`` -> ``(NAME, factory)``; a ``ConfigError`` in
    one line naming ``spec`` and what is allowed."""
    def bad(why: str) -> "dualctl.ConfigError":
        return dualctl.ConfigError(f"--controller = {spec!r}: {why}")

    name, eq, target = spec.partition("=")
    if not eq:
        raise bad(f"must be {_SPEC_FORM}")
    if not name.strip():
        raise bad(f"the name is empty; must be {_SPEC_FORM}")
    mod, colon, attr = target.partition(":")
    if not colon or not mod.strip() or not attr.strip():
        raise bad(f"the factory must be module:attr; must be {_SPEC_FORM}")
    try:
        check_names([name])
    except ValueError as e:
        raise bad(str(e).removeprefix("controllers: ")) from None
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.insert(0, os.getcwd())  # as python -m does
    try:
        m = importlib.import_module(mod)
    except Exception as e:  # ImportError, or the module raised on import
        raise bad(f"cannot import module {mod!r} ({type(e).__name__}: {e}); it must be importable "
                  f"from the current directory or sys.path") from None
    obj: Any = m
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise bad(f"module {mod!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise bad(f"{mod}:{attr} is a {type(obj).__name__}, not a factory "
                  f"(a class or a callable returning the controller)")
    return name, obj


def _own(specs: Optional[Sequence[str]]) -> Dict[str, Callable[[], Any]]:
    """The factories of the ``--controller`` values, their names checked
    together (two that differ only in case are refused)."""
    own: Dict[str, Callable[[], Any]] = {}
    for spec in specs or ():
        name, f = _load(spec)
        low = {n.lower(): n for n in own}
        if name.lower() in low:
            raise dualctl.ConfigError(
                f"--controller = {spec!r}: the name {name!r} is given twice (names differing only in case are one)")
        own[name] = f
    return own


def _failure_text(fails: Sequence[Tuple[str, Any, str]], where: str) -> str:
    name, at, msg = fails[0]
    more = f" (and {len(fails) - 1} more failed runs)" if len(fails) > 1 else ""
    at = f"{where} {at}" if where else at
    return f'error: controller "{name}" failed in {at}: {msg}{more}'


def _scenario(args) -> dualctl.Scenario:
    s = dualctl.Scenario.from_toml(args.scenario) if args.scenario else dualctl.Scenario.default()
    if getattr(args, "seed", None) is not None:
        s = s.with_values({"simulation.seed": args.seed})
    return s


def _experiment_one(s: dualctl.Scenario, which: str, out: str, args) -> Dict[str, Any]:
    seed = s.seed
    kinds = args.controllers.split(",") if args.controllers else None
    own = args.own

    def one(sd):
        try:
            return experiment_runs(s, which, sd, controllers=kinds, duration=args.duration, own=own)
        except dualctl.ControllerError as e:  # the other runs finished
            args.failures.extend((n, f"{which}, seed {sd}", m) for n, _, m in e.failures)
            return e.result

    t0 = time.perf_counter()
    setup, runs, sums = one(seed)
    wall = time.perf_counter() - t0
    labels = {k: (k if k in own else dualctl.Controller(k, setup["scenario"]).label) for k in runs}
    per_seed = [sums]
    extra = []
    n_seeds = args.seeds or s.to_dict()["experiment"]["seeds"]
    for sd in range(seed + 1, seed + n_seeds):
        _, _, ss = one(sd)
        per_seed.append(ss)
        extra.append(sd)
    os.makedirs(out, exist_ok=True)
    for k, r in runs.items():
        if len(r.columns["t"]):  # a controller that raised has none
            report.write_timeseries(os.path.join(out, f"timeseries-{k}.csv"), r.columns)
    agg = aggregate(per_seed)
    steps = sum(r.steps for r in runs.values())
    timing = {
        "wall_seconds": wall,
        "mujoco_seconds": sum(r.mujoco_seconds for r in runs.values()),
        "controller_seconds": sum(r.controller_seconds for r in runs.values()),
        "control_steps": steps,
        "mujoco_steps": steps * int(round(setup["period"] / s.mujoco["timestep"])),
    }
    summary = {
        "dualctl_version": dualctl.__version__,
        "command": f"mujoco experiment {which}",
        "plant": "mujoco",
        "seed": seed,
        "mujoco": s.mujoco,
        "true_robot": setup["true_robot"].to_dict(),
        "torque_limit": setup["torque_limit"],
        "coulomb": setup["coulomb"],
        "counts_per_rev": setup["counts_per_rev"] if s.mujoco["encoder"] else None,
        "duration": args.duration or setup["duration"],
        "event_time": setup["event_time"],
        "summaries": sums,
        "seeds": [seed] + extra,
        "aggregate": agg if len(per_seed) > 1 else None,
        "timing": timing,
    }
    report.write_json(os.path.join(out, "summary.json"), summary)
    if len(per_seed) > 1:
        rows = [[sd] + r for sd, ss in zip([seed] + extra, per_seed) for r in report.summary_rows(ss)]
        report.write_rows(os.path.join(out, "seeds.csv"), ("seed",) + report.SUMMARY_HEADER, rows)
    fig = "fig9ab.png" if which == "tracking" else "fig9cd.png"
    title = ("Tracking (Fig. 9 a, b)" if which == "tracking" else "Line test with estimator reset (Fig. 9 c, d)") + f" on MuJoCo, seed {seed}"
    report.fig9(os.path.join(out, fig), runs, labels, title, setup["event_time"])
    md = [f"# {title}\n", report.md_table(report.SUMMARY_HEADER, report.summary_rows(sums))]
    if len(per_seed) > 1:
        md.append(f"\nMedians over seeds {seed}..{seed + n_seeds - 1}:\n\n")
        md.append(report.md_table(
            ("controller", "runs", "median peak err", "median steady err", "median cost", "median peak |tau|",
             "median saturated [s]", "median peak slip [m/s]", "median slipping [s]", "lost"),
            [[a["controller"], a["runs"], a["median_peak_error"], a["median_steady_state_error"], a["median_cost"],
              a["median_peak_applied_torque"], a["median_time_saturated"], a["median_peak_slip_speed"],
              a["median_time_slipping"], a["lost"]] for a in agg]))
    md.append(f"\nWheel slip: |s| = |r omega - v_c| > {SLIP_THRESHOLD} m/s on either wheel (1 ms samples).\n")
    md.append(f"\nTiming: {timing}\n")
    text = "".join(md)
    write_atomic(os.path.join(out, "report.md"), text)
    print(text)
    return summary


def experiment(args) -> int:
    s = _scenario(args)
    if args.duration is not None:
        s = s.with_values({"experiment.duration": args.duration})
        args.duration = None
    # Validate everything before writing anything.
    whiches = ["tracking", "line-reset"] if args.which == "all" else [args.which]
    for w in whiches:
        s.experiment_setup(w, s.seed)
    if args.controllers:
        for k in args.controllers.split(","):
            kinds = tuple(dualctl.KINDS) + tuple(dualctl.BASELINES)
            if k not in kinds:
                raise dualctl.ConfigError(f"--controllers = {k}: must be one of {', '.join(kinds)}")
    args.own = _own(args.controller)
    args.failures = []
    out = {}
    for w in whiches:
        d = os.path.join(args.out, w) if args.which == "all" else args.out
        out[w] = _experiment_one(s, w, d, args)
    if args.which == "all":
        report.write_json(os.path.join(args.out, "summary.json"), out)
    print(f"wrote {args.out}")
    if args.failures:
        print(_failure_text(args.failures, ""), file=sys.stderr)
        return 1
    return 0


def _trial(job):
    """One trial in a worker: ``(rows, failures)``; the ``--controller``
    factories are imported again from their values (cached by Python)."""
    s_toml, i, specs = job
    s = dualctl.Scenario.from_toml_str(s_toml)
    own = _own(specs)
    try:
        return montecarlo_trial(s, i, controllers=own), []
    except dualctl.ControllerError as e:
        return e.result, [(n, t, m) for n, t, m in e.failures]


class _Progress:
    """The CLI's progress lines on stderr: ``montecarlo: k/n trials (p %),
    t s`` each time another tenth of the trials is done (as ``dualctl
    montecarlo`` prints them when stderr is not a terminal)."""

    def __init__(self, total: int, what: str = "montecarlo", unit: str = "trials") -> None:
        self.total, self.what, self.unit = total, what, unit
        self.started = time.perf_counter()
        self.last = None

    def __call__(self, done: int) -> None:
        decile = done * 10 // max(self.total, 1)
        if decile != self.last:
            self.last = decile
            el = time.perf_counter() - self.started
            pct = 100.0 * done / max(self.total, 1)
            print(f"{self.what}: {done}/{self.total} {self.unit} ({pct:.0f} %), {el:.1f} s",
                  file=sys.stderr, flush=True)


def montecarlo(args) -> int:
    """The CLI's Monte Carlo on MuJoCo: costs.csv (with each row's MuJoCo
    and controller seconds), then the CLI's own outputs of it through
    ``dualctl.write_montecarlo`` (summary.csv, stats.json, the boxplot,
    means and normality figures, report.md: the CLI's analysis, schema and
    divergence convention), and timing.json."""
    s = _scenario(args)
    if args.duration is not None:
        s = s.with_values({"trajectory.duration": args.duration})
    trials = args.trials if args.trials is not None else s.to_dict()["montecarlo"]["trials"]
    if not (1 <= trials <= 1_000_000):
        raise dualctl.ConfigError(f"--trials = {trials}: must be in [1, 1000000]")
    s = s.with_values({"montecarlo.trials": trials})
    s.trial(0)  # validates
    s.check_mujoco_period()
    own = _own(args.controller)  # validates (imports) them before anything runs
    t0 = time.perf_counter()
    jobs = [(s.to_toml(), i, list(args.controller or ())) for i in range(trials)]
    threads = args.threads or os.cpu_count() or 1
    progress = _Progress(trials)
    progress(0)
    results = []
    if threads > 1 and trials > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(min(threads, trials)) as pool:
            for r in pool.imap(_trial, jobs, chunksize=1):
                results.append(r)
                progress(len(results))
    else:
        for j in jobs:
            results.append(_trial(j))
            progress(len(results))
    wall = time.perf_counter() - t0
    rows = [r for rs, _ in results for r in rs]
    failures = [f for _, fs in results for f in fs]
    os.makedirs(args.out, exist_ok=True)
    report.write_rows(os.path.join(args.out, "costs.csv"), COSTS_HEADER,
                      [[_cell(r.get(h)) for h in COSTS_HEADER] for r in rows])
    analysis = dualctl.write_montecarlo(os.path.join(args.out, "costs.csv"), args.out, scenario=s,
                                        controllers=list(own))
    timing = {"wall_seconds": wall, "threads": threads,
              "mujoco_seconds": sum(r["mujoco_seconds"] for r in rows),
              "controller_seconds": sum(r["controller_seconds"] for r in rows)}
    report.write_json(os.path.join(args.out, "timing.json"), timing)
    print(analysis.table, end="")
    controllers = len({r["controller"] for r in rows})  # the eight and any baselines
    print(f"{trials} trials x {controllers} controllers on MuJoCo in {wall:.1f} s -> {args.out}")
    if failures:
        print(_failure_text(failures, "trial"), file=sys.stderr)
        return 1
    return 0


#: The MuJoCo Monte Carlo's costs.csv: the CLI's columns, then each run's
#: wall seconds of MuJoCo steps and controller steps, and its wheel slip
#: (plant.py; 1 ms samples): ``slip_peak`` the largest |s| of either wheel
#: (m/s), ``slip_time`` the seconds with |s| > SLIP_THRESHOLD, ``slip_first``
#: the first such time (s; empty: never). The analysis reads the CLI's
#: columns and ignores the others.
COSTS_HEADER = list(dualctl.COSTS_COLUMNS) + [
    "mujoco_seconds", "controller_seconds", "slip_peak", "slip_time", "slip_first"]


def _cell(v: Any) -> Any:
    """A costs.csv cell as the CLI writes it: flags ``true``/``false``,
    an absent value empty."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return v


def model(args) -> int:
    s = _scenario(args)
    setup = s.experiment_setup("tracking", s.seed)
    xml = neurobot_xml(setup["true_robot"], s.mujoco, torque_limit=setup["torque_limit"], coulomb=setup["coulomb"])
    write_atomic(args.out, xml)
    print(f"wrote {args.out}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m dualctl.mujoco", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("experiment", help="Section IV-B's tests on MuJoCo")
    e.add_argument("which", choices=["tracking", "line-reset", "all"])
    m = sub.add_parser("montecarlo", help="Section IV-A's Monte Carlo on MuJoCo")
    m.add_argument("--trials", type=int)
    m.add_argument("--threads", type=int)
    g = sub.add_parser("model", help="write neurobot.xml (the experiment's true robot)")
    for q in (e, m, g):
        q.add_argument("--out", required=True)
        q.add_argument("--scenario")
        q.add_argument("--seed", type=int)
    for q in (e, m):
        q.add_argument("--duration", type=float, help="override the run's duration (s)")
    e.add_argument("--seeds", type=int, help="seeds seed..seed+N-1 (default experiment.seeds)")
    e.add_argument("--controllers", help="comma-separated kinds (default: the CLI's)")
    for q in (e, m):
        q.add_argument("--controller", action="append", metavar="NAME=module:attr",
                       help="your own controller's factory, run beside the built-ins under NAME (repeatable)")
    args = p.parse_args(argv)
    try:
        return {"experiment": experiment, "montecarlo": montecarlo, "model": model}[args.cmd](args)
    except dualctl.ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
