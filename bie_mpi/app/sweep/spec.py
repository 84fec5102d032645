"""A sweep spec → numbered tasks, each task's resolved case, its file name; the spec checked up front.

Spec (YAML, see jobs/seed_figs.yaml):
    base: ../cases/penny.yaml          # a case file (relative to the spec) or an inline mapping
    vary:                              # dotted case keys → a list or {start, stop, step}
      crack.b: [1.0, 0.5]
      load.k2a: {start: 0.0, stop: 6.0, step: 0.1}
    friction: [null, 0.02, 0.3]        # kτ values; null = no contact (faces free)
    output: results/seed_figs          # folder of the task files (relative to the spec)

Grouping: a task is one point of the product of `vary`; it runs *every* friction value, because
they share the operator (same mesh, material and frequency): the harmonics are assembled and
factorised once (solvers.harmonics.HarmonicSet, H_1 also unshifted for the no-contact run) and the
projection loop reruns per kτ. Each task writes its file atomically (results.writer.write), named by
its varied values (task_name: inserting a value does not rename the others); it records the resolved
case of every friction value, and a task counts as finished only when that record is what the spec
asks now (app.sweep.status): a changed spec recomputes what changed, and a killed sweep resumes.
`contact:` sets the contact keys of the friction runs (normal_pressure is required with friction
values, as in a case file); `vary` takes any section.key of the case but contact.friction (that is
`friction:`) and output.path.
"""
import copy
import hashlib
import itertools
import os
import re

import numpy as np
import yaml

from ... import config
from ...bem import mesh as meshmod
from ...config.loading import read_yaml
from ...config.validate import short_repr

FRICTION_KEY = "friction"
SPEC_KEYS = ("base", "vary", FRICTION_KEY, "contact", "output")
# Varied keys a spec may not name: the friction has its own list, the output is the task's.
NOT_VARIED = {"contact.friction": "list the values under friction:", "output.path": "the task files are named by the sweep"}
# The most values one vary entry and the most tasks a spec may give (the seed sweep has 122 tasks).
MAX_VALUES = 10_000
MAX_TASKS = 100_000
# A task name longer than this becomes a hash of the varied values.
MAX_NAME = 160


# The line a sweep worker prints (rank 0) before and after each task, `MARK <id> start` and
# `MARK <id> end <rc>`: app.sweep.cli prints them, app.sweep.runner cuts the worker's output into the
# tasks' logs at them and counts the tasks done.
MARK = "@bie_mpi.sweep.task"


class SweepError(ValueError):
    """A spec that cannot be swept; str() is the one-line message."""


def expand_ids(text, what, example="0-9,12"):
    """Task ids and ranges (e.g. 0-9,12) as a list in the order given; SweepError naming `what` otherwise."""
    ids = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        try:
            ids.extend(range(int(lo), int(hi or lo) + 1))
        except ValueError:
            raise SweepError(f"{what} {text!r}: must be ids and ranges, e.g. {example}") from None
    return ids


def id_ranges(ids):
    """The inverse of expand_ids: runs of consecutive ids as ranges, [0, 1, 2, 5] → "0-2,5"."""
    parts, start = [], 0
    for i in range(1, len(ids) + 1):
        if i == len(ids) or ids[i] != ids[i - 1] + 1:
            parts.append(str(ids[start]) if i - 1 == start else f"{ids[start]}-{ids[i - 1]}")
            start = i
    return ",".join(parts)


def values(key, spec):
    """The values of one vary entry: a list, or {start, stop, step} (rounded to 12 digits)."""
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"vary.{key}: empty list")
        if len(spec) > MAX_VALUES:
            raise SweepError(f"vary.{key}: {len(spec)} values; at most {MAX_VALUES}")
        if len(set(map(repr, spec))) != len(spec):
            raise SweepError(f"vary.{key}: repeated value")
        return spec
    if isinstance(spec, dict) and set(spec) == {"start", "stop", "step"}:
        try:
            start, stop, step = (float(spec[k]) for k in ("start", "stop", "step"))
        except (TypeError, ValueError, OverflowError):
            raise SweepError(f"vary.{key}: start, stop and step must be numbers") from None
        if not (np.isfinite([start, stop, step]).all() and step > 0 and stop >= start):
            raise SweepError(f"vary.{key}: need finite numbers with step > 0 and stop >= start")
        count = np.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_VALUES:
            raise SweepError(f"vary.{key}: {count:.3g} values from start, stop, step; at most {MAX_VALUES}")
        return [round(start + i * step, 12) for i in range(int(count))]
    raise SweepError(f"vary.{key}: must be a list or {{start, stop, step}}")


