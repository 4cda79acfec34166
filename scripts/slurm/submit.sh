#!/bin/bash
# usage: submit.sh CAMPAIGN OUT S [sbatch options...]
# Submits the campaign as a job array of S shards (campaign_array.sbatch, tasks 0..S-1) and a merge job that
# starts when the whole array ended (afterany: a shard with failed runs still merges). docs/campaign.md.
set -euo pipefail
if (($# < 3)); then
  sed -n 2,4p "$0" >&2
  exit 2
fi
campaign=$(realpath "$1") out=$(realpath -m "$2") shards=$3
shift 3
here=$(dirname "$(realpath "$0")")
mkdir -p "$out"
export BREAKUP_CAMPAIGN=$campaign BREAKUP_OUT=$out BREAKUP_SHARDS=$shards
array=$(sbatch --parsable --export=ALL --array="0-$((shards - 1))" --output="$out/slurm-%A_%a.out" "$@" \
  "$here/campaign_array.sbatch")
merge=$(sbatch --parsable --export=ALL --dependency="afterany:${array%%;*}" --output="$out/slurm-merge-%j.out" \
  "$here/merge.sbatch")
echo "array job $array (tasks 0-$((shards - 1))), merge job $merge -> $out/all/campaign.h5"
