"""How the edge closure's error falls with the order: the part of a run's closure error that the error
estimate's closure step does not see.

    mpirun -n 2 .venv/bin/python benchmarks/closure_tail.py --points 1:4,1:5.6 --n-front 128 [--json PATH]

For each point b/a:k2a, the seed sweep's case (jobs/seed_figs.yaml, both friction values in lockstep, contact.tol
1e-6, the estimate's 2K harmonics) on a fine mesh (n_front given, the run's band). Every harmonic that mesh resolves
is assembled once; R(L) takes the orders ≥ L back to the edge closure (HarmonicSet.closing: the same
factorisations), L = k_c, k_c + 2, …, from the run's first closed order k_c up to the fine mesh's own threshold.
δ_k = R(k + 2) − R(k) is the closure error of harmonic k as the fine mesh sees it. app.estimate's closure step
assembles the orders k_c … k_r − 2 (k_r: the first order the refined mesh, n_front × 4/3, closes), so it measures
Σ δ over those; the tail Σ δ over k ≥ k_r (as far as the fine mesh assembles) is what it leaves out. Prints R(L), the
step, the tail and |tail| / |step|. Resumable (points kept in the JSON are skipped).
"""

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
import numpy as np  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.estimate import peak  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
import harness  # noqa: E402
from mesh_rate import seed_case  # noqa: E402  (the seed sweep's case at 2K harmonics, tol 1e-6)


def first_closed(case, orders):
    """The lowest order the case's mesh puts on the closure (None: it assembles every one)."""
    closed = Setting(case).closed_orders(orders)
    return min(closed) if closed else None


def point(b, k2a, n_fine, comm):
    """{"levels": [L], "R": {L: [R per strength]}, "k_c", "k_r"} at one point (rank 0; None elsewhere)."""
    run, strengths = seed_case(b, k2a, None)
    grid = friction.TimeGrid(friction.odd_orders(run["contact"]["harmonics"]))
    k_c = first_closed(run, grid.orders)
    k_r = first_closed(seed_case(b, k2a, config.refined_n_front(run["mesh"]["n_front"]))[0], grid.orders)
    fine = Setting(seed_case(b, k2a, n_fine)[0])
    own = fine.closed_orders(grid.orders)
    shifts = fine.case["contact"]["step"] * grid.rate
    hset = HarmonicSet(comm, fine.operator, fine.n, grid.orders, shifts, own)
    top = min(own) if own else int(grid.orders[-1]) + 2
    levels = list(range(k_c, top + 1, 2))
    out, starts = {}, None
    for L in levels:
        closed = [int(k) for k in grid.orders if k >= L]
        view = hset.closing(closed, fine.operator, shifts) if L < top else hset
        states = friction.solve_many(view, grid, fine.n, strengths, fine.case["contact"], comm, lambda m: None, starts)
        if comm.rank == 0:
            out[L] = [peak(fine, grid, s, closed).tolist() for s in states]
            starts = [s["z"] for s in states]
            print(f"a/b={1 / b:g} k2a={k2a:g} n_front={n_fine} ({fine.n} points) closed from {L}: "
                  + "; ".join(f"g={g:g} {r[0]:.5f}/{r[1]:.5f} ({s['iterations']} it)"
                              for g, r, s in zip(strengths, out[L], states)), flush=True)
    hset.destroy()
    if comm.rank != 0:
        return None
    return {"key": f"b={b:g} k2a={k2a:g}", "n_front": n_fine, "strengths": strengths, "k_c": k_c, "k_r": k_r,
            "top": top, "levels": levels, "R": {str(L): v for L, v in out.items()}}


def summary(runs):
    """Per strength and result: the step (k_c → k_r), the tail (k_r → the fine mesh's threshold), their ratio."""
    lines = []
    for r in runs:
        R = {int(L): np.array(v) for L, v in r["R"].items()}
        k_r = min(r["k_r"] or r["top"], r["top"])
        for i, g in enumerate(r["strengths"]):
            ref = R[r["top"]][i]
            step, tail = R[k_r][i] - R[r["k_c"]][i], R[r["top"]][i] - R[k_r][i]
            deltas = [R[L + 2][i] - R[L][i] for L in r["levels"][:-1]]
            for j, name in enumerate(("K_II", "K_III")):
                with np.errstate(divide="ignore", invalid="ignore"):
                    ratio = abs(tail[j]) / abs(step[j])
                lines.append(f"{r['key']} g={g:g} {name}: delta_k (k = {r['k_c']}, {r['k_c'] + 2}, ...) "
                             + " ".join(f"{100 * d[j] / ref[j]:+.3f}" for d in deltas)
                             + f" %; step (to k_r = {r['k_r']}) {100 * step[j] / ref[j]:+.3f} %, tail "
                             f"{100 * tail[j] / ref[j]:+.3f} %, |tail|/|step| {ratio:.2f}")
    return lines


def fine_argument(parser):
    parser.add_argument("--n-front", type=int, default=128, help="the fine mesh's n_front (the run's band keys)")


if __name__ == "__main__":
    harness.points_main(__doc__.splitlines()[0], "1:4,1:5.6,0.5:4.5,0.5:5.5",
                        lambda args, b, k2a, comm: point(b, k2a, args.n_front, comm), summary, fine_argument)
