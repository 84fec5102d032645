"""Frictional contact at several friction strengths sharing one set of factorisations.

    mpirun -n 2 .venv/bin/python benchmarks/friction_table.py --aspect 1 --k2a 0.05,1,3,5 \
        --g 0.001,0.02,0.3,0.9,2.0 [--n-front 256] [--harmonics 16] [--json PATH]

For each k2a the harmonics are assembled and factorised once (HarmonicSet), then the projection
loop runs for every g = kτ q_n/τ: prints iterations, loop time, |K_II/K_st|(β=0) and
|K_III/K_st|(β=90°) (max over the period) per g, and the set-up time per k2a.
"""
import argparse
import json
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config as casemod  # noqa: E402
from bie_mpi.solve import friction  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=float, default=1.0, help="b/a")
    p.add_argument("--k2a", default="0.05,1,3,5")
    p.add_argument("--g", default="0.001,0.02,0.3,0.9,2.0", help="kτ q_n/τ values")
    p.add_argument("--n-front", type=int, default=256)
    p.add_argument("--harmonics", type=int, default=16)
    p.add_argument("--min-ppw", type=float, default=10.0)
    p.add_argument("--json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    rows = []
    for k2a in [float(v) for v in args.k2a.split(",")]:
        raw = {"material": dict(casemod.SEED_MATERIAL), "crack": {"a": 1.0, "b": args.aspect},
               "load": {"k2a": k2a}, "mesh": {"n_front": args.n_front},
               "contact": {"friction": 0.3, "normal_pressure": 1.0, "harmonics": args.harmonics,
                           "min_ppw": args.min_ppw, "report_every": 10 ** 9},
               "output": {"path": "unused.h5"}}
        case = casemod.validate(raw)
        c = case["contact"]
        st = Setting(case)
        t0 = time.perf_counter()
        grid, hset = st.contact_set(comm)
        setup = time.perf_counter() - t0
        for g in [float(v) for v in args.g.split(",")]:
            t1 = time.perf_counter()
            state = friction.solve(hset, grid, st.mesh.n, g, c, comm, lambda m: None)
            loop = time.perf_counter() - t1
            if comm.rank == 0:
                k_hat = st.sif(state["du_hat"])
                r0, r90 = st.peak_at_front(grid, k_hat)
                row = {"a_over_b": 1 / args.aspect, "k2a": k2a, "g": g, "iterations": state["iterations"],
                       "converged": bool(state["converged"]), "loop_s": loop, "setup_s": setup,
                       "N": st.mesh.n, "resolved": len(hset.resolved), "harmonics": c["harmonics"],
                       "KII_beta0": float(r0), "KIII_beta90": float(r90)}
                rows.append(row)
                print(f"a/b={row['a_over_b']:g} k2a={k2a:<5g} g={g:<6g} iterations={row['iterations']:5d} "
                      f"{'ok ' if row['converged'] else 'NO '} loop {loop:6.2f} s  |K_II/K_st|(0)={r0:.4f} "
                      f"|K_III/K_st|(90)={r90:.4f}  (set-up {setup:.1f} s, {row['resolved']}/{c['harmonics']} "
                      f"harmonics resolved, N={st.mesh.n})", flush=True)
        hset.destroy()
    if comm.rank == 0 and args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
