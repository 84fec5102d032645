"""Faults: signals, the injected-fault test hook, unused PETSc options, and the condition estimate.

- `install_signal_handlers()`: SIGTERM / SIGINT (a scheduler's time limit, Ctrl-C) raise
  `Interrupted` (a BaseException, like KeyboardInterrupt, so no `except Exception` swallows it) in
  the main thread of each rank; the second signal is ignored so clean-up (output.write removing its
  temporary file) is not cut short. __main__ turns it into one line and exit status 128 + signal
  (143 SIGTERM, 130 SIGINT).
- `inject(comm)`: the **test hook** `BIE_MPI_FAULT_RANK=r` makes rank r raise `InjectedFault`
  right after PETSc is initialised, while the other ranks go on into the run and block in its
  first collective: the abort path (one line, every rank taken down) is then exercised for real.
  Unset (the default), it does nothing. `BIE_MPI_FAULT_STAGE=check` raises instead inside rank 0's
  input check (an unexpected exception before the verdict is broadcast).
- `unused_petsc_options()`: the options PETSc was given that nothing queried (misspelled, or for
  an object this run does not create), read with PetscOptionsLeftGet from the loaded libpetsc.
- `cond1_dense(a)` / `cond1_rows(...)`: 1-norm condition estimates of a factorised harmonic
  (LAPACK ?gecon for a whole matrix; a distributed lower bound from the rows block and solves), and
  `conditioning_message(...)` the one-line report naming the harmonic. See docs/reliability.md for
  where run.py / harmonics.py should call them.
"""
import ctypes
import os
import re
import signal

import numpy as np

FAULT_RANK_ENV = "BIE_MPI_FAULT_RANK"
FAULT_STAGE_ENV = "BIE_MPI_FAULT_STAGE"
# cond1 above this is reported as ill-conditioned: ~1/√eps, where LU loses half the digits
# (the operators here have cond ~1e2–1e3, tests/test_mpi_runs.py).
ILL_CONDITIONED = 1e8


class Interrupted(BaseException):
    """SIGTERM or SIGINT arrived; `signum` says which."""

    def __init__(self, signum):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_status(self):
        return 128 + self.signum


class InjectedFault(RuntimeError):
    """Raised by the BIE_MPI_FAULT_RANK test hook."""


def _handler(signum, frame):
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, signal.SIG_IGN)  # one clean-up, not two
    raise Interrupted(signum)


def install_signal_handlers():
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, _handler)


def inject(comm, stage="run"):
    """The test hook: raise InjectedFault on rank BIE_MPI_FAULT_RANK at `stage` (default: after PETSc init)."""
    rank = os.environ.get(FAULT_RANK_ENV)
    if rank is None or os.environ.get(FAULT_STAGE_ENV, "run") != stage:
        return
    if comm.rank == int(rank):
        raise InjectedFault(f"injected fault ({FAULT_RANK_ENV}={rank}, stage {stage})")


