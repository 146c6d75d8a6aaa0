#!/usr/bin/env bash
# Tries jobs/scaling-strong.sbatch and jobs/scaling-weak.sbatch under a local one-node SLURM
# (jobs/local-slurm-setup.sh) at 1 and 2 ranks: strong on the quick 3 mm injection (its bed must have been
# prepared: out/bubble/bed_3mm_quick/checkpoint.h5, tools/run-default does it), weak on the 3-D jet bed with
# 10,000 particles a rank. Prints both tables. Not part of the test suite; about 5 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bash jobs/local-slurm-setup.sh
tools/build >/dev/null
wait_for() {
  while squeue -h -j "$1" 2>/dev/null | grep -q .; do sleep 5; done
  sacct -j "$1" -o JobID,State,ExitCode,Elapsed 2>/dev/null || true
}
strong=$(RANKS=1,2 CASE=cases/bubble/3mm_quick_700K.yaml END=0.005 sbatch --parsable --ntasks=2 --time=00:20:00 jobs/scaling-strong.sbatch)
echo "submitted the strong-scaling job $strong"
wait_for "$strong"
tail -n 6 "cfddem-strong-$strong.out"
weak=$(RANKS=1,2 PER_RANK=10000 END=0.001 sbatch --parsable --ntasks=2 --time=00:20:00 jobs/scaling-weak.sbatch)
echo "submitted the weak-scaling job $weak"
wait_for "$weak"
tail -n 6 "cfddem-weak-$weak.out"
