#!/usr/bin/env bash
# `dualctl merge` end to end on the shards the merge_scale benchmark keeps:
# builds the release binary, syncs (so the merge does not share the disk
# with the write-back of the shards) and times the whole command with
# /usr/bin/time (wall, user, system time and the peak memory).
#
#   MERGE_KEEP=/tmp/merge1e6 cargo bench -p dualctl-bench --bench merge_scale
#   bash crates/bench/merge-cli.sh /tmp/merge1e6 > docs/data/perf-merge-cli.txt
#
# The merged outputs go to DIR/cli, replaced at each run.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
dir="${1:-/tmp/merge1e6}"
if [ ! -f "$dir/shard-0/shard.json" ]; then
    echo "merge-cli.sh: '$dir' holds no finished shard-0 (run MERGE_KEEP=$dir cargo bench -p dualctl-bench --bench merge_scale first)" >&2
    exit 2
fi
echo "== machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1); load $(cut -d' ' -f1-3 /proc/loadavg)"
(cd "$root" && cargo build --release -q -p dualctl)
bin="${CARGO_TARGET_DIR:-$root/target}/release/dualctl"
rm -rf "$dir/cli"
sync
echo "== sync; /usr/bin/time dualctl merge $dir/shard-* --out $dir/cli"
/usr/bin/time -o "$dir/time.txt" \
    -f "wall time: %e s (user %U s, system %S s, max RSS %M KiB)" \
    "$bin" merge "$dir"/shard-* --out "$dir/cli" >/dev/null
cat "$dir/time.txt"
echo "== the merge's own timing.json:"
cat "$dir/cli/timing.json"
echo
