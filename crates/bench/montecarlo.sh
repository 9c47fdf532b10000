#!/usr/bin/env bash
# `dualctl montecarlo --trials 500` end to end: builds the release binary and
# times the whole command (simulation of 500 trials x 8 controllers on all
# cores, statistics, figures, report) with hyperfine if installed
# (`apt-get install hyperfine`), else with /usr/bin/time, and prints the wall time.
#
#   bash crates/bench/montecarlo.sh                  # 500 trials, 3 runs (hyperfine) / 1 run
#   TRIALS=100 RUNS=5 bash crates/bench/montecarlo.sh
#
# With OTHER=/path/to/another/dualctl (e.g. built from an older commit), the
# two binaries are timed in turn with /usr/bin/time, ROUNDS times (default
# 3), and each round's ratio of wall times (this one / OTHER) is printed: a
# comparison that holds while the host's speed drifts. Each round also
# compares the two runs' costs.csv, summary.csv, stats.json and report.md
# byte for byte, and stops with exit 1 if they differ.
#
# Honours CARGO_TARGET_DIR (default: the workspace's target/). Each run
# writes into a fresh temporary directory, removed at the end.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
trials="${TRIALS:-500}"
runs="${RUNS:-3}"
threads="$(nproc)"
if ! [[ "$trials" =~ ^[0-9]+$ ]] || [ "$trials" -lt 1 ] || [ "$trials" -gt 1000000 ]; then
    echo "montecarlo.sh: TRIALS = '$trials' is not allowed: an integer in 1..=1000000" >&2
    exit 2
fi
if ! [[ "$runs" =~ ^[0-9]+$ ]] || [ "$runs" -lt 1 ] || [ "$runs" -gt 100 ]; then
    echo "montecarlo.sh: RUNS = '$runs' is not allowed: an integer in 1..=100" >&2
    exit 2
fi
# shellcheck source=ab-args.sh
. "$(dirname "$0")/ab-args.sh"
check_ab montecarlo.sh "without OTHER use RUNS"

echo "== machine: $threads cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== building the release binary"
(cd "$root" && cargo build --release -q -p dualctl)
bin="${CARGO_TARGET_DIR:-$root/target}/release/dualctl"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
if [ -n "${OTHER+x}" ]; then
    # Times `$1 montecarlo` into $2; prints the /usr/bin/time line, leaves
    # the wall time in $work/wall.txt.
    run() {
        rm -rf "$2"
        /usr/bin/time -o "$work/time.txt" \
            -f "wall time: %e s (user %U s, system %S s, max RSS %M KiB)" \
            "$1" montecarlo --trials "$trials" --threads "$threads" --out "$2" >/dev/null 2>&1 || {
            echo "montecarlo.sh: '$1 montecarlo --trials $trials' failed" >&2
            exit 1
        }
        sed -n 's/^wall time: \([0-9.]*\) s.*/\1/p' "$work/time.txt" > "$work/wall.txt"
        cat "$work/time.txt"
    }
    echo "== $rounds rounds of montecarlo --trials $trials --threads $threads, each: this dualctl, then OTHER ($OTHER)"
    walls=()
    for r in $(seq 1 "$rounds"); do
        echo "-- round $r: this"
        run "$bin" "$work/mc"
        this=$(cat "$work/wall.txt")
        walls+=("$this")
        echo "-- round $r: other"
        run "$OTHER" "$work/mc-other"
        other=$(cat "$work/wall.txt")
        for f in costs.csv summary.csv stats.json report.md; do
            if ! cmp -s "$work/mc/$f" "$work/mc-other/$f"; then
                echo "montecarlo.sh: round $r: $f differs between this build and OTHER" >&2
                exit 1
            fi
        done
        echo "ROUND $r this ${this} s other ${other} s ratio $(python3 -c "print(f'{$this / $other:.3f}')") (costs.csv, summary.csv, stats.json, report.md byte-identical)"
    done
    python3 - "$trials" "${walls[@]}" <<'EOF'
import statistics, sys
w = [float(x) for x in sys.argv[2:]]
print(f"wall time: median {statistics.median(w):.2f} s of this build (min {min(w):.2f}, max {max(w):.2f}, "
      f"{len(w)} runs alternated with OTHER, {sys.argv[1]} trials)")
EOF
    exit 0
fi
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
