#!/bin/bash
# Cases across as many SLURM allocations as they need. Each job runs cfddem on the cases in turn until SLURM's
# signal, some minutes before the time limit, makes it write its checkpoint and stop (exit status 4); the
# job then submits its successor, which continues with --restart. A case whose run has reached time.end
# returns at once ("nothing to do"), so every job walks the list from the top. The chain ends when the last
# case is done, or on any other exit status.
#   sbatch jobs/chain.sbatch case.yaml [more cases, run one after the other]
#   CHAIN_SIGNAL=B:USR1@120 sbatch --signal=B:USR1@120 --time=00:30:00 --ntasks=16 jobs/chain.sbatch case.yaml
# The successors keep the tasks, the time limit and CHAIN_SIGNAL (give it when you change --signal). Start
# a case in an empty output directory: a checkpoint there is taken as this case's, to be continued.
# Lines to adapt: the tasks, the time limit, and how long before it to stop (--signal: the checkpoint of
# the largest case takes seconds; SLURM may send the signal up to 60 s earlier than asked).
#SBATCH --job-name=cfddem-chain
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=64          # one MPI rank per core; set to the node's core count
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --signal=B:USR1@300           # to this script 5 min before the limit; it asks cfddem to stop
#SBATCH --output=cfddem-chain-%j.out
set -uo pipefail
(( $# )) || { echo "usage: sbatch jobs/chain.sbatch case.yaml [case.yaml ...]"; exit 1; }
CASES=("$@")
cd "$SLURM_SUBMIT_DIR"
CFDDEM=${CFDDEM:-cfddem}   # from PATH (tools/build installs it), or CFDDEM=/path/to/cfddem
CHAIN_SCRIPT=${CHAIN_SCRIPT:-$SLURM_SUBMIT_DIR/jobs/chain.sbatch}
[ -n "${CHAIN_ARGS+set}" ] || CHAIN_ARGS=("${CASES[@]}")   # what the successor is given
CHAIN_INDEX=${CHAIN_INDEX:-1}
CHAIN_MAX=${CHAIN_MAX:-100}           # a safety stop for a chain that makes no progress
export CHAIN_SIGNAL=${CHAIN_SIGNAL:-B:USR1@300}
# Sites with environment modules load the same MPI and PETSc that cfddem was built with, e.g.:
#   module load openmpi petsc hdf5
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
pid=
trap 'echo "cfddem chain: time limit near: asking cfddem to write its checkpoint and stop"; [ -n "$pid" ] && kill -USR1 $pid 2>/dev/null' USR1
echo "cfddem chain: job $CHAIN_INDEX ($SLURM_JOB_ID), $SLURM_NTASKS ranks on $(hostname)"
for CASE in "${CASES[@]}"; do
  # The checkpoint is output.directory/checkpoint.h5, read from the resolved case.
  OUT=$("$CFDDEM" --check "$CASE" | sed -n '/^output:/,/^[a-z]/ s/^  directory: "\(.*\)"$/\1/p')
  [ -n "$OUT" ] || { echo "cfddem chain: cannot read output.directory of $CASE"; exit 1; }
  restart=()
  [ -f "$OUT/checkpoint.h5" ] && restart=(--restart "$OUT/checkpoint.h5")
  echo "cfddem chain: $CASE ${restart[*]:-(from the start)}"
  mpirun --bind-to core "$CFDDEM" "$CASE" "${restart[@]}" &
  pid=$!
  wait $pid; rc=$?
  while kill -0 $pid 2>/dev/null; do wait $pid; rc=$?; done  # wait returns early when the trap ran
  pid=
  case $rc in
    0) continue ;;
    4) if (( CHAIN_INDEX >= CHAIN_MAX )); then echo "cfddem chain: CHAIN_MAX = $CHAIN_MAX jobs reached; stopping"; exit 1; fi
       limit=$(squeue -h -j "$SLURM_JOB_ID" -o %l)
       next=$(CHAIN_INDEX=$((CHAIN_INDEX + 1)) sbatch --parsable --export=ALL --ntasks="$SLURM_NTASKS" \
              --ntasks-per-node="${SLURM_NTASKS_PER_NODE:-$SLURM_NTASKS}" --nodes="$SLURM_JOB_NUM_NODES" \
              --time="$limit" --signal="$CHAIN_SIGNAL" "$CHAIN_SCRIPT" "${CHAIN_ARGS[@]}")
       echo "cfddem chain: stopped at its checkpoint; job $((CHAIN_INDEX + 1)) ($next) continues"
       exit 0 ;;
    *) echo "cfddem chain: cfddem exited with $rc on $CASE; the chain stops (the last checkpoint is in $OUT)"
       exit "$rc" ;;
  esac
done
echo "cfddem chain: done after $CHAIN_INDEX job(s)"
CHAIN_DONE=1
