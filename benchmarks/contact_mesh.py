"""Mesh convergence of the SIFs with friction: why mesh.richardson_n_front is refused with contact.

    mpirun -n 2 .venv/bin/python benchmarks/contact_mesh.py [--json benchmarks/results/contact_mesh.json]

k2a = 5, g = kτ q_n/τ = 0.3, 2 odd harmonics (k = 1, 3) all assembled (contact.min_ppw = 0, so that
every mesh models the same harmonics), tip estimator on 2 and 4 rows, n_front 176, 256, 384, penny
and a/b = 2: max over the period of |K_II/K_st|(β = 0), |K_III/K_st|(β = 90°). The two-mesh
extrapolation 176 → 256 is compared with Richardson (order 1) over 256/384. Resumable (runs kept in
the JSON are skipped); ~4 min here.
"""
import argparse
import json
import os
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import case as casemod, friction, run  # noqa: E402
from bie_mpi.sif import FrontStations, even_extrapolate  # noqa: E402

K2A, G, HARMONICS, MESHES, SHAPES, ROWS = 5.0, 0.3, 2, (176, 256, 384), (1.0, 0.5), (2, 4)


def solve(aspect, n_front, comm):
    raw = {"material": dict(casemod.SEED_MATERIAL), "crack": {"a": 1.0, "b": aspect}, "load": {"k2a": K2A},
           "mesh": {"n_front": n_front},
           "contact": {"friction": G, "normal_pressure": 1.0, "harmonics": HARMONICS, "min_ppw": 0.0,
                       "report_every": 10 ** 9}, "output": {"path": "unused.h5"}}
    case = casemod.validate(raw)
    st = run.Setting(case)
    t0 = time.perf_counter()
    grid, hset = st.contact_set(comm)
    state = friction.solve(hset, grid, st.mesh.n, G, case["contact"], comm, lambda m: None)
    hset.destroy()
    if comm.rank != 0:
        return None
    values = {}
    first = st.beta < np.pi / 2
    for rows in ROWS:
        k_ii, k_iii = FrontStations(st.mesh, rows).sif(state["du_hat"], st.mat.nu)
        peaks = [run._ratio(grid.peak(grid.to_samples(k[..., st.order])), st.static[i]) for i, k in enumerate((k_ii, k_iii))]
        values[f"tip{rows}"] = (float(even_extrapolate(st.beta[first], peaks[0][first], 0.0)),
                                float(even_extrapolate(st.beta[first], peaks[1][first], np.pi / 2)))
    return {"aspect": aspect, "n_front": n_front, "time_s": time.perf_counter() - t0,
            "iterations": int(state["iterations"]), "converged": bool(state["converged"]), "values": values}


def summary(runs):
    """Lines: per shape and estimator, each mesh, the two-mesh 176 → 256 value and the 256/384 reference."""
    def rich(n1, n2, v1, v2):
        return v2 + (v2 - v1) * (1 / n2) / (1 / n1 - 1 / n2)
    out = []
    for aspect in SHAPES:
        by = {r["n_front"]: r for r in runs if r["aspect"] == aspect}
        if not all(n in by for n in MESHES):
            continue
        for est in (f"tip{r}" for r in ROWS):
            v = {n: by[n]["values"][est] for n in MESHES}
            ref = [rich(256, 384, v[256][i], v[384][i]) for i in (0, 1)]
            two = [rich(176, 256, v[176][i], v[256][i]) for i in (0, 1)]
            err = lambda x: "/".join(f"{100 * (x[i] / ref[i] - 1):+.2f}" for i in (0, 1))  # noqa: E731
            out.append(f"a/b={1 / aspect:g} {est}: " + "  ".join(f"{n}: {err(v[n])} %" for n in MESHES)
                       + f"  two meshes 176->256: {err(two)} %  (reference 256/384: {ref[0]:.5f} {ref[1]:.5f})")
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default="benchmarks/results/contact_mesh.json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = []
    if comm.rank == 0 and os.path.exists(args.json):
        with open(args.json) as fh:
            runs = json.load(fh)["runs"]
    runs = comm.bcast(runs, root=0)
    done = {(r["aspect"], r["n_front"]) for r in runs}
    for aspect in SHAPES:
        for n_front in MESHES:
            if (aspect, n_front) in done:
                continue
            rec = solve(aspect, n_front, comm)
            if comm.rank == 0:
                runs.append(rec)
                print(rec, flush=True)
                with open(args.json + ".tmp", "w") as fh:
                    json.dump({"runs": runs}, fh, indent=1)
                os.replace(args.json + ".tmp", args.json)
    if comm.rank == 0:
        print("\n".join(summary(runs)))


if __name__ == "__main__":
    main()
