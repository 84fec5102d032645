"""How fast a friction result converges in the number of harmonics: R at K = 8, 16, 32, 64 odd harmonics on
one mesh, the observed rates of the steps, and what app.estimate's HARMONIC_FACTOR must bound.

    mpirun -n 2 .venv/bin/python benchmarks/harmonic_rate.py --aspect 1,0.5 --k2a 0.5,1,2,3,5 \
        [--harmonics 8,16,32,64] [--json benchmarks/results/harmonic_rate.json]

The setting is the seed sweep's (jobs/seed_figs.yaml: the default family, n_front auto, contact.tol 1e-6,
q_n = τ = 1, both friction values in lockstep); the mesh is the one n_front auto gives at K = 16 (the
default), kept for every K so that only the harmonics change. Per point and R = max|K|/K_st at β = 0 and
90°: R(K) for each K, the steps d_K = R(K) − R(2K) and the observed rate log2(|d_K| / |d_2K|).
Runs are appended to the JSON as they finish; a rerun skips those already there.
"""
import argparse

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
import harness  # noqa: E402

FRICTIONS = (0.02, 0.3)
SWEEP_CONTACT = {"tol": 1e-6}           # jobs/seed_figs.yaml


def peaks(aspect, k2a, harmonics, n_front, cache, comm):
    """[(R at 0, R at 90°), iterations, converged] per friction value with K = harmonics (rank 0)."""
    case = config.build_case(aspect, k2a, FRICTIONS[0], mesh={"element": "sqrt_quadratic", "n_front": n_front},
                             contact={**SWEEP_CONTACT, "harmonics": harmonics})
    st = Setting(case, static_cache=cache)
    grid, hset = st.contact_set(comm)
    states = friction.solve_many(hset, grid, st.n, FRICTIONS, case["contact"], comm, lambda m: None)
    out = None
    if comm.rank == 0:
        out = [(list(map(float, st.peak_at_front(grid, st.sif(s["du_hat"], grid.orders)))), int(s["iterations"]),
                bool(s["converged"])) for s in states]
    hset.destroy()
    return out, len(hset.resolved)


def rates(r):
    """Steps d_K = R(K) − R(2K) and observed rates log2(|d_K| / |d_2K|) of a list R(K) over doubling K."""
    d = np.diff(-np.asarray(r))
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.log2(np.abs(d[:-1]) / np.abs(d[1:]))
    return d.tolist(), p.tolist()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=harness.floats, default=harness.floats("1,0.5"), help="b/a values")
    p.add_argument("--k2a", type=harness.floats, default=harness.floats("0.5,1,2,3,5"))
    p.add_argument("--harmonics", type=harness.ints, default=harness.ints("8,16,32,64"))
    p.add_argument("--json", default="benchmarks/results/harmonic_rate.json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = harness.load_runs(args.json, comm)
    done = {(r["b"], r["k2a"]) for r in runs}
    for b in args.aspect:
        for k2a in args.k2a:
            if (b, k2a) in done:
                continue
            n_front = config.build_case(b, k2a, FRICTIONS[0], mesh={"element": "sqrt_quadratic"},
                                        contact=SWEEP_CONTACT)["mesh"]["n_front"]
            cache, by_k, assembled = {}, [], []
            for K in args.harmonics:
                t, (out, n_assembled) = harness.wall(comm, lambda: peaks(b, k2a, K, n_front, cache, comm))
                by_k.append(out)
                assembled.append(n_assembled)
                if comm.rank == 0:
                    print(f"b={b:g} k2a={k2a:g} n_front={n_front} K={K} ({n_assembled} assembled, {t:.1f} s): " +
                          "; ".join(f"g={g:g} R={o[0][0]:.5f}/{o[0][1]:.5f} ({o[1]} it)" for g, o in zip(FRICTIONS, out)),
                          flush=True)
            if comm.rank != 0:
                continue
            run = {"b": b, "k2a": k2a, "n_front": n_front, "harmonics": args.harmonics, "assembled": assembled}
            for i, g in enumerate(FRICTIONS):
                for j, name in enumerate(("KII_beta0", "KIII_beta90")):
                    r = [o[i][0][j] for o in by_k]
                    d, rate = rates(r)
                    run[f"g={g:g} {name}"] = {"R": r, "steps": d, "rates": rate,
                                              "converged": all(o[i][2] for o in by_k)}
                    print(f"  g={g:g} {name}: steps {', '.join(f'{100 * x / r[-1]:+.3f}' for x in d)} %, "
                          f"rates {', '.join(f'{x:.2f}' for x in rate)}", flush=True)
            runs.append(run)
            harness.save_runs(args.json, runs)


if __name__ == "__main__":
    main()
