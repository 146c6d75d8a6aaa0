"""How the test scripts start cfddem under MPI, in one place: the launcher, its rank-count flag and its
pre-flags as CMake found them (FindMPI's MPIEXEC_EXECUTABLE, MPIEXEC_NUMPROC_FLAG, MPIEXEC_PREFLAGS; ctest
passes them as CFDDEM_MPIEXEC, CFDDEM_MPIEXEC_NUMPROC_FLAG, CFDDEM_MPIEXEC_PREFLAGS). Run by hand, the
defaults are Open MPI's: mpirun -np N --oversubscribe."""
import os
import shlex


def mpirun(ranks, mpiexec=None):
    """The command prefix that starts `ranks` ranks: [launcher, flag, N, pre-flags...]."""
    exe = mpiexec or os.environ.get("CFDDEM_MPIEXEC", "mpirun")
    flag = os.environ.get("CFDDEM_MPIEXEC_NUMPROC_FLAG", "-np")
    pre = shlex.split(os.environ.get("CFDDEM_MPIEXEC_PREFLAGS", "--oversubscribe"))
    return [exe, flag, str(ranks), *pre]
