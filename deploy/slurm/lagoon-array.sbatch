#!/usr/bin/env bash
# A Lagoon job as a Slurm job array: array task i runs shard i of N
# (SLURM_ARRAY_TASK_ID -> --shard i/N, N = SLURM_ARRAY_TASK_COUNT). Edit the array size,
# KIND, SHARD_ROOT (a directory every node sees) and the lagoon arguments, then
#
#   sbatch deploy/slurm/lagoon-array.sbatch
#   # when every task is done:
#   lagoon merge dataset "$SHARD_ROOT"/shard-* --out "$SHARD_ROOT/merged"
#
# A failed task can be resubmitted alone (sbatch --array=I ...); dataset and campaign shards
# resume. `bash deploy/slurm/lagoon-array.sbatch --dry-run` with SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT set prints the command of that task.
#SBATCH --job-name=lagoon-dataset
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=12:00:00
#SBATCH --requeue
# For a renderer on a GPU instead of lavapipe: #SBATCH --gres=gpu:1
set -euo pipefail

KIND=${KIND:-dataset}
SHARD_ROOT=${SHARD_ROOT:-$PWD/out/lagoon-shards}
: "${SLURM_ARRAY_TASK_ID:?not in a Slurm array task (set SLURM_ARRAY_TASK_ID)}"
: "${SLURM_ARRAY_TASK_COUNT:?not in a Slurm array task (set SLURM_ARRAY_TASK_COUNT)}"
# sbatch runs a copy of this script from its spool directory: find run-shard.sh through
# the submit directory, where the repository (or the image's /opt/lagoon) is.
here=${LAGOON_DEPLOY:-}
for dir in "${SLURM_SUBMIT_DIR:-.}/deploy" "$(dirname "$0")/.." /opt/lagoon/deploy; do
  [ -n "$here" ] && break
  [ -f "$dir/run-shard.sh" ] && here=$dir
done
: "${here:?run-shard.sh not found: set LAGOON_DEPLOY to the deploy directory}"
exec bash "$here/run-shard.sh" "$@" "$KIND" "$SLURM_ARRAY_TASK_ID" "$SLURM_ARRAY_TASK_COUNT" "$SHARD_ROOT" -- \
  --frames 1000000 --seed 7 --renderers 1
