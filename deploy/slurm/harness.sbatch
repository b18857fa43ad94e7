#!/usr/bin/env bash
# A sharded harness run as a Slurm job array: each task gets SLURM_ARRAY_TASK_ID (offset by
# SLURM_ARRAY_TASK_MIN) and SLURM_ARRAY_TASK_COUNT, renders its share of the suite into the
# shared folder as shards/part-I-of-N.json. Resubmitting a task (or the array) skips the
# scenes it already finished. Exit codes: 0 pass, 1 a picture failed, 2 bad input, 3 device
# failure (worth requeueing: the script requeues itself once on 3).
#   sbatch deploy/slurm/harness.sbatch
#   sbatch --dependency=afterany:<jobid> --wrap "ashlar merge out/harness"   # join the shards
#SBATCH --job-name=ashlar-harness
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=ashlar-%A_%a.log
set -u
ashlar harness tests/suite.toml --out out/harness
# Frames instead (the same array splits them; ashlar merge out/frames joins the records):
#   ashlar render scenes/showcase.toml --frames 240 -o out/frames/f-###.png
code=$?
if [ "$code" -eq 3 ] && [ "${SLURM_RESTART_COUNT:-0}" -lt 1 ]; then
    scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
fi
exit "$code"
