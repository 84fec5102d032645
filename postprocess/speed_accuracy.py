"""Speed–accuracy charts from benchmarks/speed_accuracy.py: SIF error against wall time per knob.

    .venv/bin/python postprocess/speed_accuracy.py [benchmarks/results/speed_accuracy.json] [--out docs/figures]

Writes speed_accuracy.png (no contact: mesh size, SIF estimator, front grading, kernel evaluation)
and speed_accuracy_harmonics.png (contact, g = 0.3: number of odd harmonics), one panel per shape
and k2a, and prints the references and every plotted point. Error = max of the relative errors of
|K_II/K_st|(β = 0) and |K_III/K_st|(β = 90°). References: exact at k2a = 0 (contact: 1 − g, times the
same mesh's static value, since the harmonics knob isolates the time discretisation); otherwise
Richardson extrapolation over the two finest meshes with order 1 (the harmonics: the two largest K,
order 2). The same extrapolation at k2a = 0 against the exact values is printed as its check.
The curve "two meshes" is the solver's own two-mesh extrapolation (mesh.richardson_n_front) over
consecutive meshes of the sequence, its time that of both; the default no-contact setting
(176 → 256, tip with 2 rows: mesh.richardson_n_front and solver.sif_rows auto) is the star, one
mesh (256, tip with 4 rows: richardson_n_front 0) the diamond.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# The target of the issue: 0.5 % SIF error.
TARGET = 0.5
# The mesh of the seed sweep (jobs/seed_figs.yaml), whose accuracy is printed too.
SWEEP_N_FRONT = 176
# One mesh (mesh.richardson_n_front 0, what friction runs use): n_front 256, tip on 4 rows — the diamond.
ONE_MESH = {"n_front": 256, "estimator": "tip4"}
# 16 odd harmonics, the contact default — the star of the harmonics chart.
CONTACT_HARMONICS = 16
# The default no-contact setting (richardson_n_front and sif_rows auto): the SIFs of n_front 256
# extrapolated with 176, tip estimator on 2 rows — drawn as the star.
RICHARDSON = {"coarse": 176, "fine": 256, "estimator": "tip2"}
# Order of the extrapolation: the tip estimator's leading error is O(h) (measured static rates
# h^0.7–1.0); with p = 1 the exact static values are recovered to ≤ 0.07 % (printed by main()).
ORDER = 1.0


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
    with open(path) as fh:
        return [r for r in json.load(fh)["runs"] if "invalid" not in r]


# Contact strength of the harmonics knob (benchmarks/speed_accuracy.py CONTACT_G): Jenkins' limit 1 − g.
CONTACT_G = 0.3


# Harmonics: the backward-difference rate's error falls ~4× per doubling of K (friction.py): p = 2.
HARMONICS_ORDER = 2.0


def _extrapolate(h, runs, order=ORDER):
    """Per component: (v∞, v∞ from the next-coarser pair, observed order) over the runs' tip4 values."""
    out = []
    for i in (0, 1):
        v = [r["values"]["tip4"][i] for r in runs]
        out.append((richardson(h, v, order), richardson(h, v, order, skip=1), observed_order(h, v)))
    return out


def references(runs):
    """{(aspect, k2a): ((ref_II, ref_III), Richardson [(v∞, p)] × 2)} for the mesh knob and for harmonics."""
    refs, refs_h = {}, {}
    for aspect in sorted({r["config"]["aspect"] for r in runs}):
        for k2a in sorted({r["config"]["k2a"] for r in runs}):
            mesh = sorted((r for r in runs if r["config"]["knob"] == "mesh" and r["config"]["aspect"] == aspect
                           and r["config"]["k2a"] == k2a), key=lambda r: r["config"]["n_front"])
            if len(mesh) >= 3:
                ext = _extrapolate([1.0 / r["config"]["n_front"] for r in mesh], mesh)
                refs[(aspect, k2a)] = ((1.0, 1.0) if k2a == 0 else (ext[0][0], ext[1][0]), ext)
            har = sorted((r for r in runs if r["config"]["knob"] == "harmonics" and r["config"]["aspect"] == aspect
                          and r["config"]["k2a"] == k2a), key=lambda r: r["config"]["harmonics"])
            if len(har) >= 3:
                ext = _extrapolate([1.0 / r["config"]["harmonics"] for r in har], har, order=HARMONICS_ORDER)
                ref = (ext[0][0], ext[1][0])
                if k2a == 0:  # quasi-static: exactly (1 − g) × the same mesh's static value, for any K
                    st = next((r["values"]["tip4"] for r in mesh if r["config"]["n_front"] == har[0]["config"]["n_front"]), None)
                    ref = ref if st is None else ((1 - CONTACT_G) * st[0], (1 - CONTACT_G) * st[1])
                refs_h[(aspect, k2a)] = (ref, ext)
    return refs, refs_h


