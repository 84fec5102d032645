"""The injected-fault test hook, to exercise the abort path for real.

`BIE_MPI_FAULT_RANK=r` makes rank r raise `InjectedFault` right after PETSc is initialised, while
the other ranks go on into the run and block in its first collective: the abort path (one line,
every rank taken down) is then exercised. Unset (the default), it does nothing.
`BIE_MPI_FAULT_STAGE=check` raises instead inside rank 0's input check (an unexpected exception
before the verdict is broadcast).
"""
import os

FAULT_RANK_ENV = "BIE_MPI_FAULT_RANK"
FAULT_STAGE_ENV = "BIE_MPI_FAULT_STAGE"


class InjectedFault(RuntimeError):
    """Raised by the BIE_MPI_FAULT_RANK test hook."""


def inject(comm, stage="run"):
    """The test hook: raise InjectedFault on rank BIE_MPI_FAULT_RANK at `stage` (default: after PETSc init)."""
    rank = os.environ.get(FAULT_RANK_ENV)
    if rank is None or os.environ.get(FAULT_STAGE_ENV, "run") != stage:
        return
    if comm.rank == int(rank):
        raise InjectedFault(f"injected fault ({FAULT_RANK_ENV}={rank}, stage {stage})")
