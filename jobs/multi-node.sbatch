#!/bin/bash
# cfddem on several nodes.
#   sbatch --nodes=4 jobs/multi-node.sbatch case.yaml
#SBATCH --job-name=cfddem
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=64          # one MPI rank per core
#SBATCH --cpus-per-task=1
#SBATCH --exclusive                   # whole nodes: no neighbours on the memory bus
#SBATCH --time=12:00:00
#SBATCH --output=cfddem-%j.out
set -euo pipefail
CASE=${1:?usage: sbatch jobs/multi-node.sbatch case.yaml}
CFDDEM=${CFDDEM:-cfddem}   # from PATH (tools/build installs it), or CFDDEM=/path/to/cfddem
#   module load openmpi petsc hdf5      # the stack cfddem was built with
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
# Parallel HDF5 writes one file from all ranks: put output.directory on the parallel file system
# (Lustre/GPFS), not on node-local disk. On Lustre, stripe the output folder once, e.g.
#   lfs setstripe -c 8 out/
cd "$SLURM_SUBMIT_DIR"
echo "cfddem: $SLURM_NTASKS ranks on $SLURM_JOB_NUM_NODES nodes ($SLURM_JOB_NODELIST), case $CASE"
# With srun instead: srun --mpi=pmix "$CFDDEM" "$CASE" (needs Open MPI built with PMIx support).
mpirun --bind-to core --map-by ppr:${SLURM_NTASKS_PER_NODE}:node "$CFDDEM" "$CASE" -log_view :cfddem-$SLURM_JOB_ID.log_view