def error(values, ref):
    """Larger relative error [%] of the two SIF ratios."""
    return 100 * max(abs(values[0] / ref[0] - 1), abs(values[1] / ref[1] - 1))


def _series(runs, knob, aspect, k2a, sort):
    return sorted((r for r in runs if r["config"]["knob"] == knob and r["config"]["aspect"] == aspect
                   and r["config"]["k2a"] == k2a), key=sort)


def chart_free(runs, refs, out):
    shapes = sorted({r["config"]["aspect"] for r in runs}, reverse=True)
    k2as = sorted({r["config"]["k2a"] for r in runs if r["config"]["knob"] == "grading"})
    fig, axes = plt.subplots(len(shapes), len(k2as), figsize=(4.2 * len(k2as), 3.8 * len(shapes)), squeeze=False)
    rows = []
    for i, aspect in enumerate(shapes):
        for j, k2a in enumerate(k2as):
            ax = axes[i, j]
            if (aspect, k2a) not in refs:
                ax.set_visible(False)
                continue
            ref = refs[(aspect, k2a)][0]
            mesh = _series(runs, "mesh", aspect, k2a, lambda r: r["config"]["n_front"])
            t = [r["time_s"] for r in mesh]
            for est, style in (("tip4", "o-"), ("tip2", "s--"), ("tip1", "^:"), ("sqrt4", "v-."), ("front4", "x:")):
                e = [error(r["values"][est], ref) for r in mesh]
                ax.loglog(t, e, style, ms=4, label=f"n_front, {est}" if est != "tip4" else "n_front (tip, 4 rows)")
                rows += [("mesh", aspect, k2a, f"n_front={r['config']['n_front']} {est}", r["time_s"], x)
                         for r, x in zip(mesh, e)]
            flat = _series(runs, "ungraded", aspect, k2a, lambda r: r["config"]["n_front"])
            if flat:
                e = [error(r["values"]["tip4"], ref) for r in flat]
                ax.loglog([r["time_s"] for r in flat], e, "k--", marker=".", lw=0.8, label="n_front, front_grading 0")
                rows += [("ungraded", aspect, k2a, f"n_front={r['config']['n_front']} α=0", r["time_s"], x)
                         for r, x in zip(flat, e)]
            for r, x in zip(mesh, [error(r["values"]["tip4"], ref) for r in mesh]):
                ax.annotate(str(r["config"]["n_front"]), (r["time_s"], x), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
            for knob, label, marker, name in (("grading", "front_ratio", "D", lambda c: f"{c['front_ratio']:g}"),
                                              ("curvature", "front_grading", "h", lambda c: f"α={c['front_grading']:g}"),
                                              ("kernel", "kernel", "P", lambda c: f"{c['kernel']}{c['n_terms'] if c['kernel'] == 'series' else ''}")):
                pts = _series(runs, knob, aspect, k2a, lambda r: r["time_s"])
                if pts:
                    e = [error(r["values"]["tip4"], ref) for r in pts]
                    ax.loglog([r["time_s"] for r in pts], e, marker, ms=5, ls="none", label=label)
                    for n, (r, x) in enumerate(zip(pts, e)):
                        ax.annotate(name(r["config"]), (r["time_s"], x), fontsize=6, xytext=(3, -7 - 7 * (n % 4)),
                                    textcoords="offset points")
                        rows.append((knob, aspect, k2a, f"{label}={name(r['config'])}", r["time_s"], x))
            # consecutive meshes, short of the finest pair (which is the reference itself at k2a > 0)
            pairs = two_mesh(mesh[:-1], RICHARDSON["estimator"])
            if pairs:
                e = [error(v, ref) for _, _, v, _ in pairs]
                ax.loglog([t for _, _, _, t in pairs], e, "r*-", ms=5, lw=1.2,
                          label=f"two meshes (richardson_n_front), {RICHARDSON['estimator']}")
                rows += [("richardson", aspect, k2a, f"{nc}->{nf} {RICHARDSON['estimator']}", t, x)
                         for (nc, nf, _, t), x in zip(pairs, e)]
            pick = {r["config"]["n_front"]: r for r in mesh}
            if RICHARDSON["coarse"] in pick and RICHARDSON["fine"] in pick:
                (_, _, v, t), = two_mesh([pick[RICHARDSON["coarse"]], pick[RICHARDSON["fine"]]], RICHARDSON["estimator"])
                ax.loglog([t], [error(v, ref)], "*", ms=15, mfc="gold", mec="k", zorder=5,
                          label="default: 176 → 256, tip 2 rows")
            d = next((r for r in mesh if r["config"]["n_front"] == ONE_MESH["n_front"]), None)
            if d:
                ax.loglog([d["time_s"]], [error(d["values"][ONE_MESH["estimator"]], ref)], "D", ms=8, mfc="gold", mec="k",
                          label="one mesh (256, tip 4 rows)", zorder=5)
            ax.axhline(TARGET, color="grey", lw=0.8, ls="--")
            ax.set_title(f"a/b = {1 / aspect:g}, k2a = {k2a:g}" + (" (exact ref.)" if k2a == 0 else " (Richardson ref.)"),
                         fontsize=9)
            ax.set_xlabel("wall time per frequency [s]")
            ax.set_ylabel("SIF error [%]")
            ax.grid(True, which="both", lw=0.3)
    legend = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(lab, h)
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=min(len(legend), 6), fontsize=8)
    fig.suptitle("Speed against accuracy, no contact: max relative error of |K_II/K_st|(β=0), |K_III/K_st|(β=90°); "
                 "dashed: 0.5 %. References: exact (k2a = 0), Richardson p = 1 over n_front 384/512 (k2a > 0)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(os.path.join(out, "speed_accuracy.png"), dpi=120)
    return rows


def chart_harmonics(runs, refs_h, out):
    keys = sorted(refs_h)
    if not keys:
        return []
    shapes = sorted({a for a, _ in keys}, reverse=True)
    k2as = sorted({k for _, k in keys})
    fig, axes = plt.subplots(1, len(shapes), figsize=(5.5 * len(shapes), 4.0), squeeze=False)
    rows = []
    for i, aspect in enumerate(shapes):
        ax = axes[0, i]
        for k2a in k2as:
            if (aspect, k2a) not in refs_h:
                continue
            ref = refs_h[(aspect, k2a)][0]
            pts = _series(runs, "harmonics", aspect, k2a, lambda r: r["config"]["harmonics"])[:-1]
            e = [max(error(r["values"]["tip4"], ref), 1e-4) for r in pts]
            ax.loglog([r["time_s"] for r in pts], e, "o-", ms=4, label=f"k2a = {k2a:g}")
            for r, x in zip(pts, e):
                ax.annotate(f"K={r['config']['harmonics']}", (r["time_s"], x), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
                rows.append(("harmonics", aspect, k2a, f"K={r['config']['harmonics']}", r["time_s"], x))
                if r["config"]["harmonics"] == CONTACT_HARMONICS:
                    ax.loglog([r["time_s"]], [x], "*", ms=14, mfc="gold", mec="k", zorder=5)
        ax.axhline(TARGET, color="grey", lw=0.8, ls="--")
        ax.set_title(f"a/b = {1 / aspect:g}, contact g = 0.3: odd harmonics K (star: default 16)", fontsize=9)
        ax.set_xlabel("wall time (factorisations + projection loop) [s]")
        ax.set_ylabel("error of max|K|/K_st [%] vs K → ∞")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "speed_accuracy_harmonics.png"), dpi=120)
    return rows


