"""Calibrate and check the sweep's time estimate (bie_mpi.app.sweep.estimate) on a sample of a spec's tasks.

    .venv/bin/python benchmarks/sweep_estimate.py jobs/seed_figs.yaml [--every 10] [--ranks 2] [--fit]
                                                  [--json PATH]

Runs every `--every`-th task of the spec (as `mpirun -n R python -m bie_mpi.sweep task SPEC ID
--force`, its files in a temporary folder) and measures each task's wall time and CPU time (the
children's user + system time over R: on an idle machine the ranks are busy, MPI polling included,
so CPU/R ≈ wall; on a loaded one CPU/R is what the task would take alone). Prints, per task, the
estimate, wall and CPU/R, and for the sample the ratio estimate / measured. With --fit, the rates
of the cost model's terms (estimate.cost_terms) are fitted to the measured times by non-negative
least squares and printed, to be written into estimate.RATES' constants.
"""
import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import bie_mpi  # noqa: F401  (first: picks the PETSc build)
from bie_mpi.app.sweep.estimate import RATES, cost_terms, task_seconds
from bie_mpi.app.sweep.spec import FRICTION_KEY, check_spec, spec_case

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _spec_copy(spec_path, folder):
    """The spec with its base made absolute and its output in `folder` (nothing of the user's touched)."""
    import yaml
    with open(spec_path) as fh:
        spec = yaml.safe_load(fh)
    if isinstance(spec["base"], str):
        spec["base"] = os.path.join(os.path.dirname(os.path.abspath(spec_path)), spec["base"])
    spec["output"] = os.path.join(folder, "out")
    path = os.path.join(folder, "spec.yaml")
    with open(path, "w") as fh:
        yaml.safe_dump(spec, fh)
    return path


def _measure(spec_path, task_id, ranks):
    """(wall s, CPU s / ranks) of one task run."""
    mpirun = os.environ.get("BIE_MPIRUN", shutil.which("mpirun") or "mpirun")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path,
                    str(task_id), "--force"], check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu / ranks


def fit(rows):
    """Non-negative least-squares rates of the cost terms from the measured CPU/R times."""
    from scipy.optimize import nnls
    keys = [k for k in RATES if k != "lu"]      # the LU of lifted harmonics only: its rate is measured, not fitted
    a = np.array([[r["terms"][k] for k in keys] for r in rows])
    b = np.array([r["cpu_per_rank_s"] for r in rows])
    scale = np.maximum(a.max(axis=0), 1e-300)
    x, _ = nnls(a / scale, b)
    return dict(zip(keys, (x / scale).tolist()))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("spec")
    p.add_argument("--every", type=int, default=10)
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--fit", action="store_true")
    p.add_argument("--json")
    args = p.parse_args(argv)
    verdict = check_spec(args.spec)
    if isinstance(verdict, str):
        print(f"sweep_estimate: error: {verdict}", file=sys.stderr)
        return 2
    spec, base, _, todo = verdict
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        copy = _spec_copy(args.spec, tmp)
        for task_id, params in todo[::args.every]:
            est = task_seconds(spec, base, params, args.ranks)
            wall, cpu = _measure(copy, task_id, args.ranks)
            terms = cost_terms(spec_case(spec, base, params, first), spec[FRICTION_KEY], args.ranks)
            rows.append({"task": task_id, "params": params, "estimate_s": est, "wall_s": wall,
                         "cpu_per_rank_s": cpu, "terms": terms})
            print(f"task {task_id:4d} {params}: estimate {est:6.1f} s, wall {wall:6.1f} s, CPU/R {cpu:6.1f} s",
                  flush=True)
    est, wall, cpu = (sum(r[k] for r in rows) for k in ("estimate_s", "wall_s", "cpu_per_rank_s"))
    print(f"{len(rows)} of {len(todo)} tasks: estimate {est:.0f} s, wall {wall:.0f} s, CPU/R {cpu:.0f} s; "
          f"estimate / CPU/R = {est / cpu:.2f}, estimate / wall = {est / wall:.2f}")
    out = {"spec": args.spec, "every": args.every, "ranks": args.ranks, "rows": rows, "rates": dict(RATES)}
    if args.fit:
        out["fitted_rates"] = fit(rows)
        print("fitted rates:", ", ".join(f"{k} = {v:.3g}" for k, v in out["fitted_rates"].items()))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=str)
    return 0


if __name__ == "__main__":
    sys.exit(main())