def one_line(exc):
    """`Type: message` on one line; a multi-line message (PETSc's traceback) keeps its first and last lines."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    if len(lines) > 1:
        last = re.sub(r"^\[\d+\]\s*", "", lines[-1])
        text = f"{lines[0]}: {last}"
    else:
        text = lines[0] if lines else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _libpetsc():
    with open("/proc/self/maps") as fh:
        for line in fh:
            path = line.split()[-1]
            if "/libpetsc" in path and ".so" in path:
                return ctypes.CDLL(path)
    return None


def unused_petsc_options():
    """[(name, value or None)] PETSc options never queried in this process; None if it cannot tell."""
    try:
        from petsc4py import PETSc
        lib = _libpetsc()
        if lib is None:
            return None
        int_t = ctypes.c_int64 if np.dtype(PETSc.IntType).itemsize == 8 else ctypes.c_int32
        n = int_t()
        names, values = ctypes.POINTER(ctypes.c_char_p)(), ctypes.POINTER(ctypes.c_char_p)()
        args = (None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values))
        for f in (lib.PetscOptionsLeftGet, lib.PetscOptionsLeftRestore):
            f.argtypes = [ctypes.c_void_p] * 4
            f.restype = ctypes.c_int
        if lib.PetscOptionsLeftGet(*args):
            return None
        left = [(names[i].decode(), None if values[i] is None else values[i].decode()) for i in range(n.value)]
        lib.PetscOptionsLeftRestore(*args)
        return left
    except (OSError, AttributeError, ImportError, ValueError):
        return None


def unused_options_message(left):
    """One line naming the unused options, or None."""
    if not left:
        return None
    words = ", ".join(f"-{k}" + ("" if v is None else f" {v}") for k, v in left)
    return (f"WARNING: PETSc options not used (misspelled, or for something this run does not create): "
            f"{words}")


# --- condition estimates ------------------------------------------------------------------------

def cond1_dense(a):
    """1-norm condition number estimate of a square matrix (LAPACK ?getrf + ?gecon); inf if singular."""
    from scipy.linalg import lapack
    a = np.asarray(a)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"cond1_dense: need a square matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        return np.inf
    dtype = np.result_type(a.dtype, np.float64)
    getrf, gecon = lapack.get_lapack_funcs(("getrf", "gecon"), (a.astype(dtype, copy=False),))
    anorm = np.abs(a).sum(axis=0).max()
    lu, piv, info = getrf(a.astype(dtype))
    if info > 0 or anorm == 0:
        return np.inf
    rcond, info = gecon(lu, anorm, norm="1")
    return np.inf if rcond == 0 else 1.0 / rcond


def cond1_rows(block, rows, shift, solve, comm, probes=3, seed=0):
    """Lower-bound estimate of cond1(S), S = H + shift·I, distributed by rows, after S is factorised.

    block: this rank's rows of H (m, n), global row indices `rows` (m,) (DenseSystem.block and .rows;
    every row on exactly one rank); solve(rhs) → S⁻¹ rhs for a full vector on every rank
    (DenseSystem.solve, collective).
    ‖S‖₁ exactly (column sums, allreduce); ‖S⁻¹‖₁ ≥ max over probes of ‖S⁻¹b‖₁/‖b‖₁ (LINPACK-style
    probes: random ±1 vectors and the column of the largest column sum), so the result never
    overstates the condition; a singular S shows as inf or a huge value. Two smooth probes (every
    unknown 1; every second unknown 1, i.e. one slip component uniform) catch the large action of
    S⁻¹ on smooth slips (the smallest singular values of the hypersingular operator): without them
    the estimate was 0.03 × the exact cond1 on a/b = 2 meshes (tests/test_conditioning.py).
    """
    from mpi4py import MPI
    block = np.asarray(block)
    m, n = block.shape
    colsum = np.abs(block).sum(axis=0)
    if shift:
        diag = block[np.arange(m), rows]
        colsum[rows] += np.abs(diag + shift) - np.abs(diag)
    colsum = comm.allreduce(colsum, op=MPI.SUM)
    s_norm = float(colsum.max())
    rng = np.random.default_rng(seed)
    inv_norm = 0.0
    vectors = [rng.choice([-1.0, 1.0], size=n) for _ in range(probes)]
    vectors += [np.ones(n), np.tile([1.0, 0.0], n // 2 + 1)[:n]]
    e = np.zeros(n)
    e[int(np.argmax(colsum))] = 1.0
    vectors.append(e)
    for b in vectors:
        x = solve(b.astype(complex))
        if not np.all(np.isfinite(x)):
            return np.inf
        inv_norm = max(inv_norm, float(np.abs(x).sum() / np.abs(b).sum()))
    return s_norm * inv_norm


def conditioning_message(order, cond, limit=ILL_CONDITIONED):
    """One line for an ill-conditioned or singular harmonic, or None when cond <= limit."""
    if np.isfinite(cond) and cond <= limit:
        return None
    what = "singular" if not np.isfinite(cond) else "ill-conditioned"
    est = "inf" if not np.isfinite(cond) else f"{cond:.3g}"
    return (f"WARNING: harmonic k = {order}: the factorised operator is {what} (1-norm condition "
            f"estimate {est} > {limit:.0e}); results for this harmonic lose digits: refine mesh.n_front "
            f"or check the physics (a k2a at an eigenfrequency of the discrete operator?)")
