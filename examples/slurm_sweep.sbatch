#!/bin/bash
# A SLURM job array over a sweep's job list: each task runs one line.
#   activeshell scripts/sweep.lua script=scripts/model1.lua p=0.05:0.09:0.001 emit=slurm dir=sweep
#   sbatch --array=1-41 examples/slurm_sweep.sbatch sweep
#   activeshell scripts/sweep.lua script=scripts/model1.lua p=0.05:0.09:0.001 merge=sweep out=model1.csv
#SBATCH --job-name=activeshell-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
set -euo pipefail
dir=${1:-sweep}
line=$(sed -n "${SLURM_ARRAY_TASK_ID:?set by SLURM (or by hand to test)}p" "$dir/jobs.txt")
[ -n "$line" ] || { echo "no job $SLURM_ARRAY_TASK_ID in $dir/jobs.txt" >&2; exit 1; }
eval "$line"
