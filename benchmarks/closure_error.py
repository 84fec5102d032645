"""How wrong the impedance closure is for one harmonic: the same run with its last assembled
harmonic k_r closed instead, relative to that harmonic's share of the result.

    mpirun -n 2 .venv/bin/python benchmarks/closure_error.py --aspect 1 --k2a 0.5,1,2,3 --g 0.02,0.3 \
        [--n-front 96] [--harmonics 16] [--json PATH]

Run A: the family's min_ppw (harmonics 1 … k_r assembled). Run B: the same assembled rows, k_r closed
(HarmonicSet reuse: no second assembly). For each result R = max|K|/K_st at β = 0 and 90°:
share = R_A − R_A without harmonic k_r (benchmarks/harmonic_content.shares), closure error
ΔR = R_B − R_A, and ε = |ΔR| / |share|: the relative error of the closure's share at the harmonic's
k·k2a (the data behind solvers.estimate.CLOSURE_ERROR).
"""
import argparse

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
import numpy as np  # noqa: E402

from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
import harness  # noqa: E402
from friction_table import make_case  # noqa: E402
from harmonic_content import shares  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    harness.friction_arguments(p, g="0.02,0.3", n_front="auto")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    rows = []
    for k2a in args.k2a:
        st = Setting(make_case(args, k2a))
        grid, full = st.contact_set(comm)
        if len(full.resolved) < 2:
            full.destroy()
            continue
        last = full.resolved[-1]
        k_r = int(grid.orders[last])
        ppw = st.operator(k_r).points_per_wavelength()
        c = st.case["contact"]
        closed = HarmonicSet(comm, st.operator, st.n, grid.orders, c["step"] * grid.rate,
                             st.closed_orders(grid.orders) + [k_r], reuse=full)
        for g in args.g:
            a = friction.solve(full, grid, st.n, g, c, comm, lambda m: None)
            b = friction.solve(closed, grid, st.n, g, c, comm, lambda m: None)
            if comm.rank:
                continue
            r_a, per = shares(st, grid, a["du_hat"])
            on_closure = [grid.orders[j] for j in closed.closure]
            r_b = np.array(st.peak_at_front(grid, st.sif(b["du_hat"], grid.orders, on_closure)))
            k_b = st.sif(b["du_hat"], grid.orders, on_closure)
            for kh in k_b:
                kh[last] = 0.0
            r_b0 = np.array(st.peak_at_front(grid, k_b))
            share = per[last] / 100
            eps = np.abs(r_b - r_a) / np.maximum(np.abs(share), 1e-12)
            print(f"a/b={st.a / st.b:g} k2a={k2a:g} g={g:g} k_r={k_r} (k·k2a = {k_r * k2a:g}, ppw {ppw:.1f}): "
                  f"share {100 * share[0]:+.3f} / {100 * share[1]:+.3f} %, closure error "
                  f"{100 * (r_b - r_a)[0]:+.3f} / {100 * (r_b - r_a)[1]:+.3f} %, eps {eps[0]:.3f} / {eps[1]:.3f}; its K dropped: {100 * (r_b0 - r_a)[0]:+.3f} / {100 * (r_b0 - r_a)[1]:+.3f} %", flush=True)
            rows.append({"a_over_b": st.a / st.b, "k2a": k2a, "g": g, "n_front": st.case["mesh"]["n_front"],
                         "k_r": k_r, "ppw": ppw, "share": share.tolist(), "R_assembled": r_a.tolist(),
                         "R_closed": r_b.tolist(), "R_closed_no_K": r_b0.tolist(), "eps": eps.tolist(),
                         "converged": [bool(a["converged"]), bool(b["converged"])]})
        closed.destroy()
        full.destroy()
    if args.json and comm.rank == 0:
        harness.write_json(args.json, rows)


if __name__ == "__main__":
    main()
