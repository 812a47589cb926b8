#!/bin/bash
# A furrow dataset as a Slurm job array: task I of N renders shard I/N into one shared folder; the
# task that finishes last writes manifest.json (docs/cluster.md). Resubmitting the same array resumes:
# finished samples are skipped, partial ones redone.
#
#   sbatch --export=ALL,CONFIG=/shared/cfg/dataset.json,OUT=/shared/data/furrow-100k scripts/cluster/furrow-dataset.sbatch
#
# The array must be 0..N-1 (contiguous, from 0): SLURM_ARRAY_TASK_COUNT is N. A throttle (0-99%20)
# is fine. Size --cpus-per-task to the node; JOBS samples render at once within the task.
#SBATCH --job-name=furrow-dataset
#SBATCH --array=0-99
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=08:00:00
#SBATCH --requeue
#SBATCH --output=furrow-dataset-%A_%a.out
set -euo pipefail
: "${CONFIG:?set CONFIG to the dataset config (JSON)}"
: "${OUT:?set OUT to the shared output folder}"
FURROW=${FURROW:-furrow}
JOBS=${JOBS:-1}
# TBB uses the CPUs Slurm gives the task (its affinity mask)
echo "furrow-dataset: task ${SLURM_ARRAY_TASK_ID} of ${SLURM_ARRAY_TASK_COUNT} on $(hostname), ${SLURM_CPUS_PER_TASK:-?} CPUs"
exec "$FURROW" dataset --config "$CONFIG" --out "$OUT" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --jobs "$JOBS"
