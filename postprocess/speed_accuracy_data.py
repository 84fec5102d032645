"""The data side of postprocess/speed_accuracy.py: benchmarks/speed_accuracy.py's runs, their
references (exact, or Richardson extrapolation over the finest meshes / harmonics), the errors, the
solver's default settings as the charts name them, and the tables printed.
"""
import os

from h5input import ROOT, open_json  # first: puts the source tree's bie_mpi on sys.path

import bie_mpi  # noqa: E402,F401  (before numpy: picks the BLAS threads)
import numpy as np  # noqa: E402

from bie_mpi import config  # noqa: E402

# The sweep whose mesh (mesh.n_front) has its accuracy printed too: the seed's.
SEED_SWEEP = os.path.join(ROOT, "jobs", "seed_figs.yaml")
# Contact strength of the harmonics knob (benchmarks/speed_accuracy.py CONTACT_G): Jenkins' limit 1 − g.
CONTACT_G = 0.3
# Order of the extrapolation: the tip estimator's leading error is O(h) (measured static rates
# h^0.7–1.0); with p = 1 the exact static values are recovered to ≤ 0.07 % (printed by speed_accuracy.py).
ORDER = 1.0
# Harmonics: the backward-difference rate's error falls ~4× per doubling of K (solve/friction.py): p = 2.
HARMONICS_ORDER = 2.0


def setting(n_front, coarse, rows):
    """A piecewise-constant setting as the chart names it: n_front, the coarse mesh of its two-mesh
    extrapolation (0: one mesh), the estimator (as the benchmark's JSON names it) and its text."""
    return {"n_front": n_front, "coarse": coarse, "estimator": f"tip{rows}", "text": f"tip {rows} rows"}


# The first version's default no-contact setting (its mesh.richardson_n_front and solver.sif_rows
# auto, retired with the two-mesh extrapolation): n_front 256 extrapolated with 176, tip estimator on
# 2 rows — drawn as the star; here the extrapolation of the benchmark's one-mesh runs.
RICHARDSON = setting(256, 176, 2)
# One mesh (piecewise constants' auto now, and what their friction runs use): n_front 256, tip on 4 rows — the diamond.
ONE_MESH = setting(256, 0, 4)


def sweep_n_front(path=SEED_SWEEP):
    """mesh.n_front of a sweep spec: its first value in `vary`, else the base case's, else the default; where
    that is auto, the largest its tasks resolve to (the seed sweep's: 72, from k2a 0.9 on the penny)."""
    from bie_mpi.app.sweep.spec import FRICTION_KEY, load_spec, spec_case, tasks, values
    spec, base, _ = load_spec(path)
    if "mesh.n_front" in spec["vary"]:
        return int(values("mesh.n_front", spec["vary"]["mesh.n_front"])[0])
    n_front = (base.get("mesh") or {}).get("n_front", config.default("mesh", "n_front"))
    if n_front != config.AUTO:
        return int(n_front)
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    return max(spec_case(spec, base, params, first)["mesh"]["n_front"] for _, params in tasks(spec))


def richardson(h, v, p=ORDER, skip=0):
    """v∞ of v ≈ v∞ + C h^p through the two smallest h (after dropping the `skip` smallest)."""
    order = np.argsort(h)[skip:skip + 2]
    (h2, h1), (v2, v1) = np.asarray(h, float)[order], np.asarray(v, float)[order]
    return v2 + (v2 - v1) * h2 ** p / (h1 ** p - h2 ** p)


def observed_order(h, v):
    """p from the three smallest h, ratio of differences (diagnostic; nan if not monotone)."""
    order = np.argsort(h)[:3][::-1]
    (h1, h2, h3), (v1, v2, v3) = np.asarray(h, float)[order], np.asarray(v, float)[order]
    ratio = (v1 - v2) / (v2 - v3)
    ps = np.linspace(0.05, 4, 800)
    f = (h1 ** ps - h2 ** ps) / (h2 ** ps - h3 ** ps) - ratio
    hit = np.nonzero(np.diff(np.sign(f)))[0]
    return float(ps[hit[0]]) if len(hit) else float("nan")


def load(path):
    """The valid runs of the benchmark's JSON, or InputError naming what is wrong."""
    return [r for r in open_json(path, ("runs",), "benchmarks/speed_accuracy.py")["runs"] if "invalid" not in r]


def by_config(name):
    """Sort key: a run's config[name]."""
    return lambda r: r["config"][name]


