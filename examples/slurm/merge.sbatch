#!/usr/bin/env bash
# Joins the shards of the study into the outputs of one unsharded run
# (costs.csv, summary.csv, stats.json, figures, report.md: the same bytes).
# Submitted by submit.sh with --dependency=afterok:<array job>.
#SBATCH --job-name=dualctl-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=%x-%j.out
set -euo pipefail
: "${STUDY_DIR:?set by submit.sh}" "${SHARDS:?set by submit.sh}"
dirs=()
for ((i = 0; i < SHARDS; i++)); do dirs+=("$STUDY_DIR/shard-$i"); done
# Refuses (exit 2, nothing written) a missing, unfinished, duplicate or
# foreign shard, naming it.
"${DUALCTL:-dualctl}" merge "${dirs[@]}" --out "$STUDY_DIR/merged"
