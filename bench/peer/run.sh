#!/usr/bin/env bash
# The filterpy peer of UT-DUA side by side with dualctl (see README.md here):
# exports a closed-loop trace from dualctl, times dualctl on it, then checks
# the peer against it step by step and times the peer, printing the ratio.
#
#   bash bench/peer/run.sh            # 400 steps, ~6 s of timing per variant
#   STEPS=300 SECONDS_PER_VARIANT=10 bash bench/peer/run.sh
#
# Honours CARGO_TARGET_DIR (default: the workspace's target/). The venv is
# bench/peer/.venv, created on first use; outputs go to bench/peer/out/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
steps="${STEPS:-400}"
seconds="${SECONDS_PER_VARIANT:-6}"
out="$here/out"
mkdir -p "$out"

echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"

echo "== dualctl: exporting $steps steps of UT-DUA and timing dualctl on them"
# export_trace is a harness-less bench target of dualctl-bench (built in the
# bench profile, i.e. optimised; `cargo test` does not build it).
(cd "$root" && cargo bench -q -p dualctl-bench --bench export_trace -- \
    --controller ut-dua --steps "$steps" --out "$out/trace-ut-dua.json" --time "$seconds") \
    | tee "$out/dualctl-timing.json"

if [ ! -x "$here/.venv/bin/python" ]; then
    echo "== creating the venv"
    python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/pip" install -q -r "$here/requirements.txt"

echo "== peer: check and timing"
"$here/.venv/bin/python" "$here/peer.py" "$out/trace-ut-dua.json" \
    --rust-timing "$out/dualctl-timing.json" --seconds "$seconds" | tee "$out/peer.txt"
