#!/usr/bin/env bash
# The filterpy peer of UT-DUA side by side with dualctl (see README.md here):
# exports a closed-loop trace from dualctl, times dualctl on it, then checks
# the peer against it step by step and times the peer, printing the ratio.
#
#   bash crates/bench/peer/run.sh            # 400 steps, ~6 s of timing per variant
#   STEPS=300 SECONDS_PER_VARIANT=10 bash crates/bench/peer/run.sh
#
# Honours CARGO_TARGET_DIR (default: the workspace's target/). The venv is
# crates/bench/peer/.venv, created on first use; outputs go to crates/bench/peer/out/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=common.sh
source "$here/common.sh"
seconds="${SECONDS_PER_VARIANT:-6}"

echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"

export_trace ut-dua "$seconds" dualctl-timing.json

if [ ! -x "$here/.venv/bin/python" ]; then
    echo "== creating the venv"
    python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/pip" install -q -r "$here/requirements.txt"

echo "== peer: check and timing"
"$here/.venv/bin/python" "$here/peer.py" "$out/trace-ut-dua.json" \
    --rust-timing "$out/dualctl-timing.json" --seconds "$seconds" | tee "$out/peer.txt"
