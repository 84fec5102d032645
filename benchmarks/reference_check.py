"""The default setting against the independent values of ../shared/reference/README.md (and the exact
static ratio 1 at k2a = 0): |K_II/K_st| at beta = 0 and |K_III/K_st| at beta = 90 deg, penny and a/b = 2.

    .venv/bin/mpirun -n 2 .venv/bin/python benchmarks/reference_check.py [--set mesh.n_front=64 ...]

--set overrides a case key for every run (e.g. the front ring split: mesh.band_rings=2, mesh.front_ratio=0.5,
mesh.interior_ratio=1). The last line gives the largest |error| in %.
"""
import argparse
import os
import time

import bie_mpi
from mpi4py import MPI

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REF = {1: (1.14264, 1.13711, 1.05575, 1.07785), 2: (1.23556, 1.17948, 1.15484, 1.26710), 3: (0.92172, 0.69539, 1.16863, 1.29633),
       4: (0.76902, 0.74347, 1.10016, 0.94601), 5: (0.48147, 0.91758, 0.81682, 0.57707), 6: (0.36253, 0.54039, 0.63206, 0.49300)}
p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a case key for every run")
overrides = p.parse_args().set
worst = 0.0
for case, col in ((f"{ROOT}/cases/penny.yaml", 0), (f"{ROOT}/cases/ellipse_a2.yaml", 2)):
    for k in [0] + list(REF):
        t = time.perf_counter()
        r = bie_mpi.solve(case, overrides=overrides + [f"load.k2a={float(k)}"])
        w = time.perf_counter() - t
        if MPI.COMM_WORLD.rank == 0:
            ref = (1.0, 1.0) if k == 0 else REF[k][col:col + 2]
            e = [100 * (a / b - 1) for a, b in zip(r.peak_ratios, ref)]
            worst = max(worst, *map(abs, e))
            print(f"{case} k2a={k}: KII {r.peak_ratios[0]:.5f} ({e[0]:+.3f} %), KIII {r.peak_ratios[1]:.5f} ({e[1]:+.3f} %), {w:.1f} s", flush=True)
if MPI.COMM_WORLD.rank == 0:
    print(f"largest |error| {worst:.3f} %")
