#!/usr/bin/env bash
# Submits sharded `lt3d reproduce` to Slurm: N shards as a job array of
# scripts/slurm/reproduce.sbatch, then the merge, which starts once every shard ended well
# (--dependency=afterok). README, "Sharding and Slurm".
#   scripts/slurm/submit_reproduce.sh N --out /shared/results [lt3d reproduce options]
# LT3D: the lt3d binary (default: build/apps/lt3d of this checkout when built, else lt3d on
# PATH); SBATCH_ARGS: more sbatch options for both jobs (e.g. "--partition=cpu --output=...").
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
n=${1:-}
if [[ ! "$n" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $0 N --out DIR [lt3d reproduce options]   (N: the number of shards, >= 1)" >&2
  exit 2
fi
shift
if [[ -z "${LT3D:-}" ]]; then
  LT3D=lt3d
  [[ -x "$here/../../build/apps/lt3d" ]] && LT3D=$(cd "$here/../../build/apps" && pwd)/lt3d
fi
export LT3D
# shellcheck disable=SC2086  # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((n - 1)) "$here/reproduce.sbatch" shard "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterok:"$array" "$here/reproduce.sbatch" merge "$@")
merge=${merge%%;*}
echo "shards: job $array (array 0-$((n - 1)))"
echo "merge: job $merge (after job $array ends well)"
