"""One sweep task: every friction value of the spec on one point of `vary`, sharing the operator.

The harmonics are assembled and factorised once (solvers.harmonics.HarmonicSet; H_1 also unshifted
for the no-contact curve) and the projection loops of every kτ run in lockstep on them
(solvers.friction.solve_many); the task file is written atomically.
"""
import os
import time

import yaml

from ... import config
from ...results import writer
from ...results.groups import contact_groups, no_contact_groups
from ...solvers import friction as fr
from ...solvers.harmonics import HarmonicSet
from ..drivers import log
from ..estimate import estimate, recorded
from ..provenance import provenance
from ..setting import Setting
from .spec import FRICTION_KEY, label, spec_case, task_path, tasks
from .status import DONE, task_state


class StaticRows:
    """The static rows of the last mesh a worker assembled, kept for its next task on the same mesh: the
    tasks of a sweep along k2a share the mesh, so its static part (bem.operator, static_cache) is
    computed once per worker, not once per task (+½ unit of memory per rank between tasks)."""

    SECTIONS = ("material", "crack", "mesh", "solver")

    def __init__(self):
        self.key, self.rows = None, {}

    def for_case(self, case):
        """The cache dict of this case's mesh (a fresh one, the old freed, when the mesh changed)."""
        key = config.dump({s: case[s] for s in self.SECTIONS})
        if key != self.key:
            self.key, self.rows = key, {}
        return self.rows


def _factorised(st, frictions, comm):
    """(TimeGrid or None, HarmonicSet): the systems every friction value of the task shares."""
    if all(f is None for f in frictions):               # no contact at all: H_1 alone
        return None, HarmonicSet(comm, st.operator, st.n, [1], [0.0], (), free=True)
    return st.contact_set(comm, free=None in frictions)


def _contact_states(st, grid, hset, cases, comm):
    """{friction: (loop state, seconds)} of every contact value of the task (cases: friction → its case),
    the loops in lockstep on the shared factorisations (friction.solve_many; the seconds are the joint
    loop's, on rank 0)."""
    contact = [f for f in cases if f is not None]
    if grid is None or not contact:
        return {}
    t0 = time.perf_counter()
    states = fr.solve_many(hset, grid, st.n, [config.friction_strength(cases[f]) for f in contact],
                           cases[contact[0]]["contact"], comm, lambda m: None)
    return {f: (s, time.perf_counter() - t0) for f, s in zip(contact, states)}


def _solve_one(st, grid, hset, case_f, state, comm):
    """Result groups (rank 0) at one friction value of the task, on the shared factorisations (with
    contact: from its loop's state)."""
    if case_f["contact"] is None:
        du = hset.solve_free(st.operator().load(1.0))
        return no_contact_groups(st, du.reshape(-1, 2)) if comm.rank == 0 else None
    st.case = case_f
    return contact_groups(st, grid, state, config.friction_strength(case_f)) if comm.rank == 0 else None


def _task_groups(res, f, case_f, seconds):
    """The groups <label>/sif and <label>/convergence of one friction value in the task file."""
    conv = res.get("convergence", ({}, {"converged": True, "iterations": 0}))[1]
    groups = {f"{label(f)}/{name}": (res[name][0], dict(res[name][1])) for name in ("sif", "convergence") if name in res}
    groups[f"{label(f)}/sif"][1].update(converged=bool(conv["converged"]), case=config.dump(case_f), seconds=seconds)
    return groups, conv["iterations"]


def run_task(spec, base, folder, task_id, comm, force=False, static=None):
    """Solve one task (every friction value, shared factorisations) and write its file on rank 0;
    skipped when its file already holds what the spec asks (app.sweep.status), unless `force`.
    static: a StaticRows kept across the tasks of one worker (None: the task's own)."""
    params = dict(tasks(spec)[task_id][1])
    path = task_path(spec, folder, params)
    state, why = task_state(spec, base, folder, params) if comm.rank == 0 else (None, None)
    state, why = comm.bcast((state, why), root=0)
    if state == DONE and not force:
        log(comm, f"task {task_id}: {path} is up to date, skipped")
        return path
    if why:
        log(comm, f"task {task_id}: recomputed ({state}: {why})")
    if comm.rank == 0:
        os.makedirs(os.path.dirname(path), exist_ok=True)
    claimed = writer.claim(path) if comm.rank == 0 else None
    if comm.bcast(claimed, root=0):
        raise writer.OutputError(f"task {task_id}: {claimed}")
    try:
        _compute(spec, base, task_id, params, path, comm, static)
    finally:
        if comm.rank == 0:
            writer.release(path)
    return path


def _compute(spec, base, task_id, params, path, comm, static=None):
    """Solve every friction value of one task on shared factorisations; rank 0 writes the task file."""
    frictions = spec[FRICTION_KEY]
    cases = {f: spec_case(spec, base, params, f) for f in frictions}
    contact = [f for f in frictions if f is not None]
    case = cases[contact[0]] if contact else cases[None]
    st = Setting(case, static_cache=None if static is None or case["contact"] is None else static.for_case(case))
    t0 = time.perf_counter()
    grid, hset = _factorised(st, frictions, comm)
    setup = time.perf_counter() - t0
    loops = _contact_states(st, grid, hset, cases, comm)
    groups = {}
    for f in frictions:
        t1 = time.perf_counter()
        case_f = cases[f]
        state, looped = loops.get(f, (None, 0.0))
        res = _solve_one(st, grid, hset, case_f, state, comm)
        if comm.rank == 0:
            mine, iterations = _task_groups(res, f, case_f, looped + time.perf_counter() - t1)
            groups.update(mine)
            sif = res["sif"][1]
            log(comm, f"task {task_id} {params} {label(f)}: K_II/K_st(0) = {sif['KII_max_over_static_beta0']:.5f}, "
                      f"K_III/K_st(90) = {sif['KIII_max_over_static_beta90']:.5f}, iterations {iterations}")
    if grid is not None and case["contact"]["error_estimate"] == "refine":
        st.case = case
        strengths = [config.friction_strength(cases[f]) for f in contact]
        results = [recorded(groups[f"{label(f)}/sif"][1]) for f in contact] if comm.rank == 0 else None
        for f, attrs in zip(contact, estimate(st, grid, hset, strengths, results or [None] * len(contact), comm,
                                       lambda m: log(comm, f"task {task_id}: {m}"))):
            groups[f"{label(f)}/sif"][1].update(attrs)
    elif hset is not None:
        hset.destroy()
    failed = None
    if comm.rank == 0:
        attrs = provenance(case, comm)
        attrs.update(task=task_id, params=yaml.safe_dump(params), setup_seconds=setup)
        try:
            writer.write(path, attrs, groups)
            log(comm, f"task {task_id}: wrote {path}")
        except writer.OutputError as exc:
            failed = str(exc)
    failed = comm.bcast(failed, root=0)
    if failed:
        raise writer.OutputError(failed)     # on every rank
