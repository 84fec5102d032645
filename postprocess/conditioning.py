"""Conditioning of the operators and GMRES iterations, from benchmarks/conditioning.py's JSON.

    python postprocess/conditioning.py [JSON] [--out DIR]

JSON defaults to benchmarks/results/conditioning.json. Four panels into DIR/conditioning.png
(default DIR docs/figures):
  1  cond1 (exact, filled; solvers.conditioning.cond1_rows estimate, open) against N under refinement at
     k2a = 1, both shapes, with the least-squares fit cond1 ∝ N^q (= n_front^p) in the legend;
  2  cond1 against k2a on one mesh per shape; the shifted contact matrices S_k = H_k + γλ_k
     (stars) and their H_k (crosses) at the frequency k·k2a of harmonic k;
  3, 4  GMRES iterations to the relative residual of the run against N and against k2a, per
     preconditioner (colour) and restart (line style), penny (circles) and a/b = 2 (squares);
     a solve that stopped without converging is a red ✕ at its iteration count.
Prints the numbers plotted. Exit status 0 done, 2 bad input (one line on stderr).
"""
import os
import sys

import numpy as np

from h5input import benchmark_chart_inputs, open_json

PROG = "conditioning"
DPI = 120
SHAPE_MARKER = {1.0: "o", 2.0: "s"}
SHAPE_NAME = {1.0: "penny", 2.0: "a/b = 2"}
PC_COLOUR = {"none": "C0", "jacobi": "C1", "bjacobi": "C2"}
RESTART_STYLES = ["-.", "--", "-", ":"]
# Panel 2: the log y range is stretched by this factor at the top so the legend covers no point.
LEGEND_ROOM = 8.0


def load(path):
    """The benchmark's JSON, or InputError naming what is wrong."""
    return open_json(path, ("settings", "refinement", "frequency", "contact", "fits"), "benchmarks/conditioning.py")


def by_shape(rows):
    shapes = sorted({r["a_over_b"] for r in rows})
    return [(ab, [r for r in rows if r["a_over_b"] == ab]) for ab in shapes]


def print_tables(data):
    variants = [(r, pc) for r in data["settings"]["restarts"] for pc in data["settings"]["pcs"]]
    head = " ".join(f"{f'{pc}({r})':>13s}" for r, pc in variants)
    for title, rows in (("refinement (k2a = 1)", data["refinement"]), ("frequency sweep", data["frequency"])):
        print(f"{title}: cond1 exact / gecon / cond1_rows, σ_min, σ_max; GMRES iterations (✕ = not converged)")
        print(f"{'a/b':>4s} {'n_fr':>5s} {'N':>5s} {'k2a':>4s} {'exact':>9s} {'gecon':>9s} {'rows':>8s} {'rows/ex':>7s} "
              f"{'σ_min':>7s} {'σ_max':>8s} {head}")
        for r in rows:
            its = " ".join(f"{g['iterations']:>12d}{' ' if g['converged'] else '✕'}" for g in r["gmres"])
            print(f"{r['a_over_b']:4g} {r['n_front']:5d} {r['N']:5d} {r['k2a']:4g} {r['cond1_exact']:9.2f} "
                  f"{r['cond1_gecon']:9.2f} {r['cond1_rows']:8.2f} {r['cond1_rows'] / r['cond1_exact']:7.3f} "
                  f"{r.get('sigma_min', np.nan):7.4f} {r.get('sigma_max', np.nan):8.2f} {its}")
        worst = max(g["sif_err"] for r in rows for g in r["gmres"] if g["converged"])
        print(f"  largest SIF difference GMRES − LU over the converged solves: {worst:.2e}")
    for f in data["fits"]:
        print(f"fit a/b = {f['a_over_b']:g}: cond1 ∝ n_front^{f['p_n_front']:.3f} ∝ N^{f['q_N']:.3f} "
              f"∝ (1/h_min)^{f['p_h_min']:.3f}")
    print("contact: cond1 of H_k and S_k = H_k + γλ_k (exact; cond1_rows)")
    for c in data["contact"]:
        print(f"a/b = {c['a_over_b']:g} n_front {c['n_front']} k = {c['order']:2d} (k·k2a = {c['frequency_k2a']:g}, "
              f"γλ_k = {c['shift_re']:.3f}{c['shift_im']:+.3f}i): H_k {c['cond1_H']:8.2f} ({c['cond1_rows_H']:.2f})  "
              f"S_k {c['cond1_S']:8.2f} ({c['cond1_rows_S']:.2f})  S_k/H_k {c['cond1_S'] / c['cond1_H']:.3f}")


