"""How much each harmonic moves the friction result: the share of every odd harmonic in max|K|/K_st.

    mpirun -n 2 .venv/bin/python benchmarks/harmonic_content.py --aspect 1 --k2a 1,3,5 --g 0.02,0.3 \
        [--element sqrt_quadratic] [--n-front auto] [--harmonics 16] [--min-ppw auto] [--json PATH]

For each (k2a, g) the converged loop gives the SIF harmonics K̂_k at β = 0 (K_II) and 90° (K_III);
the share of harmonic k is R − R_k, R = max over the period |Σ_j K̂_j e^{ijθ}|/K_st and R_k the same
without harmonic k (in %), printed with how harmonic k was treated (assembled or impedance closure)
and its elements per shear wavelength on the mesh.
"""
import argparse
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
import numpy as np  # noqa: E402

from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
import harness  # noqa: E402
from friction_table import make_case  # noqa: E402


def shares(st, grid, du_hat):
    """(R0, R90) and per harmonic (share at β = 0, share at 90°) in % of K_st."""
    k_hat = st.sif(du_hat, grid.orders)
    full = np.array(st.peak_at_front(grid, k_hat))
    out = []
    for j in range(len(grid.orders)):
        drop = [kh.copy() for kh in k_hat]
        for kh in drop:
            kh[j] = 0.0
        out.append(100 * (full - np.array(st.peak_at_front(grid, drop))))
    return full, out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    harness.friction_arguments(p, g="0.02,0.3", n_front="auto")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    rows = []
    for k2a in args.k2a:
        st = Setting(make_case(args, k2a))
        grid, hset = st.contact_set(comm)
        ppw = [st.operator(k).points_per_wavelength() for k in grid.orders]
        for g in args.g:
            t0 = time.perf_counter()
            state = friction.solve(hset, grid, st.n, g, st.case["contact"], comm, lambda m: None)
            if comm.rank:
                continue
            full, per = shares(st, grid, state["du_hat"])
            print(f"a/b={st.a / st.b:g} k2a={k2a:g} g={g:g} N={st.n}: R = {full[0]:.5f} / {full[1]:.5f} "
                  f"({state['iterations']} it, {time.perf_counter() - t0:.1f} s)", flush=True)
            for j, k in enumerate(grid.orders):
                how = "assembled" if j in hset.resolved else "closure"
                if max(abs(per[j])) >= 0.005:
                    print(f"    k={k:2d} {how:9s} ppw {ppw[j]:5.1f}: share {per[j][0]:+.3f} % / {per[j][1]:+.3f} %")
            rows.append({"a_over_b": st.a / st.b, "k2a": k2a, "g": g, "N": st.n, "element": st.case["mesh"]["element"],
                         "n_front": st.case["mesh"]["n_front"], "R": full.tolist(),
                         "orders": grid.orders.tolist(), "ppw": ppw, "resolved": [int(j) for j in hset.resolved],
                         "share_percent": [s.tolist() for s in per]})
        hset.destroy()
    if args.json and comm.rank == 0:
        harness.write_json(args.json, rows)


if __name__ == "__main__":
    main()
