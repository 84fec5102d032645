"""Mesh refinement study: SIF error against the exact static values (penny, a/b = 2) and the
dynamic penny check values, with the observed convergence rate.

    .venv/bin/python benchmarks/refinement.py [--json PATH] [--n-front 64,96,128,192,256]

Runs on one rank (COMM_SELF); prints one row per mesh and the least-squares rate of |error| in h.
"""
import argparse
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.drivers import solve_case  # noqa: E402
import harness  # noqa: E402

# Independent semi-analytical values for the penny, ν = 0.25 (../shared/reference/README.md).
PENNY_CHECK = {1.0: (1.1426, 1.1371), 2.0: (1.2356, 1.1795)}


# The band of the study (the ellipse sizes from 176 up are what 4 rings admit: bem.mesh.min_n_front).
BAND_RINGS = 4


def make_case(aspect, k2a, n_front, method="tip"):
    """One mesh (no two-mesh extrapolation) of the refinement sequence, SIFs by `method`."""
    return config.build_case(aspect, k2a, mesh={"n_front": n_front, "band_rings": BAND_RINGS},
                             solver={"sif_method": method})


def observed_rates(rows):
    """Print the least-squares rate of |error| in h per quantity (when every error is non-zero)."""
    for key in ("err_KII_beta0", "err_KIII_beta90"):
        h = np.array([r["h"] for r in rows])
        e = np.abs([r[key] for r in rows])
        if len(rows) >= 2 and np.all(e > 0):
            rate = np.polyfit(np.log(h), np.log(e), 1)[0]
            print(f"    {key}: observed rate |err| ~ h^{rate:.2f}")


def study(aspect, k2a, n_fronts, method="tip"):
    rows = []
    for nf in n_fronts:
        case = make_case(aspect, k2a, nf, method)
        t = time.perf_counter()
        groups = solve_case(case, MPI.COMM_SELF)
        wall = time.perf_counter() - t
        attrs = groups["sif"][1]
        ref = PENNY_CHECK[k2a] if k2a else (1.0, 1.0)
        e2 = attrs["KII_max_over_static_beta0"] / ref[0] - 1
        e3 = attrs["KIII_max_over_static_beta90"] / ref[1] - 1
        n = len(groups["mesh"][0]["areas"])
        rows.append({"aspect": aspect, "k2a": k2a, "n_front": nf, "N": n, "h": 1.0 / nf,
                     "err_KII_beta0": e2, "err_KIII_beta90": e3, "wall_s": wall})
        print(f"a/b={1/aspect:g} k2a={k2a:g} n_front={nf:4d} N={n:5d}  err K_II(0)={e2:+.4%}  "
              f"err K_III(90)={e3:+.4%}  {wall:6.1f} s", flush=True)
    observed_rates(rows)
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json")
    p.add_argument("--n-front", type=harness.ints, default=harness.ints("64,96,128,192,256"))
    p.add_argument("--ellipse-n-front", type=harness.ints, default=harness.ints("176,256,352"))
    p.add_argument("--method", default=config.default("solver", "sif_method"))
    args = p.parse_args()
    rows = study(1.0, 0.0, args.n_front, args.method)
    rows += study(0.5, 0.0, args.ellipse_n_front, args.method)
    for k2a in PENNY_CHECK:
        rows += study(1.0, k2a, args.n_front, args.method)
    if args.json:
        harness.write_json(args.json, rows)


if __name__ == "__main__":
    main()
