"""What the benchmark scripts share: comma-separated arguments and those of the friction loops,
the placeholder kτ of their cases, PETSc options for one block, wall times taken on all ranks at
once, and result files written by rank 0 (whole, or run by run so that a rerun resumes).

The scripts run as `python benchmarks/NAME.py`, so this folder is on sys.path; a script the tests
load by file (benchmarks/conditioning.py) adds it itself. benchmarks/machine.py (run as
`python -m bie_mpi.bench`) stands alone.
"""
import argparse
import contextlib
import json
import os
import time

from bie_mpi import config

# kτ of the contact case of a benchmark whose loops take each friction strength g = kτ q_n/τ as an
# argument: a placeholder (the matrices and the harmonics do not depend on it).
CASE_FRICTION = 0.3


def floats(text):
    """The numbers of a comma-separated list ("0.05,1,3" -> [0.05, 1.0, 3.0])."""
    return [float(v) for v in text.split(",") if v]


def ints(text):
    """The integers of a comma-separated list ("56,64" -> [56, 64])."""
    return [int(v) for v in text.split(",") if v]


def wall(comm, f):
    """(wall seconds, f()) with every rank starting and stopping together (a barrier either side)."""
    comm.Barrier()
    t0 = time.perf_counter()
    out = f()
    comm.Barrier()
    return time.perf_counter() - t0, out


@contextlib.contextmanager
def petsc_options(values):
    """Global PETSc options {name: value} for the block, deleted afterwards (what DenseSystem reads
    when it makes and factorises its matrix)."""
    from petsc4py import PETSc
    opts = PETSc.Options()
    for k, v in values.items():
        opts[k] = v
    try:
        yield
    finally:
        for k in values:
            opts.delValue(k)


def write_json(path, data):
    """Write data to path (indented JSON), creating its folder; call on rank 0 only."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as fh:
        json.dump(data, fh, indent=1)


def load_runs(path, comm):
    """The runs of a resumable result file {"runs": [...]} on every rank ([] when there is none yet)."""
    runs = []
    if comm.rank == 0 and os.path.exists(path):
        with open(path) as fh:
            runs = json.load(fh)["runs"]
    return comm.bcast(runs, root=0)


def save_runs(path, runs):
    """Replace the resumable result file by {"runs": runs} in one step (a killed run leaves the old
    file whole); call on rank 0 only."""
    write_json(path + ".tmp", {"runs": list(runs)})
    os.replace(path + ".tmp", path)


def resume_points(points, path, comm, compute):
    """The runs of the resumable result file `path` (None: none) and of each point "b/a:k2a" of `points` (comma-
    separated) it lacks, computed by compute(b, k2a, comm) (collective; rank 0's run kept) and the file rewritten
    after each; the runs on rank 0."""
    runs = load_runs(path, comm) if path else []
    done = {r["key"] for r in runs}
    for item in points.split(","):
        b, k2a = (float(v) for v in item.split(":"))
        key = f"b={b:g} k2a={k2a:g}"
        if key not in done:
            done.add(key)
            run = compute(b, k2a, comm)
            if comm.rank == 0:
                runs.append(run)
                if path:
                    save_runs(path, runs)
    return runs


def points_main(description, points, compute, summary, add_arguments=None):
    """The command line of a resumable points benchmark: --points (default `points`), its own arguments
    (add_arguments(parser)), --json; compute(args, b, k2a, comm) per missing point (resume_points), then the lines
    of summary(runs) printed on rank 0."""
    from mpi4py import MPI
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--points", default=points, help="b/a:k2a, comma-separated")
    if add_arguments:
        add_arguments(p)
    p.add_argument("--json", help="results file (resumed)")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = resume_points(args.points, args.json, comm, lambda b, k2a, c: compute(args, b, k2a, c))
    if comm.rank == 0:
        print("\n".join(summary(runs)))


def _auto_or(typ):
    """An argument type: `auto` or a number."""
    return lambda text: text if text == "auto" else typ(text)


def friction_arguments(parser, g, n_front):
    """The arguments of the friction-loop benchmarks: crack shape, frequencies, friction strengths
    g = kτ q_n/τ and the contact case's mesh and harmonics (defaults: the case schema's)."""
    parser.add_argument("--aspect", type=float, default=1.0, help="b/a")
    parser.add_argument("--k2a", type=floats, default=floats("0.05,1,3,5"))
    parser.add_argument("--g", type=floats, default=floats(g), help="kτ q_n/τ values")
    parser.add_argument("--element", default="sqrt_quadratic", help="mesh.element (default: the shipped cases')")
    parser.add_argument("--n-front", type=_auto_or(int), default=n_front, help="auto: the family's")
    parser.add_argument("--harmonics", type=_auto_or(int), default=config.default("contact", "harmonics"),
                        help="auto: 16 below k2a 0.8, else 64")
    parser.add_argument("--min-ppw", type=_auto_or(float), default=config.default("contact", "min_ppw"),
                        help="auto: the family's")
    parser.add_argument("--json")
