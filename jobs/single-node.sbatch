#!/bin/bash
# cfddem on one node: all cores of the node as MPI ranks.
#   sbatch jobs/single-node.sbatch cases/hot_jet/case.yaml
#SBATCH --job-name=cfddem
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=64          # one MPI rank per core; set to the node's core count
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=cfddem-%j.out
set -euo pipefail
CASE=${1:?usage: sbatch jobs/single-node.sbatch case.yaml}
# cfddem from PATH (tools/build installs it), or CFDDEM=/path/to/cfddem.
CFDDEM=${CFDDEM:-cfddem}
# Sites with environment modules load the same MPI and PETSc that cfddem was built with, e.g.:
#   module load openmpi petsc hdf5
# One thread per rank: PETSc and the BLAS must not start threads of their own.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
# Open MPI refuses to run as root unless told (only matters in containers and test clusters).
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
cd "$SLURM_SUBMIT_DIR"
echo "cfddem: $SLURM_NTASKS ranks on $(hostname), case $CASE, job $SLURM_JOB_ID"
# mpirun reads the allocation from SLURM (no -np needed); --bind-to core keeps each rank on its core.
mpirun --bind-to core "$CFDDEM" "$CASE" -log_view :cfddem-$SLURM_JOB_ID.log_view
