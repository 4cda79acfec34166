#!/bin/bash
# usage: missing_shards.sh CAMPAIGN OUT S [--resubmit [sbatch options...]]
# Lists (comma-separated, for sbatch --array) the shards of OUT that did not finish: no directory, or a
# progress.json whose state is not "finished" (planned, interrupted by the time limit or pre-emption, killed,
# aborted). Halted shards (too many failed runs) are reported on stderr and not listed: look at them first.
# With --resubmit it submits those tasks again (each resumes its directory) and a new merge job after them.
set -euo pipefail
if (($# < 3)); then
  sed -n 2,6p "$0" >&2
  exit 2
fi
campaign=$(realpath "$1") out=$(realpath -m "$2") shards=$3
shift 3
missing=()
for ((i = 0; i < shards; ++i)); do
  progress="$out/shard_$i/progress.json"
  state=$(sed -n 's/^ *"state": "\([a-z]*\)".*/\1/p' "$progress" 2>/dev/null || true)
  case "$state" in
    finished) ;;
    halted) echo "shard $i halted (too many failed runs): see breakup status $out/shard_$i" >&2 ;;
    *) missing+=("$i") ;;
  esac
done
list=$(IFS=,; echo "${missing[*]}")
echo "$list"
if [[ "${1:-}" == "--resubmit" && -n "$list" ]]; then
  shift
  here=$(dirname "$(realpath "$0")")
  export BREAKUP_CAMPAIGN=$campaign BREAKUP_OUT=$out BREAKUP_SHARDS=$shards
  array=$(sbatch --parsable --export=ALL --array="$list" --output="$out/slurm-%A_%a.out" "$@" \
    "$here/campaign_array.sbatch")
  merge=$(sbatch --parsable --export=ALL --dependency="afterany:${array%%;*}" \
    --output="$out/slurm-merge-%j.out" "$here/merge.sbatch")
  echo "resubmitted tasks $list as array job $array, merge job $merge" >&2
fi
