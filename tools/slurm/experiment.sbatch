#!/usr/bin/env bash
# SLURM job array: one shard of the grid per array task, then a dependent merge job.
# Submit from the repository root after tools/setup has built build/alcal:
#   GRID=data/thesis_grid.toml OUT=results/thesis sbatch --array=1-64 tools/slurm/experiment.sbatch
# then, once the array is done (or submit with --dependency=afterok:<jobid>):
#   build/alcal merge results/thesis && tools/plot results/thesis
# Reruns skip finished cells, so a failed or preempted task is simply resubmitted, alone
# with SHARDS set to the array's size (task 7 of 64):
#   GRID=... OUT=... SHARDS=64 sbatch --array=7 tools/slurm/experiment.sbatch
# ALCAL_BIN selects the alcal binary (default: build/alcal).
#SBATCH --job-name=alcal-experiment
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --output=alcal-%A_%a.log
set -euo pipefail
: "${GRID:?set GRID to the experiment TOML}" "${OUT:?set OUT to the output directory}"
n=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?submit as a job array (--array=1-N)}}
i=${SLURM_ARRAY_TASK_ID:?submit as a job array (--array=1-N)}
# Array indices must be 1..N (use --array=1-N) so that shard i/N covers every cell.
"${ALCAL_BIN:-build/alcal}" experiment --config "$GRID" --out "$OUT" --shard "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-1}"
