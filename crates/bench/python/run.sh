#!/usr/bin/env bash
# crates/bench/python: dualctl's Controller.step from Python against the Rust step,
# and the filterpy peer's UT-DUA loop against dualctl's, with the figures
# printed (see bench.py). Uses the repository's .venv (scripts/test.sh makes
# it) and the peer's exported trace (built with cargo bench, optimised).
#
#   bash crates/bench/python/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
py="$root/.venv/bin/python"
if [ ! -x "$py" ]; then
    python3 -m venv "$root/.venv"
fi
"$root/.venv/bin/pip" install -q -r "$root/crates/python/requirements-test.txt"
"$root/.venv/bin/pip" install -q "$root/crates/python"
mkdir -p "$here/out"
echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
(cd "$root" && cargo bench -q -p dualctl-bench --bench export_trace -- \
    --controller ut-dua --steps "${STEPS:-400}" --out "$here/out/trace-ut-dua.json" > /dev/null)
"$py" "$here/bench.py" --trace "$here/out/trace-ut-dua.json" "$@"
