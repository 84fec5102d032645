"""Mesh convergence of the SIFs with friction (g = kτ q_n/τ = 0.3), penny and a/b = 2, n_front 176, 256, 384.

    mpirun -n 2 .venv/bin/python benchmarks/contact_mesh.py [--json benchmarks/results/contact_mesh.json]

Two studies, max over the period of |K_II/K_st|(β = 0), |K_III/K_st|(β = 90°), tip estimator on 2 and 4 rows:
  fixed    k2a = 5, 2 odd harmonics (k = 1, 3) assembled on every mesh (contact.min_ppw = 0): a clean
           mesh sequence; the two-mesh extrapolation 176 → 256 against Richardson (order 1) over
           256/384 — why the first version refused its two-mesh extrapolation with contact (~4 min);
  default  k2a = 3 and 5, the default 16 harmonics and contact.min_ppw = 10: what the seed sweep's
           mesh (176) buys against 256 and 384, where the set of assembled harmonics grows with the
           mesh (the rest take the impedance closure) (~10 min).
Resumable (runs kept in the JSON are skipped).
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
from bie_mpi.results.sif import FrontStations  # noqa: E402
import harness  # noqa: E402

G, SHAPES, ROWS = 0.3, (1.0, 0.5), (2, 4)
# The meshes (piecewise constants, the family of a case without mesh.element): their auto n_front, the
# coarse mesh of the first version's two-mesh extrapolation (11/16 of it, the first seed sweep's mesh)
# and a finer one for the reference.
DEFAULT_MESH = 256
COARSE_MESH, FINE_MESH = 176, 384
MESHES = (COARSE_MESH, DEFAULT_MESH, FINE_MESH)
# study: (k2a values, odd harmonics, contact.min_ppw); "default" at the contact defaults.
STUDIES = {"fixed": ((5.0,), 2, 0.0),
           "default": ((3.0, 5.0), config.default("contact", "harmonics"), config.default("contact", "min_ppw"))}


def make_case(study, k2a, aspect, n_front):
    """The contact case (g = G) of one study, frequency, shape and mesh."""
    _, harmonics, min_ppw = STUDIES[study]
    return config.build_case(aspect, k2a, friction=G, mesh={"n_front": n_front},
                             contact={"harmonics": harmonics, "min_ppw": min_ppw})


def solve(study, k2a, aspect, n_front, comm):
    case = make_case(study, k2a, aspect, n_front)
    st = Setting(case)
    t0 = time.perf_counter()
    grid, hset = st.contact_set(comm)
    resolved = [grid.orders[j] for j in hset.resolved]
    state = friction.solve(hset, grid, st.mesh.n, G, case["contact"], comm, lambda m: None)
    hset.destroy()
    if comm.rank != 0:
        return None
    values = {}
    for rows in ROWS:
        k_hat = FrontStations(st.mesh, rows).sif(state["du_hat"], st.mat.nu)
        values[f"tip{rows}"] = st.peak_at_front(grid, [k[..., st.order] for k in k_hat])
    return {"study": study, "k2a": k2a, "aspect": aspect, "n_front": n_front, "time_s": time.perf_counter() - t0,
            "harmonics_assembled": [int(k) for k in resolved], "iterations": int(state["iterations"]),
            "converged": bool(state["converged"]), "values": values}


def extrapolated(v, coarse, fine):
    """Richardson (order 1, h = 1/n_front) of both SIF ratios over the meshes n_front = coarse and fine:
    K_f + (K_f − K_c) h_f/(h_c − h_f)."""
    return [v[fine][i] + (v[fine][i] - v[coarse][i]) * coarse / (fine - coarse) for i in (0, 1)]


def summary(runs):
    """Lines: per study, k2a, shape and estimator, the error of each mesh (and for the fixed study of
    the two-mesh 176 → 256 value) against the reference: Richardson over 256/384 (fixed), the 384
    mesh itself (default: its harmonics differ from the coarser meshes', so no extrapolation)."""
    out = []
    for study, (k2as, _, _) in STUDIES.items():
        for k2a in k2as:
            for aspect in SHAPES:
                by = {r["n_front"]: r for r in runs if (r["study"], r["k2a"], r["aspect"]) == (study, k2a, aspect)}
                if not all(n in by for n in MESHES):
                    continue
                for est in (f"tip{r}" for r in ROWS):
                    v = {n: by[n]["values"][est] for n in MESHES}
                    ref = (extrapolated(v, DEFAULT_MESH, FINE_MESH) if study == "fixed" else v[FINE_MESH])
                    err = lambda x: "/".join(f"{100 * (x[i] / ref[i] - 1):+.2f}" for i in (0, 1))  # noqa: E731
                    line = (f"{study} k2a={k2a:g} a/b={1 / aspect:g} {est}: "
                            + "  ".join(f"{n} {by[n]['harmonics_assembled']}: {err(v[n])} %" for n in MESHES))
                    if study == "fixed":
                        two = extrapolated(v, COARSE_MESH, DEFAULT_MESH)
                        line += f"  two meshes {COARSE_MESH}->{DEFAULT_MESH}: {err(two)} %"
                    out.append(line + f"  (reference {ref[0]:.5f} {ref[1]:.5f})")
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default="benchmarks/results/contact_mesh.json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = harness.load_runs(args.json, comm)
    done = {(r["study"], r["k2a"], r["aspect"], r["n_front"]) for r in runs}
    todo = [(s, k, a, n) for s, (k2as, _, _) in STUDIES.items() for k in k2as for a in SHAPES for n in MESHES]
    for key in (t for t in todo if t not in done):
        rec = solve(*key, comm)
        if comm.rank == 0:
            runs.append(rec)
            print(rec, flush=True)
            harness.save_runs(args.json, runs)
    if comm.rank == 0:
        print("\n".join(summary(runs)))


if __name__ == "__main__":
    main()
