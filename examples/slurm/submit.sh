#!/usr/bin/env bash
# A dualctl Monte Carlo study as a Slurm job array of N shards and a merge
# job that runs when every shard has succeeded.
#
#   STUDY_DIR=$SCRATCH/mc TRIALS=5000 SHARDS=16 bash examples/slurm/submit.sh
#
# Optional: SEED (0), SCENARIO (a scenario file), DUALCTL (the binary,
# default `dualctl` on PATH). Extra arguments are passed to both sbatch calls
# (e.g. --partition=short --account=myproj).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
: "${STUDY_DIR:?STUDY_DIR: the folder of the study, on a file system every node sees}"
TRIALS=${TRIALS:-500}
SHARDS=${SHARDS:-8}
mkdir -p "$STUDY_DIR"
export STUDY_DIR TRIALS SHARDS SEED="${SEED:-0}" SCENARIO="${SCENARIO:-}" DUALCTL="${DUALCTL:-dualctl}"
array=$(sbatch --parsable --export=ALL --array=0-$((SHARDS - 1)) "$@" "$here/shard.sbatch")
array=${array%%;*}
merge=$(sbatch --parsable --export=ALL --dependency=afterok:"$array" "$@" "$here/merge.sbatch")
echo "shards: job $array (array 0-$((SHARDS - 1))), merge: job $merge -> $STUDY_DIR/merged"
