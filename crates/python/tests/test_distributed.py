"""dualctl.distributed on a local Ray cluster (127.0.0.1, 2 CPUs): the Monte
Carlo in chunks equals the CLI's run byte for byte, also when a worker
process is killed mid-chunk (Ray retries it) and when the driver is killed
and the run resumed. The cluster is shut down whatever happens."""

from __future__ import annotations

import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import pytest

import dualctl

ray = pytest.importorskip("ray")
from dualctl import distributed  # noqa: E402

FILES = ["costs.csv", "stats.json", "summary.csv", "montecarlo.json", "report.md"]


@pytest.fixture(scope="module")
def cluster():
    """A local Ray on 127.0.0.1 with 2 CPUs; yields its GCS address."""
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        _node_ip_address="127.0.0.1",
        log_to_driver=False,
    )
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


def _cli_run(cli, out, trials, seed):
    subprocess.run(
        [cli, "montecarlo", "--trials", str(trials), "--seed", str(seed), "--out", str(out)],
        check=True,
        capture_output=True,
    )


def _assert_same(a: pathlib.Path, b: pathlib.Path):
    for f in FILES:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f"{f} differs"


def _journal_trials(path: pathlib.Path) -> int:
    if not path.exists():
        return 0
    lines = [l for l in path.read_text().splitlines()[1:] if l.count(",") == 12]
    return len(lines) // 8


def test_chunks_equal_the_cli(cli, cluster, tmp_path):
    _cli_run(cli, tmp_path / "cli", 60, 3)
    r = distributed.montecarlo(None, trials=60, seed=3, chunk=10, out=tmp_path / "ray")
    _assert_same(tmp_path / "cli", tmp_path / "ray")
    assert r.trials == 60
    assert r.stats == json.loads((tmp_path / "cli" / "stats.json").read_text())
    assert r.table == dualctl.montecarlo(trials=60, seed=3).table
    assert not (tmp_path / "ray" / "costs.partial.csv").exists()


def _descendants_running(title: str) -> list:
    """Pids of this process's descendants whose title starts with `title`."""
    me = os.getpid()
    found = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            cmd = pathlib.Path(f"/proc/{d}/cmdline").read_bytes().split(b"\0")[0].decode()
        except OSError:
            continue
        if not cmd.startswith(title):
            continue
        pid = int(d)
        while pid > 1:
            try:
                stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
            except OSError:
                break
            pid = int(stat.rsplit(")", 1)[1].split()[1])
            if pid == me:
                found.append(int(d))
                break
    return found


def test_a_killed_worker_is_retried_and_the_result_is_identical(cli, cluster, tmp_path):
    _cli_run(cli, tmp_path / "cli", 60, 4)
    result = {}

    def drive():
        try:
            result["r"] = distributed.montecarlo(
                None, trials=60, seed=4, chunk=10, out=tmp_path / "ray", max_retries=3
            )
        except BaseException as e:  # reported below
            result["e"] = e

    t = threading.Thread(target=drive)
    t.start()
    killed = []
    deadline = time.monotonic() + 120
    try:
        while t.is_alive() and not killed and time.monotonic() < deadline:
            for pid in _descendants_running("ray::_run_chunk"):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                break
            time.sleep(0.002)
    finally:
        t.join(300)
    assert "e" not in result, result.get("e")
    assert killed, "no running chunk task was seen to kill"
    _assert_same(tmp_path / "cli", tmp_path / "ray")


def test_a_killed_driver_resumes_to_the_same_files(cli, cluster, tmp_path):
    trials = 200
    _cli_run(cli, tmp_path / "cli", trials, 5)
    out = tmp_path / "ray"
    journal = out / "costs.partial.csv"
    driver = subprocess.Popen(
        [sys.executable, "-m", "dualctl.distributed", "montecarlo", "--trials", str(trials),
         "--seed", "5", "--chunk", "10", "--out", str(out), "--address", cluster, "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 120
        while _journal_trials(journal) < 20 and driver.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        driver.send_signal(signal.SIGKILL)
    finally:
        driver.kill()
        _, err = driver.communicate(timeout=60)
    assert driver.returncode == -signal.SIGKILL, err.decode()
    before = _journal_trials(journal)
    assert not (out / "costs.csv").exists(), "the driver finished before it was killed"
    assert 10 <= before < trials
    r = distributed.montecarlo(None, trials=trials, seed=5, chunk=10, out=out, resume=True)
    _assert_same(tmp_path / "cli", out)
    assert r.trials == trials


STUDY = """trials = 12
seed = 2
[[factor]]
key = "trajectory.v0"
levels = [0.0, 0.5]
[[factor]]
key = "trajectory.duration"
levels = [10.0]
"""


def test_study_equals_the_cli(cli, cluster, tmp_path):
    f = tmp_path / "st.toml"
    f.write_text(STUDY)
    subprocess.run([cli, "study", str(f), "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    r = distributed.study(f, tmp_path / "ray", chunk=5)
    for name in ["study.json", "study.csv", "pairs.csv", "claims.csv", "report.md"]:
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "ray" / name).read_bytes(), name
    for p in ["000", "001"]:
        _assert_same(tmp_path / "cli" / "points" / p, tmp_path / "ray" / "points" / p)
    assert len(r.points) == 2
    assert r.text == dualctl.study(f, tmp_path / "py").text


def test_bad_arguments_name_the_value(tmp_path):
    with pytest.raises(ValueError, match="chunk = 0"):
        distributed.montecarlo(None, trials=4, chunk=0, out=tmp_path / "x")
    with pytest.raises(ValueError, match="resume=True needs out="):
        distributed.montecarlo(None, trials=4, resume=True)
    with pytest.raises(dualctl.ConfigError, match="montecarlo.trials"):
        distributed.montecarlo(None, trials=0, out=tmp_path / "y")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