def _read(path, what):
    try:
        return read_yaml(path, what)
    except config.CaseError as exc:
        raise SweepError(str(exc)) from None


def _base(spec, folder):
    base = spec["base"]
    if isinstance(base, str):
        path = os.path.join(folder, base)
        if not os.path.isfile(path):
            raise SweepError(f"sweep spec: base = {short_repr(base)}: case file not found "
                             f"(relative to {folder})")
        base = _read(path, "sweep spec: base case file")
    if not isinstance(base, dict):
        raise SweepError("sweep spec: base must be a case file name or a case mapping")
    return base


def _check_vary(vary):
    if not isinstance(vary, dict):
        raise SweepError("sweep spec: vary: must be a mapping of section.key to values")
    for key in vary:
        if not isinstance(key, str) or len(key.split(".")) != 2:
            raise SweepError(f"sweep spec: vary key {short_repr(key)}: must be section.key "
                             f"(e.g. load.k2a)")
        if key in NOT_VARIED:
            raise SweepError(f"sweep spec: vary.{key}: cannot be varied ({NOT_VARIED[key]})")


def _check_frictions(frictions):
    if not isinstance(frictions, list) or not frictions or any(
            f is not None and (isinstance(f, bool) or not isinstance(f, (int, float)) or f < 0) for f in frictions):
        raise SweepError("sweep spec: friction: must be a non-empty list of k_tau >= 0 or null")
    if len(set(frictions)) != len(frictions):
        raise SweepError(f"sweep spec: friction = {frictions!r}: repeated value")


def load_spec(path):
    """(spec dict, base raw case, folder of the spec); the spec's own keys checked."""
    if not os.path.isfile(path):
        raise SweepError(f"sweep spec {short_repr(path)}: not found")
    spec = _read(path, "sweep spec")
    if not isinstance(spec, dict) or "base" not in spec:
        raise SweepError(f"sweep spec {short_repr(path)}: must be a mapping with keys "
                         f"{', '.join(SPEC_KEYS)} (base required)")
    unknown = [k for k in spec if k not in SPEC_KEYS]
    if unknown:
        raise SweepError(f"sweep spec: unknown key {short_repr(unknown[0])}; allowed: "
                         f"{', '.join(SPEC_KEYS)}")
    folder = os.path.dirname(os.path.abspath(path))
    base = _base(spec, folder)
    spec["vary"] = {} if spec.get("vary") is None else spec["vary"]
    _check_vary(spec["vary"])
    _check_frictions(spec.setdefault(FRICTION_KEY, [None]))
    spec["contact"] = {} if spec.get("contact") is None else spec["contact"]
    if not isinstance(spec["contact"], dict) or FRICTION_KEY in spec["contact"]:
        raise SweepError("sweep spec: contact: must be a mapping of contact keys other than friction "
                         "(normal_pressure, harmonics, tol, ...)")
    spec.setdefault("output", "results/sweep")
    if not isinstance(spec["output"], str) or not spec["output"]:
        raise SweepError("sweep spec: output: must be a folder name")
    return spec, base, folder


def tasks(spec):
    """The numbered task list: [(id, {dotted key: value})], product of `vary` in spec order."""
    keys = list(spec["vary"])
    grids = [values(k, spec["vary"][k]) for k in keys]
    count = int(np.prod([len(g) for g in grids], dtype=float))
    if count > MAX_TASKS:
        raise SweepError(f"sweep spec: vary gives {count} tasks; at most {MAX_TASKS}")
    return [(i, dict(zip(keys, combo))) for i, combo in enumerate(itertools.product(*grids))]