def iterations_panel(ax, data, rows, x_key):
    restarts, pcs = data["settings"]["restarts"], data["settings"]["pcs"]
    for ab, group in by_shape(rows):
        x = np.array([r[x_key] for r in group])
        for i, restart in enumerate(restarts):
            for pc in pcs:
                g = [next(v for v in r["gmres"] if v["restart"] == restart and v["pc"] == pc) for r in group]
                its = np.array([v["iterations"] for v in g])
                bad = np.array([not v["converged"] for v in g])
                ax.plot(x, its, RESTART_STYLES[i % len(RESTART_STYLES)], color=PC_COLOUR.get(pc, "k"),
                        marker=SHAPE_MARKER.get(ab, "^"), ms=4)
                ax.plot(x[bad], its[bad], "x", color="red", ms=10, mew=2)
    ax.set_yscale("log")
    ax.set_ylabel(f"GMRES iterations (rtol {data['settings']['rtol']:g})")
    ax.grid(True, which="both", alpha=0.3)


def legend_proxies(ax, data):
    from matplotlib.lines import Line2D
    h = [Line2D([], [], color=PC_COLOUR.get(pc, "k"), label=f"pc {pc}") for pc in data["settings"]["pcs"]]
    h += [Line2D([], [], color="grey", ls=RESTART_STYLES[i % len(RESTART_STYLES)], label=f"restart {r}")
          for i, r in enumerate(data["settings"]["restarts"])]
    h += [Line2D([], [], color="grey", ls="", marker=m, label=SHAPE_NAME[ab]) for ab, m in SHAPE_MARKER.items()]
    h += [Line2D([], [], color="red", ls="", marker="x", mew=2, label="not converged")]
    ax.legend(handles=h, fontsize=7, ncol=2)


def plot(data, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    ax = axes[0, 0]
    fits = {f["a_over_b"]: f for f in data["fits"]}
    for ab, group in by_shape(data["refinement"]):
        n = np.array([r["N"] for r in group])
        c = np.array([r["cond1_exact"] for r in group])
        f = fits[ab]
        line = ax.loglog(n, c, SHAPE_MARKER[ab], label=f"{SHAPE_NAME[ab]}: cond1 exact")[0]
        ax.loglog(n, [r["cond1_rows"] for r in group], SHAPE_MARKER[ab], mfc="none", color=line.get_color(),
                  label=f"{SHAPE_NAME[ab]}: cond1_rows estimate")
        coef = np.polyfit(np.log(n), np.log(c), 1)
        ax.loglog(n, np.exp(np.polyval(coef, np.log(n))), "-", color=line.get_color(), lw=1,
                  label=f"fit ∝ N^{f['q_N']:.2f} = n_front^{f['p_n_front']:.2f}")
    ax.set_xlabel("N (quarter elements)")
    ax.set_ylabel("1-norm condition number")
    ax.set_title(f"refinement, k2a = {data['settings']['refinement_k2a']:g}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)

    ax = axes[0, 1]
    for ab, group in by_shape(data["frequency"]):
        k = [r["k2a"] for r in group]
        line = ax.semilogy(k, [r["cond1_exact"] for r in group], "-" + SHAPE_MARKER[ab],
                           label=f"{SHAPE_NAME[ab]} (n_front {group[0]['n_front']}): H exact")[0]
        ax.semilogy(k, [r["cond1_rows"] for r in group], "--" + SHAPE_MARKER[ab], mfc="none",
                    color=line.get_color(), label=f"{SHAPE_NAME[ab]}: H cond1_rows")
        cont = [c for c in data["contact"] if c["a_over_b"] == ab]
        ax.semilogy([c["frequency_k2a"] for c in cont], [c["cond1_H"] for c in cont], "x", ms=8,
                    color=line.get_color(), label=f"{SHAPE_NAME[ab]}: H_k (harmonic k at k·k2a)")
        ax.semilogy([c["frequency_k2a"] for c in cont], [c["cond1_S"] for c in cont], "*", ms=10,
                    color=line.get_color(), label=f"{SHAPE_NAME[ab]}: S_k = H_k + γλ_k")
    ax.set_xlabel("k2a (frequency of the matrix)")
    ax.set_ylabel("1-norm condition number")
    ax.set_title("frequency; contact harmonics of k2a = 1")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_ylim(top=ax.get_ylim()[1] * LEGEND_ROOM)
    ax.legend(fontsize=7, ncol=2, loc="upper center")

    iterations_panel(axes[1, 0], data, data["refinement"], "N")
    axes[1, 0].set_xscale("log")
    axes[1, 0].set_xlabel("N (quarter elements)")
    axes[1, 0].set_title("GMRES under refinement, k2a = 1")
    legend_proxies(axes[1, 0], data)
    iterations_panel(axes[1, 1], data, data["frequency"], "k2a")
    axes[1, 1].set_xlabel("k2a")
    axes[1, 1].set_title("GMRES against frequency")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def main(argv=None):
    inputs = benchmark_chart_inputs(PROG, __doc__, "conditioning", load, argv)
    if inputs is None:
        return 2
    args, data = inputs
    print_tables(data)
    path = os.path.join(args.out, "conditioning.png")
    plot(data, path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
