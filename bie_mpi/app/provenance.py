"""Root attributes of every output file: versions, PETSc build, ranks and the resolved case."""
import numpy as np
from petsc4py import PETSc

from .. import __version__, config


def provenance(case, comm):
    """Root attributes of every output file."""
    return {"bie_mpi_version": __version__, "case": config.dump(case),
            "petsc_version": "%d.%d.%d" % PETSc.Sys.getVersion(),
            "scalar_type": np.dtype(PETSc.ScalarType).name, "mpi_size": comm.size}
