"""Issue 28: look, analyse, compare. `Run.plot` and `MonteCarloResult.plot`
draw the CLI's figures with the CLI's code (the PNG and SVG equal the files
`dualctl simulate` / `dualctl montecarlo` write, byte for byte);
`analyse` is the CLI's Table II analysis of a costs table (its stats.json,
to the byte); `write_montecarlo` writes the CLI's Monte Carlo outputs."""

from __future__ import annotations

import json
import math
import os
import subprocess

import pytest

import dualctl

FAULT = "spike@4,magnitude=40"
RUN_KINDS = ("trajectory", "errors", "health")
MC_KINDS = ("boxplot", "means", "normality")
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cli_run(cli, short_file, tmp_path_factory):
    """`dualctl simulate` of UT-DUA with a spike, and the same run from Python."""
    out = tmp_path_factory.mktemp("sim") / "run"
    subprocess.run(
        [cli, "simulate", "--controller", "ut-dua", "--scenario", str(short_file),
         "--seed", "3", "--fault", FAULT, "--out", str(out)],
        check=True, capture_output=True,
    )
    run = dualctl.simulate("ut-dua", dualctl.Scenario.from_toml(short_file), seed=3, faults=[FAULT])
    return out, run


@pytest.fixture(scope="module")
def cli_mc(cli, short_file, tmp_path_factory):
    """A 20-trial `dualctl montecarlo`, and the same study from Python."""
    out = tmp_path_factory.mktemp("mc") / "mc"
    subprocess.run(
        [cli, "montecarlo", "--trials", "20", "--scenario", str(short_file),
         "--seed", "5", "--threads", "2", "--out", str(out)],
        check=True, capture_output=True,
    )
    scenario = dualctl.Scenario.from_toml(short_file).with_values({"simulation.seed": 5})
    mc = dualctl.montecarlo(scenario, trials=20, threads=2)
    return out, mc, scenario


@pytest.mark.parametrize("kind", RUN_KINDS)
def test_run_plot_is_the_cli_figure(cli_run, kind):
    out, run = cli_run
    fig = run.plot(kind)
    assert isinstance(fig, dualctl.Figure) and fig.kind == kind
    assert fig.png == (out / f"{kind}.png").read_bytes()
    assert fig.svg == (out / f"{kind}.svg").read_text()
    assert fig.png.startswith(PNG) and fig.svg.lstrip().startswith("<svg")
    w, h = fig.size
    assert int.from_bytes(fig.png[16:20], "big") == w and int.from_bytes(fig.png[20:24], "big") == h


def test_the_health_figure_is_among_simulates_outputs(cli_run):
    out, run = cli_run
    assert {"health.png", "health.svg"} <= set(os.listdir(out))
    svg = run.plot("health").svg
    for text in ("NIS against its gate", "trace P", "update status", "Wheel torques",
                 "Wheel speeds", "fault: spike"):
        assert text in svg, text


def test_a_run_and_a_study_show_themselves(cli_run, cli_mc):
    _, run = cli_run
    _, mc, _ = cli_mc
    assert run._repr_png_() == run.plot("trajectory").png == run.plot().png
    assert mc._repr_png_() == mc.plot("boxplot").png == mc.plot().png
    fig = run.plot("errors")
    assert fig._repr_png_() == fig.png
    assert "errors" in repr(fig)


@pytest.mark.parametrize("target", ["run", "mc", "analysis"])
def test_an_unknown_kind_names_it_and_the_kinds(cli_run, cli_mc, target):
    obj = {"run": cli_run[1], "mc": cli_mc[1],
           "analysis": dualctl.analyse(cli_mc[1].costs)}[target]
    allowed = RUN_KINDS if target == "run" else MC_KINDS
    with pytest.raises(dualctl.ConfigError) as e:
        obj.plot("histogram")
    msg = str(e.value)
    assert e.value.key == "kind" and "histogram" in msg and "\n" not in msg
    assert all(k in msg for k in allowed), msg


def test_figure_save_writes_atomically(cli_run, tmp_path):
    fig = cli_run[1].plot("health")
    assert fig.save(tmp_path / "h.png") == [str(tmp_path / "h.png")]
    assert (tmp_path / "h.png").read_bytes() == fig.png
    fig.save(str(tmp_path / "h.svg"))
    assert (tmp_path / "h.svg").read_text() == fig.svg
    written = fig.save(tmp_path / "both")
    assert written == [str(tmp_path / "both.svg"), str(tmp_path / "both.png")]
    assert (tmp_path / "both.png").read_bytes() == fig.png
    # Nothing but the files themselves (no temporary file left behind).
    assert sorted(os.listdir(tmp_path)) == ["both.png", "both.svg", "h.png", "h.svg"]
    with pytest.raises(OSError):
        fig.save(tmp_path / "no-such-folder" / "x.png")


@pytest.mark.parametrize("kind", MC_KINDS)
def test_montecarlo_plot_is_the_cli_figure(cli_mc, kind):
    out, mc, _ = cli_mc
    fig = mc.plot(kind)
    assert fig.png == (out / f"{kind}.png").read_bytes()
    assert fig.svg == (out / f"{kind}.svg").read_text()


