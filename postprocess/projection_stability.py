"""Iterations of the friction loops against g, one panel per k2a, from benchmarks/projection_stability.py.

    python postprocess/projection_stability.py [JSON] [--out DIR]

JSON (default benchmarks/results/projection_stability.json) holds one row per run: the shipped loop
(DR + Anderson), plain DR and the seed's plain projection at each step γ. Iterations to the
tolerance on a log axis; a run that did not converge is drawn at max_iter: a cross when the
baseline stopped it as diverged (residual above DIVERGED × its best), an open marker when it ran
out of iterations. Writes DIR/projection_stability.png (default docs/figures) and prints the
table it draws (iterations, status, loop time) and, for the plain runs that converged, how far
their tractions and SIFs are from the shipped loop's.
Exit status 0 done, 2 bad input (one line on stderr).
"""
import os
import sys

import numpy as np

from h5input import InputError, benchmark_chart_inputs, open_json

PROG = "projection_stability"
DPI = 120
PANEL = (3.3, 4.0)   # inches per k2a panel
Y_TICKS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000]
MARKERS = ["o", "s", "^", "v", "D", "P"]
# Method i is drawn at g × SPREAD^(i − centre), so that runs pinned at max_iter stay apart.
SPREAD = 1.07


def load(path):
    """(settings, rows) from the benchmark's JSON, or InputError naming what is wrong."""
    data = open_json(path, ("settings", "rows"), "benchmarks/projection_stability.py")
    if not data["rows"]:
        raise InputError(f"{path}: no runs")
    return data["settings"], data["rows"]


def label(row):
    return f"plain projection γ = {row['gamma']:g}" if row["method"] == "plain" else row["method"]


def status(row):
    return "ok" if row["converged"] else ("diverged" if row["diverged"] else "max_iter")


def table(settings, rows):
    """Lines: per (k2a, g) every method's iterations, status and loop time; then the agreement."""
    lines = [f"penny a/b = {1 / settings['aspect']:g}, n_front {settings['n_front']}, K = {settings['harmonics']}, "
             f"tol {settings['tol']:g}, max_iter {settings['max_iter']}, {settings['ranks']} rank(s)",
             f"{'k2a':>5} {'g':>5}  {'method':28s} {'iter':>5} {'status':9s} {'final res':>9} {'time s':>7}"]
    for r in rows:
        lines.append(f"{r['k2a']:5g} {r['g']:5g}  {label(r):28s} {r['iterations']:5d} {status(r):9s} "
                     f"{r['final_residual']:9.1e} {r['loop_s']:7.2f}")
    ref = {(r["k2a"], r["g"]): r for r in rows if r["method"].startswith("DR+Anderson")}
    ok = [r for r in rows if r["method"] == "plain" and r["converged"]]
    shipped = [r["iterations"] for r in ref.values()]
    lines.append(f"shipped loop: {len(shipped)}/{len(shipped)} runs, {min(shipped)}–{max(shipped)} iterations, "
                 f"all converged: {all(r['converged'] for r in ref.values())}")
    lines.append(f"plain projection: {len(ok)} of {sum(r['method'] == 'plain' for r in rows)} runs converged")
    if ok:
        dk = max(max(abs(r["KII_beta0"] - ref[(r["k2a"], r["g"])]["KII_beta0"]),
                     abs(r["KIII_beta90"] - ref[(r["k2a"], r["g"])]["KIII_beta90"])) for r in ok)
        lines.append(f"converged plain runs against the shipped loop: max|q − q_DRA|/g = "
                     f"{max(r['q_diff_vs_shipped'] for r in ok):.1e}, max |ΔK/K_st| = {dk:.1e}")
    return lines


def draw(settings, rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k2as = sorted({r["k2a"] for r in rows})
    names = list(dict.fromkeys(label(r) for r in rows))
    top = settings["max_iter"]
    fig, axes = plt.subplots(1, len(k2as), figsize=(PANEL[0] * len(k2as), PANEL[1]), sharey=True,
                             constrained_layout=True)
    for ax, k2a in zip(np.atleast_1d(axes), k2as):
        for i, name in enumerate(names):
            runs = sorted((r for r in rows if r["k2a"] == k2a and label(r) == name), key=lambda r: r["g"])
            g = np.array([r["g"] for r in runs]) * SPREAD ** (i - (len(names) - 1) / 2)
            it = np.array([r["iterations"] if r["converged"] else top for r in runs], dtype=float)
            shipped = name.startswith("DR+Anderson")
            style = dict(color="k" if shipped else f"C{i}", linewidth=2.2 if shipped else 1.2,
                         linestyle="-" if name.startswith("DR") else "--")
            ax.plot(g, it, **style, label=name)
            ok = np.array([r["converged"] for r in runs])
            div = np.array([r["diverged"] for r in runs])
            marker = MARKERS[i % len(MARKERS)]
            ax.plot(g[ok], it[ok], linestyle="none", marker=marker, color=style["color"], markersize=5)
            ax.plot(g[~ok & ~div], it[~ok & ~div], linestyle="none", marker=marker, markersize=8,
                    markerfacecolor="none", markeredgecolor=style["color"])
            ax.plot(g[div], it[div], linestyle="none", marker="x", markersize=9, markeredgewidth=2,
                    color=style["color"])
        ax.axhline(top, color="0.5", linewidth=0.8, linestyle=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(sorted({r["g"] for r in rows}))
        ax.set_xticklabels([f"{v:g}" for v in sorted({r["g"] for r in rows})])
        ax.set_xticks([], minor=True)
        ax.set_title(f"$k_2a$ = {k2a:g}", fontsize=10)
        ax.set_xlabel(r"$g = k_\tau q_n/\tau$")
        ax.grid(True, which="both", alpha=0.3)
    first = np.atleast_1d(axes)[0]
    low = min(r["iterations"] for r in rows if r["converged"]) if any(r["converged"] for r in rows) else top
    first.set_ylim(low / 1.5, top * 1.5)
    ticks = [t for t in Y_TICKS if low / 1.5 <= t <= top * 1.5]
    first.set_yticks(ticks, [f"{t:g}" for t in ticks])
    first.set_yticks([], minor=True)
    first.set_ylabel(f"iterations to residual < {settings['tol']:g}")
    handles, labels = first.get_legend_handles_labels()
    handles += [first.plot([], [], "kx", markersize=8, markeredgewidth=2)[0],
                first.plot([], [], "ko", markersize=8, markerfacecolor="none")[0]]
    labels += [f"diverged (stopped), drawn at max_iter = {top}", f"not converged in max_iter = {top}"]
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=(len(labels) + 1) // 2,
               fontsize=8)
    fig.suptitle(f"Friction loop: shipped DR + Anderson vs plain DR vs the seed's plain projection "
                 f"(penny, n_front {settings['n_front']}, K = {settings['harmonics']})", fontsize=10)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    inputs = benchmark_chart_inputs(PROG, __doc__, "projection_stability", load, argv)
    if inputs is None:
        return 2
    args, (settings, rows) = inputs
    path = os.path.join(args.out, "projection_stability.png")
    for line in table(settings, rows):
        print(line)
    draw(settings, rows, path)
    print(f"wrote {path} ({os.path.getsize(path) / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
