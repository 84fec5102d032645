"""The curves of a merged sweep file (`python -m bie_mpi.sweep merge SPEC OUT.h5`), and choosing some.

Layout read (bie_mpi/app/sweep/merge.py): `/curves/a_over_b=X[/key=value...]/<label>`, label
`no_contact` or `k_tau=V`, each with datasets k2a, KII_over_static_beta0, KIII_over_static_beta90 and,
when present, task, converged (all points converged if absent), attrs b_over_a, case, differs.
"""
from dataclasses import dataclass, field

import numpy as np

from h5input import InputError, open_h5

CURVE_DATA = ("k2a", "KII_over_static_beta0", "KIII_over_static_beta90")
# Estimated errors of the two ratios (contact.error_estimate: refine), read when the curve has them.
CURVE_ERRORS = ("KII_over_static_beta0_error", "KIII_over_static_beta90_error")
# a/b in a group name is written with %g (6 significant digits): values match to this, relative.
AB_TOL = 1e-5
# Friction values match to this, relative.
FRICTION_TOL = 1e-9
NO_CONTACT = ("none", "no_contact", "null")


@dataclass
class Curve:
    """One curve over k2a (arrays sorted by k2a)."""
    aspect: float            # a/b, from the group name
    levels: tuple            # ((key, value text), ...): the extra levels of the path
    friction: object         # None (no contact) or kτ
    path: str                # the group's path in the file
    data: dict               # k2a, KII_over_static_beta0, KIII_over_static_beta90 (float arrays)
    converged: np.ndarray
    task: np.ndarray = None
    attrs: dict = field(default_factory=dict)

    @property
    def label(self):
        return "no_contact" if self.friction is None else f"k_tau={self.friction:g}"


def friction_of(label, where):
    """None for `no_contact`, V for `k_tau=V`; InputError otherwise."""
    if label == "no_contact":
        return None
    if label.startswith("k_tau="):
        try:
            return float(label.split("=", 1)[1])
        except ValueError:
            pass
    raise InputError(f"{where}: unknown curve group {label!r} (expected no_contact or k_tau=V)")


def _curve(path, where, name, g, aspect, levels):
    missing = [k for k in CURVE_DATA if k not in g]
    if missing:
        raise InputError(f"{path}: {where} has no {missing[0]}")
    d = {k: np.asarray(g[k][()], dtype=float) for k in CURVE_DATA + CURVE_ERRORS if k in g}
    n = d["k2a"].shape
    if any(v.shape != n or v.ndim != 1 for v in d.values()):
        raise InputError(f"{path}: {where}: {', '.join(d)} are not 1-D arrays of one length")
    conv = np.asarray(g["converged"][()], dtype=bool) if "converged" in g else np.ones(n, bool)
    task = np.asarray(g["task"][()]) if "task" in g else None
    order = np.argsort(d["k2a"], kind="stable")
    attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
    return Curve(aspect, tuple(levels), friction_of(name, where), where, {k: v[order] for k, v in d.items()},
                 conv[order], None if task is None else task[order], attrs)


def _walk(path, where, g, aspect, levels, out):
    import h5py
    for name, child in g.items():
        here = f"{where}/{name}"
        if not isinstance(child, h5py.Group):   # e.g. a dimension scale beside the groups
            continue
        if name == "no_contact" or name.startswith("k_tau="):
            out.append(_curve(path, here, name, child, aspect, levels))
        elif "=" in name:
            key, value = name.split("=", 1)
            _walk(path, here, child, aspect, levels + [(key, value)], out)
        else:
            friction_of(name, f"{path}: {here}")


def load(path):
    """Every curve of a merged sweep file, in file order; InputError if it is not one."""
    with open_h5(path) as f:
        if "curves" not in f or not len(f["curves"]):
            raise InputError(f"{path}: no /curves group: not a merged sweep file "
                             f"(make one with python -m bie_mpi.sweep merge SPEC OUT.h5)")
        out = []
        for name, g in f["curves"].items():
            if not name.startswith("a_over_b="):
                raise InputError(f"{path}: /curves/{name}: expected a_over_b=X")
            try:
                aspect = float(name.split("=", 1)[1])
            except ValueError:
                raise InputError(f"{path}: /curves/{name}: a/b is not a number") from None
            _walk(path, f"/curves/{name}", g, aspect, [], out)
    if not out:
        raise InputError(f"{path}: /curves holds no curve (no_contact or k_tau=V groups)")
    return out


def by_aspect(curves, path):
    """{a/b: {friction: dict of arrays (CURVE_DATA and converged)}}: the shape compare_sweeps reads;
    InputError for a file with extra levels (several curves per a/b and friction)."""
    out = {}
    for c in curves:
        if c.levels:
            raise InputError(f"{path}: {c.path}: curves with extra levels (key=value) are not compared")
        out.setdefault(c.aspect, {})[c.friction] = dict(c.data, converged=c.converged)
    return out


def same_aspect(x, y, tol=AB_TOL):
    return abs(x - y) <= tol * max(abs(x), abs(y))


def same_friction(f, g):
    if f is None or g is None:
        return f is g
    return abs(f - g) <= FRICTION_TOL * max(1.0, abs(f))


def parse_list(text, option, none_ok=False):
    """'0.3,none' -> [0.3, None] (None only with none_ok); InputError naming the bad value."""
    out = []
    for tok in str(text).split(","):
        tok = tok.strip()
        if none_ok and tok.lower() in NO_CONTACT:
            out.append(None)
            continue
        try:
            out.append(float(tok))
        except ValueError:
            allowed = "numbers or none" if none_ok else "numbers"
            raise InputError(f"{option} {text}: {tok!r} is not a number (expected comma-separated {allowed})") from None
    return out


def parse_where(items):
    """['key=value', ...] -> [(key, value)]; InputError for an item without '='."""
    out = []
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise InputError(f"--where {item}: expected KEY=VALUE (a level of the curves' paths)")
        out.append((key.strip(), value.strip()))
    return out


def _same_value(x, y):
    try:
        return float(x) == float(y)
    except ValueError:
        return x == y


def select(curves, aspects=None, frictions=None, where=(), source=None):
    """The curves with a/b in `aspects`, friction in `frictions` and every (key, value) of `where`
    among their levels (None: any); InputError naming what the file has when none is left."""
    out = [c for c in curves
           if (aspects is None or any(same_aspect(c.aspect, a) for a in aspects))
           and (frictions is None or any(same_friction(c.friction, f) for f in frictions))
           and all(any(k == key and _same_value(v, value) for k, v in c.levels) for key, value in where)]
    if not out:
        has = (f"a/b = {', '.join(f'{x:g}' for x in sorted({c.aspect for c in curves}))}; curves "
               f"{', '.join(sorted({c.label for c in curves}))}")
        levels = sorted({f"{k}={v}" for c in curves for k, v in c.levels})
        raise InputError(f"{source + ': ' if source else ''}no curve matches the filters (the file has {has}"
                         f"{'; levels ' + ', '.join(levels) if levels else ''})")
    return out
