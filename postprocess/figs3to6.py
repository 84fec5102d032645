"""The seed's Figs 3-6: max |K| over the period / static |K| against k2a, from a merged sweep file.

    python postprocess/figs3to6.py MERGED.h5 [--out DIR]

MERGED.h5 is the output of `python -m bie_mpi.sweep merge SPEC OUT.h5` (groups
/curves/a_over_b=X[/key=value...]/<no_contact | k_tau=V>/{k2a, KII_over_static_beta0, KIII_over_static_beta90}).

  Fig. 3  |K_II / K_II^st| at beta = 0,   a/b = 1    fig3_KII_ab1.{png,pdf}
  Fig. 4  |K_III / K_III^st| at beta = 90, a/b = 1   fig4_KIII_ab1.{png,pdf}
  Fig. 5  |K_II / K_II^st| at beta = 0,   a/b = 2    fig5_KII_ab2.{png,pdf}
  Fig. 6  |K_III / K_III^st| at beta = 90, a/b = 2   fig6_KIII_ab2.{png,pdf}

Curves as in the seed: 1 - without contact, 2 - k_tau = 0.02, 3 - k_tau = 0.3 (q_n = tau = 1);
other friction values in the file are drawn too, numbered after them (and curves of extra levels,
named in the legend). A figure whose a/b is not in the file is skipped (with a line saying so).
Points whose friction loop did not converge are drawn as open markers and reported. One figure per
file; PNG at 120 dpi and PDF, into DIR (default: the folder of MERGED.h5). Prints every file written.
Exit status 0 done, 2 bad input (one line on stderr).
These are plot_sweep.py's panels (plot_sweep.draw_separate) with the seed's numbering and file names;
`plot_sweep.py MERGED.h5` draws any other a/b, quantity and friction choice.
"""
import argparse
import os
import sys

from figure_files import report
from h5input import InputError, fail, make_folder
from plot_sweep import QUANTITIES, Panel, draw_separate, level_order, levels_text
from sweep_curves import load as load_curves
from sweep_curves import same_aspect, same_friction

PROG = "figs3to6"
# (figure number, a/b, quantity (plot_sweep.QUANTITIES), file stem)
FIGURES = [(3, 1.0, "KII", "fig3_KII_ab1"), (4, 1.0, "KIII", "fig4_KIII_ab1"),
           (5, 2.0, "KII", "fig5_KII_ab2"), (6, 2.0, "KIII", "fig6_KIII_ab2")]
# The seed's curve numbers; a/b values in the file match these to this tolerance.
SEED_FRICTION = [None, 0.02, 0.3]
AB_TOL = 1e-6
FORMATS = ("png", "pdf")


def seed_order(curves):
    """Curves by their levels, then the seed's numbering of frictions first, the others by value."""
    def rank(c):
        seed = next((i for i, f in enumerate(SEED_FRICTION) if same_friction(f, c.friction)), None)
        return (level_order(c.levels), 0 if seed is not None else 1, seed or 0, c.friction or 0.0)
    return sorted(curves, key=rank)


def seed_label(i, curve):
    text = f"{i} \u2013 without contact" if curve.friction is None else f"{i} \u2013 k\u03c4 = {curve.friction:g}"
    return text + (f", {levels_text(curve.levels)}" if curve.levels else "")


def figure_panels(curves, out_dir):
    """(the panels of the figures whose a/b the file has, lines on the figures skipped)."""
    panels, notes = [], []
    have = sorted({c.aspect for c in curves})
    for num, ab, quantity, stem in FIGURES:
        mine = [c for c in curves if same_aspect(c.aspect, ab, AB_TOL)]
        if not mine:
            notes.append(f"skipped Fig. {num} ({stem}): no a/b = {ab:g} in the file "
                         f"(has {', '.join(f'{x:g}' for x in have)})")
            continue
        entries = [(c, seed_label(i, c)) for i, c in enumerate(seed_order(mine), start=1)]
        panels.append(Panel(f"Fig. {num}", f"Fig. {num}: a/b = {ab:g}, {QUANTITIES[quantity][2]}", quantity,
                            entries, stem=os.path.join(out_dir, stem)))
    return panels, notes


def main(argv=None):
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    parser.add_argument("merged", help="merged sweep file (python -m bie_mpi.sweep merge SPEC OUT.h5)")
    parser.add_argument("--out", help="folder for the figures (default: the folder of MERGED)")
    args = parser.parse_args(argv)
    out_dir = args.out or os.path.dirname(os.path.abspath(args.merged))
    try:
        curves = load_curves(args.merged)
        make_folder(out_dir)
        panels, notes = figure_panels(curves, out_dir)
        if not panels:
            raise InputError(f"{args.merged}: no curves for a/b = 1 or 2 "
                             f"(has a/b = {', '.join(f'{x:g}' for x in sorted({c.aspect for c in curves}))})")
        written, more = draw_separate(panels, FORMATS)
    except InputError as exc:
        return fail(PROG, exc)
    report(PROG, notes + more, written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
