"""The SIFs along the crack front of one run: |K| / |K_st| (or |K| and |K_st|) against beta on [0, 360).

    python postprocess/plot_front.py RUN.h5 [--quantity KII|KIII|both] [--absolute] [--out PREFIX]
        [--formats png,pdf] [--csv PATH]

RUN.h5 is the output of `python -m bie_mpi CASE.yaml` (with or without contact). Default: the ratios
/sif/KII_over_static and /sif/KIII_over_static (max over the period of |K| / the exact static |K| at
the same front point) against /sif/beta_deg, the parametric angle (x1 = a cos beta, x2 = b sin beta).
--absolute: |K| in Pa m^1/2 with the static |K_st| (/sif/KII_static, /sif/KIII_static) dashed; |K| is
|/sif/KII| without contact, the ratio times |K_st| (the max over the period) with contact. A
quarter-symmetry run (/mesh attr quarter) is unfolded to the whole front (run_file.whole_front:
complex K_II even about beta = 0 and odd about 90 deg, K_III the reverse; the ratios even about both).
One panel per quantity. Writes PREFIX.<format> (default PREFIX: <RUN>_front next to RUN); --csv the
plotted numbers (beta_deg, then per quantity the ratio, or |K| and |K_st|). Prints every file written.
Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import os
import sys

import numpy as np

from figure_files import default_prefix, number, parse_formats, pyplot, report, save, write_csv
from h5input import InputError, fail
from run_file import KII, KIII, is_quarter, open_run, stored_case, whole_front

PROG = "plot_front"
NAMES = {"KII": (KII, "K_{II}"), "KIII": (KIII, "K_{III}")}
FIGSIZE = (6.4, 3.0)   # inches per panel


def magnitude(f, name, ratio, static):
    """|K| at the stations: |/sif/K| without contact; with contact the ratio times |K_st|, and where
    the static value is zero (ratio NaN) the largest sampled |K(t)|."""
    if f"sif/{name}" in f:
        return np.abs(f[f"sif/{name}"][()])
    k = ratio * np.abs(static)
    if f"sif/{name}_t" in f:
        k = np.where(np.isnan(k), np.abs(f[f"sif/{name}_t"][()]).max(axis=0), k)
    return k


def read(path, quantities, absolute):
    """{'beta': β (deg, whole front), quantity: {'ratio' | 'K', 'K_st': values}, 'title', 'stations'}."""
    with open_run(path) as f:
        case = stored_case(f, path)
        quarter = is_quarter(f, case)
        beta = f["sif/beta_deg"][()]
        out = {"stations": len(beta), "quarter": quarter}
        for q in quantities:
            comp, _ = NAMES[q]
            ratio, static = f[f"sif/{q}_over_static"][()], f[f"sif/{q}_static"][()]
            if ratio.shape != beta.shape or static.shape != beta.shape:
                raise InputError(f"{path}: /sif/{q}_over_static {ratio.shape} or /sif/{q}_static {static.shape} "
                                 f"is not the shape of /sif/beta_deg {beta.shape}")
            if absolute:
                out["beta"], k = whole_front(beta, magnitude(f, q, ratio, static), quarter)
                _, k_st = whole_front(beta, static, quarter, comp)
                out[q] = {"K": k, "K_st": np.abs(k_st)}
            else:
                out["beta"], r = whole_front(beta, ratio, quarter)
                out[q] = {"ratio": r}
    out["title"] = title(path, case)
    return out


def title(path, case):
    crack, contact = case.get("crack", {}), case.get("contact")
    text = f"{os.path.basename(path)}: a/b = {crack.get('a', 1.0) / crack.get('b', 1.0):g}, " \
           f"k2a = {case.get('load', {}).get('k2a', float('nan')):g}, "
    if contact is None:
        return text + "without contact"
    return text + f"k\u03c4 = {contact.get('friction'):g}, q_n = {contact.get('normal_pressure'):g} Pa"


def draw(data, quantities, absolute, stem, formats):
    """One panel per quantity against β; the files written."""
    plt = pyplot()
    fig, axes = plt.subplots(len(quantities), 1, figsize=(FIGSIZE[0], FIGSIZE[1] * len(quantities)),
                             sharex=True, constrained_layout=True, squeeze=False)
    beta = data["beta"]
    for ax, q in zip(axes[:, 0], quantities):
        sym = NAMES[q][1]
        if absolute:
            ax.plot(beta, data[q]["K"], "-o", ms=3, lw=1.4, label=f"$|{sym}|$")
            ax.plot(beta, data[q]["K_st"], "--", color="k", lw=1.0, label=f"$|{sym}^{{\\mathrm{{st}}}}|$ (static)")
            ax.set_ylabel(f"$|{sym}|$ [Pa m$^{{1/2}}$]")
        else:
            ax.plot(beta, data[q]["ratio"], "-o", ms=3, lw=1.4, label=f"$|{sym}|\\,/\\,|{sym}^{{\\mathrm{{st}}}}|$")
            ax.axhline(1.0, color="k", lw=0.8, ls=":", label="static")
            ax.set_ylabel(f"$|{sym}|\\,/\\,|{sym}^{{\\mathrm{{st}}}}|$")
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel(r"$\beta$ [deg] (front point $x_1 = a\cos\beta$, $x_2 = b\sin\beta$)")
    axes[-1, 0].set_xlim(0, 360)
    axes[-1, 0].set_xticks(np.arange(0, 361, 45))
    axes[0, 0].set_title(data["title"] + (" (quarter unfolded)" if data["quarter"] else ""), fontsize=9)
    written = save(fig, stem, formats)
    plt.close(fig)
    return written


def csv_table(data, quantities, absolute):
    header, cols = ["beta_deg"], [data["beta"]]
    for q in quantities:
        if absolute:
            header += [f"abs_{q}", f"abs_{q}_static"]
            cols += [data[q]["K"], data[q]["K_st"]]
        else:
            header.append(f"{q}_over_static")
            cols.append(data[q]["ratio"])
    return header, [[number(c[i]) for c in cols] for i in range(len(data["beta"]))]


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("run", help="output file of python -m bie_mpi CASE.yaml")
    p.add_argument("--quantity", choices=("KII", "KIII", "both"), default="both")
    p.add_argument("--absolute", action="store_true", help="|K| in Pa m^1/2 against the static |K|, not the ratio")
    p.add_argument("--out", help="output prefix (default: <RUN>_front next to RUN)")
    p.add_argument("--formats", default="png,pdf", help="comma-separated: png, pdf, svg (default png,pdf)")
    p.add_argument("--csv", help="also write the plotted numbers to this CSV file")
    args = p.parse_args(argv)
    quantities = ["KII", "KIII"] if args.quantity == "both" else [args.quantity]
    try:
        formats = parse_formats(args.formats)
        data = read(args.run, quantities, args.absolute)
        written = draw(data, quantities, args.absolute, args.out or default_prefix(args.run, "front"), formats)
        if args.csv:
            written.append(write_csv(args.csv, *csv_table(data, quantities, args.absolute)))
    except InputError as exc:
        return fail(PROG, exc)
    n = len(data["beta"])
    report(PROG, [f"{n} stations on the whole front" +
                  (f" (a quarter's {data['stations']} unfolded)" if data["quarter"] else "")], written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
