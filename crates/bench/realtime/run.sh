#!/usr/bin/env bash
# A real-time loop through the C ABI (loop.c here): the controller thread at
# RATE Hz on absolute deadlines, the plant in another thread at 1 kHz, both
# pinned (controller core 1, plant core 0) and SCHED_FIFO when permitted,
# memory locked. Counts the deadlines missed (the torque published after
# the next release).
#
#   bash crates/bench/realtime/run.sh                  # UT-DUA and EKF-DUA at 200 Hz for 600 s each
#   SECONDS_AT_200=60 bash crates/bench/realtime/run.sh
#   RATES="1000 2000 5000 10000" SWEEP_SECONDS=30 bash crates/bench/realtime/run.sh   # then the sweep
#
# Builds the release static library (cargo) and loop.c (gcc -O2). The
# RESULT lines are JSON, one per run; outputs go to crates/bench/realtime/out/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
out="$here/out"
mkdir -p "$out"
cc="${CC:-gcc}"
(cd "$root" && cargo build --release -q -p dualctl-ffi)
"$cc" -std=c11 -O2 -Wall -Wextra -Werror -I"$root/include" "$here/loop.c" \
    "$target/release/libdualctl_ffi.a" -lm -lpthread -ldl -o "$out/loop"
echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg); kernel $(uname -r)"
status=0
for kind in ut-dua ekf-dua; do
    "$out/loop" "$kind" 200 "${SECONDS_AT_200:-600}" || status=$?
done
for rate in ${RATES:-}; do
    for kind in ut-dua ekf-dua; do
        "$out/loop" "$kind" "$rate" "${SWEEP_SECONDS:-30}" || true
    done
done
exit "$status"
