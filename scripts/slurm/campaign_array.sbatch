#!/bin/bash
# One task of a Slurm job array: shard $SLURM_ARRAY_TASK_ID of $BREAKUP_SHARDS of a campaign, on the task's
# cores (a local farm inside the allocation). Submitted by submit.sh and missing_shards.sh; docs/campaign.md
# "Slurm job arrays". A resubmitted task finds its planned shard directory and resumes it.
#SBATCH --job-name=breakup-shard
#SBATCH --cpus-per-task=8
#SBATCH --time=04:00:00
#SBATCH --signal=B:TERM@120
# (--signal: SIGTERM 120 s before the time limit; exec below makes breakup the signalled shell, which stops
# dispatching, lets running runs finish for --grace seconds and leaves a resumable directory.)
set -euo pipefail
: "${BREAKUP_CAMPAIGN:?the campaign file}" "${BREAKUP_OUT:?the output folder}" "${BREAKUP_SHARDS:?the shard count S}"
task=${SLURM_ARRAY_TASK_ID:?not an array task}
exec "${BREAKUP:-breakup}" campaign "$BREAKUP_CAMPAIGN" -o "$BREAKUP_OUT/shard_$task" \
  --shard "$task/$BREAKUP_SHARDS" --workers "${SLURM_CPUS_PER_TASK:-0}"
