"""bie_mpi: PETSc/MPI batch solver for a dynamic crack problem."""

# Must run before numpy / petsc4py are imported anywhere in this package:
# it picks the PETSc build (PETSC_DIR) and the BLAS thread count.
from bie_mpi.runtime import environment as _environment

_environment.prepare()

__version__ = "0.1.0"
