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
# The tour notebook runs top to bottom (it cannot rot).
.venv/bin/python - <<'PY'
import nbformat
from nbclient import NotebookClient

nb = nbformat.read("examples/python/tour.ipynb", as_version=4)
NotebookClient(nb, timeout=600, kernel_name="python3",
               resources={"metadata": {"path": "examples/python"}}).execute()
print("examples/python/tour.ipynb: executed")
PY
