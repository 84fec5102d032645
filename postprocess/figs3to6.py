"""The seed's Figs 3-6: max |K| over the period / static |K| against k2a, from a merged sweep file.

    python postprocess/figs3to6.py MERGED.h5 [--out DIR]

MERGED.h5 is the output of `python -m bie_mpi.sweep merge SPEC OUT.h5` (groups
/curves/a_over_b=X/<no_contact | k_tau=V>/{k2a, KII_over_static_beta0, KIII_over_static_beta90}).

  Fig. 3  |K_II / K_II^st| at beta = 0,   a/b = 1    fig3_KII_ab1.{png,pdf}
  Fig. 4  |K_III / K_III^st| at beta = 90, a/b = 1   fig4_KIII_ab1.{png,pdf}
  Fig. 5  |K_II / K_II^st| at beta = 0,   a/b = 2    fig5_KII_ab2.{png,pdf}
  Fig. 6  |K_III / K_III^st| at beta = 90, a/b = 2   fig6_KIII_ab2.{png,pdf}

Curves as in the seed: 1 - without contact, 2 - k_tau = 0.02, 3 - k_tau = 0.3 (q_n = tau = 1);
other friction values in the file are drawn too, numbered after them. A figure whose a/b is not in
the file is skipped (with a line saying so). Points whose friction loop did not converge are drawn
as open markers and reported. One figure per file; PNG at 120 dpi and PDF, into DIR (default: the
folder of MERGED.h5). Prints every file written. Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import os
import sys

import numpy as np

from h5input import InputError, fail, make_folder, open_h5

PROG = "figs3to6"
# (figure number, a/b, dataset, y label, beta text, file stem)
FIGURES = [
    (3, 1.0, "KII_over_static_beta0", r"$|K_{II}\,/\,K_{II}^{\mathrm{st}}|$", r"$\beta = 0$", "fig3_KII_ab1"),
    (4, 1.0, "KIII_over_static_beta90", r"$|K_{III}\,/\,K_{III}^{\mathrm{st}}|$", r"$\beta = 90^\circ$", "fig4_KIII_ab1"),
    (5, 2.0, "KII_over_static_beta0", r"$|K_{II}\,/\,K_{II}^{\mathrm{st}}|$", r"$\beta = 0$", "fig5_KII_ab2"),
    (6, 2.0, "KIII_over_static_beta90", r"$|K_{III}\,/\,K_{III}^{\mathrm{st}}|$", r"$\beta = 90^\circ$", "fig6_KIII_ab2"),
]
# The seed's curve numbers; a/b values in the file match these to this tolerance.
SEED_FRICTION = [None, 0.02, 0.3]
AB_TOL = 1e-6
STYLES = ["-", "--", "-.", ":"]
MARKERS = ["o", "s", "^", "v", "D", "x"]
DPI = 120
FIGSIZE = (5.0, 3.6)   # inches: 600 x 432 px at 120 dpi


def _friction(label):
    if label == "no_contact":
        return None
    if label.startswith("k_tau="):
        return float(label.split("=", 1)[1])
    raise InputError(f"unknown curve group {label!r} (expected no_contact or k_tau=V)")


def load(path):
    """{a/b: {friction (None = no contact): dict of arrays}} from a merged sweep file."""
    with open_h5(path) as f:
        if "curves" not in f or not len(f["curves"]):
            raise InputError(f"{path}: no /curves group: not a merged sweep file "
                             f"(make one with python -m bie_mpi.sweep merge SPEC OUT.h5)")
        out = {}
        for name, g in f["curves"].items():
            if not name.startswith("a_over_b="):
                raise InputError(f"{path}: /curves/{name}: expected a_over_b=X")
            ab = float(name.split("=", 1)[1])
            for label, c in g.items():
                need = ("k2a", "KII_over_static_beta0", "KIII_over_static_beta90")
                missing = [k for k in need if k not in c]
                if missing:
                    raise InputError(f"{path}: /curves/{name}/{label} has no {missing[0]}")
                d = {k: np.asarray(c[k][()], dtype=float) for k in need}
                d["converged"] = (np.asarray(c["converged"][()], dtype=bool) if "converged" in c
                                  else np.ones(d["k2a"].shape, bool))
                order = np.argsort(d["k2a"])
                out.setdefault(ab, {})[_friction(label)] = {k: v[order] for k, v in d.items()}
    return out


def _curve_order(curves):
    """Frictions in the seed's numbering first, then the others by value."""
    seed = [f for f in SEED_FRICTION if any(_same(f, g) for g in curves)]
    rest = sorted(f for f in curves if f is not None and not any(_same(f, s) for s in SEED_FRICTION))
    return [next(g for g in curves if _same(f, g)) for f in seed] + rest