def two_mesh(mesh, estimator):
    """[(n_coarse, n_fine, extrapolated values, time of both)] over consecutive meshes of a sorted series."""
    out = []
    for c, f in zip(mesh[:-1], mesh[1:]):
        nc, nf = c["config"]["n_front"], f["config"]["n_front"]
        v = tuple(richardson([1.0 / nc, 1.0 / nf], [c["values"][estimator][i], f["values"][estimator][i]])
                  for i in (0, 1))
        out.append((nc, nf, v, c["time_s"] + f["time_s"]))
    return out


def richardson_table(runs, refs, coarse=RICHARDSON["coarse"], fine=RICHARDSON["fine"],
                     estimator=RICHARDSON["estimator"]):
    """Rows (a/b, k2a, error K_II %, error K_III %, time s of both meshes) of the two-mesh setting."""
    rows = []
    for (aspect, k2a), (ref, _) in sorted(refs.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        pick = {r["config"]["n_front"]: r for r in runs if r["config"]["knob"] == "mesh"
                and r["config"]["aspect"] == aspect and r["config"]["k2a"] == k2a}
        if coarse in pick and fine in pick:
            (_, _, v, t), = two_mesh([pick[coarse], pick[fine]], estimator)
            rows.append((1 / aspect, k2a, 100 * (v[0] / ref[0] - 1), 100 * (v[1] / ref[1] - 1), t))
    return rows


def one_mesh_table(runs, refs, n_front=ONE_MESH["n_front"]):
    """Rows (a/b, k2a, error K_II %, error K_III %, larger error in units of K_st %, reference spread %,
    time s) of one mesh."""
    rows = []
    for (aspect, k2a), (ref, ext) in sorted(refs.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        d = next((r for r in runs if r["config"]["knob"] == "mesh" and r["config"]["aspect"] == aspect
                  and r["config"]["k2a"] == k2a and r["config"]["n_front"] == n_front), None)
        if d is None:
            continue
        v = d["values"][ONE_MESH["estimator"]]
        spread = max(abs(e[0] / e[1] - 1) for e in ext) * 100
        rows.append((1 / aspect, k2a, 100 * (v[0] / ref[0] - 1), 100 * (v[1] / ref[1] - 1),
                     100 * max(abs(v[0] - ref[0]), abs(v[1] - ref[1])), spread, d["time_s"]))
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("json", nargs="?", default="benchmarks/results/speed_accuracy.json")
    p.add_argument("--out", default="docs/figures")
    args = p.parse_args(argv)
    try:
        runs = load(args.json)
    except (OSError, ValueError, KeyError) as exc:
        sys.exit(f"speed_accuracy: {args.json}: cannot read ({exc})")
    os.makedirs(args.out, exist_ok=True)
    refs, refs_h = references(runs)
    print("references |K_II/K_st|(0), |K_III/K_st|(90): the value used; Richardson (p = 1) over the two finest "
          "meshes [over the next pair] (observed order from three)")
    for (aspect, k2a), (ref, ext) in sorted(refs.items()):
        print(f"  a/b={1 / aspect:g} k2a={k2a:g}: ref {ref[0]:.5f} {ref[1]:.5f}; " + "; ".join(
            f"{e[0]:.5f} [{e[1]:.5f}] (p_obs {e[2]:.2f})" for e in ext))
    for (aspect, k2a), (ref, ext) in sorted(refs_h.items()):
        print(f"  contact a/b={1 / aspect:g} k2a={k2a:g}: ref {ref[0]:.5f} {ref[1]:.5f}; Richardson in K (p = 2) "
              + "; ".join(f"{e[0]:.5f} [{e[1]:.5f}] (p_obs {e[2]:.2f})" for e in ext))
    for r in (r for r in runs if r["config"]["knob"] == "refcheck"):
        c = r["config"]
        finest = max((m for m in runs if m["config"]["knob"] == "mesh" and m["config"]["aspect"] == c["aspect"]
                      and m["config"]["k2a"] == c["k2a"]), key=lambda m: m["config"]["n_front"])
        n0 = finest["config"]["n_front"]
        ext = [richardson([1.0 / n0, 1.0 / c["n_front"]], [finest["values"]["tip4"][i], r["values"]["tip4"][i]])
               for i in (0, 1)]
        ref = refs[(c["aspect"], c["k2a"])][0]
        print(f"  check of the reference, a/b={1 / c['aspect']:g} k2a={c['k2a']:g}: Richardson over n_front "
              f"{n0}/{c['n_front']} {ext[0]:.5f} {ext[1]:.5f}, i.e. {100 * (ext[0] / ref[0] - 1):+.3f} % / "
              f"{100 * (ext[1] / ref[1] - 1):+.3f} % from the reference")
    for n_front in (ONE_MESH["n_front"], SWEEP_N_FRONT):
        print(f"n_front {n_front} (tip 4 rows, hybrid kernel, front_grading 1): error against the reference; spread = "
              "Richardson over the two finest meshes against the next pair")
        print("  a/b  k2a   K_II(0) [%]  K_III(90) [%]  of K_st [%]  spread [%]  time [s]")
        for row in one_mesh_table(runs, refs, n_front):
            print("  %3g %4g   %+9.3f   %+9.3f   %9.3f   %8.3f   %7.2f" % row)
    print(f"default no-contact setting: n_front {RICHARDSON['fine']}, richardson_n_front {RICHARDSON['coarse']}, "
          f"{RICHARDSON['estimator']}: error against the reference (time = both meshes)")
    print("  a/b  k2a   K_II(0) [%]  K_III(90) [%]  time [s]")
    for row in richardson_table(runs, refs):
        print("  %3g %4g   %+9.3f   %+9.3f   %7.2f" % row)
    rows = chart_free(runs, refs, args.out) + chart_harmonics(runs, refs_h, args.out)
    print("knob       a/b  k2a  setting                 time [s]  error [%]")
    for knob, aspect, k2a, label, t, e in rows:
        print(f"{knob:10s} {1 / aspect:3g} {k2a:4g}  {label:22s} {t:8.2f}  {e:8.3f}")
    print(f"wrote {args.out}/speed_accuracy.png, speed_accuracy_harmonics.png")


if __name__ == "__main__":
    main()
