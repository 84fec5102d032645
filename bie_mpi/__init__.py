"""bie_mpi: PETSc/MPI batch solver for a dynamic crack problem.

Python API (app/api.py): `bie_mpi.solve(case_or_path, overrides=None, comm=None, verbose=False,
output=None) -> Result`, `bie_mpi.run_sweep(spec_path, jobs=1, ranks=2, out=None) -> curves`,
`bie_mpi.load(path) -> Result`, `bie_mpi.load_curves(path)`; `bie_mpi.Result`.
"""

# Must run before numpy / petsc4py are imported anywhere in this package:
# it picks the PETSc build (PETSC_DIR) and the BLAS thread count.
from bie_mpi.runtime import environment as _environment

_environment.prepare()

__version__ = "0.1.0"

# The API is imported on first use: `import bie_mpi` itself loads neither numpy nor PETSc.
_API = {"solve": "bie_mpi.app.api", "run_sweep": "bie_mpi.app.api", "load": "bie_mpi.app.api",
        "load_curves": "bie_mpi.app.api", "Result": "bie_mpi.results.result"}
__all__ = sorted(_API) + ["__version__"]


def __getattr__(name):
    if name in _API:
        import importlib
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'bie_mpi' has no attribute {name!r}")
