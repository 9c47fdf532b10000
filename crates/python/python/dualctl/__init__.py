"""dualctl: UT/EKF dual adaptive control of mobile robots (Bugeja & Fabri),
the Rust controllers, plant and studies from Python.

Units are SI throughout (m, rad, s, N m, rad/s, kg); poses are
``(x, y, phi)`` and wheel pairs ``(right, left)``; arrays are float64 numpy
copies. The API mirrors the Rust crates and the scenario keys of
``dualctl scenario default``:

- ``Scenario``: the configuration (``default``, ``from_toml``, ``from_dict``,
  ``with_values``, ``to_toml``), validated with the CLI's ranges and messages
  (``ConfigError``, a ``ValueError``).
- ``Controller(kind, scenario=None)``: one of ``KINDS`` for your own loop;
  ``step(t, pose, nu_measured)`` -> ``(torque (2,), Diagnostics)``.
- ``Plant(robot)``: the ideal plant (1)+(5); ``advance(torque, dt)``, ``state``.
- ``Estimator(kind, scenario=None, z0=None)``: a controller's EKF (``"ekf"``)
  or UKF (``"ukf"``) estimator alone, for system identification;
  ``update``, ``predict``, ``fit(nu, tau)`` of a recorded run, ``x``, ``P``.
- ``simulate(kind, scenario=None, seed=None, faults=(), *, out=None,
  every=None, keep=None)`` -> ``Run``: the time series in memory
  (``every``-th steps), streamed to a CSV file (``out``, the CLI's
  ``timeseries.csv``) or not kept (``keep="summary"``); a 10**7-step run
  fits in bounded memory with ``out``.
- ``montecarlo(scenario=None, trials=None, ..., controllers=None)`` ->
  ``MonteCarloResult``; ``controllers={"mine": Mine}`` runs your own
  controllers (``PythonController``) beside the eight.
- ``study(file, out)`` -> ``StudyResult`` (the what-if studies).
- ``faultbench(scenario=None, kinds=None, seeds=20, ..., controllers=None)``
  -> ``FaultBenchResult``: the fault bench of ``dualctl faultbench``, your
  own controllers as its columns.
- ``probing(scenario=None, trials=None, ..., bin=1.0, out=None)`` ->
  ``ProbingResult``: how much EKF-DUA and UT-DUA probe, and when
  (``dualctl probing``).
- ``calibrate(file, out)`` -> ``dict``: fit the scenario keys a paper leaves
  open to its Table II (``dualctl calibrate``), with a confirmation on
  fresh trials.
- ``Run.plot(kind)``, ``MonteCarloResult.plot(kind)`` -> ``Figure``: the
  CLI's figures, drawn by its own renderer (PNG and SVG, no matplotlib).
- ``analyse(costs)`` -> ``Analysis``: Table II's statistics (stats.json) of a
  costs table (a DataFrame or a costs.csv path) by the CLI's analysis;
  ``write_montecarlo(costs, out)`` writes the CLI's Monte Carlo outputs.

See ``help(dualctl.Controller)`` and the stub file ``_dualctl.pyi``.
"""

# The namespace is the public API only (``__all__``; ``dir(dualctl)`` shows
# nothing else that does not start with ``_``): typing names are imported
# under private aliases, and no ``from __future__ import annotations``
# (it would bind ``annotations``); annotations here are strings instead.
from typing import (
    Any as _Any,
    Callable as _Callable,
    Mapping as _Mapping,
    Optional as _Optional,
    Protocol as _Protocol,
    Sequence as _Sequence,
    Tuple as _Tuple,
)

from . import _dualctl
from ._dualctl import (
    COSTS_COLUMNS,
    Analysis,
    Figure,
    analyse,
    write_montecarlo,
    BASELINES,
    KINDS,
    SAFETY_PRESETS,
    TIMESERIES_COLUMNS,
    ConfigError,
    Controller,
    ControllerError,
    Diagnostics,
    Estimator,
    FaultBenchResult,
    MonteCarloResult,
    Plant,
    ProbingResult,
    Robot,
    Run,
    Scenario,
    StudyResult,
    __version__,
    simulate,
)

