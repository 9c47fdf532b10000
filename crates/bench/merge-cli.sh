#!/usr/bin/env bash
# `dualctl merge` end to end on the shards the merge_scale benchmark keeps:
# builds the release binary, syncs (so the merge does not share the disk
# with the write-back of the shards) and times the whole command with
# /usr/bin/time (wall, user, system time and the peak memory).
#
#   MERGE_KEEP=/tmp/merge1e6 cargo bench -p dualctl-bench --bench merge_scale
#   bash crates/bench/merge-cli.sh /tmp/merge1e6 > docs/data/perf-merge-cli.txt
#
# With OTHER=/path/to/another/dualctl (e.g. built from an older commit), the
# two binaries are timed in turn, ROUNDS times (default 3), on the same
# shards, and each round's ratio of wall times (this one / OTHER) is
# printed: a comparison that holds while the host's speed drifts.
#
# The merged outputs go to DIR/cli (and DIR/cli-other), replaced at each run.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
dir="${1:-/tmp/merge1e6}"
if [ ! -f "$dir/shard-0/shard.json" ]; then
    echo "merge-cli.sh: '$dir' holds no finished shard-0 (run MERGE_KEEP=$dir cargo bench -p dualctl-bench --bench merge_scale first)" >&2
    exit 2
fi
# shellcheck source=ab-args.sh
. "$(dirname "$0")/ab-args.sh"
check_ab merge-cli.sh "without OTHER the merge runs once"
echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"
(cd "$root" && cargo build --release -q -p dualctl)
bin="${CARGO_TARGET_DIR:-$root/target}/release/dualctl"
# Times `$1 merge` into $2; prints the /usr/bin/time line, leaves the wall
# time in $dir/wall.txt.
run() {
    rm -rf "$2"
    sync
    /usr/bin/time -o "$dir/time.txt" \
        -f "wall time: %e s (user %U s, system %S s, max RSS %M KiB)" \
        "$1" merge "$dir"/shard-* --out "$2" >/dev/null
    sed -n 's/^wall time: \([0-9.]*\) s.*/\1/p' "$dir/time.txt" > "$dir/wall.txt"
    cat "$dir/time.txt"
}
if [ -z "${OTHER+x}" ]; then
    echo "== sync; /usr/bin/time dualctl merge $dir/shard-* --out $dir/cli"
    run "$bin" "$dir/cli"
    echo "== the merge's own timing.json:"
    cat "$dir/cli/timing.json"
    echo
    exit 0
fi
echo "== $rounds rounds, each: this dualctl, then OTHER ($OTHER), after a sync each"
for r in $(seq 1 "$rounds"); do
    echo "-- round $r: this"
    run "$bin" "$dir/cli"
    this=$(cat "$dir/wall.txt")
    echo "-- round $r: other"
    run "$OTHER" "$dir/cli-other"
    other=$(cat "$dir/wall.txt")
    echo "ROUND $r this ${this} s other ${other} s ratio $(python3 -c "print(f'{$this / $other:.3f}')")"
done
