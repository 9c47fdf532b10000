#!/usr/bin/env bash
# Runs submit.sh on this machine with a stand-in `sbatch` that executes the
# array tasks one after another and then the merge, and checks that the
# merged costs.csv and stats.json equal an unsharded run's.
#   bash examples/slurm/dry-run.sh [path/to/dualctl]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
DUALCTL=${1:-$here/../../target/release/dualctl}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/bin"
cat > "$work/bin/sbatch" <<'SH'
#!/usr/bin/env bash
# Stand-in sbatch: --array=A-B runs the script once per index; other
# options are ignored; prints a job id as --parsable does.
set -euo pipefail
array=""
for a in "$@"; do
    case "$a" in
        --array=*) array=${a#--array=} ;;
        -*) ;;
        *) script=$a ;;
    esac
done
if [ -n "$array" ]; then
    for ((i = ${array%-*}; i <= ${array#*-}; i++)); do
        SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=1 bash "$script" > /dev/null 2>&1
    done
else
    bash "$script" > /dev/null 2>&1
fi
echo $RANDOM
SH
chmod +x "$work/bin/sbatch"
export PATH="$work/bin:$PATH"
STUDY_DIR="$work/study" TRIALS=40 SHARDS=4 SEED=3 DUALCTL="$DUALCTL" bash "$here/submit.sh"
"$DUALCTL" montecarlo --trials 40 --seed 3 --out "$work/whole" > /dev/null 2>&1
for f in costs.csv stats.json summary.csv report.md; do
    cmp "$work/whole/$f" "$work/study/merged/$f"
done
echo "dry run: 4 array tasks + merge == unsharded run (costs.csv, stats.json, summary.csv, report.md)"
