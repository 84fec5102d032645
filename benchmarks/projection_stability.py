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
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers import projection_baseline  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
import harness  # noqa: E402


# The study's mesh and iteration budget (the plain projection is given up on after MAX_ITER).
N_FRONT, MAX_ITER = 128, 2000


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
    return st.peak_at_front(grid, st.sif(state["du_hat"], grid.orders))


def make_case(args, k2a):
    """The contact case of one frequency (kτ harness.CASE_FRICTION: the loops take g per run)."""
    return config.build_case(args.aspect, k2a, friction=harness.CASE_FRICTION, mesh={"n_front": args.n_front},
                             contact={"harmonics": args.harmonics, "min_ppw": args.min_ppw,
                                      "max_iter": args.max_iter, "tol": args.tol})


def set_up(st, comm):
    """(grid, shifted set, unshifted set, set-up figures): the rows assembled once, factorised twice."""
    c = st.case["contact"]
    grid = friction.TimeGrid(odd_orders(c["harmonics"]))
    ops = {k: SharedRows(st.operator(k)) for k in grid.orders}
    t0 = time.perf_counter()
    shifted = HarmonicSet(comm, ops.get, st.mesh.n, grid.orders, c["step"] * grid.rate, st.closed_orders(grid.orders))
    t1 = time.perf_counter()
    plain = HarmonicSet(comm, ops.get, st.mesh.n, grid.orders, 0 * grid.rate, st.closed_orders(grid.orders))
    setup = {"k2a": st.k2a, "shifted_s": t1 - t0, "unshifted_s": time.perf_counter() - t1, "N": st.mesh.n,
             "resolved": len(shifted.resolved)}
    if comm.rank == 0:
        print(f"k2a={st.k2a:g}: N={st.mesh.n}, {setup['resolved']}/{c['harmonics']} harmonics resolved, "
              f"set-up {setup['shifted_s']:.1f} s (assembly + shifted LU) + {setup['unshifted_s']:.1f} s "
              f"(unshifted LU)", flush=True)
    return grid, shifted, plain, setup


def result_row(st, grid, state, name, gamma, g, elapsed, q_ref):
    """The figures of one run (rank 0); q_ref: the shipped loop's tractions at this (k2a, g)."""
    h = state["history"]
    k_ii, k_iii = peaks(st, grid, state)
    return {"method": name, "gamma": gamma, "k2a": st.k2a, "g": g, "iterations": state["iterations"],
            "converged": bool(state["converged"]), "diverged": bool(state.get("diverged", False)),
            "final_residual": float(h[-1]), "best_residual": float(np.min(h)),
            "max_growth": float(np.max(h / np.minimum.accumulate(h))), "loop_s": elapsed,
            "KII_beta0": k_ii, "KIII_beta90": k_iii,
            "q_diff_vs_shipped": float(np.max(np.abs(state["q"] - q_ref)) / g)}


def print_row(r):
    status = "ok " if r["converged"] else ("DIV" if r["diverged"] else "NO ")
    print(f"k2a={r['k2a']:<5g} g={r['g']:<5g} {r['method']:16s} γ={r['gamma']:<5g} it={r['iterations']:5d} {status} "
          f"res {r['final_residual']:.1e} (best {r['best_residual']:.1e}) {r['loop_s']:6.2f} s  "
          f"K_II {r['KII_beta0']:.5f} K_III {r['KIII_beta90']:.5f}  |q−q_DRA|/g {r['q_diff_vs_shipped']:.1e}",
          flush=True)


def run_friction(st, grid, shifted, plain, g, gammas, comm):
    """Every method at friction strength g: the rows (rank 0; [] elsewhere)."""
    rows, q_ref = [], None
    for name, gamma, loop, hset, opts in methods(st.case["contact"], gammas, shifted, plain):
        t0 = time.perf_counter()
        state = loop(hset, grid, st.mesh.n, g, opts, comm, lambda m: None)
        elapsed = time.perf_counter() - t0
        if comm.rank != 0:
            continue
        q_ref = state["q"] if q_ref is None else q_ref
        rows.append(result_row(st, grid, state, name, gamma, g, elapsed, q_ref))
        print_row(rows[-1])
    return rows


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    harness.friction_arguments(p, g="0.02,0.3,0.9", n_front=N_FRONT)
    p.add_argument("--gamma", type=harness.floats, default=harness.floats("0.05,0.25,1,4"),
                   help="steps of the plain projection [μ/a per radian]")
    p.add_argument("--max-iter", type=int, default=MAX_ITER)
    p.add_argument("--tol", type=float, default=config.default("contact", "tol"))
    return p.parse_args()


def main():
    args = parse_args()
    comm = MPI.COMM_WORLD
    rows, setups = [], []
    for k2a in args.k2a:
        st = Setting(make_case(args, k2a))
        grid, shifted, plain, setup = set_up(st, comm)
        setups.append(setup)
        for g in args.g:
            rows += run_friction(st, grid, shifted, plain, g, args.gamma, comm)
        shifted.destroy()
        plain.destroy()
    if comm.rank == 0 and args.json:
        settings = {"aspect": args.aspect, "n_front": args.n_front, "harmonics": args.harmonics,
                    "max_iter": args.max_iter, "tol": args.tol, "min_ppw": args.min_ppw, "ranks": comm.size,
                    "diverged_factor": projection_baseline.DIVERGED}
        harness.write_json(args.json, {"settings": settings, "setup": setups, "rows": rows})


if __name__ == "__main__":
    main()