__all__ = [
    "COSTS_COLUMNS",
    "Analysis",
    "Figure",
    "analyse",
    "write_montecarlo",
    "BASELINES",
    "KINDS",
    "SAFETY_PRESETS",
    "TIMESERIES_COLUMNS",
    "ConfigError",
    "Controller",
    "ControllerError",
    "Diagnostics",
    "Estimator",
    "FaultBenchResult",
    "MonteCarloResult",
    "Plant",
    "ProbingResult",
    "PythonController",
    "Robot",
    "Run",
    "Scenario",
    "StudyResult",
    "__version__",
    "calibrate",
    "faultbench",
    "montecarlo",
    "probing",
    "simulate",
    "study",
]


# ``experiment(which, out, ...)`` -> the summary.json dict of ``dualctl
# experiment`` (Section IV-B on the realistic plant), with the baselines
# and your own controllers (``controllers=``) beside the test's own.
from ._dualctl import experiment  # noqa: E402

__all__ += ["experiment"]


class PythonController(_Protocol):
    """A controller written in Python, for ``montecarlo(...,
    controllers={"name": Factory})`` (docs/own-controller.md).

    ``Factory`` (a class, or any callable returning such an object) is
    called once per run, so that runs share no state; then ``reset`` once
    and ``step`` at every control instant. Units SI, wheel pairs
    ``(right, left)``.
    """

    def reset(self, scenario: "Scenario", seed: int) -> None:
        """Before the run: the study's scenario and the trial's seed (a
        64-bit integer, the seed of its noise and of the built-ins' ``z_0``:
        ``Controller(kind, scenario)`` then
        ``reset_estimate(scenario.prior_draw(seed))`` is the built-in kind
        exactly as the study runs it)."""

    def step(
        self,
        t: float,
        pose: "_Tuple[float, float, float]",
        nu: "_Tuple[float, float]",
        reference: "_Tuple[_Tuple[float, float, float, float, float], _Tuple[float, float, float, float, float]]",
    ) -> "_Sequence[float]":
        """One control step at ``t`` (s): the measured ``pose`` ``(x, y,
        phi)`` and wheel speeds ``nu`` (rad/s, with the trial's noise), the
        ``reference`` rows at ``t`` and ``t + T`` (``x_r, y_r, phi_r, v_r,
        omega_r``; the shape ``Controller.step`` takes). Returns the torque
        ``(tau_r, tau_l)`` (N m) to hold until the next step; a non-finite
        torque is a divergence, an exception fails the run
        (``ControllerError``)."""


class _Bar:
    """A tqdm bar if tqdm is installed, else nothing."""

    def __init__(self, total: int, desc: str, unit: str) -> None:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            self._bar = None
        else:
            self._bar = tqdm(total=total, desc=desc, unit=unit)
        self._n = 0

    def __call__(self, done: int) -> None:
        if self._bar is not None and done > self._n:
            self._bar.update(done - self._n)
            self._n = done

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _with_bar(bar: "_Optional[_Bar]", call: "_Callable[[_Optional[_Bar]], _Any]") -> "_Any":
    """``call(bar)``, closing ``bar`` (if any) however it ends."""
    try:
        return call(bar)
    finally:
        if bar is not None:
            bar.close()


def montecarlo(
    scenario: "_Optional[Scenario]" = None,
    trials: "_Optional[int]" = None,
    seed: "_Optional[int]" = None,
    threads: "_Optional[int]" = None,
    progress: bool = False,
    controllers: "_Optional[_Mapping[str, _Callable[[], PythonController]]]" = None,
) -> "MonteCarloResult":
    """The Monte Carlo study of Section IV-A2, equal to ``dualctl montecarlo``.

    Every trial runs the eight controllers on one random robot (load mass kg,
    offset m, friction N m s/rad drawn from ``[randomisation]``), with the
    scenario's ``faults`` injected in every trial and for every controller
    (``.stats["faults"]`` names them). ``trials``
    overrides ``montecarlo.trials``, ``seed`` overrides
    ``simulation.seed``; ``threads`` workers (default: all
    cores; results do not depend on it). Releases the GIL while it runs;
    Ctrl-C stops it between trials with ``KeyboardInterrupt`` (nothing is
    kept). ``progress=True`` shows a tqdm bar when tqdm is installed.

    Returns a ``MonteCarloResult``: ``.costs`` (the columns of costs.csv as
    numpy arrays; cost is the sum of squared pose errors, ``inf`` when
    diverged), ``.stats`` (the dict of stats.json), ``.table`` (Table II),
    ``.to_pandas()``.

    ``controllers={"mine": Mine}``: your own controllers
    (``PythonController``), each run in every trial after the eight on the
    same robot, noise sequence, reference and ``z_0`` seed; their rows join
    ``.costs``, ``.stats`` (Table II's extra rows, like NTNA's: no rank, in
    no test) and the figures. A name may not be a built-in's, empty or hold
    a comma (``ValueError``). They run on the worker threads, each holding
    the GIL only for its Python call (docs/own-controller.md has the cost).
    If one raises, the study still finishes, then ``ControllerError``
    names the first failed trial and the message (``.failures`` every one,
    ``.result`` the whole result, the failed runs marked diverged).
    """
    bar = None
    if progress:
        sc = scenario if scenario is not None else Scenario.default()
        total = trials if trials is not None else sc.to_dict()["montecarlo"]["trials"]
        bar = _Bar(int(total), "montecarlo", "trials")
    return _with_bar(
        bar, lambda b: _dualctl.montecarlo(scenario, trials, seed, threads, b, controllers)
    )


