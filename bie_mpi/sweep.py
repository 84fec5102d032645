"""Parameter sweeps: a spec → numbered tasks; run a task; skip finished tasks; merge into curves.

Spec (YAML, see jobs/seed_figs.yaml):
    base: ../cases/penny.yaml          # a case file (relative to the spec) or an inline mapping
    vary:                              # dotted case keys → a list or {start, stop, step}
      crack.b: [1.0, 0.5]
      load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
    friction: [null, 0.02, 0.3]        # kτ values; null = no contact (faces free)
    output: results/seed_figs          # folder of the task files (relative to the spec)

Grouping: a task is one point of the product of `vary`; it runs *every* friction value, because
they share the operator (same mesh, material and frequency): the harmonics are assembled and
factorised once (harmonics.HarmonicSet, H_1 also unshifted for the no-contact run) and the
projection loop reruns per kτ. Each task writes `task_NNNN.h5` atomically (output.write): a task
whose file exists is finished and is skipped, so a killed sweep resumes where it stopped.

Commands: `python -m bie_mpi.sweep list SPEC [--dry-run | --count]`, `task SPEC ID` (under mpirun),
`run SPEC [--jobs N] [--ranks R]` (local runner), `merge SPEC OUT.h5`.
"""
import argparse
import copy
import itertools
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

from . import case as casemod, mesh as meshmod

FRICTION_KEY = "friction"
# Keys a merge may find different between tasks: the swept ones. Anything else must agree.
SWEPT = ("load.k2a", "crack.b", "crack.a", "contact.friction", "output.path")


class SweepError(ValueError):
    """A spec that cannot be swept; str() is the one-line message."""


def _values(key, spec):
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"vary.{key}: empty list")
        return spec
    if isinstance(spec, dict) and set(spec) == {"start", "stop", "step"}:
        try:
            start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        except (TypeError, ValueError):
            raise SweepError(f"vary.{key} = {spec}: start, stop and step must be numbers") from None
        if step <= 0 or stop < start:
            raise SweepError(f"vary.{key} = {spec}: need step > 0 and stop >= start")
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        return [round(start + i * step, 12) for i in range(n)]
    raise SweepError(f"vary.{key} = {spec!r}: must be a list or {{start, stop, step}}")


def load_spec(path):
    """(spec dict, base raw case, folder of the spec); validates every task's case up front."""
    try:
        with open(path) as fh:
            spec = yaml.safe_load(fh)
    except OSError:
        raise SweepError(f"sweep spec {path!r}: not found") from None
    except yaml.YAMLError:
        raise SweepError(f"sweep spec {path!r}: malformed YAML") from None
    if not isinstance(spec, dict) or "base" not in spec:
        raise SweepError(f"sweep spec {path!r}: must be a mapping with base, vary, friction, output")
    unknown = set(spec) - {"base", "vary", FRICTION_KEY, "output"}
    if unknown:
        raise SweepError(f"sweep spec: unknown key {sorted(unknown)[0]!r}; allowed: base, vary, friction, output")
    folder = os.path.dirname(os.path.abspath(path))
    base = spec["base"]
    if isinstance(base, str):
        try:
            with open(os.path.join(folder, base)) as fh:
                base = yaml.safe_load(fh)
        except OSError:
            raise SweepError(f"sweep spec: base = {spec['base']!r}: case file not found "
                             f"(relative to {folder})") from None
        except yaml.YAMLError:
            raise SweepError(f"sweep spec: base = {spec['base']!r}: malformed YAML") from None
    if not isinstance(base, dict):
        raise SweepError("sweep spec: base must be a case file name or a case mapping")
    if spec.get("vary") is None:
        spec["vary"] = {}
    if not isinstance(spec["vary"], dict):
        raise SweepError(f"sweep spec: vary = {spec['vary']!r}: must be a mapping of section.key to values")
    for key in spec["vary"]:
        if not isinstance(key, str) or len(key.split(".")) != 2:
            raise SweepError(f"sweep spec: vary key {key!r}: must be section.key (e.g. load.k2a)")
    frictions = spec.setdefault(FRICTION_KEY, [None])
    if not isinstance(frictions, list) or not frictions or any(
            f is not None and (isinstance(f, bool) or not isinstance(f, (int, float)) or f < 0) for f in frictions):
        raise SweepError(f"sweep spec: friction = {frictions!r}: must be a non-empty list of k_tau >= 0 or null")
    if len(set(frictions)) != len(frictions):
        raise SweepError(f"sweep spec: friction = {frictions!r}: repeated value")
    spec.setdefault("output", "results/sweep")
    if not isinstance(spec["output"], str) or not spec["output"]:
        raise SweepError(f"sweep spec: output = {spec['output']!r}: must be a folder name")
    return spec, base, folder


