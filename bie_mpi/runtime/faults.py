"""The injected-fault test hook, to exercise the abort path for real.

`BIE_MPI_FAULT_RANK=r` makes rank r raise `InjectedFault` right after PETSc is initialised, while
the other ranks go on into the run and block in its first collective: the abort path (one line,
every rank taken down) is then exercised. Unset (the default), it does nothing.
`BIE_MPI_FAULT_STAGE=check` raises instead inside rank 0's input check (an unexpected exception
before the verdict is broadcast); `BIE_MPI_FAULT_STAGE=task` with `BIE_MPI_FAULT_TASK=i` inside sweep
task i (a worker dying in one of its tasks).
"""
import os

FAULT_RANK_ENV = "BIE_MPI_FAULT_RANK"
FAULT_STAGE_ENV = "BIE_MPI_FAULT_STAGE"
FAULT_TASK_ENV = "BIE_MPI_FAULT_TASK"


class InjectedFault(RuntimeError):
    """Raised by the BIE_MPI_FAULT_RANK test hook."""


def inject(comm, stage="run", task=None):
    """The test hook: raise InjectedFault on rank BIE_MPI_FAULT_RANK at `stage` (default: after PETSc init;
    stage "task": in sweep task `task` when it is BIE_MPI_FAULT_TASK)."""
    rank = os.environ.get(FAULT_RANK_ENV)
    if rank is None or os.environ.get(FAULT_STAGE_ENV, "run") != stage:
        return
    if stage == "task" and os.environ.get(FAULT_TASK_ENV) != str(task):
        return
    if comm.rank == int(rank):
        raise InjectedFault(f"injected fault ({FAULT_RANK_ENV}={rank}, stage {stage})")
