"""Frictional contact at several friction strengths sharing one set of factorisations.

    mpirun -n 2 .venv/bin/python benchmarks/friction_table.py --aspect 1 --k2a 0.05,1,3,5 \
        --g 0.001,0.02,0.3,0.9,2.0 [--element sqrt_quadratic] [--n-front auto] [--harmonics 16] [--lift 1] [--json PATH]

For each k2a the harmonics are assembled and factorised once (HarmonicSet), then the projection
loop runs for every g = kτ q_n/τ: prints iterations, loop time, |K_II/K_st|(β=0) and
|K_III/K_st|(β=90°) (max over the period) per g, and the set-up time per k2a.
"""
import argparse
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
import harness  # noqa: E402


def make_case(args, k2a):
    """The contact case of one frequency: the arguments' shape, mesh, harmonics and min_ppw."""
    return config.build_case(args.aspect, k2a, friction=harness.CASE_FRICTION, mesh={"element": args.element, "n_front": args.n_front},
                             contact={"harmonics": args.harmonics, "min_ppw": args.min_ppw, "lift": args.lift})


def table_row(st, grid, hset, state, g, loop, setup):
    """The figures of one friction strength (rank 0), printed as they are made."""
    c = st.case["contact"]
    r0, r90 = st.peak_at_front(grid, st.sif(state["du_hat"], grid.orders, fine=state.get("du_fine")))
    row = {"a_over_b": st.a / st.b, "k2a": st.k2a, "g": g, "iterations": state["iterations"],
           "converged": bool(state["converged"]), "loop_s": loop, "setup_s": setup,
           "N": st.n, "element": st.case["mesh"]["element"], "resolved": len(hset.resolved), "harmonics": c["harmonics"],
           "lifted": [int(k) for k in st.lifted_orders(grid.orders)],
           "lift_n_front": st.fine.case["mesh"]["n_front"] if st.fine is not None else 0,
           "KII_beta0": float(r0), "KIII_beta90": float(r90)}
    print(f"a/b={row['a_over_b']:g} k2a={st.k2a:<5g} g={g:<6g} iterations={row['iterations']:5d} "
          f"{'ok ' if row['converged'] else 'NO '} loop {loop:6.2f} s  |K_II/K_st|(0)={r0:.4f} "
          f"|K_III/K_st|(90)={r90:.4f}  (set-up {setup:.1f} s, {row['resolved']}/{c['harmonics']} "
          f"harmonics resolved, N={st.n})", flush=True)
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    harness.friction_arguments(p, g="0.001,0.02,0.3,0.9,2.0", n_front=config.default("mesh", "n_front"))
    p.add_argument("--lift", type=int, default=0, help="contact.lift: the first closed orders assembled on a finer mesh")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    rows = []
    for k2a in args.k2a:
        st = Setting(make_case(args, k2a))
        t0 = time.perf_counter()
        grid, hset = st.contact_set(comm)
        setup = time.perf_counter() - t0
        for g in args.g:
            t1 = time.perf_counter()
            state = friction.solve(hset, grid, st.n, g, st.case["contact"], comm, lambda m: None)
            loop = time.perf_counter() - t1
            if comm.rank == 0:
                rows.append(table_row(st, grid, hset, state, g, loop, setup))
        hset.destroy()
    if comm.rank == 0 and args.json:
        harness.write_json(args.json, rows)


if __name__ == "__main__":
    main()