def tasks(spec):
    """The numbered task list: [(id, {dotted key: value})], product of `vary` in spec order."""
    keys = list(spec["vary"])
    grids = [_values(k, spec["vary"][k]) for k in keys]
    return [(i, dict(zip(keys, combo))) for i, combo in enumerate(itertools.product(*grids))]


def task_case(base, params, friction, frictions=()):
    """The resolved case of one task at one friction value (None = no contact) of the spec's
    `frictions`: with friction values among them the no-contact curve rides on the friction runs'
    factorisations, so its `auto` keys resolve as with contact."""
    raw = copy.deepcopy(base)
    for key, value in params.items():
        casemod.apply_override(raw, f"{key}={yaml.safe_dump(value, default_flow_style=True).splitlines()[0]}")
    if friction is None:
        raw["contact"] = None
    else:
        contact = dict(raw.get("contact") or {})
        contact.setdefault("normal_pressure", 1.0)
        contact["friction"] = friction
        raw["contact"] = contact
    return casemod.validate(raw, as_contact=friction is None and any(f is not None for f in frictions))


def task_path(spec, folder, task_id):
    return os.path.join(folder, spec["output"], f"task_{task_id:04d}.h5")


def label(friction):
    return "no_contact" if friction is None else f"k_tau={friction:g}"


def estimate(case, frictions):
    """(bytes per rank of dense matrices, seconds) for a task on 2 ranks, from measured rates.

    Memory: per assembled harmonic the numpy rows, the PETSc matrix and its ScaLAPACK copy,
    3 × 16 (2N)² bytes over the ranks. Time: assembly 2.0e-6 N² s per harmonic on 2 ranks and
    0.2 s per 1000 unknowns² of projection loop (penny, n_front 256, measured December 2026). With
    mesh.richardson_n_front (no contact) the coarse mesh's assembly time is added, not its memory:
    it is solved after the main mesh's system is freed (run.no_contact).
    """
    n = meshmod.build(case).n
    harmonics = max([1] + [case["contact"]["harmonics"] if f is not None else 1 for f in frictions])
    per = 3 * 16 * (2 * n) ** 2 / 2
    loops = sum(1 for f in frictions if f is not None)
    seconds = harmonics * 2.0e-6 * n * n + loops * 0.2 * (2 * n / 1000.0) ** 2 * harmonics
    coarse = casemod.coarse_case(case)
    if coarse is not None:
        seconds += 2.0e-6 * meshmod.build(coarse).n ** 2
    return harmonics * per, seconds, n


def run_task(spec, base, folder, task_id, comm, overwrite=False):
    """Solve one task (every friction value, shared factorisations) and write its file on rank 0."""
    from . import friction as fr, output
    from .harmonics import HarmonicSet
    from .run import Setting, contact_groups, log, no_contact, no_contact_groups, provenance

    path = task_path(spec, folder, task_id)
    if os.path.exists(path) and not overwrite:
        log(comm, f"task {task_id}: {path} exists, skipped")
        return path
    params = dict(tasks(spec)[task_id][1])
    frictions = spec[FRICTION_KEY]
    first = next((f for f in frictions if f is not None), None)
    case = task_case(base, params, first, frictions)
    st = Setting(case)
    # mesh.richardson_n_front is for no contact only (case.validate): such a task is one case run
    two_meshes = st.coarse is not None
    t0 = time.perf_counter()
    if two_meshes:
        grid = hset = None
    elif first is None:                     # no contact at all: H_1 alone
        grid = None
        hset = HarmonicSet(comm, st.operator, st.mesh.n, [1], [0.0], 0.0, free=True)
    else:
        grid, hset = st.contact_set(comm, free=None in frictions)
    setup = time.perf_counter() - t0
    groups = {}
    for f in frictions:
        t1 = time.perf_counter()
        case_f = task_case(base, params, f, frictions)
        if two_meshes:
            res = no_contact(st, comm)[0]
        elif f is None:
            du = hset.solve_free(st.operator().load(1.0))
            res = no_contact_groups(st, du.reshape(-1, 2)) if comm.rank == 0 else None
        else:
            st.case = case_f
            g = f * case_f["contact"]["normal_pressure"] / st.tau
            state = fr.solve(hset, grid, st.mesh.n, g, case_f["contact"], comm, lambda m: None)
            res = contact_groups(st, grid, state, g) if comm.rank == 0 else None
        if comm.rank == 0:
            sif = res["sif"][1]
            conv = res.get("convergence", ({}, {"converged": True, "iterations": 0}))[1]
            log(comm, f"task {task_id} {params} {label(f)}: K_II/K_st(0) = {sif['KII_max_over_static_beta0']:.5f}, "
                      f"K_III/K_st(90) = {sif['KIII_max_over_static_beta90']:.5f}, iterations {conv['iterations']}")
            for name in ("sif", "convergence"):
                if name in res:
                    groups[f"{label(f)}/{name}"] = (res[name][0], dict(res[name][1]))
            groups[f"{label(f)}/sif"][1].update(converged=bool(conv["converged"]), case=casemod.dump(case_f),
                                                 seconds=time.perf_counter() - t1)
    if hset is not None:
        hset.destroy()
    if comm.rank == 0:
        attrs = provenance(case, comm)
        attrs.update(task=task_id, params=yaml.safe_dump(params), setup_seconds=setup)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        output.write(path, attrs, groups)
        log(comm, f"task {task_id}: wrote {path}")
    comm.Barrier()
    return path


