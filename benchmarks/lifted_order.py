"""What lifting the first closed orders onto a finer mesh buys: the run's R with them on the edge closure
against R with them assembled on a finer mesh F (solvers.lifted, app.lift), the friction law on the run's points.

    mpirun -n 2 .venv/bin/python benchmarks/lifted_order.py --points 1:5.6,1:5 [--count 1] [--json PATH]

For each point b/a:k2a, the seed sweep's case (jobs/seed_figs.yaml, both friction values in lockstep, contact.tol
1e-6, the estimate's 2K harmonics) on its own mesh C, then with contact.lift = count: the first `count` orders C
closes are assembled on the mesh that config.lift_n_front gives for the highest of them (C's band keys). Prints R (K_II(0), K_III(90°)) of both, their difference
in % of R, the lifted harmonics' assembly and LU seconds and the loops' iterations. The difference is to be set
against benchmarks/closure_tail.py's δ_k of the lifted orders (the closure's error of those orders as n_front 128
sees it, all harmonics on it), which the lift removes. Resumable (points kept in the JSON are skipped).
"""
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])

from bie_mpi.app.estimate import peak  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
import harness  # noqa: E402
from mesh_rate import seed_case  # noqa: E402  (the seed sweep's case at 2K harmonics, tol 1e-6)


def count_argument(parser):
    parser.add_argument("--count", type=int, default=1, help="how many of the first closed orders to lift")


def _loops(st, grid, hset, strengths, comm):
    """The loops' states in lockstep and their wall seconds."""
    t0 = time.perf_counter()
    states = friction.solve_many(hset, grid, st.n, strengths, st.case["contact"], comm, lambda m: None)
    return states, time.perf_counter() - t0


def point(b, k2a, count, comm):
    """{"R_run", "R_lift", "lifted", ...} at one point (rank 0; None elsewhere)."""
    run, strengths = seed_case(b, k2a, None)
    st = Setting(run)
    grid, hset = st.contact_set(comm)
    plain, t_plain = _loops(st, grid, hset, strengths, comm)
    hset.destroy()
    lifted = Setting({**run, "contact": {**run["contact"], "lift": count}})
    t0 = time.perf_counter()
    grid, hset = lifted.contact_set(comm)
    t_setup = time.perf_counter() - t0
    orders = lifted.lifted_orders(grid.orders)
    timing = comm.gather({k: v for k, v in hset.per_harmonic.items() if k in orders}, root=0)
    states, t_lift = _loops(lifted, grid, hset, strengths, comm)
    hset.destroy()
    if comm.rank != 0:
        return None
    out = {"key": f"b={b:g} k2a={k2a:g}", "n_front": run["mesh"]["n_front"], "n_fine": lifted.fine.case["mesh"]["n_front"],
           "points": [st.n, lifted.fine.n], "strengths": strengths, "lifted": orders,
           "R_run": [peak(st, grid, s).tolist() for s in plain], "R_lift": [peak(lifted, grid, s).tolist() for s in states],
           "iterations": [[int(s["iterations"]) for s in plain], [int(s["iterations"]) for s in states]],
           "seconds": {"loops_run": t_plain, "setup_lift": t_setup, "loops_lift": t_lift},
           "lifted_harmonics": {str(k): v for t in timing for k, v in t.items()}}
    print("\n".join(summary([out])), flush=True)
    return out


def summary(runs):
    """Per point and strength: R of the run and of the lifted run, their difference in % of R."""
    lines = []
    for r in runs:
        for g, a, b in zip(r["strengths"], r["R_run"], r["R_lift"]):
            d = [100 * (y - x) / y for x, y in zip(a, b)]
            lines.append(f"{r['key']} g={g:g} n_front {r['n_front']}, k = {r['lifted']} lifted to {r['n_fine']}: "
                         f"R {a[0]:.5f}/{a[1]:.5f} -> {b[0]:.5f}/{b[1]:.5f} ({d[0]:+.3f} / {d[1]:+.3f} %)")
        lines.append(f"{r['key']}: iterations {r['iterations'][0]} -> {r['iterations'][1]}; seconds {r['seconds']}; "
                     f"lifted harmonics {r['lifted_harmonics']}")
    return lines


if __name__ == "__main__":
    harness.points_main(__doc__.splitlines()[0], "1:5.6,1:5,0.5:4.5,1:4",
                        lambda args, b, k2a, comm: point(b, k2a, args.count, comm), summary, count_argument)