def test_analyse_of_a_cli_costs_csv_is_its_stats_json(cli_mc):
    out, mc, scenario = cli_mc
    text = (out / "stats.json").read_text()
    a = dualctl.analyse(out / "costs.csv", scenario=scenario)
    assert a.to_json() == text
    assert a.to_dict() == json.loads(text) == mc.stats
    assert a.table == mc.table and a.trials == 20
    assert a.summary_csv == (out / "summary.csv").read_text()
    assert a.report == (out / "report.md").read_text()
    assert a.plot("means").png == (out / "means.png").read_bytes()
    # A str path, the DataFrame and the dict of columns give the same.
    assert dualctl.analyse(str(out / "costs.csv")).to_dict() == mc.stats
    assert dualctl.analyse(mc.to_pandas()).to_dict() == mc.stats
    assert dualctl.analyse(mc.costs).to_dict() == mc.stats
    # Row order does not matter (the CLI's is by trial and controller).
    df = mc.to_pandas().sample(frac=1.0, random_state=1)
    assert dualctl.analyse(df).to_json() == text


def test_write_montecarlo_writes_the_cli_outputs(cli_mc, tmp_path):
    out, mc, scenario = cli_mc
    mine = tmp_path / "new" / "mc"
    a = dualctl.write_montecarlo(mc.to_pandas(), mine, scenario=scenario)
    assert a.to_dict() == mc.stats
    files = ["stats.json", "summary.csv", "report.md"] + [
        f"{k}.{e}" for k in MC_KINDS for e in ("png", "svg")]
    assert sorted(os.listdir(mine)) == sorted(files)
    for f in files:
        assert (mine / f).read_bytes() == (out / f).read_bytes(), f


def _synthetic(trials: int = 6):
    """A tiny costs table: per trial, the eight controllers' costs (the
    NTNA of trial 0 diverged)."""
    labels = [dualctl.Controller(k).label for k in dualctl.KINDS]
    cols = {"trial": [], "controller": [], "cost": [], "diverged": []}
    for t in range(trials):
        for j, label in enumerate(labels):
            lost = t == 0 and label == "NTNA"
            cols["trial"].append(t)
            cols["controller"].append(label)
            cols["cost"].append(math.inf if lost else 0.01 * (j + 1) * (1 + 0.37 * ((t * 7 + j) % 5)))
            cols["diverged"].append(lost)
    return cols


def test_write_montecarlo_of_a_synthetic_table(tmp_path):
    """The MuJoCo command's output path without MuJoCo: a costs table
    written as that command writes it (extra columns, Python's csv) gives
    the CLI's outputs, and stats.json equals analyse of that costs.csv."""
    cols = _synthetic()
    path = tmp_path / "costs.csv"
    lines = ["trial,controller,cost,diverged,mujoco_seconds"]
    for i in range(len(cols["trial"])):
        lines.append(f"{cols['trial'][i]},{cols['controller'][i]},{cols['cost'][i]!r},"
                     f"{'true' if cols['diverged'][i] else 'false'},0.5")
    path.write_text("\n".join(lines) + "\n")
    a = dualctl.write_montecarlo(path, tmp_path)
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats == dualctl.analyse(cols).to_dict() == a.to_dict()
    assert (tmp_path / "stats.json").read_text() == a.to_json()
    ntna = next(c for c in stats["controllers"] if c["name"] == "NTNA")
    assert ntna["n_diverged"] == 1 and ntna["n"] == 6
    for f in ("summary.csv", "report.md", "boxplot.png", "means.svg", "normality.png"):
        assert (tmp_path / f).exists(), f


def _bad(costs, *words):
    with pytest.raises(ValueError) as e:
        dualctl.analyse(costs)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("costs: "), msg
    for w in words:
        assert w in msg, (w, msg)


def test_analyse_refuses_a_bad_table(tmp_path):
    cols = _synthetic()
    _bad({k: v for k, v in cols.items() if k != "cost"}, "'cost'")
    nan = dict(cols, cost=[math.nan] + cols["cost"][1:])
    _bad(nan, "cost = nan", "row 0")
    _bad(dict(cols, cost=["cheap"] + cols["cost"][1:]), "'cheap'", "'cost'")
    _bad(dict(cols, controller=["XT-DUA"] + cols["controller"][1:]), "'XT-DUA'", "UT-DUA")
    _bad(dict(cols, trial=[-1] + cols["trial"][1:]), "-1", "'trial'")
    _bad(dict(cols, diverged=["maybe"] + cols["diverged"][1:]), "'maybe'", "'diverged'")
    lost = dict(cols, diverged=[True] + cols["diverged"][1:])
    _bad(lost, "diverged = True", "inf")
    _bad({k: [] for k in cols}, "no rows")
    _bad(42, "int")
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    _bad(empty, "empty")
    pd = pytest.importorskip("pandas")
    _bad(pd.DataFrame({"trial": [0], "controller": ["UT-DUA"]}), "'cost'")
    _bad(pd.DataFrame(columns=["trial", "controller", "cost", "diverged"]), "no rows")
