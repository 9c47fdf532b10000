"""Monte Carlo studies on a Ray cluster, bit-identical to ``dualctl montecarlo``.

``montecarlo(scenario, trials, seed, address=None, chunk=50, out=...)`` splits
the trials still missing from the folder's journal into chunks of ``chunk``
trials, submits each chunk as a Ray task (one CPU each; a task runs
``_dualctl._run_trials`` in a worker process), and records every finished
chunk in the same journal as the CLI (``costs.partial.csv``: one synced write
per trial), so a driver that dies is resumed with ``resume=True`` (or
``dualctl montecarlo --resume`` on one machine) and only runs what is
missing. A task whose worker dies is retried by Ray (``max_retries``). The
outputs (``costs.csv``, ``summary.csv``, ``stats.json``, the figures,
``report.md``) are written by the same Rust code as the CLI's and are
byte-identical to them; the return value is ``dualctl.montecarlo``'s.

If this process is already connected to Ray (``ray.init`` was called), that
connection is used and ``address`` is ignored. Otherwise ``address=None``
starts a local Ray for the call (and stops it after);
``"auto"`` joins the cluster of this machine (``ray start``), ``"ray://host:port"``
a remote one through Ray Client. Every node needs the same ``dualctl``
installed (a chunk's rows carry the settings hash; rows of another scenario
or version are refused). Requires the ``ray`` extra: ``pip install
'dualctl[ray]'`` (from a clone: ``pip install './crates/python[ray]'``).

``study(file, out, ...)`` does the same for a what-if study: every point's
missing trials (all points' chunks submitted at once), each point journaled
in ``points/NNN`` as ``dualctl study`` does, the same files.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from typing import Any, List, Optional, Sequence

from . import _Bar, _dualctl
from ._dualctl import MonteCarloResult, Scenario, StudyResult

__all__ = ["montecarlo", "study", "main"]

#: Trials per Ray task, and Ray's retries of a task whose worker died, when
#: not given (the functions' and the command line's defaults).
_CHUNK = 50
_MAX_RETRIES = 3


def _run_chunk(
    scenario: Optional[Scenario], trials: Optional[int], seed: Optional[int], indices: List[int]
) -> tuple:
    """One Ray task: the rows of trials ``indices`` (on one thread)."""
    return _dualctl._run_trials(scenario, trials, seed, indices, 1)


def _ray():
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError(
            "dualctl.distributed needs Ray: pip install 'dualctl[ray]' "
            "(from a clone: pip install './crates/python[ray]')"
        ) from e
    return ray


def montecarlo(
    scenario: Optional[Scenario] = None,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    address: Optional[str] = None,
    chunk: int = _CHUNK,
    out: Any = None,
    resume: bool = False,
    force: bool = False,
    max_retries: int = _MAX_RETRIES,
    num_cpus: Optional[int] = None,
    progress: bool = False,
) -> MonteCarloResult:
    """The Monte Carlo study of ``dualctl montecarlo`` with its trials run as
    Ray tasks of ``chunk`` trials each (see the module docs).

    ``out``: the folder of the journal and outputs (as ``--out``); ``None``
    uses a temporary folder removed at the end (no resume possible).
    ``resume=True`` continues the folder's run (its settings must be the
    same), ``force=True`` discards it. ``max_retries``: Ray's retries of a
    task whose worker died. ``num_cpus``: CPUs of the local Ray started
    when ``address`` is None (default: all). ``progress=True`` shows a tqdm
    bar (finished trials). Returns a ``MonteCarloResult``.
    """
    _check(chunk, max_retries)
    ray = _ray()
    tmp = None
    if out is None:
        if resume:
            raise ValueError("resume=True needs out= (the folder of the run to continue)")
        tmp = tempfile.mkdtemp(prefix="dualctl-ray-")
        out = os.path.join(tmp, "montecarlo")
    journal = _dualctl.MonteCarloJournal(
        os.fspath(out), scenario, trials, seed, resume=resume, force=force
    )
    try:
        workers = _drive(
            ray, [(journal, scenario, trials, seed)], address, chunk, max_retries, num_cpus,
            "montecarlo (ray)" if progress else None,
        )
        return journal.finish(threads=workers)
    finally:
        journal.close()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _check(chunk, max_retries):
    if not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1:
        raise ValueError(f"chunk = {chunk!r}: must be an integer >= 1 (trials per Ray task)")
    if not isinstance(max_retries, int) or isinstance(max_retries, bool) or max_retries < 0:
        raise ValueError(f"max_retries = {max_retries!r}: must be an integer >= 0")


def _drive(ray, jobs, address, chunk, max_retries, num_cpus, bar_name):
    """Runs the missing trials of each (journal, scenario, trials, seed) of
    `jobs` as Ray tasks of `chunk` trials, all submitted at once, appending
    every finished chunk to its journal. Connects to Ray (and disconnects)
    unless this process already is. Returns the cluster's CPUs."""
    connected = False
    bar = None
    try:
        for j, *_ in jobs:
            for w in j.warnings():
                print(f"dualctl: warning: {w}", file=sys.stderr)
        if not ray.is_initialized():
            if address is None:
                ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
            connected = True
        task = ray.remote(num_cpus=1, max_retries=max_retries)(_run_chunk)
        total = sum(j.trials for j, *_ in jobs)
        pending = {}
        done = 0
        for j, sc, trials, seed in jobs:
            missing = j.missing()
            done += j.trials - len(missing)
            ref = ray.put(sc)
            for i in range(0, len(missing), chunk):
                part = missing[i : i + chunk]
                pending[task.remote(ref, trials, seed, part)] = (j, part)
        if bar_name is not None:
            bar = _Bar(total, bar_name, "trials")
            bar(done)
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                j, part = pending.pop(ref)
                _version, settings_hash, rows = ray.get(ref)
                j.append(settings_hash, rows)
                done += len(part)
                if bar is not None:
                    bar(done)
        return int(ray.cluster_resources().get("CPU", 1))
    finally:
        if bar is not None:
            bar.close()
        if connected:
            ray.shutdown()


