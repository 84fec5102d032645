"""Curves of a merged sweep file: max |K| over the period / static |K| against k2a, any a/b and friction.

    python postprocess/plot_sweep.py MERGED.h5 [--quantity KII|KIII|both] [--aspect 1.5,2]
        [--friction 0.3,none] [--where KEY=VALUE ...] [--out PREFIX] [--separate]
        [--formats png,pdf] [--csv PATH]

MERGED.h5 is the output of `python -m bie_mpi.sweep merge SPEC OUT.h5` (read by sweep_curves.py:
/curves/a_over_b=X[/key=value...]/<no_contact | k_tau=V>). One panel per (a/b, quantity):
KII is |K_II / K_II^st| at beta = 0, KIII is |K_III / K_III^st| at beta = 90 deg, against k2a. Every
curve that passes the filters is drawn, its legend naming the friction value (and the extra levels
that differ between the panel's curves; those shared go in the title). --aspect keeps those a/b,
--friction those friction values (`none` = without contact), --where a level's value (repeatable).
Points whose friction loop did not converge are circled (and reported).
Writes PREFIX.<format> (one figure, a row of panels per a/b; default PREFIX: <MERGED>_curves next to
MERGED), or with --separate PREFIX_ab<a/b>_<KII|KIII>.<format> per panel; --csv writes the plotted
numbers (a_over_b, levels, friction, quantity, k2a, value, converged, task). Prints every file
written. Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import sys
from dataclasses import dataclass

import numpy as np

from figure_files import default_prefix, number, parse_formats, pyplot, report, save, write_csv
from h5input import InputError, fail
from sweep_curves import load, parse_list, parse_where, select

PROG = "plot_sweep"
# quantity -> (dataset of a curve, y label, where on the front)
QUANTITIES = {
    "KII": ("KII_over_static_beta0", r"$|K_{II}\,/\,K_{II}^{\mathrm{st}}|$", r"$\beta = 0$"),
    "KIII": ("KIII_over_static_beta90", r"$|K_{III}\,/\,K_{III}^{\mathrm{st}}|$", r"$\beta = 90^\circ$"),
}
XLABEL = r"$k_2 a$ (shear wave number $\times$ semi-axis $a$)"
STYLES = ["-", "--", "-.", ":"]
MARKERS = ["o", "s", "^", "v", "D", "x"]
FIGSIZE = (5.0, 3.6)   # inches per panel: 600 x 432 px at 120 dpi
CSV_HEADER = ("a_over_b", "levels", "friction", "quantity", "k2a", "value", "converged", "task")


@dataclass
class Panel:
    """One panel: its curves with their legend labels, and where it goes."""
    name: str              # names the panel in the printed notes
    title: str
    quantity: str          # a key of QUANTITIES
    entries: list          # [(sweep_curves.Curve, legend label)]
    stem: str = None       # its own file (draw_separate), without the extension
    unconverged_label: str = None   # legend entry of the circled points (None: none)


def ylabel(quantity):
    _, text, beta = QUANTITIES[quantity]
    return f"{text} at {beta}"


def friction_text(friction):
    return "without contact" if friction is None else f"k\u03c4 = {friction:g}"


def levels_text(levels):
    return ", ".join(f"{k} = {v}" for k, v in levels)


def level_order(levels):
    """A sort key of a curve's levels: numbers by value, other values as text."""
    def one(v):
        try:
            return (0, float(v), "")
        except ValueError:
            return (1, 0.0, v)
    return tuple((k,) + one(v) for k, v in levels)


def line_style(i, n_points):
    """Colour, line style and marker of the i-th curve of a panel (0-based)."""
    return dict(color=f"C{i}", linestyle=STYLES[i % len(STYLES)], marker=MARKERS[i % len(MARKERS)],
                markersize=3 if n_points > 20 else 5)


def draw_panel(ax, panel):
    """Draw one panel on ax; the notes on unconverged points."""
    key = QUANTITIES[panel.quantity][0]
    notes, marked = [], False
    for i, (c, label) in enumerate(panel.entries):
        x, y = c.data["k2a"], c.data[key]
        line, = ax.plot(x, y, label=label, linewidth=1.4, **line_style(i, len(x)))
        err = c.data.get(f"{key}_error")
        if err is not None and np.isfinite(err).any():     # contact.error_estimate: refine (NaN: none)
            ax.errorbar(x, y, yerr=np.where(np.isfinite(err), err, 0.0), fmt="none", ecolor=line.get_color(),
                        elinewidth=0.8, capsize=2)
        bad = ~c.converged
        if bad.any():
            ax.plot(x[bad], y[bad], linestyle="none", marker="o", markersize=7, markerfacecolor="none",
                    markeredgecolor="k", label=None if marked else panel.unconverged_label)
            marked = True
            notes.append(f"{panel.name}: {label}: friction loop not converged at k2a = "
                         f"{', '.join(f'{k:g}' for k in x[bad])} (open circles)")
    ax.set_xlabel(XLABEL)
    ax.set_ylabel(ylabel(panel.quantity))
    ax.set_title(panel.title, fontsize=10)
    ax.grid(True, alpha=0.4)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="best")
    return notes