def _same(f, g):
    if f is None or g is None:
        return f is g
    return abs(f - g) <= 1e-12 * max(1.0, abs(f))


def _label(i, f):
    return f"{i} \u2013 without contact" if f is None else f"{i} \u2013 k\u03c4 = {f:g}"


def draw(data, out_dir):
    """Write the figures; returns (files written, lines to print)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written, notes = [], []
    for num, ab, key, ylabel, beta, stem in FIGURES:
        match = [x for x in data if abs(x - ab) <= AB_TOL * ab]
        if not match:
            notes.append(f"skipped Fig. {num} ({stem}): no a/b = {ab:g} in the file "
                         f"(has {', '.join(f'{x:g}' for x in sorted(data))})")
            continue
        curves = data[match[0]]
        fig, ax = plt.subplots(figsize=FIGSIZE, constrained_layout=True)
        for i, f in enumerate(_curve_order(curves), start=1):
            c = curves[f]
            style = dict(color=f"C{i - 1}", linestyle=STYLES[(i - 1) % len(STYLES)],
                         marker=MARKERS[(i - 1) % len(MARKERS)], markersize=3 if len(c["k2a"]) > 20 else 5)
            ax.plot(c["k2a"], c[key], label=_label(i, f), linewidth=1.4, **style)
            bad = ~c["converged"]
            if bad.any():
                ax.plot(c["k2a"][bad], c[key][bad], linestyle="none", marker="o", markersize=7,
                        markerfacecolor="none", markeredgecolor="k")
                notes.append(f"Fig. {num}: {_label(i, f)}: friction loop not converged at k2a = "
                             f"{', '.join(f'{k:g}' for k in c['k2a'][bad])} (open circles)")
        ax.set_xlabel(r"$k_2 a$ (shear wave number $\times$ semi-axis $a$)")
        ax.set_ylabel(f"{ylabel} at {beta}")
        ax.set_title(f"Fig. {num}: a/b = {ab:g}, {beta}", fontsize=10)
        ax.grid(True, alpha=0.4)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=8, loc="best")
        for ext in ("png", "pdf"):
            path = os.path.join(out_dir, f"{stem}.{ext}")
            fig.savefig(path, dpi=DPI)
            written.append(path)
        plt.close(fig)
    return written, notes


def main(argv=None):
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    parser.add_argument("merged", help="merged sweep file (python -m bie_mpi.sweep merge SPEC OUT.h5)")
    parser.add_argument("--out", help="folder for the figures (default: the folder of MERGED)")
    args = parser.parse_args(argv)
    out_dir = args.out or os.path.dirname(os.path.abspath(args.merged))
    try:
        data = load(args.merged)
        make_folder(out_dir)
        written, notes = draw(data, out_dir)
        if not written:
            raise InputError(f"{args.merged}: no curves for a/b = 1 or 2 "
                             f"(has a/b = {', '.join(f'{x:g}' for x in sorted(data))})")
    except InputError as exc:
        return fail(PROG, exc)
    for line in notes:
        print(f"{PROG}: {line}")
    for path in written:
        print(f"wrote {path} ({os.path.getsize(path) / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