def task_case(base, params, friction, frictions=(), contact=None):
    """The resolved case of one task at one friction value (None = no contact) of the spec's
    `frictions`, the spec's `contact` keys over the base case's: with friction values among them the
    no-contact curve rides on the friction runs' factorisations, so its `auto` keys resolve as with contact."""
    raw = copy.deepcopy(base)
    section = raw.get("contact")
    raw["contact"] = {**(section if isinstance(section, dict) else {}), **(contact or {}), FRICTION_KEY: friction}
    for key, value in params.items():
        config.apply_override(raw, config.override(key, value))
    shared = raw["contact"] if isinstance(raw["contact"], dict) else {}
    if friction is None:
        raw["contact"] = None
    return config.validate(raw, as_contact=shared if friction is None and any(f is not None for f in frictions) else False)


def spec_case(spec, base, params, friction):
    """task_case with the spec's frictions and contact keys."""
    return task_case(base, params, friction, spec[FRICTION_KEY], spec["contact"])


def _text(value):
    return repr(value) if isinstance(value, float) else str(value)


def task_name(params, spec):
    """The file name of a task: its values of the keys varied over more than one value
    (task_<key>=<value>_...), or a hash of them when long or unsafe for a file name; `task_base` when
    nothing varies. A key given one value is left out (changing it makes the tasks stale, not new)."""
    keys = [k for k in params if len(values(k, spec["vary"][k])) > 1]
    if not keys:
        return "task_base"
    name = "task_" + "_".join(f"{k}={_text(params[k])}" for k in keys)
    if len(name) <= MAX_NAME and re.fullmatch(r"[A-Za-z0-9_.=+-]+", name):
        return name
    return "task_" + hashlib.sha1(yaml.safe_dump({k: params[k] for k in keys}, sort_keys=True).encode()).hexdigest()[:16]


def task_path(spec, folder, params):
    """The file of the task with varied values `params`."""
    return os.path.join(folder, spec["output"], task_name(params, spec) + ".h5")


def label(friction):
    return "no_contact" if friction is None else f"k_tau={friction:g}"


def _runnable(spec, case, mesh, task_id):
    """One line why the task's harmonics cannot serve its friction values (as HarmonicSet would fail), or None."""
    c = case["contact"]
    if c is None or None not in spec[FRICTION_KEY]:
        return None
    ppw = mesh.points_per_wavelength(case["load"]["k2a"])
    if ppw < c["min_ppw"]:
        return (f"task {task_id} (load.k2a = {case['load']['k2a']:g}): the first harmonic has {ppw:.1f} elements "
                f"per wavelength < contact.min_ppw = {c['min_ppw']:g}, so the no-contact curve cannot ride on the "
                f"friction factorisations; raise mesh.n_front or lower contact.min_ppw")
    return None


def geometry(case):
    """What a resolved case's mesh depends on: (aspect, mesh section, symmetry)."""
    return case["crack"]["b"] / case["crack"]["a"], tuple(case["mesh"].values()), case["solver"]["symmetry"]


def mesh_of(case, meshes):
    """The mesh of a resolved case, built once per geometry in `meshes`."""
    key = geometry(case)
    if key not in meshes:
        meshes[key] = meshmod.build(case)
    return meshes[key]


def _check_tasks(spec, base, todo):
    """Every task's case at every friction value validated, its mesh built (once per geometry) and its
    harmonics checked (_runnable); SweepError / CaseError / MeshError otherwise."""
    if any(f is not None for f in spec[FRICTION_KEY]) and "normal_pressure" not in {
            **(base.get("contact") or {}), **spec["contact"]}:
        raise SweepError("sweep spec: contact.normal_pressure: required with friction values (the pressure "
                         "q_n pressing the faces, > 0 Pa): set it under contact: in the spec or the base case")
    meshes = {}
    for task_id, params in todo:
        for f in spec[FRICTION_KEY]:
            case = spec_case(spec, base, params, f)
            problem = _runnable(spec, case, mesh_of(case, meshes), task_id)
            if problem:
                raise SweepError(problem)


def check_spec(path):
    """(spec, base, folder, tasks) with every task's case, mesh and harmonics checked, or a one-line message."""
    try:
        spec, base, folder = load_spec(path)
        todo = tasks(spec)
        _check_tasks(spec, base, todo)
    except (SweepError, config.CaseError, meshmod.MeshError) as exc:
        return str(exc)
    return spec, base, folder, todo
