"""Iterations and time of the friction loops: shipped DR + Anderson, plain DR, the seed's plain projection.

    mpirun -n 2 .venv/bin/python benchmarks/projection_stability.py [--k2a 0.05,1,3,5] \
        [--g 0.02,0.3,0.9] [--gamma 0.05,0.25,1,4] [--n-front 128] [--harmonics 16] \
        [--max-iter 2000] [--json PATH]

For each k2a the harmonics are assembled once and factorised twice: S_k = H_k + γλ_k (the shipped
step, for friction.solve with Anderson memory 5 and 0) and S_k = H_k (projection_baseline.solve, at
every γ); both sets serve every g = kτ q_n/τ. Per run: iterations to max|y − q|/g < tol, whether it
converged, diverged (the baseline's DIVERGED stop) or ran out of iterations, final and best
residual, max_growth (the largest residual over the best before it), loop time, |K_II/K_st|(β=0), |K_III/K_st|(β=90°), and max|q − q_shipped|/g.
"""
import argparse
import json
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config as casemod  # noqa: E402
from bie_mpi.solve import friction  # noqa: E402
from bie_mpi.solve import projection_baseline  # noqa: E402
from bie_mpi.solve.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.solve.friction import odd_orders  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402


class SharedRows:
    """An Operator whose rows are computed once and serve both factorisations (shifted, unshifted)."""

    def __init__(self, op):
        self.op, self.store = op, {}

    def __getattr__(self, name):
        return getattr(self.op, name)

    def block(self, lo, hi):
        if (lo, hi) not in self.store:
            self.store[(lo, hi)] = self.op.block(lo, hi)
        return self.store[(lo, hi)]


def methods(c, gammas, shifted, plain):
    """(name, γ, loop, harmonic set, options): the shipped loop first (the reference)."""
    out = [("DR+Anderson(%d)" % c["anderson"], c["step"], friction.solve, shifted, c),
           ("DR", c["step"], friction.solve, shifted, dict(c, anderson=0))]
    return out + [("plain", gm, projection_baseline.solve, plain, dict(c, step=gm)) for gm in gammas]


def peaks(st, grid, state):
    """|K_II/K_st|(β=0), |K_III/K_st|(β=90°), max over the period."""
    return st.peak_at_front(grid, st.sif(state["du_hat"]))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=float, default=1.0, help="b/a")
    p.add_argument("--k2a", default="0.05,1,3,5")
    p.add_argument("--g", default="0.02,0.3,0.9", help="kτ q_n/τ values")
    p.add_argument("--gamma", default="0.05,0.25,1,4", help="steps of the plain projection [μ/a per radian]")
    p.add_argument("--n-front", type=int, default=128)
    p.add_argument("--harmonics", type=int, default=16)
    p.add_argument("--max-iter", type=int, default=2000)
    p.add_argument("--tol", type=float, default=1e-8)
    p.add_argument("--min-ppw", type=float, default=10.0)
    p.add_argument("--json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    gammas = [float(v) for v in args.gamma.split(",")]
    rows, setups = [], []
    for k2a in [float(v) for v in args.k2a.split(",")]:
        raw = {"material": dict(casemod.SEED_MATERIAL), "crack": {"a": 1.0, "b": args.aspect},
               "load": {"k2a": k2a}, "mesh": {"n_front": args.n_front},
               "contact": {"friction": 0.3, "normal_pressure": 1.0, "harmonics": args.harmonics,
                           "min_ppw": args.min_ppw, "report_every": 10 ** 9, "max_iter": args.max_iter,
                           "tol": args.tol},
               "output": {"path": "unused.h5"}}
        case = casemod.validate(raw)
        c = case["contact"]
        st = Setting(case)
        grid = friction.TimeGrid(odd_orders(c["harmonics"]))
        ops = {k: SharedRows(st.operator(k)) for k in grid.orders}
        t0 = time.perf_counter()
        shifted = HarmonicSet(comm, ops.get, st.mesh.n, grid.orders, c["step"] * grid.rate, c["min_ppw"])
        t1 = time.perf_counter()
        plain = HarmonicSet(comm, ops.get, st.mesh.n, grid.orders, 0 * grid.rate, c["min_ppw"])
        setup = {"k2a": k2a, "shifted_s": t1 - t0, "unshifted_s": time.perf_counter() - t1, "N": st.mesh.n,
                 "resolved": len(shifted.resolved)}
        setups.append(setup)
        if comm.rank == 0:
            print(f"k2a={k2a:g}: N={st.mesh.n}, {setup['resolved']}/{c['harmonics']} harmonics resolved, "
                  f"set-up {setup['shifted_s']:.1f} s (assembly + shifted LU) + {setup['unshifted_s']:.1f} s "
                  f"(unshifted LU)", flush=True)
        for g in [float(v) for v in args.g.split(",")]:
            q_ref = None
            for name, gamma, loop, hset, opts in methods(c, gammas, shifted, plain):
                t2 = time.perf_counter()
                state = loop(hset, grid, st.mesh.n, g, opts, comm, lambda m: None)
                elapsed = time.perf_counter() - t2
                if comm.rank != 0:
                    continue
                q_ref = state["q"] if q_ref is None else q_ref
                h = state["history"]
                k_ii, k_iii = peaks(st, grid, state)
                row = {"method": name, "gamma": gamma, "k2a": k2a, "g": g, "iterations": state["iterations"],
                       "converged": bool(state["converged"]), "diverged": bool(state.get("diverged", False)),
                       "final_residual": float(h[-1]), "best_residual": float(np.min(h)),
                       "max_growth": float(np.max(h / np.minimum.accumulate(h))), "loop_s": elapsed,
                       "KII_beta0": k_ii, "KIII_beta90": k_iii,
                       "q_diff_vs_shipped": float(np.max(np.abs(state["q"] - q_ref)) / g)}
                rows.append(row)
                status = "ok " if row["converged"] else ("DIV" if row["diverged"] else "NO ")
                print(f"k2a={k2a:<5g} g={g:<5g} {name:16s} γ={gamma:<5g} it={row['iterations']:5d} {status} "
                      f"res {row['final_residual']:.1e} (best {row['best_residual']:.1e}) {elapsed:6.2f} s  "
                      f"K_II {k_ii:.5f} K_III {k_iii:.5f}  |q−q_DRA|/g {row['q_diff_vs_shipped']:.1e}", flush=True)
        shifted.destroy()
        plain.destroy()
    if comm.rank == 0 and args.json:
        settings = {"aspect": args.aspect, "n_front": args.n_front, "harmonics": args.harmonics,
                    "max_iter": args.max_iter, "tol": args.tol, "min_ppw": args.min_ppw, "ranks": comm.size,
                    "diverged_factor": projection_baseline.DIVERGED}
        with open(args.json, "w") as fh:
            json.dump({"settings": settings, "setup": setups, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
