#!/bin/bash
# One shard of a hoop sweep per task of a Slurm job array. Arguments: the sweep file, a prefix
# for the shard folders, the number of shards N; submit it as the array 1-N:
#   sbatch --array=1-8 sweep_array.sbatch fig27.toml fig27 8
# Task I writes the folder PREFIX_I (results.csv, sweep.json); its log is hoop-sweep_JOB_I.out.
#SBATCH --job-name=hoop-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=%x_%A_%a.out
set -eu
usage="usage: sbatch --array=1-N sweep_array.sbatch SWEEP.toml PREFIX N"
sweep=${1:?$usage}
prefix=${2:?$usage}
shards=${3:?$usage}
task=${SLURM_ARRAY_TASK_ID:?not a task of a job array: $usage}
# exec: the scheduler's SIGTERM (scancel, the time limit) reaches hoop, which finishes the runs
# under way, keeps every row and exits; the same command later does only the missing runs
exec hoop sweep "$sweep" --out "${prefix}_${task}" --shard "$task/$shards" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}"