def series(runs, knob, aspect, k2a, sort):
    """The runs of one knob, shape and k2a, sorted by `sort`."""
    return sorted((r for r in runs if r["config"]["knob"] == knob and r["config"]["aspect"] == aspect
                   and r["config"]["k2a"] == k2a), key=sort)


def extrapolate(runs, name, order=ORDER):
    """Per component: (v∞, v∞ from the next-coarser pair, observed order) over the runs' tip4 values,
    h = 1/config[name]."""
    h = [1.0 / r["config"][name] for r in runs]
    out = []
    for i in (0, 1):
        v = [r["values"]["tip4"][i] for r in runs]
        out.append((richardson(h, v, order), richardson(h, v, order, skip=1), observed_order(h, v)))
    return out


def references(runs):
    """{(aspect, k2a): ((ref_II, ref_III), Richardson [(v∞, v∞ next pair, p)] × 2)} for the mesh knob and for harmonics."""
    refs, refs_h = {}, {}
    for aspect, k2a in sorted({(r["config"]["aspect"], r["config"]["k2a"]) for r in runs}):
        mesh = series(runs, "mesh", aspect, k2a, by_config("n_front"))
        if len(mesh) >= 3:
            ext = extrapolate(mesh, "n_front")
            refs[(aspect, k2a)] = ((1.0, 1.0) if k2a == 0 else (ext[0][0], ext[1][0]), ext)
        har = series(runs, "harmonics", aspect, k2a, by_config("harmonics"))
        if len(har) >= 3:
            ext = extrapolate(har, "harmonics", order=HARMONICS_ORDER)
            ref = (ext[0][0], ext[1][0])
            if k2a == 0:  # quasi-static: exactly (1 − g) × the same mesh's static value, for any K
                st = next((r["values"]["tip4"] for r in mesh if r["config"]["n_front"] == har[0]["config"]["n_front"]), None)
                ref = ref if st is None else ((1 - CONTACT_G) * st[0], (1 - CONTACT_G) * st[1])
            refs_h[(aspect, k2a)] = (ref, ext)
    return refs, refs_h


def error(values, ref):
    """Larger relative error [%] of the two SIF ratios."""
    return 100 * max(abs(values[0] / ref[0] - 1), abs(values[1] / ref[1] - 1))


def two_mesh(mesh, estimator):
    """[(n_coarse, n_fine, extrapolated values, time of both)] over consecutive meshes of a sorted series."""
    out = []
    for c, f in zip(mesh[:-1], mesh[1:]):
        nc, nf = c["config"]["n_front"], f["config"]["n_front"]
        v = tuple(richardson([1.0 / nc, 1.0 / nf], [c["values"][estimator][i], f["values"][estimator][i]])
                  for i in (0, 1))
        out.append((nc, nf, v, c["time_s"] + f["time_s"]))
    return out


def by_shape(refs):
    """refs' items, a/b ascending (aspect descending), then k2a."""
    return sorted(refs.items(), key=lambda kv: (-kv[0][0], kv[0][1]))


def richardson_table(runs, refs, coarse=RICHARDSON["coarse"], fine=RICHARDSON["n_front"],
                     estimator=RICHARDSON["estimator"]):
    """Rows (a/b, k2a, error K_II %, error K_III %, time s of both meshes) of the two-mesh setting."""
    rows = []
    for (aspect, k2a), (ref, _) in by_shape(refs):
        pick = {r["config"]["n_front"]: r for r in series(runs, "mesh", aspect, k2a, by_config("n_front"))}
        if coarse in pick and fine in pick:
            (_, _, v, t), = two_mesh([pick[coarse], pick[fine]], estimator)
            rows.append((1 / aspect, k2a, 100 * (v[0] / ref[0] - 1), 100 * (v[1] / ref[1] - 1), t))
    return rows


def one_mesh_table(runs, refs, n_front=ONE_MESH["n_front"]):
    """Rows (a/b, k2a, error K_II %, error K_III %, larger error in units of K_st %, reference spread %,
    time s) of one mesh."""
    rows = []
    for (aspect, k2a), (ref, ext) in by_shape(refs):
        d = next((r for r in series(runs, "mesh", aspect, k2a, by_config("n_front"))
                  if r["config"]["n_front"] == n_front), None)
        if d is None:
            continue
        v = d["values"][ONE_MESH["estimator"]]
        spread = max(abs(e[0] / e[1] - 1) for e in ext) * 100
        rows.append((1 / aspect, k2a, 100 * (v[0] / ref[0] - 1), 100 * (v[1] / ref[1] - 1),
                     100 * max(abs(v[0] - ref[0]), abs(v[1] - ref[1])), spread, d["time_s"]))
    return rows
