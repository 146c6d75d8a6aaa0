#!/usr/bin/env bash
# Tries jobs/chain.sbatch under a local one-node SLURM (jobs/local-slurm-setup.sh) with a time limit far
# shorter than the run: the restart test's case (tests/data/restart_jet.yaml) to 0.45 s, about 2 min of work
# at 2 ranks, in jobs of 2 min that SLURM signals 75 s before their end (up to 60 s earlier, by its own
# rules), so that it takes several jobs. Then runs the same case in one go and compares the two bitwise:
# the final checkpoint (gas, particles by id, the run's state), every snapshot, the CSV series and XDMF.
# Not part of the test suite (about 10 min).   bash jobs/local-slurm-chain-test.sh [WORKDIR]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=$(realpath -m "${1:-build/slurm-chain}")
bash jobs/local-slurm-setup.sh >/dev/null
tools/build >/dev/null
rm -rf "$work" && mkdir -p "$work"
sed "s#directory: out/restart_jet#directory: $work/chained#; s/end: 0.02,/end: 0.45,/; s/interval: 0.005/interval: 0.1/;
     s/monitor_interval: 0.0005/monitor_interval: 0.01/; s/bubbles: {interval: 0.002}/bubbles: {interval: 0.02}/" \
    tests/data/restart_jet.yaml > "$work/case.yaml"
sed "s#$work/chained#$work/single#" "$work/case.yaml" > "$work/single.yaml"
export CFDDEM=$root/build/cfddem CHAIN_SIGNAL=B:USR1@75
first=$(cd "$work" && sbatch --parsable --chdir="$work" --signal=$CHAIN_SIGNAL --time=00:02:00 --ntasks=2 --ntasks-per-node=2 \
        --export=ALL,CHAIN_SCRIPT=$root/jobs/chain.sbatch "$root/jobs/chain.sbatch" "$work/case.yaml")
echo "submitted the first job of the chain: $first"
while ! grep -qs "cfddem chain: done\|the chain stops\|CHAIN_MAX" "$work"/cfddem-chain-*.out; do sleep 5; done
grep -h "cfddem chain:" "$work"/cfddem-chain-*.out
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
(cd "$work" && mpirun -np 2 "$CFDDEM" single.yaml > single.log 2>&1)
/usr/bin/python3 - "$work" <<'PY'
import os, sys
sys.path.insert(0, "tests")
from check_restart import compare, series_ok
w = sys.argv[1]
a, b = f"{w}/single", f"{w}/chained"
series_ok(b)
for fn in ("monitors.csv", "profile_T_z.csv", "bubbles.csv", "fields.xdmf", "particles.xdmf"):
    if open(f"{a}/{fn}", "rb").read() != open(f"{b}/{fn}", "rb").read():
        sys.exit(f"{b}/{fn} differs from the single run's")
snaps = sorted(f for f in os.listdir(a) if f.startswith("fields_") and f.endswith(".h5"))
for s in snaps:
    compare(f"{a}/{s}", f"{b}/{s}", 0)
compare(f"{a}/checkpoint.h5", f"{b}/checkpoint.h5", 0, skip=("run/case.resolved", "run/case.file"))
jobs = len([f for f in os.listdir(w) if f.startswith("cfddem-chain-")])
print(f"the chain of {jobs} jobs equals the single run bitwise ({len(snaps)} snapshots, CSV series, XDMF, final checkpoint)")
PY
