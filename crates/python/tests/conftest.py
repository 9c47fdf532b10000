"""Shared fixtures: the repository, the CLI binary built from this tree, and
short scenarios (the tests compare values, not the paper's horizon)."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

import dualctl

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def cli() -> str:
    """The `dualctl` binary of this tree (DUALCTL_BIN, or built with cargo)."""
    env = os.environ.get("DUALCTL_BIN")
    if env:
        return env
    subprocess.run(
        ["cargo", "build", "-q", "-p", "dualctl"], cwd=REPO, check=True
    )
    return str(REPO / "target" / "debug" / "dualctl")


SHORT_TOML = """
[trajectory]
duration = 8.0

[simulation]
initial_error = [0.05, -0.03, 0.1]
"""


@pytest.fixture(scope="session")
def short_file(tmp_path_factory) -> pathlib.Path:
    p = tmp_path_factory.mktemp("scenario") / "short.toml"
    p.write_text(SHORT_TOML)
    return p


@pytest.fixture(scope="session")
def short(short_file) -> dualctl.Scenario:
    return dualctl.Scenario.from_toml(short_file)
