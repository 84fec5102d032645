"""Small solved cases shared by the file-layout and xarray tests (tests/unit/results): result groups of
bie_mpi.app.drivers.solve_case on COMM_SELF (about a second each here), computed once per session."""
import functools

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.drivers import solve_case  # noqa: E402

# n_front 64 (95 elements in the quarter), 4 odd harmonics (16 time samples): layout, not accuracy.
MESH = {"n_front": 64}
HARMONICS = 4


@functools.lru_cache(maxsize=None)
def case(kind):
    """The resolved case of `kind`: "free" (no contact, piecewise constants), "weighted" (no contact, the
    default family), "contact" (k_tau = 0.3, k2a = 1), "quasi_static" (k_tau = 0.3, k2a = 0)."""
    if kind == "free":
        return config.build_case(1.0, 1.0, mesh=MESH)
    if kind == "weighted":
        return config.build_case(1.0, 1.0, mesh={"element": "sqrt_quadratic", "n_front": 32})
    k2a = {"contact": 1.0, "quasi_static": 0.0}[kind]
    return config.build_case(1.0, k2a, friction=0.3, mesh=MESH, contact={"harmonics": HARMONICS})


@functools.lru_cache(maxsize=None)
def _groups(kind):
    return solve_case(case(kind), MPI.COMM_SELF)


def groups(kind):
    """{name: (datasets, attrs)} of `kind` (a fresh outer dict: callers may add groups)."""
    return dict(_groups(kind))
