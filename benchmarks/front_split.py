"""The front ring split under friction: R and its estimated error (contact.error_estimate: refine) on meshes whose
front ring is split in two (mesh.band_rings 2, front_ratio 0.5, interior_ratio 1: the interior of one ring, 18 more
elements a quadrant), against the one-ring default and the references refined in every knob.

    mpirun -n 2 .venv/bin/python benchmarks/front_split.py [--aspect 1,0.5] [--g 0.02,0.3] [--k2a 1,3,5,6] \
        [--n-front 64,72] [--json benchmarks/results/front_split.json]

The one-ring values and references are read, not run: benchmarks/results/error_check_cross.json and
error_check_k2a1_64.json (n_front 72, one ring; references n_front 128 with 256 harmonics, one ring). The points are
the seed sweep's setting (jobs/seed_figs.yaml: q_n = τ = 1, contact.tol 3e-5, harmonics auto). Per result: R, the
bar e and its three parts; printed: R ± e and R − R_ref of the split run and of the one-ring run, in %. Runs are appended to the JSON
as they finish; a rerun skips those already there.
"""
import argparse
import os
import time

import bie_mpi
from mpi4py import MPI

import harness
from bie_mpi.app import estimate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE = os.path.join(ROOT, "cases", "penny.yaml")
ONE_RING = [os.path.join(ROOT, "benchmarks", "results", name) for name in ("error_check_cross.json", "error_check_k2a1_64.json")]
SPLIT = {"mesh.element": "sqrt_quadratic", "mesh.band_rings": 2, "mesh.front_ratio": 0.5, "mesh.interior_ratio": 1.0}
SEED_CONTACT = {"normal_pressure": 1.0, "tol": 3e-5, "error_estimate": "refine"}


def one_ring_rows(comm):
    """{(b, g, k2a): row} of the stored one-ring runs (error_check.py rows: R, error, R_ref per result)."""
    return {(r["b"], r["g"], r["k2a"]): r for path in ONE_RING for r in harness.load_runs(path, comm)}


def split_row(b, g, k2a, n_front, comm):
    """The split-mesh run of one point with its estimate: a row on rank 0, None elsewhere."""
    t0 = time.perf_counter()
    run = bie_mpi.solve(BASE, overrides={**SPLIT, "mesh.n_front": n_front, "crack.b": b, "load.k2a": k2a,
                                         "contact": {**SEED_CONTACT, "friction": g}}, comm=comm)
    if comm.rank:
        return None
    a = run.groups["sif"][1]
    row = {"b": b, "g": g, "k2a": k2a, "n_front": n_front, "points": len(run.groups["mesh"][0]["areas"]),
           "seconds": time.perf_counter() - t0, "converged": bool(run.convergence["converged"])}
    for i, name in enumerate(estimate.NAMES):
        row[name] = {"R": run.peak_ratios[i], "error": a[f"{name}_error"], "harmonics": a[f"{name}_error_harmonics"],
                     "mesh_closure": a[f"{name}_error_mesh_closure"], "loop": a[f"{name}_error_loop"]}
    return row


def line(row, old):
    """One printed line: per result R ± e (in %) and R − R_ref in % of the split run and of the one-ring run."""
    parts = []
    for name in estimate.NAMES:
        s, o = row[name], (old or {}).get(name)
        dev = (f"{100 * (s['R'] / o['R_ref'] - 1):+.3f} / {100 * (o['R'] / o['R_ref'] - 1):+.3f} %" if o else "n/a")
        parts.append(f"{name[:4]} {s['R']:.5f} ± {100 * s['error'] / s['R']:.2f} %, vs ref (split / one ring) {dev}")
    return (f"n_front {row['n_front']} ({row['points']} points) b/a={row['b']:g} g={row['g']:g} k2a={row['k2a']:g}: "
            + "; ".join(parts) + f"  ({row['seconds']:.0f} s)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=harness.floats, default=harness.floats("1,0.5"), help="b/a values")
    p.add_argument("--g", type=harness.floats, default=harness.floats("0.02,0.3"), help="kτ (q_n = τ = 1)")
    p.add_argument("--k2a", type=harness.floats, default=harness.floats("1,3,5,6"))
    p.add_argument("--n-front", type=harness.ints, default=harness.ints("64,72"))
    p.add_argument("--json", default=os.path.join(ROOT, "benchmarks", "results", "front_split.json"))
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    runs = harness.load_runs(args.json, comm)
    done = {(r["n_front"], r["b"], r["g"], r["k2a"]) for r in runs}
    old = one_ring_rows(comm)
    for n_front in args.n_front:
        for k2a in args.k2a:
            for b in args.aspect:
                for g in args.g:
                    if (n_front, b, g, k2a) in done:
                        continue
                    row = split_row(b, g, k2a, n_front, comm)
                    if comm.rank == 0:
                        print(line(row, old.get((b, g, k2a))), flush=True)
                        runs.append(row)
                        harness.save_runs(args.json, runs)


if __name__ == "__main__":
    main()
