"""How far two output files of `python -m bie_mpi` are apart: every numeric dataset, largest
relative difference max|B − A| / max|A| per dataset, and the SIF attributes at the front.

    python postprocess/compare_runs.py A.h5 B.h5 [--tol 1e-12]

Exit status 0 when every dataset of A is in B with the same shape and within --tol (timings are
not compared), 1 when one differs, 2 on bad input. Used to show that a change of layout leaves the
results alone (docs/architecture.md, "Checked").
"""
import argparse
import sys

import h5py
import numpy as np

from h5input import InputError, open_h5

from bie_mpi.results.layout import GENERATED

PROG = "compare_runs"
# Groups whose values are measurements of the run, not results.
SKIP = ("timing",)
# Dimension scales without values of their own (an index 0..n-1) are the file's labels, not results:
# bie_mpi.results.layout.GENERATED.


def _datasets(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return {k: v for k, v in out.items() if k.split("/")[0] not in SKIP and k.split("/")[-1] not in GENERATED
            and np.issubdtype(np.asarray(v).dtype, np.number)}


def _attrs(f):
    if "sif" not in f:
        raise InputError(f"{f.filename}: no /sif group: not an output of python -m bie_mpi")
    return {f"sif@{k}": v for k, v in f["sif"].attrs.items() if isinstance(v, (float, np.floating))}


def compare(a, b):
    """[(name, relative difference or None when missing / reshaped)] for every dataset and SIF attribute of a."""
    da, db = _datasets(a), _datasets(b)
    da.update(_attrs(a))
    db.update(_attrs(b))
    rows = []
    for name, x in sorted(da.items()):
        y = db.get(name)
        if y is None or np.shape(x) != np.shape(y):
            rows.append((name, None))
            continue
        x, y = np.asarray(x), np.asarray(y)
        ok = np.isfinite(x) & np.isfinite(y)
        same_nan = np.array_equal(np.isnan(x), np.isnan(y))
        scale = np.max(np.abs(x[ok]), initial=0.0)
        diff = np.max(np.abs(x[ok] - y[ok]), initial=0.0) / scale if scale else float(np.max(np.abs(y[ok]), initial=0.0))
        rows.append((name, diff if same_nan else np.inf))
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--tol", type=float, default=1e-12, help="largest relative difference allowed")
    args = p.parse_args(argv)
    try:
        with open_h5(args.a) as a, open_h5(args.b) as b:
            rows = compare(a, b)
    except InputError as exc:
        print(exc, file=sys.stderr)
        return 2
    worst = 0.0
    for name, d in rows:
        print(f"{name:40s} {'missing or reshaped' if d is None else f'{d:.3e}'}")
        worst = np.inf if d is None else max(worst, d)
    print(f"{PROG}: largest relative difference {worst:.3e} (tolerance {args.tol:g})")
    return 0 if worst <= args.tol else 1


if __name__ == "__main__":
    sys.exit(main())
