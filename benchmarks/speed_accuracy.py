"""Speed against accuracy: SIF error and wall time per knob, penny and a/b = 2, k2a ∈ {0, 1, 3, 5}.

    mpirun -n 2 .venv/bin/python benchmarks/speed_accuracy.py [--json benchmarks/results/speed_accuracy.json]
                                                            [--only mesh,grading,kernel,harmonics]

Knobs (everything else at its default):
  mesh       mesh.n_front over a refinement sequence (also the reference sequence, below); every SIF
             estimator (tip with 1–4 rows, sqrt, front) is read from the same solutions;
  grading    mesh.front_ratio (band ring width / front element length) at GRADING_N_FRONT, and for
             a/b = 2 the curvature grading mesh.front_grading α there (knob "curvature") and over a
             short refinement sequence without it (α = 0, knob "ungraded");
  kernel     series with n terms / closed form / hybrid at KERNEL_N_FRONT (k2a > 0);
  harmonics  contact (g = kτ q_n/τ = CONTACT_G) with K odd harmonics at CONTACT_N_FRONT.
The default mesh is also checked at k2a ∈ CHECK_K2A (n_front CHECK_SEQ for its reference), and the
reference itself at REF_CHECK by one finer mesh (knob "refcheck", ~4 min and ~20 GB on 2 ranks each).
Quantity: |K_II/K_st| at β = 0 and |K_III/K_st| at β = 90° (max over the period with contact);
the error of a run is the larger of the two relative errors against the reference.
Reference: k2a = 0 — the exact static values (Kassir–Sih), and Jenkins' 1 − g for contact;
k2a > 0 — Richardson extrapolation v ≈ v∞ + C h^p (h = 1/n_front, p fitted) over the three finest
meshes of the mesh sequence (in K for the harmonics knob, with h = 1/K); the same extrapolation
applied at k2a = 0 is compared with the exact values (postprocess/speed_accuracy.py prints it).
Runs are appended to the JSON as they finish; a rerun skips the runs already there (resumable);
`--retime 1,2` solves the finished runs of those shapes at the charted and checked k2a (K2A, CHECK_K2A) again and
keeps the new times (the values must repeat to REPEAT_RTOL), for times measured on an otherwise idle machine.
Times are wall seconds on the ranks this script runs on (assembly + LU + solve [+ loop]).
"""
import argparse
import json
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.solvers import dense as assembly  # noqa: E402
from bie_mpi import config  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.results.groups import ratio_to_static  # noqa: E402
from bie_mpi.bem.mesh import MeshError  # noqa: E402
from bie_mpi.bem.operator import Operator  # noqa: E402
from bie_mpi.results.sif import FrontStations  # noqa: E402
import harness  # noqa: E402

SHAPES = (1.0, 0.5)
K2A = (0.0, 1.0, 3.0, 5.0)
# The default mesh is also checked at these k2a (with the finer meshes its reference needs).
CHECK_K2A, CHECK_SEQ = (2.0, 4.0, 6.0), (176, 256, 384, 512)
# A check of the reference where it is least sharp (a/b = 2, k2a = 4, 5): one finer mesh, knob "refcheck".
REF_CHECK = {"aspect": 0.5, "k2a": (4.0, 5.0), "n_front": 640}
# The refinement sequences (n_front); a/b = 2 needs n_front ≥ 176 for a 4-ring band (bem.mesh.min_n_front).
MESH_SEQ = {1.0: (96, 128, 176, 192, 256, 384, 512), 0.5: (176, 256, 320, 384, 512)}
GRADING_N_FRONT, FRONT_RATIOS = {1.0: 192, 0.5: 256}, (0.5, 0.75, 1.5, 2.0)
# Curvature grading exponents (mesh.front_grading; default 1): on the penny every α gives the same mesh.
FRONT_GRADINGS, UNGRADED_SEQ = (0.0, 0.5, 1.5), (176, 256, 384)
KERNEL_N_FRONT, KERNELS = {1.0: 192, 0.5: 256}, (("series", 10), ("series", 20), ("series", 30), ("closed", 30))
CONTACT_N_FRONT, CONTACT_G, HARMONICS = {1.0: 128, 0.5: 176}, 0.3, (4, 8, 16, 32, 64)
# A retimed run must reproduce its SIFs to this relative tolerance: only the rounding order may differ
# (BLAS; the LU's process grid and the row blocks kernels are evaluated in, since the rows go straight
# into ScaLAPACK's layout). With the hybrid kernel that moves the SIFs by < 1e-9; the closed-form
# kernel's cancellation at small k·r amplifies it to 1.0e-6 (penny, k2a = 1, n_front 192, measured);
# both far below any error on the chart (≥ 1e-4).
REPEAT_RTOL = 1e-5
ESTIMATORS = (("tip", 4), ("tip", 3), ("tip", 2), ("tip", 1), ("sqrt", 4), ("front", 4))


