"""How the mesh step of the friction error estimate splits: the elements (closure held) and the closure.

    mpirun -n 2 .venv/bin/python benchmarks/mesh_rate.py --points 1:3,1:5,0.5:3,0.5:5 [--json benchmarks/results/mesh_rate.json]

For each point b/a:k2a, the seed sweep's case (jobs/seed_figs.yaml, both friction values in lockstep, contact.tol
1e-6) on its mesh n_front n and on n·4/3 and n·16/9 (config.refined_n_front), all at the estimate's 2K harmonics
(config.doubled_harmonics), R = max over the period |K_II/K_st|(0), |K_III/K_st|(90°):
  held   the harmonics the run's mesh closes stay closed on the finer meshes: only the elements change;
  own    each mesh closes what its own elements do not resolve (contact.min_ppw, closure_from refined as
         config.refined_case does): what app.estimate steps.
Prints the element rate p = log(|s1| / |s2|) / log(4/3) of the held steps s1 = R(4n/3) − R(n), s2 = R(16n/9) −
R(4n/3), and the closure step R_own − R_held on each finer mesh. Resumable (runs kept in the JSON are skipped).
"""
import argparse
import os

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
import numpy as np  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.app.sweep.spec import FRICTION_KEY, check_spec, spec_case  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
import harness  # noqa: E402

SPEC = os.path.join(os.path.dirname(__file__), "..", "jobs", "seed_figs.yaml")
TOL = 1e-6


def seed_case(b, k2a, n_front):
    """The seed sweep's case at (b, k2a) on n_front front pieces, 2K harmonics, closure_from refined as the
    estimate's finer mesh has it when n_front is not the run's."""
    spec, base, _, _ = check_spec(SPEC)
    frictions = [f for f in spec[FRICTION_KEY] if f is not None]
    case = spec_case(spec, base, {"crack.b": b, "load.k2a": k2a}, frictions[0])
    case = config.doubled_harmonics({**case, "contact": {**case["contact"], "tol": TOL}})
    strengths = [config.friction_strength(spec_case(spec, base, {"crack.b": b, "load.k2a": k2a}, f)) for f in frictions]
    if n_front is not None and n_front != case["mesh"]["n_front"]:
        case = {**case, "mesh": {**case["mesh"], "n_front": n_front},
                "contact": {**case["contact"], "closure_from": config.refined_closure_from(case["contact"]["closure_from"])}}
    return case, strengths


def _peaks(st, grid, hset, closed, strengths, comm):
    """[(R (2,), iterations, converged)] per strength, the loops in lockstep (rank 0; None elsewhere)."""
    states = friction.solve_many(hset, grid, st.n, strengths, st.case["contact"], comm,
                                 lambda m: print(m, flush=True) if os.environ.get("MESH_RATE_VERBOSE") else None)
    if comm.rank != 0:
        return None
    return [(np.asarray(st.peak_at_front(grid, st.sif(s["du_hat"], grid.orders, closed=closed))).tolist(), s["iterations"],
             bool(s["converged"])) for s in states]


def point(b, k2a, comm):
    """{mesh n_front: {"held": peaks, "own": peaks, "assembled": [held, own]}} at one point."""
    base_case, strengths = seed_case(b, k2a, None)
    n0 = base_case["mesh"]["n_front"]
    meshes = [n0, config.refined_n_front(n0), config.refined_n_front(config.refined_n_front(n0))]
    grid = friction.TimeGrid(friction.odd_orders(base_case["contact"]["harmonics"]))
    held = Setting(base_case).closed_orders(grid.orders)
    out = {}
    for n in meshes:
        case, _ = seed_case(b, k2a, n)
        st = Setting(case)
        shifts = case["contact"]["step"] * grid.rate
        hset = HarmonicSet(comm, st.operator, st.n, grid.orders, shifts, held)
        run = {"held": _peaks(st, grid, hset, held, strengths, comm), "assembled": [len(hset.resolved)]}
        own = st.closed_orders(grid.orders)
        if own != held:
            hset_own = HarmonicSet(comm, st.operator, st.n, grid.orders, shifts, own, reuse=hset)
            hset.destroy()
            hset = hset_own
            run["own"] = _peaks(st, grid, hset, own, strengths, comm)
        else:
            run["own"] = run["held"]
        run["assembled"].append(len(hset.resolved))
        hset.destroy()
        out[str(n)] = run
        if comm.rank == 0:
            print(f"a/b={1 / b:g} k2a={k2a:g} n_front={n} ({st.n} points) assembled {run['assembled']}: "
                  + "; ".join(f"g={g:g} held {h[0][0]:.5f}/{h[0][1]:.5f} own {o[0][0]:.5f}/{o[0][1]:.5f}"
                              for g, h, o in zip(strengths, run["held"], run["own"])), flush=True)
    return {"key": f"b={b:g} k2a={k2a:g}", "strengths": strengths, "meshes": meshes, "runs": out}


def summary(runs):
    """Per strength and result: the held steps, the element rate, the closure steps (relative to R)."""
    lines = []
    for r in runs:
        key = r["key"]
        n = [str(m) for m in r["meshes"]]
        for i, g in enumerate(r["strengths"]):
            R = [np.array(r["runs"][m]["held"][i][0]) for m in n]
            own = [np.array(r["runs"][m]["own"][i][0]) for m in n]
            s1, s2 = R[1] - R[0], R[2] - R[1]
            with np.errstate(divide="ignore", invalid="ignore"):
                p = np.log(np.abs(s1) / np.abs(s2)) / np.log(4 / 3)
            for j, name in enumerate(("K_II", "K_III")):
                lines.append(f"{key} g={g:g} {name}: held steps {100 * s1[j] / R[0][j]:+.3f} % {100 * s2[j] / R[0][j]:+.3f} %"
                             f" (p = {p[j]:.2f}); closure steps {100 * (own[1][j] - R[1][j]) / R[0][j]:+.3f} %"
                             f" {100 * (own[2][j] - R[2][j]) / R[0][j]:+.3f} %; estimate's step "
                             f"{100 * (own[1][j] - R[0][j]) / R[0][j]:+.3f} %")
    return lines


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--points", default="1:3,1:5,0.5:3,0.5:5", help="b/a:k2a, comma-separated")
    p.add_argument("--json", help="results file (resumed)")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = harness.resume_points(args.points, args.json, comm, point)
    if comm.rank == 0:
        print("\n".join(summary(runs)))


if __name__ == "__main__":
    main()