def study(
    file: "_Any",
    out: "_Any",
    threads: "_Optional[int]" = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    controllers: "_Optional[_Mapping[str, _Callable[[], PythonController]]]" = None,
) -> "StudyResult":
    """A what-if study file (``examples/studies/*.toml``: factors over scenario
    keys, a Monte Carlo at each point on the same trials), run into folder
    ``out`` exactly as ``dualctl study FILE --out OUT`` (journaled;
    ``resume=True`` continues an interrupted study, ``force=True`` discards
    the folder's earlier one). Releases the GIL. Returns a ``StudyResult``:
    ``.points`` (per point its factor values, stats.json dict and costs
    columns), ``.text`` (the CLI's summary), ``.out``.

    ``controllers``: your own controllers, as for ``montecarlo``, run at
    every point (``reset`` gets the point's scenario); their rows join each
    point's files, ``.points[i]["costs"]``, ``["stats"]`` and study.csv.
    A failure raises ``ControllerError`` naming the point and the trial
    once the study is done (``.result`` the ``StudyResult``)."""
    bar = _Bar(0, "study", "points") if progress else None
    return _with_bar(
        bar, lambda b: _dualctl.study(file, out, threads, resume, force, b, controllers)
    )


def faultbench(
    scenario: "_Optional[Scenario]" = None,
    kinds: "_Optional[_Sequence[str]]" = None,
    seeds: "_Optional[int]" = None,
    blind_stop: "_Optional[float]" = None,
    threads: "_Optional[int]" = None,
    out: "_Any" = None,
    force: bool = False,
    progress: bool = False,
    controllers: "_Optional[_Mapping[str, _Callable[[], PythonController]]]" = None,
) -> "FaultBenchResult":
    """The fault bench, equal to ``dualctl faultbench``: a fixed matrix of
    faults (each kind at a moderate and an extreme level, and a storm) x
    the controllers under the robust protection layers, ``seeds`` seeds
    per cell (``None``: the bench's 20; seed ``s``: ``simulation.seed = s``, the robot ``compare`` draws from it, its noise
    and ``z_0``). ``kinds``: built-in kinds (default the six adaptive ones;
    ``"pi"`` and ``"ce-rls"`` too; NTNA and PTNA are refused: they learn
    nothing); ``blind_stop`` sets ``controller.blind_stop`` (s) for every
    run; ``out`` writes the CLI's files (faultbench.csv,
    faultbench-runs.csv, faultbench.md, the heat map) into a new or empty
    folder (``force=True`` replaces a folder's results). Releases the GIL;
    ``progress=True`` shows a tqdm bar when tqdm is installed. A
    ``scenario`` with ``faults``, or setting what each seed replaces
    (``simulation.seed``, ``simulation.initial_error``, the robot's load
    and friction) or ``[montecarlo]`` / ``[experiment]``, or too short for
    the matrix's last fault (the refusal names it) is refused by key
    (ConfigError).

    Returns a ``FaultBenchResult``: ``.cells`` and ``.runs`` (the columns
    of faultbench.csv and faultbench-runs.csv as numpy arrays; NaN where
    the CSV field is empty), ``.table`` (the Markdown table the CLI
    prints), ``.controllers``, ``.to_pandas("cells" | "runs")``.

    ``controllers={"mine": Mine}``: your own controllers
    (``PythonController``), each a column after the kinds, on the same
    robots, noise, references and ``z_0`` seeds. A reset fault does not
    reach them (dualctl knows no estimate of theirs), and a cell flags a
    run only by a health counter the controller reports, which a Python
    controller does not: its cells show what the faults cost it (peak
    error, recovery, divergence) and ``flag 0/n``. A failure raises
    ``ControllerError`` once the bench is done (``.result`` the
    ``FaultBenchResult``, the failed runs marked diverged)."""
    bar = None
    if progress:
        n_kinds = len(kinds) if kinds is not None else 6
        per_seed = 19 * (n_kinds + len(controllers or {}))
        bar = _Bar(int(20 if seeds is None else seeds) * per_seed, "faultbench", "runs")
    return _with_bar(
        bar,
        lambda b: _dualctl.faultbench(
            scenario, kinds, seeds, blind_stop, threads, out, force, b, controllers
        ),
    )


