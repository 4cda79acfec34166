#!/bin/bash
# Gathers the shard directories $BREAKUP_OUT/shard_<i> (i < $BREAKUP_SHARDS) into $BREAKUP_OUT/all and writes
# $BREAKUP_OUT/all/campaign.h5 (breakup merge; safe to run again after resubmitted shards finished).
#SBATCH --job-name=breakup-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
set -euo pipefail
: "${BREAKUP_OUT:?the output folder}" "${BREAKUP_SHARDS:?the shard count S}"
shards=()
for ((i = 0; i < BREAKUP_SHARDS; ++i)); do
  if [[ -f "$BREAKUP_OUT/shard_$i/plan.toml" ]]; then shards+=("$BREAKUP_OUT/shard_$i"); fi
done
if ((${#shards[@]} == 0)); then
  echo "merge.sbatch: no shard directory in $BREAKUP_OUT" >&2
  exit 2
fi
exec "${BREAKUP:-breakup}" merge "$BREAKUP_OUT/all" "${shards[@]}"
