"""Issue 25 #2: a long run in bounded memory. `simulate` streams to a file
(`out=`, the CLI's timeseries.csv byte for byte), decimates (`every=`) or
keeps a summary (`keep="summary"`), and refuses up front a kept time series
that would not fit in the memory available."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import dualctl


def _python(code: str) -> str:
    """Runs `code` in a fresh interpreter (its own peak RSS and limits)."""
    r = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, check=True,
    )
    return r.stdout


@pytest.mark.parametrize("kind", ["ut-dua", "ntna"])
def test_out_is_the_clis_timeseries_byte_for_byte(kind, cli, short, short_file, tmp_path):
    cli_out = tmp_path / "cli"
    subprocess.run(
        [cli, "simulate", "--controller", kind, "--scenario", str(short_file),
         "--seed", "3", "--fault", "spike@2,magnitude=40", "--out", str(cli_out)],
        check=True, capture_output=True,
    )
    path = tmp_path / "py" / "run.csv"
    path.parent.mkdir()
    run = dualctl.simulate(kind, short, seed=3, faults=["spike@2,magnitude=40"], out=path)
    assert path.read_bytes() == (cli_out / "timeseries.csv").read_bytes()
    # Atomic: only the file itself, no temporary beside it.
    assert os.listdir(path.parent) == ["run.csv"]
    # With out= and no every=, nothing of the series is kept in memory.
    assert run.timeseries is None and run.out == str(path)
    meta = json.loads((cli_out / "run.json").read_text())
    assert meta["steps"] == run.instants == run.k_end + 1
    assert meta["max_torque"] == run.max_torque
    assert meta["counters"] == run.counters
    cost = meta["cost"]
    assert (cost is None and math.isinf(run.cost)) or cost == run.cost
    with pytest.raises(ValueError, match="kept no time series.*read_csv"):
        run.to_pandas()


def test_every_keeps_every_nth_step_of_the_full_series(short, tmp_path):
    full = dualctl.simulate("ut-dua", short, seed=1)
    for n in (1, 7, 10_000):
        dec = dualctl.simulate("ut-dua", short, seed=1, every=n)
        assert list(dec.timeseries) == list(dualctl.TIMESERIES_COLUMNS)
        for name, col in full.timeseries.items():
            got = dec.timeseries[name]
            assert got.dtype == col.dtype, name
            np.testing.assert_array_equal(got, col[::n], err_msg=name)
        assert (dec.cost, dec.instants, dec.counters) == (full.cost, full.instants, full.counters)
    # out= and every= together: the whole series in the file, every 5th in memory.
    path = tmp_path / "ts.csv"
    both = dualctl.simulate("ut-dua", short, seed=1, out=path, every=5)
    np.testing.assert_array_equal(both.timeseries["t"], full.timeseries["t"][::5])
    assert len(path.read_text().splitlines()) == full.instants + 1


def test_summary_keeps_the_cost_divergence_and_counters(short):
    full = dualctl.simulate("ekf-dua", short, seed=2, faults=["nan@1,duration=0.5"])
    s = dualctl.simulate("ekf-dua", short, seed=2, faults=["nan@1,duration=0.5"], keep="summary")
    assert s.timeseries is None and s.out is None
    for a in ("cost", "partial_cost", "diverged", "diverged_at", "max_pose_error",
              "max_torque", "k_end", "instants", "counters"):
        assert getattr(s, a) == getattr(full, a), a
    assert s.counters["bad_measurement"] == full.timeseries["counters.bad_measurement"][-1] > 0
    with pytest.raises(ValueError, match='keep="summary"'):
        s.to_pandas()


def test_bad_keep_every_and_out_are_refused(short, tmp_path):
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.simulate("ntna", short, keep="some")
    assert (e.value.key, e.value.value) == ("keep", '"some"') and '"summary"' in e.value.allowed
    for bad in (0, -3, 1.5, True, "2", float("nan"), 2**64, 2**200):
        with pytest.raises(dualctl.ConfigError) as e:
            dualctl.simulate("ntna", short, every=bad)
        assert e.value.key == "every" and "[1, 18446744073709551615]" in e.value.allowed, bad
    for bad in ("", ".", "..", "/"):
        with pytest.raises(dualctl.ConfigError) as e:
            dualctl.simulate("ntna", short, out=bad)
        assert e.value.key == "out", bad
    assert dualctl.simulate("ntna", short, every=np.int64(3)).timeseries["t"][1] == 3 * short.period
    with pytest.raises(dualctl.ConfigError, match='every = 2: must be left out with keep="summary"'):
        dualctl.simulate("ntna", short, every=2, keep="summary")
    # An existing file is kept unless force=True; a folder or a device is never the file.
    f = tmp_path / "mine.csv"
    f.write_text("mine\n")
    with pytest.raises(FileExistsError, match="force=True"):
        dualctl.simulate("ntna", short, out=f)
    assert f.read_text() == "mine\n"
    dualctl.simulate("ntna", short, out=f, force=True)
    assert f.read_text().startswith("t,x,y,phi,")
    with pytest.raises(IsADirectoryError, match="is a folder"):
        dualctl.simulate("ntna", short, out=tmp_path)
    with pytest.raises(ValueError, match="not a regular file"):
        dualctl.simulate("ntna", short, out="/dev/null", force=True)
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")
    with pytest.raises(OSError, match="nope"):
        dualctl.simulate("ntna", short, out=tmp_path / "nope" / "ts.csv")
    assert sorted(os.listdir(tmp_path)) == ["mine.csv"]


def test_a_kept_series_that_would_not_fit_is_refused_before_the_run(tmp_path):
    # 10^7 steps kept in memory (about 4.7 GB) under an address-space limit
    # of the interpreter's size + 512 MB: refused up front, naming the
    # numbers, with nothing written; a summary of a short run still runs.
    out = _python(f"""
        import resource, dualctl
        size = int(open("/proc/self/status").read().split("VmSize:")[1].split()[0]) * 1024
        resource.setrlimit(resource.RLIMIT_AS, (size + 512 * 2**20, resource.RLIM_INFINITY))
        sc = dualctl.Scenario.default().with_values(
            {{"controller.period": 0.001, "trajectory.duration": 10000.0}})
        try:
            dualctl.simulate("ut-dua", sc, out={str(tmp_path / "ts.csv")!r}, keep="all")
        except dualctl.ConfigError as e:
            print("REFUSED", e.key, e.value, "|", e)
        short = dualctl.Scenario.default().with_values({{"trajectory.duration": 1.0}})
        print("SUMMARY", dualctl.simulate("ut-dua", short, keep="summary").k_end)
    """)
    refused = next(l for l in out.splitlines() if l.startswith("REFUSED"))
    assert refused.startswith("REFUSED every 1 | every = 1: must be large enough"), refused
    assert "10000001 of the run's 10000001 steps" in refused
    assert re.search(r"about 4\.\d GB, but only \d+(\.\d)? MB are available", refused), refused
    m = re.search(r"every >= (\d+) fits", refused)
    assert m and 5 <= int(m.group(1)) <= 20, refused
    assert "out=" in refused and 'keep="summary"' in refused
    assert "SUMMARY 20" in out
    assert os.listdir(tmp_path) == []


def test_a_long_run_with_out_stays_in_bounded_memory(tmp_path):
    # 10^6 steps streamed to a file: the peak RSS grows by well under the
    # ~440 MB the series takes in memory (995 MB before issue 25 #2).
    path = tmp_path / "long.csv"
    out = _python(f"""
        import resource, dualctl, numpy
        sc = dualctl.Scenario.default().with_values(
            {{"controller.period": 0.001, "trajectory.duration": 1000.0}})
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        r = dualctl.simulate("ut-dua", sc, out={str(path)!r})
        after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(r.k_end, (after - before) * 1024)
    """)
    steps, growth = map(int, out.split())
    assert steps == 1_000_000
    assert growth < 32 * 2**20, f"RSS grew by {growth / 1e6:.1f} MB"
    assert path.stat().st_size > 200 * steps


def test_a_kept_series_costs_its_columns_not_more(tmp_path):
    # 2 * 10^5 steps kept in memory: the arrays hold 8 bytes a number (no
    # per-step objects), and the peak RSS grows by little more than them.
    out = _python("""
        import resource, dualctl, numpy
        sc = dualctl.Scenario.default().with_values(
            {"controller.period": 0.001, "trajectory.duration": 200.0})
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        r = dualctl.simulate("ut-dua", sc)
        after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        nbytes = sum(a.nbytes for a in r.timeseries.values())
        print(len(r.timeseries["t"]), nbytes, (after - before) * 1024)
    """)
    rows, nbytes, growth = map(int, out.split())
    assert rows == 200_001
    assert nbytes / rows < 50 * 8 + 4 * 16
    assert growth / rows < 600, f"{growth / rows:.0f} B a step"


def test_ctrl_c_stops_a_long_simulate_and_leaves_no_file(tmp_path):
    # A real SIGINT half a second into a 2*10^6-step run (about 20 s):
    # KeyboardInterrupt at the next step, and no file, no temporary file.
    # (Before, the run went on to its end and wrote the file, then raised.)
    import signal
    import threading

    s = dualctl.Scenario.default().with_values(
        {"controller.period": 0.001, "trajectory.duration": 2000.0}
    )
    out = tmp_path / "ts.csv"
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        dualctl.simulate("ntna", s, out=out)
    timer.join()
    assert os.listdir(tmp_path) == []
