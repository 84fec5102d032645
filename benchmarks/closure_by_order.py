"""What the edge closure by order costs: R of both seed friction values with contact.closure_from as given
(0: every harmonic the mesh resolves is assembled) on a given mesh.

    mpirun -n 2 .venv/bin/python benchmarks/closure_by_order.py --aspect 1 --k2a 1 --n-front 40 --closure-from 13

Prints R = |K_II/K_st|(0) / |K_III/K_st|(90°) for kτ = 0.02 and 0.3 (q_n = τ = 1, contact.tol 1e-6 as in
jobs/seed_figs.yaml), the loops in lockstep on one set of harmonics, with how many were assembled.
"""
import argparse

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
import harness  # noqa: E402

FRICTIONS = (0.02, 0.3)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=float, default=1.0, help="b/a")
    p.add_argument("--k2a", type=harness.floats, default=harness.floats("1"))
    p.add_argument("--n-front", type=int, required=True)
    p.add_argument("--closure-from", type=int, required=True)
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    for k2a in args.k2a:
        case = config.build_case(args.aspect, k2a, FRICTIONS[0], mesh={"element": "sqrt_quadratic", "n_front": args.n_front},
                                 contact={"tol": 1e-6, "closure_from": args.closure_from})
        st = Setting(case)
        grid, hset = st.contact_set(comm)
        states = friction.solve_many(hset, grid, st.n, FRICTIONS, case["contact"], comm, lambda m: None)
        if comm.rank == 0:
            for g, s in zip(FRICTIONS, states):
                r = st.peak_at_front(grid, st.sif(s["du_hat"], grid.orders))
                print(f"a/b={1 / args.aspect:g} k2a={k2a:g} n_front={args.n_front} closure_from={args.closure_from} "
                      f"assembled {len(hset.resolved)}/{len(grid.orders)} g={g:g}: R = {r[0]:.5f} / {r[1]:.5f} "
                      f"({s['iterations']} it)", flush=True)
        hset.destroy()


if __name__ == "__main__":
    main()