def settings_signature(case_text, core=False):
    """The resolved case without the swept keys (and without `contact` when core): what must agree."""
    case = yaml.safe_load(case_text)
    for key in SWEPT:
        sec, k = key.split(".")
        if isinstance(case.get(sec), dict):
            case[sec].pop(k, None)
    if core:
        case.pop("contact", None)
    return yaml.safe_dump(case, sort_keys=True)


def merge(spec, folder, out):
    """Gather the task files into /curves/a_over_b=X/<label>/{k2a, KII_..., KIII_...}; refuse mixed settings."""
    import h5py
    from . import output
    curves, by_label, core, missing = {}, {}, None, []
    for task_id, _ in tasks(spec):
        path = task_path(spec, folder, task_id)
        if not os.path.exists(path):
            missing.append(task_id)
            continue
        with h5py.File(path, "r") as f:
            for name in f:
                a = f[name]["sif"].attrs
                case = yaml.safe_load(a["case"])
                full, bare = settings_signature(a["case"]), settings_signature(a["case"], core=True)
                if name in by_label and by_label[name][0] != full:
                    _refuse(by_label[name], (full, path))
                if core is not None and core[0] != bare:
                    _refuse(core, (bare, path))
                by_label.setdefault(name, (full, path))
                core = core or (bare, path)
                key = (case["crack"]["b"] / case["crack"]["a"], name)
                curves.setdefault(key, []).append((case["load"]["k2a"], a["KII_max_over_static_beta0"],
                                                   a["KIII_max_over_static_beta90"], task_id, bool(a["converged"])))
    if missing:
        raise SweepError(f"merge: tasks {missing[:10]}{'...' if len(missing) > 10 else ''} have no output yet")
    groups = {}
    for (aspect, name), rows in sorted(curves.items()):
        rows.sort()
        arr = np.array([r[:3] for r in rows], dtype=float)
        groups[f"curves/a_over_b={1 / aspect:g}/{name}"] = (
            {"k2a": arr[:, 0], "KII_over_static_beta0": arr[:, 1], "KIII_over_static_beta90": arr[:, 2],
             "task": np.array([r[3] for r in rows]), "converged": np.array([r[4] for r in rows])},
            {"b_over_a": aspect})
    output.write(out, {"spec": yaml.safe_dump(spec), "settings": core[0] if core else ""}, groups)
    return out


def _refuse(a, b):
    la, lb = a[0].splitlines(), b[0].splitlines()
    diff = next((x for x, y in zip(la, lb) if x != y), "(length)")
    raise SweepError(f"merge: {b[1]} was computed with other settings than {a[1]} (first difference: {diff.strip()})")