def draw_separate(panels, formats):
    """One figure per panel, to panel.stem.<format>; (files written, notes)."""
    plt = pyplot()
    written, notes = [], []
    for panel in panels:
        fig, ax = plt.subplots(figsize=FIGSIZE, constrained_layout=True)
        notes += draw_panel(ax, panel)
        written += save(fig, panel.stem, formats)
        plt.close(fig)
    return written, notes


def draw_grid(panels, ncols, stem, formats):
    """All panels in one figure, ncols per row, to stem.<format>; (files written, notes)."""
    plt = pyplot()
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(FIGSIZE[0] * ncols, FIGSIZE[1] * nrows),
                             constrained_layout=True, squeeze=False)
    notes = []
    for ax, panel in zip(axes.flat, panels):
        notes += draw_panel(ax, panel)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    written = save(fig, stem, formats)
    plt.close(fig)
    return written, notes


def sweep_panels(curves, quantities, prefix=None):
    """Panels (a/b ascending, then quantities) of the chosen curves, curves ordered by their levels
    and friction (no contact first); stems PREFIX_ab<a/b>_<quantity> when prefix is given."""
    panels = []
    for ab in sorted({c.aspect for c in curves}):
        mine = sorted((c for c in curves if c.aspect == ab),
                      key=lambda c: (level_order(c.levels), c.friction is not None, c.friction or 0.0))
        keys = {k for c in mine for k, _ in c.levels}
        shared = [(k, v) for k, v in mine[0].levels if all((k, v) in c.levels for c in mine)]
        varying = [k for k in sorted(keys) if k not in dict(shared)]
        entries = []
        for c in mine:
            own = levels_text([(k, v) for k, v in c.levels if k in varying])
            entries.append((c, friction_text(c.friction) + (f", {own}" if own else "")))
        title = f"a/b = {ab:g}" + (f", {levels_text(shared)}" if shared else "")
        for q in quantities:
            panels.append(Panel(f"a/b = {ab:g}, {q}", f"{title}: {QUANTITIES[q][2]}", q, entries,
                                stem=f"{prefix}_ab{ab:g}_{q}" if prefix else None,
                                unconverged_label="not converged"))
    return panels


def csv_rows(panels):
    """The plotted numbers, one row per point of every panel (CSV_HEADER)."""
    rows = []
    for p in panels:
        key = QUANTITIES[p.quantity][0]
        for c, _ in p.entries:
            for j, k2a in enumerate(c.data["k2a"]):
                rows.append((f"{c.aspect:g}", ";".join(f"{k}={v}" for k, v in c.levels),
                             "none" if c.friction is None else number(c.friction), p.quantity, number(k2a),
                             number(c.data[key][j]), int(c.converged[j]), "" if c.task is None else int(c.task[j])))
    return rows


def arguments(argv):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("merged", help="merged sweep file (python -m bie_mpi.sweep merge SPEC OUT.h5)")
    p.add_argument("--quantity", choices=("KII", "KIII", "both"), default="both",
                   help="KII: |K_II/K_II,st| at beta = 0; KIII: |K_III/K_III,st| at beta = 90 deg (default both)")
    p.add_argument("--aspect", help="a/b values to draw, comma-separated (default: all)")
    p.add_argument("--friction", help="friction values to draw, comma-separated, none = without contact (default: all)")
    p.add_argument("--where", action="append", metavar="KEY=VALUE", help="keep curves whose level KEY is VALUE")
    p.add_argument("--out", help="output prefix (default: <MERGED>_curves next to MERGED)")
    p.add_argument("--separate", action="store_true", help="one file per panel: PREFIX_ab<a/b>_<quantity>")
    p.add_argument("--formats", default="png,pdf", help="comma-separated: png, pdf, svg (default png,pdf)")
    p.add_argument("--csv", help="also write the plotted numbers to this CSV file")
    return p.parse_args(argv)


def main(argv=None):
    args = arguments(argv)
    quantities = ["KII", "KIII"] if args.quantity == "both" else [args.quantity]
    prefix = args.out or default_prefix(args.merged, "curves")
    try:
        formats = parse_formats(args.formats)
        curves = select(load(args.merged),
                        parse_list(args.aspect, "--aspect") if args.aspect else None,
                        parse_list(args.friction, "--friction", none_ok=True) if args.friction else None,
                        parse_where(args.where), source=args.merged)
        panels = sweep_panels(curves, quantities, prefix if args.separate else None)
        if args.separate:
            written, notes = draw_separate(panels, formats)
        else:
            written, notes = draw_grid(panels, len(quantities), prefix, formats)
        if args.csv:
            written.append(write_csv(args.csv, CSV_HEADER, csv_rows(panels)))
    except InputError as exc:
        return fail(PROG, exc)
    report(PROG, notes, written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
