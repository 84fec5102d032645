"""Is the estimated error of a friction result (contact.error_estimate: refine) an error bar? Each
point against a run refined in every knob: n_front × (4/3)², --harmonics-factor × the harmonics (2 by
default, the estimate's own refined level; 4 makes the check independent of it in that knob too, where the
memory allows), contact.closure_from refined twice (13 → 49: config.refined_closure_from).

    mpirun -n 2 .venv/bin/python benchmarks/error_check.py [--aspect 1,0.5] [--g 0.02,0.3] [--k2a 1,3,5] \
        [--set mesh.element=constant --set mesh.n_front=176] [--harmonics-factor 2] \
        [--json benchmarks/results/error_check.json] [--references benchmarks/results/error_check_64.json]

--reference-closure-from K puts the reference's harmonics k >= K on the edge closure (where k·k2a >= 10): at k2a 1 a
reference on n_front 128 would otherwise assemble every harmonic up to k ≈ 47, more than this machine's memory holds.
--references takes R_ref from an earlier result file where its reference run had the same settings
(n_front, harmonics, closure_from): a changed estimate is checked again without recomputing the references.

The base is the seed sweep's setting (jobs/seed_figs.yaml: cases/penny.yaml with mesh.element and
mesh.n_front as varied there, q_n = 1, τ = 1). Per point and result R = max|K|/K_st at β = 0 and 90°:
the run's R and estimated error e, the refined run's R_ref, and whether |R_ref − R| ≤ e. Runs are
appended to the JSON as they finish; a rerun skips those already there.
"""
import argparse
import os
import time

import bie_mpi
from mpi4py import MPI

import harness
from bie_mpi import config
from bie_mpi.app import estimate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE = os.path.join(ROOT, "cases", "penny.yaml")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aspect", type=harness.floats, default=harness.floats("1,0.5"), help="b/a values")
    p.add_argument("--g", type=harness.floats, default=harness.floats("0.02,0.3"), help="kτ (q_n = τ = 1)")
    p.add_argument("--k2a", type=harness.floats, default=harness.floats("1,3,5"))
    p.add_argument("--set", action="append", default=["mesh.element=constant", "mesh.n_front=176"])
    p.add_argument("--harmonics-factor", type=int, default=2, choices=(2, 4), help="the reference's harmonics / the run's")
    p.add_argument("--json", default=os.path.join(ROOT, "benchmarks", "results", "error_check.json"))
    p.add_argument("--references", help="an earlier result file whose reference runs to reuse")
    p.add_argument("--reference-closure-from", type=int, default=None,
                   help="contact.closure_from of the reference (default: the run's refined twice); bounds its memory "
                        "where the refined mesh would assemble more harmonics than fit (k2a 1 at 128 harmonics)")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    base = dict(kv.split("=", 1) for kv in args.set)
    base = {k: (int(v) if v.isdigit() else v) for k, v in base.items()}
    runs = harness.load_runs(args.json, comm)
    done = {(r["b"], r["g"], r["k2a"]) for r in runs}
    earlier = {reference_key(r): r for r in harness.load_runs(args.references, comm)} if args.references else {}
    for b in args.aspect:
        for g in args.g:
            for k2a in args.k2a:
                if (b, g, k2a) in done:
                    continue
                point = {**base, "crack.b": b, "load.k2a": k2a, "contact": {"friction": g, "normal_pressure": 1.0}}
                t0 = time.perf_counter()
                run = bie_mpi.solve(BASE, overrides={**point, "contact.error_estimate": "refine"}, comm=comm)
                t1 = time.perf_counter()
                (ref_ratios, ref_converged, seconds_ref, reused), (n_ref, k_ref, c_ref) = reference(
                    point, run, args, earlier, comm)
                if comm.rank:
                    continue
                a = run.groups["sif"][1]
                row = {"b": b, "g": g, "k2a": k2a, "n_front": run.case["mesh"]["n_front"], "n_front_ref": n_ref,
                       "harmonics_ref": k_ref, "closure_from_ref": c_ref, "seconds": t1 - t0, "seconds_ref": seconds_ref,
                       "converged": bool(run.convergence["converged"]), "converged_ref": ref_converged,
                       "reference_from": args.references if reused else None}
                for i, name in enumerate(estimate.NAMES):
                    r, e, r_ref = run.peak_ratios[i], a[f"{name}_error"], ref_ratios[i]
                    row[name] = {"R": r, "error": e, "harmonics": a[f"{name}_error_harmonics"],
                                 "mesh_closure": a[f"{name}_error_mesh_closure"], "loop": a[f"{name}_error_loop"], "R_ref": r_ref,
                                 "R_double_harmonics": a[f"{name}_double_harmonics"], "R_refined_mesh": a[f"{name}_refined_mesh"],
                                 "within": bool(abs(r_ref - r) <= e)}
                print(f"b/a={b:g} g={g:g} k2a={k2a:g}: " + "; ".join(
                    f"{name[:4]} R {row[name]['R']:.4f} ± {row[name]['error']:.4f} (K {row[name]['harmonics']:.4f}, "
                    f"mesh+closure {row[name]['mesh_closure']:.4f}), refined {row[name]['R_ref']:.4f}: "
                    f"{'within' if row[name]['within'] else 'OUTSIDE'}" for name in estimate.NAMES)
                    + f"  ({row['seconds']:.0f} s + {row['seconds_ref']:.0f} s)", flush=True)
                runs.append(row)
                harness.save_runs(args.json, runs)


def reference(point, run, args, earlier, comm):
    """((R_ref, converged, seconds, reused), (n_front, harmonics, closure_from)) of the run refined in every knob
    (R_ref etc. on rank 0): taken from `earlier` where it holds that reference, else computed."""
    settings = None
    if comm.rank == 0:
        c = run.case["contact"]
        closure_from = (config.refined_closure_from(c["closure_from"], 2) if args.reference_closure_from is None
                        else args.reference_closure_from)
        settings = (config.refined_n_front(run.case["mesh"]["n_front"], estimate.MESH_FACTOR ** 2),
                    args.harmonics_factor * c["harmonics"], closure_from)
    settings = comm.bcast(settings, root=0)
    key = (point["crack.b"], point["contact"]["friction"], point["load.k2a"]) + settings
    if key in earlier:
        row = earlier[key]
        return ([row[name]["R_ref"] for name in estimate.NAMES], row["converged_ref"], row["seconds_ref"], True), settings
    t0 = time.perf_counter()
    n_ref, k_ref, c_ref = settings
    ref = bie_mpi.solve(BASE, overrides={**point, "mesh.n_front": n_ref, "contact.harmonics": k_ref, "contact.closure_from": c_ref},
                        comm=comm)
    if comm.rank:
        return (None, None, None, False), settings
    return (ref.peak_ratios, bool(ref.convergence["converged"]), time.perf_counter() - t0, False), settings


def reference_key(row):
    """What identifies a reference run: the point and the reference's n_front, harmonics and closure_from."""
    return (row["b"], row["g"], row["k2a"], row["n_front_ref"], row["harmonics_ref"], row["closure_from_ref"])


if __name__ == "__main__":
    main()