def study(
    file: Any,
    out: Any,
    address: Optional[str] = None,
    chunk: int = _CHUNK,
    resume: bool = False,
    force: bool = False,
    max_retries: int = _MAX_RETRIES,
    num_cpus: Optional[int] = None,
    progress: bool = False,
) -> StudyResult:
    """A what-if study file run into folder ``out`` as ``dualctl study FILE
    --out OUT``, every point's trials as Ray tasks of ``chunk`` trials (all
    points' chunks submitted at once), each point journaled in
    ``points/NNN`` as the CLI's (``resume=True`` continues it). The files are
    the CLI's bytes; returns ``dualctl.study``'s ``StudyResult``. See
    ``montecarlo`` for ``address``, ``max_retries``, ``num_cpus``."""
    _check(chunk, max_retries)
    ray = _ray()
    sj = _dualctl.StudyJournal(os.fspath(file), os.fspath(out), resume=resume, force=force)
    journals = []
    try:
        for i in range(sj.points):
            journals.append((sj.open_point(i), sj.point_scenario(i), None, None))
        _drive(ray, journals, address, chunk, max_retries, num_cpus, "study (ray)" if progress else None)
        for j, *_ in journals:
            j.finish()
        return sj.finish()
    finally:
        for j, *_ in journals:
            j.close()
        sj.close()


def _parse_set(values: Sequence[str]) -> dict:
    import json

    out = {}
    for v in values:
        key, sep, text = v.partition("=")
        if not sep or not key:
            raise SystemExit(f"dualctl-ray: error: --set {v}: must be KEY=VALUE (a scenario key)")
        try:
            out[key] = json.loads(text)  # numbers, true/false, [arrays]
        except ValueError:
            out[key] = text  # a name: rest, ut-dua, figure-eight
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``dualctl-ray montecarlo|study ...``: ``dualctl montecarlo`` and
    ``dualctl study`` on Ray."""
    p = argparse.ArgumentParser(
        prog="dualctl-ray",
        description="dualctl studies on a Ray cluster, byte-identical to the CLI's.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    m = sub.add_parser(
        "montecarlo",
        help="the Monte Carlo study of dualctl montecarlo, its trials as Ray tasks",
        description="dualctl montecarlo with its trials run as Ray tasks; the same "
        "journal, outputs and bytes. Scenario keys other than --trials and --seed are "
        "set in --scenario or with --set KEY=VALUE (e.g. --set controller.period=0.02).",
    )
    m.add_argument("--scenario", metavar="FILE", help="scenario file (TOML)")
    m.add_argument("--trials", type=int, metavar="N", help="number of trials [default: the scenario's montecarlo.trials]")
    m.add_argument("--seed", type=int, help="master seed of the trials [default: the scenario's simulation.seed]")
    m.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a scenario key (repeatable)"
    )
    m.add_argument("--out", metavar="DIR", required=True, help="output folder")
    g = m.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    g.add_argument("--force", action="store_true", help="discard existing results in --out")
    st = sub.add_parser(
        "study",
        help="a what-if study of dualctl study, every point's trials as Ray tasks",
        description="dualctl study FILE with every point's trials run as Ray tasks; "
        "the same journals, outputs and bytes.",
    )
    st.add_argument("file", metavar="FILE", help="the study file (TOML)")
    st.add_argument("--out", metavar="DIR", required=True, help="output folder")
    g = st.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue an interrupted study in --out")
    g.add_argument("--force", action="store_true", help="discard an earlier study in --out")
    for q in (m, st):
        q.add_argument(
            "--address",
            help="Ray cluster: auto or ray://host:port [default: start a local Ray]",
        )
        q.add_argument(
            "--chunk", type=int, default=_CHUNK, metavar="N", help=f"trials per Ray task [default: {_CHUNK}]"
        )
        q.add_argument(
            "--max-retries", type=int, default=_MAX_RETRIES, metavar="N",
            help=f"retries of a task whose worker died [default: {_MAX_RETRIES}]",
        )
        q.add_argument("--num-cpus", type=int, metavar="N", help="CPUs of the local Ray [default: all]")
        q.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    if a.command == "study":
        try:
            done = study(
                a.file, a.out, address=a.address, chunk=a.chunk, resume=a.resume, force=a.force,
                max_retries=a.max_retries, num_cpus=a.num_cpus, progress=not a.quiet,
            )
        except (ValueError, OSError) as e:
            print(f"dualctl-ray: error: {e}", file=sys.stderr)
            return 2
        print(done.text, end="")
        print(f"{len(done.points)} points -> {done.out}")
        return 0
    try:
        sc = Scenario.from_toml(a.scenario) if a.scenario else Scenario.default()
        if a.set:
            sc = sc.with_values(_parse_set(a.set))
        r = montecarlo(
            sc,
            trials=a.trials,
            seed=a.seed,
            address=a.address,
            chunk=a.chunk,
            out=a.out,
            resume=a.resume,
            force=a.force,
            max_retries=a.max_retries,
            num_cpus=a.num_cpus,
            progress=not a.quiet,
        )
    except (ValueError, OSError) as e:
        print(f"dualctl-ray: error: {e}", file=sys.stderr)
        return 2
    print(r.table, end="")
    controllers = len(set(r.costs["controller"]))  # the eight and any baselines
    print(f"{r.trials} trials x {controllers} controllers in {r.wall_seconds:.1f} s -> {a.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