def configs(only):
    out = []
    for aspect in SHAPES:
        for k2a in K2A:
            if "mesh" in only:
                out += [dict(knob="mesh", aspect=aspect, k2a=k2a, n_front=n) for n in MESH_SEQ[aspect]]
            if "grading" in only:
                out += [dict(knob="grading", aspect=aspect, k2a=k2a, n_front=GRADING_N_FRONT[aspect], front_ratio=r)
                        for r in FRONT_RATIOS]
                if aspect < 1:
                    out += [dict(knob="curvature", aspect=aspect, k2a=k2a, n_front=GRADING_N_FRONT[aspect],
                                 front_grading=g) for g in FRONT_GRADINGS]
                    out += [dict(knob="ungraded", aspect=aspect, k2a=k2a, n_front=n, front_grading=0.0)
                            for n in UNGRADED_SEQ]
            if "kernel" in only and k2a > 0:
                out += [dict(knob="kernel", aspect=aspect, k2a=k2a, n_front=KERNEL_N_FRONT[aspect], kernel=k, n_terms=n)
                        for k, n in KERNELS]
            if "harmonics" in only:
                out += [dict(knob="harmonics", aspect=aspect, k2a=k2a, n_front=CONTACT_N_FRONT[aspect], harmonics=h)
                        for h in HARMONICS]
        if "mesh" in only:
            out += [dict(knob="mesh", aspect=aspect, k2a=k2a, n_front=n) for k2a in CHECK_K2A for n in CHECK_SEQ]
            if aspect == REF_CHECK["aspect"]:
                out += [dict(knob="refcheck", aspect=aspect, k2a=k2a, n_front=REF_CHECK["n_front"])
                        for k2a in REF_CHECK["k2a"]]
    return out


def key(c):
    return json.dumps(c, sort_keys=True)


def make_case(c):
    """The case of one run configuration: the knob's key set, every other key at its default."""
    mesh = {"n_front": c["n_front"]}
    mesh.update({k: c[k] for k in ("front_ratio", "front_grading") if k in c})
    solver = {"kernel": c["kernel"]} if "kernel" in c else {}
    if c["knob"] == "harmonics":
        return config.build_case(c["aspect"], c["k2a"], friction=CONTACT_G, mesh=mesh, solver=solver,
                                 contact={"harmonics": c["harmonics"]})
    return config.build_case(c["aspect"], c["k2a"], mesh=mesh, solver=solver)


def _at_front(st, k_ii, k_iii):
    """(|K_II/K_st|(β=0), |K_III/K_st|(β=90°)) from K at the sorted stations."""
    return st.at_front(ratio_to_static(k_ii, st.static[0]), ratio_to_static(k_iii, st.static[1]))


def _estimates(st, du):
    """Every estimator's (K_II, K_III) ratios from one solution Δu (N, 2)."""
    out = {}
    for method, rows in ESTIMATORS:
        k = FrontStations(st.mesh, rows).sif(du, st.mat.nu, method)
        out[f"{method}{rows}"] = _at_front(st, k[0][..., st.order], k[1][..., st.order])
    return out


