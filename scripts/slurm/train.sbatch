#!/bin/bash
# Data-parallel training of the 3D tracker on Slurm: srun starts one task per rank, and each task's
# `lt3d train` reads its place from srun's environment (SLURM_PROCID, SLURM_NTASKS; the rendezvous
# at the first node of the step, port MASTER_PORT or 20000 + SLURM_JOB_ID % 20000;
# tracker/distributed.h). The arguments are those of `lt3d train`; the config's batch is the global
# batch of a step and must be at least the number of tasks (paper: 8; the cpu config has 1, so give
# a config file with "batch": 2 or more). --out must be on a filesystem every node sees.
#
#   sbatch --nodes=2 --ntasks-per-node=1 --cpus-per-task=16 scripts/slurm/train.sbatch \
#       --stage sceneflow --config paper --out /shared/lt3d/paper
#
# LT3D overrides the binary (default: build/apps/lt3d of the submit folder).
#SBATCH --job-name=lt3d-train
#SBATCH --ntasks=2
#SBATCH --cpus-per-task=1
#SBATCH --output=lt3d-train-%j.out
set -euo pipefail
LT3D=${LT3D:-${SLURM_SUBMIT_DIR:-.}/build/apps/lt3d}
# --kill-on-bad-exit: a task that fails ends the step at once; the others would otherwise stop on
# their own after --dist-timeout (default 300 s) with a line naming the collective.
srun --kill-on-bad-exit=1 "$LT3D" -j "${SLURM_CPUS_PER_TASK:-1}" train "$@"
