"""Choose the PETSc build, the BLAS threading and glibc's malloc thresholds *before* numpy/petsc4py load.

:func:`prepare` is called first thing by ``bie_mpi/__init__.py``, so
``import bie_mpi`` (and ``python -m bie_mpi``) sets things up before any
numerics module is imported.  This module must therefore import nothing but
the standard library.

Rules
-----
* A "cluster module" is left alone: if ``PETSC_DIR`` is already set, or
  ``petsc4py`` is importable on its own (pip/conda/Spack/module build), nothing
  about PETSc is changed.
* Otherwise the Debian build is used:
  ``/usr/lib/petscdir/petsc3.*/<triplet>-{complex,real}`` (highest version
  wins), chosen by ``BIE_MPI_SCALAR`` = ``complex`` (default) | ``real``.
  ``PETSC_DIR`` is exported (so child processes agree) and the build's
  ``lib/python3/dist-packages`` is put at the front of ``sys.path``: Debian's
  ``petsc4py.pth`` only reads ``PETSC_DIR`` at interpreter start-up, so setting
  the variable alone would be too late.
* Under MPI with more than one rank (``OMPI_COMM_WORLD_SIZE`` or ``PMI_SIZE``
  > 1), ``OPENBLAS_NUM_THREADS`` and ``OMP_NUM_THREADS`` default to 1 so ranks
  do not oversubscribe the cores.  Values already set are kept.
* On glibc, arrays below MMAP_THRESHOLD come from the heap and up to TRIM_THRESHOLD of
  freed heap is kept (``mallopt``), unless ``MALLOC_MMAP_THRESHOLD_`` / ``MALLOC_TRIM_THRESHOLD_``
  are set.  The projection loop's temporaries at 64 harmonics are 1–5 MB (128 samples × points × 2);
  at glibc's defaults (128 kB, raised dynamically, trimmed at twice that) they are mapped and trimmed
  again and again, and the kernel zero-fills every page on first touch: ``zf + ff − c @ dzf`` of
  Anderson's step on 320 000 doubles took 4.5 ms against 0.7 ms (docs/performance.md, "The seed sweep").

The scalar type cannot be switched once ``petsc4py.PETSc`` has been imported
in a process; choose it through the environment of a new process.
"""

from __future__ import annotations

import ctypes
import glob
import importlib.util
import os
import re
import sys
import warnings

__all__ = ["prepare", "debian_petsc_dir", "mpi_world_size", "SCALAR_ENV", "STATE"]

SCALAR_ENV = "BIE_MPI_SCALAR"
DEFAULT_SCALAR = "complex"
VALID_SCALARS = ("complex", "real")
DEBIAN_PETSC_ROOT = "/usr/lib/petscdir"
# Debian's default alternative (only present with libpetsc*-dev / petsc-dev).
DEBIAN_DEFAULT_LINK = "/usr/lib/petsc"

# glibc mallopt parameters and the values set (bytes): arrays above 16 MB (the penny's matrices from n_front 64 on) stay
# mapped and go back to the system on free; at most 64 MB of freed heap is kept.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD = 16 << 20
TRIM_THRESHOLD = 64 << 20

#: What the last :func:`prepare` call decided (for diagnostics / logging).
STATE: dict = {}


def _version_key(path: str):
    m = re.search(r"petsc(\d+(?:\.\d+)*)", path)
    return tuple(int(x) for x in m.group(1).split(".")) if m else ()


def debian_petsc_dir(scalar: str = DEFAULT_SCALAR, root: str = DEBIAN_PETSC_ROOT):
    """Return the newest Debian PETSc build directory for ``scalar``, or None.

    Matches ``<root>/petsc3.*/*-linux-gnu-<scalar>`` (not the petsc64 builds,
    whose 64-bit indices we do not use), preferring this machine's triplet.
    """
    if scalar not in VALID_SCALARS:
        raise ValueError(f"scalar must be one of {VALID_SCALARS}, got {scalar!r}")
    cands = [
        d
        for d in glob.glob(os.path.join(root, "petsc3.*", f"*-{scalar}"))
        if os.path.isdir(os.path.join(d, "lib", "python3", "dist-packages", "petsc4py"))
    ]
    if not cands:
        return None
    multiarch = getattr(sys.implementation, "_multiarch", None)
    cands.sort(
        key=lambda d: (_version_key(d), bool(multiarch) and os.path.basename(d).startswith(multiarch))
    )
    return cands[-1]


