#!/usr/bin/env bash
# One shard of a dualctl Monte Carlo study per array task.
# Submitted by submit.sh as `sbatch --array=0-$((N-1)) shard.sbatch`.
#SBATCH --job-name=dualctl-shard
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
: "${STUDY_DIR:?set by submit.sh}" "${SHARDS:?set by submit.sh}" "${TRIALS:?set by submit.sh}"
# The one line that is Slurm's: this task's index. Another scheduler's
# array index goes here (PBS/Torque: $PBS_ARRAYID or $PBS_ARRAY_INDEX,
# LSF: $((LSB_JOBINDEX-1)), SGE: $((SGE_TASK_ID-1)), HTCondor: $(Process)).
I=${SLURM_ARRAY_TASK_ID}
# --resume: a requeued or preempted task continues its own journal
# (costs.partial.csv) instead of starting over.
resume=()
if [ -e "$STUDY_DIR/shard-$I/costs.partial.csv" ] || [ -e "$STUDY_DIR/shard-$I/costs.csv" ]; then
    resume=(--resume)
fi
"${DUALCTL:-dualctl}" montecarlo ${SCENARIO:+--scenario "$SCENARIO"} \
    --trials "$TRIALS" --seed "${SEED:-0}" \
    --shard "$I/$SHARDS" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$STUDY_DIR/shard-$I" "${resume[@]}"
