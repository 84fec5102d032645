"""What the tests of postprocess/plot_*.py share: small real runs solved in this process and written
as `python -m bie_mpi` writes them, a synthetic merged sweep file, running a script, reading its CSV."""
import csv

import h5py
import numpy as np
import yaml

import bie_mpi  # noqa: F401  (picks the PETSc build before petsc4py loads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app import drivers, provenance  # noqa: E402
from bie_mpi.results import writer  # noqa: E402
from mpi_util import REPO_ROOT, python_executable, run_command  # noqa: E402

POSTPROCESS = REPO_ROOT / "postprocess"
SCRIPT_TIMEOUT = 120       # one figure: ~2 s here
# A drawn figure with a few curves is tens of kB; an empty or failed one a few kB.
MIN_PNG_BYTES = 10_000
# Small meshes: ~1 s per no-contact run (95 quarter elements), ~1 s quarter / ~5 s whole crack with
# friction (4 harmonics).
NO_CONTACT_MESH = {"n_front": 64}
CONTACT = dict(friction=0.3, mesh={"n_front": 64}, contact={"harmonics": 4})
WHOLE = {"symmetry": "full"}


def solve_to(path, case):
    """Solve `case` on this process (COMM_SELF) and write its output file at `path`."""
    groups = drivers.solve_case(case, MPI.COMM_SELF)
    writer.write(str(path), provenance.provenance(case, MPI.COMM_SELF), groups)
    return path


def no_contact_run(path, **sections):
    return solve_to(path, config.build_case(1.0, 1.0, mesh=NO_CONTACT_MESH, **sections))


def contact_run(path, **sections):
    return solve_to(path, config.build_case(1.0, 1.0, **CONTACT, **sections))


def run_script(name, *args):
    """postprocess/NAME ARGS with the venv's python."""
    return run_command([python_executable(), str(POSTPROCESS / name), *map(str, args)], timeout=SCRIPT_TIMEOUT,
                       cwd=REPO_ROOT)


def ok(res):
    assert res.returncode == 0, f"exit {res.returncode}\nstdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    return res


def refused(res, *words):
    """res exited 2 with one line on stderr holding every word, and no traceback."""
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1, f"exit {res.returncode}\nstderr:\n{res.stderr}"
    assert "Traceback" not in res.stderr and all(w in lines[0] for w in words), lines[0]
    return lines[0]


def png_ok(path, shape=None):
    """A written, non-trivial PNG (of `shape` (rows, columns) pixels when given)."""
    import matplotlib.image
    assert path.is_file() and path.stat().st_size > MIN_PNG_BYTES, (path, path.stat().st_size if path.exists() else 0)
    if shape is not None:
        assert matplotlib.image.imread(path).shape[:2] == shape


def read_csv(path):
    """{column: list of text} of a CSV file with one header line."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}


def floats(values):
    return np.array([float(v) for v in values])


# The synthetic sweep: /curves/a_over_b=X/mesh.n_front=N/<label>, as bie_mpi.sweep merge writes it for
# a spec varying crack.b, load.k2a, mesh.n_front (two values: an extra level) and friction.
SWEEP_K2A = np.array([0.0, 0.5, 1.0, 1.5])
SWEEP_ASPECTS = (1.0, 1.5)
SWEEP_LEVELS = (96, 128)
SWEEP_FRICTION = (None, 0.1)
UNCONVERGED = (1.5, 128, 0.1, 2)   # (a/b, n_front, friction, index of k2a) of the one unconverged point


def sweep_values(ab, n_front, friction):
    """(KII ratio, KIII ratio) of one synthetic curve at SWEEP_K2A: distinct for every curve."""
    f = 0.0 if friction is None else friction
    base = 1.0 + 0.1 * SWEEP_K2A - 2.0 * f + 0.01 * (ab - 1.0) + 1e-4 * n_front
    return base, base * 1.01 + 0.003


def merged_sweep(path):
    """A merged sweep file in bie_mpi.sweep merge's layout (k2a stored unsorted, as a check)."""
    order = np.array([2, 0, 3, 1])
    with h5py.File(path, "w") as f:
        f.attrs["spec"] = yaml.safe_dump({"vary": {"crack.b": [1.0, 1 / 1.5], "mesh.n_front": list(SWEEP_LEVELS)}})
        for ab in SWEEP_ASPECTS:
            for n in SWEEP_LEVELS:
                for fr in SWEEP_FRICTION:
                    label = "no_contact" if fr is None else f"k_tau={fr:g}"
                    g = f.create_group(f"curves/a_over_b={ab:g}/mesh.n_front={n}/{label}")
                    kii, kiii = sweep_values(ab, n, fr)
                    conv = np.ones(len(SWEEP_K2A), bool)
                    if (ab, n, fr) == UNCONVERGED[:3]:
                        conv[UNCONVERGED[3]] = False
                    g["k2a"], g["KII_over_static_beta0"] = SWEEP_K2A[order], kii[order]
                    g["KIII_over_static_beta90"], g["converged"] = kiii[order], conv[order]
                    g["task"] = np.arange(len(SWEEP_K2A))[order]
                    g.attrs["b_over_a"] = 1.0 / ab
                    g.attrs["case"] = yaml.safe_dump({"crack": {"a": 1.0, "b": 1.0 / ab}})
                    g.attrs["differs"] = yaml.safe_dump({"mesh.n_front": n})
    return path