def _scalar_of_debian_dir(path: str):
    """'complex'/'real' if ``path`` is a Debian PETSc build dir, else None."""
    real = os.path.realpath(path)
    if not real.startswith(DEBIAN_PETSC_ROOT + os.sep):
        return None
    for s in VALID_SCALARS:
        if os.path.basename(real.rstrip(os.sep)).endswith("-" + s):
            return s
    return None


def mpi_world_size() -> int:
    """Number of MPI ranks as told by the launcher (1 if not under MPI).

    OpenMPI's mpirun sets OMPI_COMM_WORLD_SIZE; MPICH/Hydra and Intel MPI set
    PMI_SIZE.
    """
    for var in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        val = os.environ.get(var, "").strip()
        if val:
            try:
                return int(val)
            except ValueError:
                continue
    return 1


def _petsc4py_origin():
    """Directory petsc4py would be imported from, or None (no import done)."""
    try:
        spec = importlib.util.find_spec("petsc4py")
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if spec.submodule_search_locations:
        return list(spec.submodule_search_locations)[0]
    return spec.origin


def _requested_scalar() -> str:
    raw = os.environ.get(SCALAR_ENV, "").strip().lower()
    if not raw:
        return DEFAULT_SCALAR
    if raw not in VALID_SCALARS:
        raise ValueError(
            f"{SCALAR_ENV}={os.environ[SCALAR_ENV]!r} is not valid: use 'complex' or 'real'"
        )
    return raw


def _prepare_threads():
    if mpi_world_size() > 1:
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
            os.environ.setdefault(var, "1")
        STATE["threads"] = "one BLAS/OpenMP thread per rank (unless set)"
        if "numpy" in sys.modules:
            warnings.warn(
                "bie_mpi: numpy was imported before bie_mpi; OPENBLAS_NUM_THREADS may not take effect",
                RuntimeWarning,
                stacklevel=3,
            )


def _prepare_petsc():
    scalar = _requested_scalar()  # validate even when we leave PETSc alone
    STATE["scalar_requested"] = scalar

    petsc_dir = os.environ.get("PETSC_DIR")
    if petsc_dir:
        STATE["petsc"] = "PETSC_DIR already set: left alone"
        STATE["petsc_dir"] = petsc_dir
        s = _scalar_of_debian_dir(petsc_dir)
        if s is not None and SCALAR_ENV in os.environ and s != scalar:
            warnings.warn(
                f"bie_mpi: PETSC_DIR={petsc_dir} is a {s} build but {SCALAR_ENV}={scalar}; "
                "PETSC_DIR wins. Unset PETSC_DIR to let bie_mpi choose.",
                RuntimeWarning,
                stacklevel=3,
            )
        return

    origin = _petsc4py_origin()
    if origin is not None and not os.path.realpath(origin).startswith(
        (DEBIAN_DEFAULT_LINK + os.sep, os.path.realpath(DEBIAN_PETSC_ROOT) + os.sep)
    ):
        # Importable without our help and not a Debian build: a cluster/pip module.
        STATE["petsc"] = f"petsc4py importable from {origin}: left alone"
        return

    if "petsc4py" in sys.modules:
        STATE["petsc"] = "petsc4py already imported: too late to choose a build"
        return

    target = debian_petsc_dir(scalar)
    if target is None:
        STATE["petsc"] = f"no Debian {scalar} PETSc build under {DEBIAN_PETSC_ROOT}: nothing done"
        return

    os.environ["PETSC_DIR"] = target
    os.environ.pop("PETSC_ARCH", None)
    site_dir = os.path.join(target, "lib", "python3", "dist-packages")
    if site_dir in sys.path:
        sys.path.remove(site_dir)
    sys.path.insert(0, site_dir)
    importlib.invalidate_caches()
    STATE["petsc"] = f"Debian {scalar} build chosen"
    STATE["petsc_dir"] = target


def _prepare_malloc():
    if not sys.platform.startswith("linux") or "MALLOC_MMAP_THRESHOLD_" in os.environ or "MALLOC_TRIM_THRESHOLD_" in os.environ:
        STATE["malloc"] = "left alone"
        return
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the C library the interpreter runs on
    except (OSError, AttributeError):        # not glibc
        STATE["malloc"] = "no mallopt: left alone"
        return
    ok = mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1 and mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
    STATE["malloc"] = f"mmap threshold {MMAP_THRESHOLD >> 20} MB, trim threshold {TRIM_THRESHOLD >> 20} MB" if ok else "mallopt refused"


def prepare() -> dict:
    """Set up PETSc selection, threading and malloc; safe to call more than once.

    Returns a copy of :data:`STATE` describing what was decided.
    """
    STATE.clear()
    _prepare_petsc()
    _prepare_threads()
    _prepare_malloc()
    return dict(STATE)