def calibrate(
    file: "_Any",
    out: "_Any",
    threads: "_Optional[int]" = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
) -> "dict":
    """A calibration file (``examples/calibrations/*.toml``: the ``[[fit]]``
    keys with their bounds, the ``[[target]]`` statistics of Table II, the
    claims' and ranks' weights, ``[[constraint]]``s, the ``fixed`` keys),
    run into folder ``out`` exactly as ``dualctl calibrate FILE --out OUT``
    (docs/calibrate.md): Nelder-Mead over the keys, each evaluation a Monte
    Carlo on the same trials, journaled (``resume=True`` continues an
    interrupted calibration, ``force=True`` discards the folder's earlier
    one), then a confirmation on fresh trials. Releases the GIL;
    ``progress=True`` shows a tqdm bar of the evaluations when tqdm is
    installed.

    Returns the contents of fit.json as a dict: ``"keys"``, ``"fitted"``
    (their values), ``"fit"`` and ``"confirmation"`` (the loss and its
    parts in sample and out of sample), ``"table_ii"`` (per controller the
    paper's, the fit's and the confirmation's statistics), ``"claims"``;
    with ``"report"`` (report.md) and ``"out"`` (the folder, which also
    holds calibrated.toml, the fitted scenario)."""
    bar = _Bar(0, "calibrate", "evaluations") if progress else None
    return _with_bar(bar, lambda b: _dualctl.calibrate(file, out, threads, resume, force, b))


def probing(
    scenario: "_Optional[Scenario]" = None,
    trials: "_Optional[int]" = None,
    seed: "_Optional[int]" = None,
    bin: float = 1.0,
    threads: "_Optional[int]" = None,
    out: "_Any" = None,
    force: bool = False,
    progress: bool = False,
) -> "ProbingResult":
    """How much the dual laws probe, and when, equal to ``dualctl
    probing``: at every instant of each trial's EKF-DUA and UT-DUA run (the
    Monte Carlo's runs, bit for bit) the torque beside the cautious law's
    (``Q3 = 0``) and the HCE law's (``Q3 = -Q1``) from the same state;
    probing ``|tau_dual - tau_CAU|``, caution ``|tau_CAU - tau_HCE|`` (N m).
    ``trials`` overrides ``montecarlo.trials``, ``seed``
    ``simulation.seed``; ``bin``: the time bin (s, > 0, at most the run's
    duration). ``out`` writes the CLI's files (probing.csv,
    probing-trials.csv, probing.json, probing.md, the figure) into a new or
    empty folder (``force=True`` replaces a folder's results). Releases the
    GIL; ``progress=True`` shows a tqdm bar when tqdm is installed.

    Returns a ``ProbingResult``: ``.summaries`` (per dual controller, as
    probing.json), ``.bins`` and ``.per_trial`` (the columns of probing.csv
    and probing-trials.csv as numpy arrays), ``.table``,
    ``.to_pandas("bins" | "trials")``."""
    bar = None
    if progress:
        n = trials
        if n is None and (scenario is None or isinstance(scenario, Scenario)):
            sc = scenario if scenario is not None else Scenario.default()
            n = sc.to_dict()["montecarlo"]["trials"]
        bar = _Bar(int(n) if isinstance(n, int) else 0, "probing", "trials")
    return _with_bar(
        bar, lambda b: _dualctl.probing(scenario, trials, seed, bin, threads, out, force, b)
    )
