#!/usr/bin/env bash
# The C++17/Eigen peer of UT-DUA and EKF-DUA side by side with dualctl (see
# README.md here): exports a closed-loop trace of each scheme from dualctl and
# times dualctl on it (crates/bench/benches/export_trace.rs, the same export
# as the filterpy peer), builds peer.cpp with -O3 -march=native, then the
# peer checks itself against dualctl step by step (tolerance 1e-9, as the
# filterpy peer) and times itself on the same trace. The last line is
#   RESULT {"ut_dua": {"peer_us": …, "ours_us": …, "speedup": …}, "ekf_dua": {…}}
# (speedup = peer time / our time, estimator + law per step).
#
#   bash crates/bench/peer-cpp/run.sh            # 400 steps, ~4 s of timing per side
#   STEPS=300 SECONDS_PER_SIDE=10 bash crates/bench/peer-cpp/run.sh
#   ROOFLINE=1 bash crates/bench/peer-cpp/run.sh   # also the throughput of throughput.cpp
#
# Needs g++ (C++17) and Eigen 3 (Debian's libeigen3-dev, installed here with
# apt-get when /usr/include/eigen3 is missing and we may). Honours
# CARGO_TARGET_DIR and CXX. Outputs go to crates/bench/peer-cpp/out/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../peer/common.sh
source "$here/../peer/common.sh"
seconds="${SECONDS_PER_SIDE:-4}"
cxx="${CXX:-g++}"

if [ ! -f /usr/include/eigen3/Eigen/Dense ]; then
    echo "== installing libeigen3-dev"
    if [ "$(id -u)" = 0 ]; then
        apt-get install -y libeigen3-dev >/dev/null || { apt-get update >/dev/null && apt-get install -y libeigen3-dev >/dev/null; }
    else
        sudo apt-get install -y libeigen3-dev >/dev/null
    fi
fi
eigen_version="$(dpkg-query -W -f='${Version}' libeigen3-dev 2>/dev/null || echo unknown)"

echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== building the peer: $cxx -std=c++17 -O3 -march=native -DNDEBUG (Eigen $eigen_version)"
"$cxx" -std=c++17 -O3 -march=native -DNDEBUG -I/usr/include/eigen3 \
    -o "$out/peer" "$here/peer.cpp"

for scheme in ut-dua ekf-dua; do
    # export_trace splits --time between estimator + law (the peer's scope)
    # and full steps.
    export_trace "$scheme" "$(awk "BEGIN { print 2 * $seconds }")" "dualctl-timing-$scheme.json"
done

# ROOFLINE=1: also this machine's floating-point throughput (throughput.cpp,
# docs/perf/roofline.md).
if [ "${ROOFLINE:-0}" = 1 ]; then
    echo "== throughput"
    "$cxx" -std=c++17 -O2 -march=native -I/usr/include/eigen3 -o "$out/throughput" "$here/throughput.cpp"
    "$out/throughput"
fi

echo "== peer: check and timing"
"$out/peer" --ut "$out/trace-ut-dua.json" --ut-timing "$out/dualctl-timing-ut-dua.json" \
    --ekf "$out/trace-ekf-dua.json" --ekf-timing "$out/dualctl-timing-ekf-dua.json" \
    --seconds "$seconds" | tee "$out/peer.txt"
