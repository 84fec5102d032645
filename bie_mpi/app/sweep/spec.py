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
factorised once (solve.harmonics.HarmonicSet, H_1 also unshifted for the no-contact run) and the
projection loop reruns per kτ. Each task writes `task_NNNN.h5` atomically (results.writer.write): a task
whose file exists is finished and is skipped, so a killed sweep resumes where it stopped.
"""
import copy
import itertools
import os

import numpy as np
import yaml

from ... import config
from ...bem import mesh as meshmod

FRICTION_KEY = "friction"
# Keys a merge may find different between tasks: the swept ones. Anything else must agree.
SWEPT = ("load.k2a", "crack.b", "crack.a", "contact.friction", "output.path")


class SweepError(ValueError):
    """A spec that cannot be swept; str() is the one-line message."""


def values(key, spec):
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
    grids = [values(k, spec["vary"][k]) for k in keys]
    return [(i, dict(zip(keys, combo))) for i, combo in enumerate(itertools.product(*grids))]


def task_case(base, params, friction, frictions=()):
    """The resolved case of one task at one friction value (None = no contact) of the spec's
    `frictions`: with friction values among them the no-contact curve rides on the friction runs'
    factorisations, so its `auto` keys resolve as with contact."""
    raw = copy.deepcopy(base)
    for key, value in params.items():
        config.apply_override(raw, f"{key}={yaml.safe_dump(value, default_flow_style=True).splitlines()[0]}")
    if friction is None:
        raw["contact"] = None
    else:
        contact = dict(raw.get("contact") or {})
        contact.setdefault("normal_pressure", 1.0)
        contact["friction"] = friction
        raw["contact"] = contact
    return config.validate(raw, as_contact=friction is None and any(f is not None for f in frictions))


def task_path(spec, folder, task_id):
    return os.path.join(folder, spec["output"], f"task_{task_id:04d}.h5")


def label(friction):
    return "no_contact" if friction is None else f"k_tau={friction:g}"


def check_spec(path):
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
    except (SweepError, config.CaseError, meshmod.MeshError) as exc:
        return str(exc)
    return spec, base, folder, todo
