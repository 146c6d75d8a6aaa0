#!/usr/bin/env bash
# Tries jobs/single-node.sbatch under a local one-node SLURM (jobs/local-slurm-setup.sh): submits the default
# case with 2 tasks and waits for it. Not part of the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash jobs/local-slurm-setup.sh
tools/build >/dev/null
job=$(sbatch --parsable --ntasks-per-node=2 --time=00:20:00 jobs/single-node.sbatch cases/hot_jet/case.yaml)
echo "submitted job $job"
while squeue -h -j "$job" 2>/dev/null | grep -q .; do sleep 5; done
sacct -j "$job" 2>/dev/null || true
tail -n 5 "cfddem-$job.out"