def solve_free(c, comm):
    st = Setting(make_case(c))
    op = st.operator() if c.get("n_terms") is None else Operator(
        st.mesh, st.k2a, st.mat.nu, kernel=c["kernel"], n_terms=c["n_terms"])
    t_asm, system = harness.wall(comm, lambda: assembly.DenseSystem(comm, st.mesh.n, 2, op.block,
                                                                     real_problem=(st.k2a == 0)))
    t_lu, _ = harness.wall(comm, system.factor)
    t0 = time.perf_counter()
    du = system.solve(op.load(1.0)).reshape(-1, 2)
    t_solve = time.perf_counter() - t0
    system.destroy()
    return {"N": st.mesh.n, "assembly_s": t_asm, "lu_s": t_lu, "solve_s": t_solve,
            "time_s": t_asm + t_lu + t_solve, "values": _estimates(st, du)}


def solve_contact(c, comm):
    case = make_case(c)
    st = Setting(case)
    cc = case["contact"]
    comm.Barrier()
    t0 = time.perf_counter()
    grid, hset = st.contact_set(comm)
    t1 = time.perf_counter()
    state = friction.solve(hset, grid, st.mesh.n, CONTACT_G, cc, comm, lambda m: None)
    t2 = time.perf_counter()
    resolved = len(hset.resolved)
    hset.destroy()
    if comm.rank != 0:
        return None
    return {"N": st.mesh.n, "setup_s": t1 - t0, "loop_s": t2 - t1, "time_s": t2 - t0, "resolved": resolved,
            "iterations": state["iterations"], "converged": bool(state["converged"]),
            "values": {"tip4": st.peak_at_front(grid, st.sif(state["du_hat"], grid.orders))}}


def check_repeat(c, old, res):
    """A retimed run must give the SIFs it gave before (to REPEAT_RTOL)."""
    if old is not None and not all(np.allclose(old["values"][k], v, rtol=REPEAT_RTOL, atol=0, equal_nan=True)
                                   for k, v in res["values"].items()):
        raise SystemExit(f"speed_accuracy: {c}: values changed on retiming: {old['values']} -> {res['values']}")


def solve(c, comm):
    """The figures of one run configuration; a mesh the case cannot have is kept as invalid."""
    try:
        return (solve_contact if c["knob"] == "harmonics" else solve_free)(c, comm)
    except MeshError as exc:                   # e.g. a band too deep for the front's curvature
        return {"invalid": str(exc), "N": 0, "time_s": float("nan"), "values": {"tip4": (np.nan, np.nan)}}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default="benchmarks/results/speed_accuracy.json")
    p.add_argument("--only", default="mesh,grading,kernel,harmonics")
    p.add_argument("--retime", default="", help="a/b values (e.g. 1,2) whose finished runs are solved again "
                   "for their times alone (the machine otherwise idle); the SIF values must repeat")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    done = {key(r["config"]): r for r in harness.load_runs(args.json, comm)}
    retime = [1.0 / v for v in harness.floats(args.retime)]
    todo = [c for c in configs(args.only.split(",")) if key(c) not in done or
            (c["aspect"] in retime and c["k2a"] in K2A + CHECK_K2A and "invalid" not in done[key(c)])]
    for n, c in enumerate(todo, 1):
        res = solve(c, comm)
        if comm.rank == 0:
            check_repeat(c, done.get(key(c)), res)
            done[key(c)] = {"config": c, "ranks": comm.size, **res}
            v = res["values"]["tip4"]
            print(f"[{n}/{len(todo)}] {c}: N={res['N']} {res['time_s']:.1f} s  K_II {v[0]:.5f}  K_III {v[1]:.5f}",
                  flush=True)
            harness.save_runs(args.json, done.values())


if __name__ == "__main__":
    main()
