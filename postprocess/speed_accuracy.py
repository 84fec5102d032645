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
mesh (256, tip with 4 rows: richardson_n_front 0) the diamond. Exit status 0 done, 2 bad input (one
line on stderr).
"""
import os
import sys

# first: imports bie_mpi before numpy (the BLAS threads)
from speed_accuracy_data import (CONTACT_G, ONE_MESH, ORDER, RICHARDSON, by_config, error, load,
                                 one_mesh_table, references, richardson, richardson_table, series, sweep_n_front,
                                 two_mesh)

import matplotlib  # noqa: E402
from bie_mpi import config  # noqa: E402
from bie_mpi.config.schema import FAMILY_AUTO  # noqa: E402
from h5input import benchmark_chart_inputs  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PROG = "speed_accuracy"
# The target of the issue: 0.5 % SIF error.
TARGET = 0.5
# Curves of the mesh knob: (estimator, line style); tip4 is the reference curve of the other knobs.
ESTIMATOR_STYLES = (("tip4", "o-"), ("tip2", "s--"), ("tip1", "^:"), ("sqrt4", "v-."), ("front4", "x:"))
# Point knobs: (knob, label, marker, setting text of a run's config).
POINT_KNOBS = (("grading", "front_ratio", "D", lambda c: f"{c['front_ratio']:g}"),
               ("curvature", "front_grading", "h", lambda c: f"α={c['front_grading']:g}"),
               ("kernel", "kernel", "P", lambda c: f"{c['kernel']}{c['n_terms'] if c['kernel'] == 'series' else ''}"))


def plot_errors(ax, rows, key, points, ref, fmt, **style):
    """Draw the errors of points [(setting, time, values)] against time, append (*key, setting, time,
    error) to rows; the errors [%]."""
    e = [error(v, ref) for _, _, v in points]
    ax.loglog([t for _, t, _ in points], e, fmt, **style)
    rows += [(*key, label, t, x) for (label, t, _), x in zip(points, e)]
    return e


def mesh_curves(ax, rows, runs, aspect, k2a, ref):
    """Every estimator over the mesh sequence, and tip4 over the ungraded one; the mesh series."""
    mesh = series(runs, "mesh", aspect, k2a, by_config("n_front"))
    for est, fmt in ESTIMATOR_STYLES:
        points = [(f"n_front={r['config']['n_front']} {est}", r["time_s"], r["values"][est]) for r in mesh]
        plot_errors(ax, rows, ("mesh", aspect, k2a), points, ref, fmt, ms=4,
                    label=f"n_front, {est}" if est != "tip4" else "n_front (tip, 4 rows)")
    flat = series(runs, "ungraded", aspect, k2a, by_config("n_front"))
    if flat:
        points = [(f"n_front={r['config']['n_front']} α=0", r["time_s"], r["values"]["tip4"]) for r in flat]
        plot_errors(ax, rows, ("ungraded", aspect, k2a), points, ref, "k--", marker=".", lw=0.8,
                    label="n_front, front_grading 0")
    for r in mesh:
        ax.annotate(str(r["config"]["n_front"]), (r["time_s"], error(r["values"]["tip4"], ref)), fontsize=6,
                    xytext=(2, 2), textcoords="offset points")
    return mesh


def knob_points(ax, rows, runs, aspect, k2a, ref):
    """The point knobs (front_ratio, front_grading, kernel), each point labelled with its setting."""
    for knob, label, marker, name in POINT_KNOBS:
        pts = series(runs, knob, aspect, k2a, lambda r: r["time_s"])
        if not pts:
            continue
        points = [(f"{label}={name(r['config'])}", r["time_s"], r["values"]["tip4"]) for r in pts]
        e = plot_errors(ax, rows, (knob, aspect, k2a), points, ref, marker, ms=5, ls="none", label=label)
        for n, (r, x) in enumerate(zip(pts, e)):
            ax.annotate(name(r["config"]), (r["time_s"], x), fontsize=6, xytext=(3, -7 - 7 * (n % 4)),
                        textcoords="offset points")


def setting_marks(ax, rows, mesh, aspect, k2a, ref):
    """The two-mesh curve over consecutive meshes, the default setting (star) and one mesh (diamond)."""
    est = RICHARDSON["estimator"]
    # consecutive meshes, short of the finest pair (which is the reference itself at k2a > 0)
    pairs = two_mesh(mesh[:-1], est)
    if pairs:
        plot_errors(ax, rows, ("richardson", aspect, k2a), [(f"{nc}->{nf} {est}", t, v) for nc, nf, v, t in pairs],
                    ref, "r*-", ms=5, lw=1.2, label=f"two meshes (richardson_n_front), {est}")
    pick = {r["config"]["n_front"]: r for r in mesh}
    coarse, fine = RICHARDSON["coarse"], RICHARDSON["n_front"]
    if coarse in pick and fine in pick:
        (_, _, v, t), = two_mesh([pick[coarse], pick[fine]], est)
        ax.loglog([t], [error(v, ref)], "*", ms=15, mfc="gold", mec="k", zorder=5,
                  label=f"default: {coarse} → {fine}, {RICHARDSON['text']}")
    d = pick.get(ONE_MESH["n_front"])
    if d:
        ax.loglog([d["time_s"]], [error(d["values"][ONE_MESH["estimator"]], ref)], "D", ms=8, mfc="gold", mec="k",
                  label=f"one mesh ({ONE_MESH['n_front']}, {ONE_MESH['text']})", zorder=5)


def panel_free(ax, runs, aspect, k2a, ref):
    """One panel of the no-contact chart; the rows (knob, aspect, k2a, setting, time, error) it draws."""
    rows = []
    mesh = mesh_curves(ax, rows, runs, aspect, k2a, ref)
    knob_points(ax, rows, runs, aspect, k2a, ref)
    setting_marks(ax, rows, mesh, aspect, k2a, ref)
    ax.axhline(TARGET, color="grey", lw=0.8, ls="--")
    ax.set_title(f"a/b = {1 / aspect:g}, k2a = {k2a:g}" + (" (exact ref.)" if k2a == 0 else " (Richardson ref.)"),
                 fontsize=9)
    ax.set_xlabel("wall time per frequency [s]")
    ax.set_ylabel("SIF error [%]")
    ax.grid(True, which="both", lw=0.3)
    return rows


def chart_free(runs, refs, out):
    shapes = sorted({r["config"]["aspect"] for r in runs}, reverse=True)
    k2as = sorted({r["config"]["k2a"] for r in runs if r["config"]["knob"] == "grading"})
    fig, axes = plt.subplots(len(shapes), len(k2as), figsize=(4.2 * len(k2as), 3.8 * len(shapes)), squeeze=False)
    rows = []
    for i, aspect in enumerate(shapes):
        for j, k2a in enumerate(k2as):
            if (aspect, k2a) in refs:
                rows += panel_free(axes[i, j], runs, aspect, k2a, refs[(aspect, k2a)][0])
            else:
                axes[i, j].set_visible(False)
    legend = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(lab, h)
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=min(len(legend), 6), fontsize=8)
    finest = sorted({r["config"]["n_front"] for r in runs if r["config"]["knob"] == "mesh"})[-2:]
    fig.suptitle("Speed against accuracy, no contact: max relative error of |K_II/K_st|(β=0), |K_III/K_st|(β=90°); "
                 f"dashed: {TARGET:g} %. References: exact (k2a = 0), Richardson p = {ORDER:g} over n_front "
                 f"{'/'.join(map(str, finest))} (k2a > 0)", fontsize=10)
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
            pts = series(runs, "harmonics", aspect, k2a, by_config("harmonics"))[:-1]
            e = [max(error(r["values"]["tip4"], ref), 1e-4) for r in pts]
            ax.loglog([r["time_s"] for r in pts], e, "o-", ms=4, label=f"k2a = {k2a:g}")
            for r, x in zip(pts, e):
                ax.annotate(f"K={r['config']['harmonics']}", (r["time_s"], x), fontsize=6, xytext=(2, 2),
                            textcoords="offset points")
                rows.append(("harmonics", aspect, k2a, f"K={r['config']['harmonics']}", r["time_s"], x))
                if r["config"]["harmonics"] == config.auto_harmonics(k2a):
                    ax.loglog([r["time_s"]], [x], "*", ms=14, mfc="gold", mec="k", zorder=5)
        ax.axhline(TARGET, color="grey", lw=0.8, ls="--")
        ax.set_title(f"a/b = {1 / aspect:g}, contact g = {CONTACT_G:g}: odd harmonics K (star: the default, "
                     f"contact.harmonics auto)", fontsize=9)
        ax.set_xlabel("wall time (factorisations + projection loop) [s]")
        ax.set_ylabel("error of max|K|/K_st [%] vs K → ∞")
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "speed_accuracy_harmonics.png"), dpi=120)
    return rows


def print_references(runs, refs, refs_h):
    """The references used, the extrapolations behind them, and the check of the reference by a finer mesh."""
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
        finest = series(runs, "mesh", c["aspect"], c["k2a"], by_config("n_front"))[-1]
        n0 = finest["config"]["n_front"]
        ext = [richardson([1.0 / n0, 1.0 / c["n_front"]], [finest["values"]["tip4"][i], r["values"]["tip4"][i]])
               for i in (0, 1)]
        ref = refs[(c["aspect"], c["k2a"])][0]
        print(f"  check of the reference, a/b={1 / c['aspect']:g} k2a={c['k2a']:g}: Richardson over n_front "
              f"{n0}/{c['n_front']} {ext[0]:.5f} {ext[1]:.5f}, i.e. {100 * (ext[0] / ref[0] - 1):+.3f} % / "
              f"{100 * (ext[1] / ref[1] - 1):+.3f} % from the reference")


def print_tables(runs, refs):
    """The error of one mesh (the default and the seed sweep's) and of the default two-mesh setting."""
    for n_front in (ONE_MESH["n_front"], sweep_n_front()):
        print(f"n_front {n_front} ({ONE_MESH['text']}, {config.default('solver', 'kernel')} kernel, front_grading "
              f"{FAMILY_AUTO['constant']['front_grading']:g}): error against the reference; spread = "
              "Richardson over the two finest meshes against the next pair")
        print("  a/b  k2a   K_II(0) [%]  K_III(90) [%]  of K_st [%]  spread [%]  time [s]")
        for row in one_mesh_table(runs, refs, n_front):
            print("  %3g %4g   %+9.3f   %+9.3f   %9.3f   %8.3f   %7.2f" % row)
    print(f"default no-contact setting: n_front {RICHARDSON['n_front']}, richardson_n_front {RICHARDSON['coarse']}, "
          f"{RICHARDSON['estimator']}: error against the reference (time = both meshes)")
    print("  a/b  k2a   K_II(0) [%]  K_III(90) [%]  time [s]")
    for row in richardson_table(runs, refs):
        print("  %3g %4g   %+9.3f   %+9.3f   %7.2f" % row)


def main(argv=None):
    inputs = benchmark_chart_inputs(PROG, __doc__, "speed_accuracy", load, argv)
    if inputs is None:
        return 2
    args, runs = inputs
    refs, refs_h = references(runs)
    print_references(runs, refs, refs_h)
    print_tables(runs, refs)
    rows = chart_free(runs, refs, args.out) + chart_harmonics(runs, refs_h, args.out)
    print("knob       a/b  k2a  setting                 time [s]  error [%]")
    for knob, aspect, k2a, label, t, e in rows:
        print(f"{knob:10s} {1 / aspect:3g} {k2a:4g}  {label:22s} {t:8.2f}  {e:8.3f}")
    print(f"wrote {args.out}/speed_accuracy.png, speed_accuracy_harmonics.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
