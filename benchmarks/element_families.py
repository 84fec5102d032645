"""Speed against accuracy of the element families (mesh.element), judged by independent values.

    .venv/bin/mpirun -n 2 .venv/bin/python benchmarks/element_families.py [--json benchmarks/results/element_families.json]
    .venv/bin/python postprocess/plot_element_families.py benchmarks/results/element_families.json docs/figures/element_families.png

For each setting (family, n_front; everything else auto) and shape (penny, a/b = 2): one solve per
k2a = 0, 1, …, 6 through bie_mpi.solve on the ranks of this run. Error: |K_II/K_st| at β = 0 and
|K_III/K_st| at β = 90° against the exact static ratio 1 (k2a = 0) and the independent values of
../shared/reference/README.md (k2a ≥ 1). Time: the solve's own wall time (timing.total: set-up,
assembly, LU, solve, SIFs; start-up of the interpreter excluded, it is the same for all). The
elements per shear wavelength of each point, 2π/(k2a·h), h the mesh's element size, go with it
(the data behind contact.min_ppw per family). Runs are appended to the JSON as they finish; a rerun
skips those already there.
"""
import argparse
import json
import os
import time

import bie_mpi
from mpi4py import MPI

from bie_mpi.app.api import resolve
from bie_mpi.bem import mesh as meshmod

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# ../shared/reference/README.md: k2a → (penny K_II, penny K_III, a/b = 2 K_II, a/b = 2 K_III).
REF = {1: (1.14264, 1.13711, 1.05575, 1.07785), 2: (1.23556, 1.17948, 1.15484, 1.26710),
       3: (0.92172, 0.69539, 1.16863, 1.29633), 4: (0.76902, 0.74347, 1.10016, 0.94601),
       5: (0.48147, 0.91758, 0.81682, 0.57707), 6: (0.36253, 0.54039, 0.63206, 0.49300)}
SHAPES = ((1.0, "penny", 0), (0.5, "a/b = 2", 2))
# (label, overrides): the first version's default, its single meshes, and the new families.
# "constant 256+176" in the JSON is the first version's default, measured before its two-mesh
# extrapolation was retired (mesh.richardson_n_front); a rerun keeps that record and skips it.
SETTINGS = [("constant 176", {"mesh.element": "constant", "mesh.n_front": 176}),
            ("constant 256", {"mesh.element": "constant", "mesh.n_front": 256})]
SETTINGS += [(f"sqrt_constant {n}", {"mesh.element": "sqrt_constant", "mesh.n_front": n}) for n in (64, 128)]
SETTINGS += [(f"sqrt_quadratic {n}", {"mesh.element": "sqrt_quadratic", "mesh.n_front": n})
             for n in (40, 48, 56, 64, 72, 80, 96)]


def run_point(aspect, col, k, overrides):
    case = resolve(f"{ROOT}/cases/penny.yaml", {**overrides, "crack.b": aspect, "load.k2a": float(k),
                                               "output.path": "/tmp/element_families.h5"})
    r = bie_mpi.solve(case)
    if r is None:                                   # not rank 0
        return None
    ref = (1.0, 1.0) if k == 0 else REF[k][col:col + 2]
    errors = [a / b - 1 for a, b in zip(r.peak_ratios, ref)]
    h = meshmod.build(case).h
    ppw = None if k == 0 else 2 * 3.141592653589793 / (k * h)
    return {"errors": errors, "ratios": list(r.peak_ratios), "seconds": r.timing["total"], "ppw": ppw, "h": h}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=f"{ROOT}/benchmarks/results/element_families.json")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    done = json.load(open(args.json)) if os.path.exists(args.json) else {}
    for label, overrides in SETTINGS:
        for aspect, shape, col in SHAPES:
            key = f"{label} | {shape}"
            if key in done:
                continue
            t0 = time.perf_counter()
            try:
                points = {k: run_point(aspect, col, k, overrides) for k in range(7)}
            except meshmod.MeshError as exc:                     # e.g. a/b = 2 below the band's n_front
                if comm.rank == 0:
                    print(f"{key}: skipped ({exc})", flush=True)
                continue
            if comm.rank == 0:
                worst = max(abs(e) for p in points.values() for e in p["errors"])
                mean_s = sum(p["seconds"] for p in points.values()) / len(points)
                print(f"{key}: worst error {100 * worst:.3f} %, {mean_s:.2f} s per frequency "
                      f"({time.perf_counter() - t0:.0f} s)", flush=True)
                done[key] = {"label": label, "shape": shape, "overrides": overrides, "ranks": comm.size,
                             "points": {str(k): p for k, p in points.items()}}
                json.dump(done, open(args.json, "w"), indent=1)


if __name__ == "__main__":
    main()
