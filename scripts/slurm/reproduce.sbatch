#!/bin/bash
# Sharded `lt3d reproduce` on Slurm (README, "Sharding and Slurm"). As a job array, each task runs
# its shard (lt3d reproduce --shard auto: K and N from the array); as a plain job, the merge.
# scripts/slurm/submit_reproduce.sh submits both, the merge with --dependency=afterok on the array:
#   sbatch --array=0-3 scripts/slurm/reproduce.sbatch shard --out /shared/results [options]
#   sbatch --dependency=afterok:<array job id> scripts/slurm/reproduce.sbatch merge --out /shared/results [options]
# Every shard and the merge take the same lt3d reproduce options and one --out folder on a
# filesystem all nodes share. LT3D names the binary (default: lt3d on PATH).
#SBATCH --job-name=lt3d-reproduce
#SBATCH --cpus-per-task=1
set -euo pipefail
lt3d=${LT3D:-lt3d}
mode=${1:-}
shift || true
case "$mode" in
  shard)
    if [[ -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
      echo "reproduce.sbatch shard: not a job array task (submit with sbatch --array=0-<N-1>)" >&2
      exit 1
    fi
    exec "$lt3d" reproduce --shard auto "$@"
    ;;
  merge)
    exec "$lt3d" reproduce --merge "$@"
    ;;
  *)
    echo "usage: reproduce.sbatch shard|merge --out DIR [lt3d reproduce options]" >&2
    exit 2
    ;;
esac
