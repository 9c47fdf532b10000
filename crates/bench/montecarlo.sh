#!/usr/bin/env bash
# `dualctl montecarlo --trials 500` end to end: builds the release binary and
# times the whole command (simulation of 500 trials x 8 controllers on all
# cores, statistics, figures, report) with hyperfine if installed
# (`apt-get install hyperfine`), else with /usr/bin/time, and prints the wall time.
#
#   bash crates/bench/montecarlo.sh                  # 500 trials, 3 runs (hyperfine) / 1 run
#   TRIALS=100 RUNS=5 bash crates/bench/montecarlo.sh
#
# Honours CARGO_TARGET_DIR (default: the workspace's target/). Each run
# writes into a fresh temporary directory, removed at the end.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
trials="${TRIALS:-500}"
runs="${RUNS:-3}"
threads="$(nproc)"

echo "== machine: $threads cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== building the release binary"
(cd "$root" && cargo build --release -q -p dualctl)
bin="${CARGO_TARGET_DIR:-$root/target}/release/dualctl"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmd="$bin montecarlo --trials $trials --threads $threads --out $work/mc --force"
echo "== $cmd"
if command -v hyperfine >/dev/null 2>&1; then
    hyperfine --runs "$runs" --warmup 0 --prepare "rm -rf $work/mc" \
        --export-json "$work/hyperfine.json" "$cmd"
    python3 - "$work/hyperfine.json" "$trials" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))["results"][0]
print(f"wall time: median {r['median']:.2f} s, mean {r['mean']:.2f} s +- {r['stddev'] or 0:.2f} s "
      f"(min {r['min']:.2f}, max {r['max']:.2f}, {len(r['times'])} runs, {sys.argv[2]} trials); "
      f"user {r['user']:.2f} s, system {r['system']:.2f} s")
EOF
else
    /usr/bin/time -o "$work/time.txt" \
        -f "wall time: %e s (user %U s, system %S s, max RSS %M KiB; 1 run, $trials trials)" \
        $cmd >/dev/null 2>&1
    cat "$work/time.txt"
fi
if [ -f "$work/mc/timing.json" ]; then
    echo "== the run's own timing.json (last run):"
    cat "$work/mc/timing.json"
    echo
fi