def _runner(spec_path, spec, folder, jobs, ranks, only):
    """Local runner: every unfinished task as `mpirun -n R python -m bie_mpi.sweep task`, N at a time."""
    todo = [t for t, _ in tasks(spec) if (only is None or t in only) and not os.path.exists(task_path(spec, folder, t))]
    print(f"bie_mpi.sweep: {len(tasks(spec))} tasks, {len(todo)} to run, {jobs} at a time on {ranks} rank(s)", flush=True)
    running, failed, t0 = [], [], time.perf_counter()
    mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
    while todo or running:
        while todo and len(running) < jobs:
            t = todo.pop(0)
            cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.sweep", "task", spec_path, str(t)]
            errf = tempfile.TemporaryFile(mode="w+")
            running.append((t, subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=errf, text=True), errf))
        time.sleep(0.2)
        for t, proc, errf in list(running):
            if proc.poll() is not None:
                running.remove((t, proc, errf))
                errf.seek(0)
                err = errf.read()
                errf.close()
                if proc.returncode:
                    failed.append(t)
                    # the task's own message, not mpirun's trailing banner of dashes
                    lines = [x for x in err.splitlines() if x.strip() and not x.startswith("---")]
                    ours = [x for x in lines if x.startswith("bie_mpi")]
                    print(f"bie_mpi.sweep: task {t} failed (exit {proc.returncode}): "
                          f"{(ours or lines or [''])[-1].strip()}", flush=True)
                else:
                    print(f"bie_mpi.sweep: task {t} done ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 1 if failed else 0


def _parse_ids(text, n):
    ids = set()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            ids.update(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            raise SweepError(f"--tasks {text!r}: must be ids and ranges, e.g. 0-9,12") from None
    return sorted(i for i in ids if 0 <= i < n)


def _check_spec(path):
    """(spec, base, folder, tasks) with every task's case and mesh checked, or a one-line message."""
    try:
        spec, base, folder = load_spec(path)
        todo = tasks(spec)
        checked = set()
        for _, params in todo:
            for f in spec[FRICTION_KEY]:
                case = task_case(base, params, f, spec[FRICTION_KEY])
                geometry = (case["crack"]["b"] / case["crack"]["a"], tuple(case["mesh"].values()))
                if geometry not in checked:
                    meshmod.build(case)
                    checked.add(geometry)
    except (SweepError, casemod.CaseError, meshmod.MeshError) as exc:
        return str(exc)
    return spec, base, folder, todo


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m bie_mpi.sweep", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("list", help="print the tasks (with --dry-run: memory and time estimates)")
    a.add_argument("spec")
    a.add_argument("--dry-run", action="store_true")
    a.add_argument("--count", action="store_true", help="print only the number of tasks (for sbatch --array)")
    a = sub.add_parser("task", help="run one task (under mpirun); skipped when its file exists")
    a.add_argument("spec")
    a.add_argument("id", type=int)
    a = sub.add_parser("run", help="local runner: all unfinished tasks")
    a.add_argument("spec")
    a.add_argument("--jobs", type=int, default=1, help="tasks at a time")
    a.add_argument("--ranks", type=int, default=2, help="MPI ranks per task")
    a.add_argument("--tasks", help="only these ids, e.g. 0-9,12")
    a = sub.add_parser("merge", help="gather the task files into one file of curves")
    a.add_argument("spec")
    a.add_argument("out")
    args = p.parse_args(argv)
    comm = None
    if args.cmd == "task":                               # under mpirun: rank 0 checks, all ranks follow
        import petsc4py
        petsc4py.init([sys.argv[0]])
        from mpi4py import MPI
        comm = MPI.COMM_WORLD
    verdict = _check_spec(args.spec) if comm is None or comm.rank == 0 else None
    if comm is not None:
        verdict = comm.bcast(verdict, root=0)
    if isinstance(verdict, str):
        if comm is None or comm.rank == 0:
            print(f"bie_mpi.sweep: error: {verdict}", file=sys.stderr)
        return 2
    spec, base, folder, todo = verdict
    if args.cmd == "list" and args.count:
        print(len(todo))
        return 0
    if args.cmd == "list":
        total_s = 0.0
        for t, params in todo:
            line = f"{t:4d} " + " ".join(f"{k}={v}" for k, v in params.items()) + f"  friction {spec[FRICTION_KEY]}"
            if args.dry_run:
                mem, sec, n = estimate(task_case(base, params, next((f for f in spec[FRICTION_KEY] if f is not None), None)),
                                       spec[FRICTION_KEY])
                total_s += sec
                line += f"  N={n}  ~{mem / 2 ** 30:.2f} GiB/rank  ~{sec:.0f} s on 2 ranks"
            done = os.path.exists(task_path(spec, folder, t))
            print(line + ("  [done]" if done else ""))
        if args.dry_run:
            print(f"{len(todo)} tasks, ~{total_s / 3600:.2f} h on 2 ranks in all (estimate)")
        return 0
    if args.cmd == "run":
        try:
            only = None if args.tasks is None else set(_parse_ids(args.tasks, len(todo)))
        except SweepError as exc:
            print(f"bie_mpi.sweep: error: {exc}", file=sys.stderr)
            return 2
        return _runner(args.spec, spec, folder, args.jobs, args.ranks, only)
    if args.cmd == "merge":
        try:
            print(f"bie_mpi.sweep: wrote {merge(spec, folder, args.out)}")
        except SweepError as exc:
            print(f"bie_mpi.sweep: error: {exc}", file=sys.stderr)
            return 2
        return 0
    if not 0 <= args.id < len(todo):
        if comm.rank == 0:
            print(f"bie_mpi.sweep: error: task {args.id}: must be in 0..{len(todo) - 1}", file=sys.stderr)
        return 2
    try:
        run_task(spec, base, folder, args.id, comm)
    except Exception as exc:
        print(f"bie_mpi.sweep: error on rank {comm.rank}: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        if comm.size > 1:
            comm.Abort(1)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
