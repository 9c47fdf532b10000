#!/usr/bin/env bash
# The single test command: the Rust tests, then the Python package's tests
# and its notebook, in a venv built from the project's own pinned files.
#
#   bash scripts/test.sh            # everything
#   SKIP_CARGO=1 bash scripts/test.sh   # only the Python side
#
# The venv is .venv at the repository root (gitignored), created on first
# use. The package is built once, as the abi3 wheel a Python user installs
# (`maturin build --release`, in the workspace's target/, release profile,
# so a second run only relinks); the tests run against that wheel installed
# into .venv, and the README's Python quick-start runs in a fresh venv from
# the same wheel.
#
# What it downloads from PyPI (from pip's cache after the first run): into
# .venv the pinned crates/python/requirements-test.txt, about 1 GB installed
# (ray 240 MB, scipy 113 MB with filterpy, pandas 85 MB, mujoco 60 MB,
# numpy 45 MB, matplotlib 35 MB, mypy, pytest, maturin, nbclient, ipykernel); into
# the quick-start's throwaway venv only numpy (the core install).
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
# `python -m pip`, not .venv/bin/pip: a venv copied from another checkout
# keeps that checkout's path in its scripts' #! lines, and its pip would
# install there.
.venv/bin/python -m pip install -q -r crates/python/requirements-test.txt
# The wheel (issue 27): built once, installed over any earlier build of the
# same version (its dependencies are the pinned ones above).
wheels="${CARGO_TARGET_DIR:-$PWD/target}/wheels"
rm -f "$wheels"/dualctl-*.whl
.venv/bin/maturin build --release --quiet -m crates/python/Cargo.toml --out "$wheels"
wheel="$(echo "$wheels"/dualctl-*-cp39-abi3-*.whl)"
[ -f "$wheel" ] || { echo "no abi3 wheel in $wheels" >&2; exit 1; }
.venv/bin/python -m pip install -q --force-reinstall --no-deps "$wheel"
.venv/bin/python -m pytest -q crates/python/tests
# Issue 28: the stubs (_dualctl.pyi, the API contract) and the package's .py
# modules match the installed runtime, name for name and signature for
# signature (mypy's stubtest; its settings in crates/python/pyproject.toml).
.venv/bin/python -m mypy.stubtest dualctl --mypy-config-file crates/python/pyproject.toml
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
# Issue 27: the README's Python quick-start (between its quickstart:python
# markers) as pasted: its shell lines, then its Python as quickstart.py, in a
# fresh venv in a temp folder outside the repository, from the wheel above
# (no second build); the core install has no pandas, and to_pandas() says
# which extra to install. Adds about 8 s (a venv, numpy: 17 MB from PyPI
# or pip's cache, the quick-start itself 1 s).
QS="$(mktemp -d)"
trap 'rm -rf "$MJ_OUT" "$QS"' EXIT
awk '/<!-- quickstart:python -->/{f=1; next} /<!-- \/quickstart:python -->/{f=0} f' README.md > "$QS/block.md"
sed -n '/^```sh$/,/^```$/{/^```/d;p}' "$QS/block.md" > "$QS/quickstart.sh"
sed -n '/^```python$/,/^```$/{/^```/d;p}' "$QS/block.md" > "$QS/quickstart.py"
grep -q 'pip install dualctl-\*.whl' "$QS/quickstart.sh" && grep -q 'import dualctl' "$QS/quickstart.py" || {
    echo "README.md: no Python quick-start (sh and python blocks) between the quickstart:python markers" >&2
    exit 1
}
cp "$wheel" "$QS/"
if ! (cd "$QS" && env -u VIRTUAL_ENV -u PYTHONPATH bash -e quickstart.sh > out.log 2>&1); then
    cat "$QS/out.log" >&2
    echo "README.md: the Python quick-start failed in a fresh venv ($QS)" >&2
    exit 1
fi
grep -q '^Table II' "$QS/out.log" && grep -q '^own loop: pose' "$QS/out.log" || {
    cat "$QS/out.log" >&2
    echo "README.md: the Python quick-start did not print its results" >&2
    exit 1
}
(cd "$QS" && venv/bin/python - <<'PY')
import importlib.metadata as md
import dualctl

installed = {d.metadata["Name"].lower() for d in md.distributions()}
heavy = installed & {"pandas", "mujoco", "matplotlib", "ray", "tqdm", "scipy"}
assert not heavy, f"the core install pulled in {sorted(heavy)}"
run = dualctl.simulate("ntna", dualctl.Scenario.default().with_values({"trajectory.duration": 1.0}))
try:
    run.to_pandas()
except ImportError as e:
    assert "pip install 'dualctl[pandas]'" in str(e), e
else:
    raise AssertionError("to_pandas() without pandas did not raise ImportError")
PY
echo "README.md: the Python quick-start ran in a fresh venv from $(basename "$wheel")"
# The tour notebook runs top to bottom (it cannot rot), and shows figures.
.venv/bin/python - <<'PY'
import nbformat
from nbclient import NotebookClient

nb = nbformat.read("examples/python/tour.ipynb", as_version=4)
NotebookClient(nb, timeout=600, kernel_name="python3",
               resources={"metadata": {"path": "examples/python"}}).execute()
# Issue 28: it shows the CLI's figures, drawn by plot() (at least three PNGs).
pngs = sum("image/png" in o.get("data", {}) for c in nb.cells if c.cell_type == "code" for o in c.outputs)
assert pngs >= 3, f"examples/python/tour.ipynb: {pngs} image/png outputs, expected at least 3"
print(f"examples/python/tour.ipynb: executed, {pngs} figures")
PY
