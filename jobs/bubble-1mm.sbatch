#!/bin/bash
# The 1 mm bubble study (550,000 glass spheres; cases/bubble, docs/bubbles.md): the bed preparation, then
# the injection at 300, 500, 700 and 900 K from the same bed, one after the other in one allocation.
#   sbatch jobs/bubble-1mm.sbatch                 # all four temperatures
#   sbatch jobs/bubble-1mm.sbatch 700 900         # some of them
# The bubble cases split the bed across x only (grid.ranks: [0, 1, 1]), so that every rank holds an equal
# slice of the bed: 120 columns of cells allow at most 40 ranks (3 columns each). For more ranks, set
# grid.ranks to [n_x, 1, n_z] in tools/bubble_cases.py (n_x n_z = ranks) and rerun it.
# Cost measured on 2 cores (docs/bubbles.md) sets the wall time below; adjust it to your nodes.
#SBATCH --job-name=cfddem-bubble-1mm
#SBATCH --nodes=1
#SBATCH --ntasks=40                   # one MPI rank per core, at most 40 (see above)
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00               # estimated 1.5 h of work at 40 ranks (docs/bubbles.md), ~2.5 h at 60 % efficiency
#SBATCH --output=cfddem-bubble-1mm-%j.out
set -euo pipefail
CFDDEM=${CFDDEM:-$SLURM_SUBMIT_DIR/build/cfddem}
# Sites with environment modules load the same MPI and PETSc that cfddem was built with, e.g.:
#   module load openmpi petsc hdf5
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
cd "$SLURM_SUBMIT_DIR"
TEMPS=${*:-300 500 700 900}
echo "cfddem bubble study, 1 mm: $SLURM_NTASKS ranks on $(hostname), job $SLURM_JOB_ID, temperatures $TEMPS"
# The bed once (skipped when an earlier job finished it; a checkpoint alone may be from a cut-off run).
if [ ! -f out/bubble/bed_1mm/finished ]; then
  mpirun --bind-to core "$CFDDEM" cases/bubble/bed_1mm.yaml
  touch out/bubble/bed_1mm/finished
fi
for T in $TEMPS; do
  mpirun --bind-to core "$CFDDEM" cases/bubble/1mm_${T}K.yaml -log_view :cfddem-$SLURM_JOB_ID-1mm_${T}K.log_view
done
/usr/bin/python3 tools/bubble_figures.py $(for T in $TEMPS; do echo out/bubble/1mm_${T}K; done) --out out/bubble/figures_1mm
