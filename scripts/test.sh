#!/usr/bin/env bash
# The single test command: the Rust tests, then the Python package's tests
# and its notebook, in a venv built from the project's own pinned files.
#
#   bash scripts/test.sh            # everything
#   SKIP_CARGO=1 bash scripts/test.sh   # only the Python side
#
# The venv is .venv at the repository root (gitignored), created on first
# use; `pip install ./crates/python` builds the extension with maturin in
# the workspace's target/ (release profile), so a second run only relinks.
set -euo pipefail
cd "$(dirname "$0")/.."
# dualctl-python has no Rust tests (pytest tests it below, through the
# wheel); excluding it keeps pyo3 out of the test build (95 s cold).
if [ -z "${SKIP_CARGO:-}" ]; then
    cargo test --workspace --exclude dualctl-python
fi
# The CLI binary the identity tests compare against (built by cargo test).
cargo build -q -p dualctl
export DUALCTL_BIN="$PWD/target/debug/dualctl"
# The Slurm example (examples/slurm) with a stand-in sbatch: shards + merge
# equal an unsharded run.
bash examples/slurm/dry-run.sh "$DUALCTL_BIN"
if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/pip install -q -r crates/python/requirements-test.txt
.venv/bin/pip install -q ./crates/python
.venv/bin/python -m pytest -q crates/python/tests
# Issue 16: the MuJoCo commands from the command line, a few simulated
# seconds each (MuJoCo comes with the package; ~10 s in all).
MJ_OUT="$(mktemp -d)"
trap 'rm -rf "$MJ_OUT"' EXIT
printf '[experiment]\nduration = 2.0\nreset_time = 1.0\n' > "$MJ_OUT/short.toml"
.venv/bin/python -m dualctl.mujoco experiment all --scenario "$MJ_OUT/short.toml" --out "$MJ_OUT/exp" > /dev/null
.venv/bin/python -m dualctl.mujoco montecarlo --trials 2 --duration 2 --threads 1 --out "$MJ_OUT/mc" > /dev/null
for f in examples/scenarios/mujoco-slip.toml examples/scenarios/mujoco-bump.toml; do
    cat "$f" "$MJ_OUT/short.toml" > "$MJ_OUT/s.toml"
    .venv/bin/python -m dualctl.mujoco experiment line-reset --scenario "$MJ_OUT/s.toml" --out "$MJ_OUT/$(basename "$f" .toml)" > /dev/null
done
echo "dualctl.mujoco: short runs of experiment, montecarlo, slip and bump passed"
# The tour notebook runs top to bottom (it cannot rot).
.venv/bin/python - <<'PY'
import nbformat
from nbclient import NotebookClient

nb = nbformat.read("examples/python/tour.ipynb", as_version=4)
NotebookClient(nb, timeout=600, kernel_name="python3",
               resources={"metadata": {"path": "examples/python"}}).execute()
print("examples/python/tour.ipynb: executed")
PY
