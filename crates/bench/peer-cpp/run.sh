#!/usr/bin/env bash
# The C++/Eigen peer of UT-DUA and EKF-DUA side by side with dualctl (see
# README.md here): exports a closed-loop trace of each scheme from dualctl
# (crates/bench/benches/export_trace.rs, the same export as the filterpy
# peer), builds peer.cpp with -O3 -march=native, then the peer checks itself
# against dualctl step by step (tolerance 1e-9, as the filterpy peer).
#
# The timing is interleaved: ROUNDS rounds (default 7), each timing dualctl
# on the trace (export_trace --time) and then the peer on it, for
# SECONDS_PER_SIDE / ROUNDS seconds per scheme and side. A machine whose speed
# drifts (a shared host) then slows both sides of a round alike, and the
# speedup reported is the median over rounds of the round's ratio. The last
# line is
#   RESULT {"ut_dua": {"peer_us": …, "ours_us": …, "speedup": …, "rounds": …}, "ekf_dua": {…}}
# (speedup = peer time / our time, estimator + law per step; peer_us and
# ours_us the medians over rounds of each side's per-round median, and
# ours_full_us the same of dualctl's full controller step).
#
#   bash crates/bench/peer-cpp/run.sh            # 400 steps, 7 rounds, ~4 s of timing per side
#   STEPS=300 SECONDS_PER_SIDE=10 ROUNDS=11 bash crates/bench/peer-cpp/run.sh
#   ROOFLINE=1 bash crates/bench/peer-cpp/run.sh   # also the throughput of throughput.cpp
#
# Needs g++ (C++17) and Eigen 3 (Debian's libeigen3-dev, installed here with
# apt-get when /usr/include/eigen3 is missing and we may). Honours
# CARGO_TARGET_DIR and CXX. Outputs go to crates/bench/peer-cpp/out/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# shellcheck source=../peer/common.sh
source "$here/../peer/common.sh"
seconds="${SECONDS_PER_SIDE-4}"
rounds="${ROUNDS-7}"
case "$rounds" in
    '' | *[!0-9]*) echo "ROUNDS='$rounds': a whole number from 1 to 9999" >&2; exit 2 ;;
esac
if ! awk -v s="$seconds" 'BEGIN { exit !(s ~ /^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$/ && s + 0 > 0 && s + 0 <= 3600) }'; then
    echo "SECONDS_PER_SIDE='$seconds': a number of seconds in (0, 3600]" >&2
    exit 2
fi
if [ "${#rounds}" -gt 4 ] || [ "$((10#$rounds))" -lt 1 ]; then
    echo "ROUNDS='$rounds': a whole number from 1 to 9999" >&2
    exit 2
fi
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

# The traces (and a first timing, discarded: it warms the build and caches).
for scheme in ut-dua ekf-dua; do
    export_trace "$scheme" 0.2 "dualctl-timing-$scheme.json"
done

# ROOFLINE=1: also this machine's floating-point throughput (throughput.cpp,
# docs/perf/roofline.md).
if [ "${ROOFLINE:-0}" = 1 ]; then
    echo "== throughput"
    "$cxx" -std=c++17 -O2 -march=native -I/usr/include/eigen3 -o "$out/throughput" "$here/throughput.cpp"
    "$out/throughput"
fi

per_round="$(awk "BEGIN { print $seconds / $rounds }")"
echo "== timing: $rounds rounds of dualctl then the peer, ${per_round} s per scheme and side each"
: > "$out/rounds.txt"
for round in $(seq 1 "$rounds"); do
    for scheme in ut-dua ekf-dua; do
        (cd "$root" && cargo bench -q -p dualctl-bench --bench export_trace -- \
            --controller "$scheme" --steps "$steps" --time "$(awk "BEGIN { print 2 * $per_round }")") \
            > "$out/dualctl-timing-$scheme.json"
    done
    # The first round prints the peer's check in full; every round its timing.
    if ! "$out/peer" --ut "$out/trace-ut-dua.json" --ut-timing "$out/dualctl-timing-ut-dua.json" \
        --ekf "$out/trace-ekf-dua.json" --ekf-timing "$out/dualctl-timing-ekf-dua.json" \
        --seconds "$per_round" > "$out/peer-round.txt"; then
        cat "$out/peer-round.txt"
        echo "round $round: the peer failed" >&2
        exit 1
    fi
    if [ "$round" = 1 ]; then
        grep -v '^RESULT' "$out/peer-round.txt"
    fi
    grep -q '^check: PASS' "$out/peer-round.txt" || { echo "round $round: the peer's check failed" >&2; exit 1; }
    # The round's line: the peer's RESULT with dualctl's full step added.
    python3 - "$out/peer-round.txt" "$out/dualctl-timing-ut-dua.json" "$out/dualctl-timing-ekf-dua.json" "$round" \
        <<'PY' | tee -a "$out/rounds.txt"
import json, sys
text = open(sys.argv[1], encoding="utf-8").read()
r = json.loads(text.split("RESULT ", 1)[1])
for scheme, path in (("ut_dua", sys.argv[2]), ("ekf_dua", sys.argv[3])):
    r[scheme]["ours_full_us"] = json.loads(open(path, encoding="utf-8").read())["full_step_us_per_step"]
print(f"round {sys.argv[4]}: RESULT " + json.dumps(r))
PY
done

python3 - "$out/rounds.txt" <<'PY'
import json, statistics, sys
rounds = [json.loads(line.split("RESULT ", 1)[1]) for line in open(sys.argv[1], encoding="utf-8")]
result = {}
for scheme in ("ut_dua", "ekf_dua"):
    rs = [r[scheme] for r in rounds]
    result[scheme] = {
        "peer_us": round(statistics.median(r["peer_us"] for r in rs), 4),
        "ours_us": round(statistics.median(r["ours_us"] for r in rs), 4),
        "ours_full_us": round(statistics.median(r["ours_full_us"] for r in rs), 4),
        "speedup": round(statistics.median(r["peer_us"] / r["ours_us"] for r in rs), 3),
        "speedup_min": round(min(r["peer_us"] / r["ours_us"] for r in rs), 3),
        "speedup_max": round(max(r["peer_us"] / r["ours_us"] for r in rs), 3),
        "rounds": len(rs),
    }
print("check: PASS")
print("RESULT " + json.dumps(result))
PY
