"""dualctl.calibrate equals dualctl calibrate (issue 30): the toy file of
examples/ gives the CLI's files byte for byte, and bad input is refused."""

from __future__ import annotations

import json
import pathlib
import subprocess

import pytest

import dualctl

REPO = pathlib.Path(__file__).resolve().parents[3]
TOY = REPO / "examples" / "calibrations" / "toy.toml"


def test_the_toy_calibration_equals_the_cli(cli, tmp_path):
    r = dualctl.calibrate(TOY, tmp_path / "py", threads=2)
    subprocess.run(
        [cli, "calibrate", str(TOY), "--threads", "1", "--out", str(tmp_path / "cli")],
        check=True,
        capture_output=True,
    )
    for f in ["evaluations.csv", "calibrated.toml", "fit.json", "report.md"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    fit = json.loads((tmp_path / "py" / "fit.json").read_text())
    assert r["fitted"] == fit["fitted"] and r["keys"] == ["trajectory.v0"]
    assert r["report"] == (tmp_path / "py" / "report.md").read_text()
    assert pathlib.Path(r["out"]) == tmp_path / "py"
    lo, hi = fit["bounds"][0]
    assert lo <= r["fitted"][0] <= hi
    # The fitted scenario is a scenario file.
    sc = dualctl.Scenario.from_toml(tmp_path / "py" / "calibrated.toml")
    assert sc.to_dict()["trajectory"]["v0"] == r["fitted"][0]
    # Table II rows: the paper's eight, the paper's value beside ours.
    assert [row["controller"] for row in r["table_ii"]][:2] == ["EKF-HCE", "EKF-CAU"]
    assert r["table_ii"][6]["paper"][0] == 6.36


def test_bad_input_is_refused_before_anything_is_written(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(TOY.read_text().replace("confirm_seed = 1", "confirm_seed = 0").replace(
        '"toy-scenario.toml"', json.dumps(str(TOY.parent / "toy-scenario.toml"))
    ))
    with pytest.raises(dualctl.ConfigError, match="confirm_seed"):
        dualctl.calibrate(bad, tmp_path / "x")
    with pytest.raises(ValueError, match="resume and force"):
        dualctl.calibrate(TOY, tmp_path / "x", resume=True, force=True)
    with pytest.raises(dualctl.ConfigError, match="threads"):
        dualctl.calibrate(TOY, tmp_path / "x", threads=0)
    assert not (tmp_path / "x").exists()
