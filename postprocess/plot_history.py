"""Time histories of one contact run over the period: K_II(t), K_III(t) at a front station, and the
slip and contact traction at an element with the friction bound g*tau.

    python postprocess/plot_history.py RUN.h5 [--beta 0] [--at x1,x2] [--out PREFIX]
        [--formats png,pdf] [--csv PATH]

RUN.h5 is the output of `python -m bie_mpi CASE.yaml` for a case with a contact section (a no-contact
file is refused: it has no time dependence beyond e^{i omega t}). Against omega*t = /time/theta (deg):
  top:    K_II(t), K_III(t) [Pa m^1/2] (/sif/KII_t, /sif/KIII_t) at the front station nearest to
          --beta (deg, parametric angle; default 0), with +-|K_st| there dotted;
  middle: the slip Delta u_1, Delta u_2 [m] (/time/slip) at the element whose centroid
          (/mesh/centroids) is nearest to --at x1,x2 (m; default the centre 0,0; a negative x1
          is written --at=-0.5,0.3);
  bottom: its traction q_1, q_2 and |q| [Pa] (/time/traction) with the friction bound
          +-g*tau = (/solution attr g_over_tau) * (load.tau of the root attr `case`) dashed.
A quarter-symmetry run is unfolded: stations by run_file.whole_front (K_II even about beta = 0, odd
about 90 deg; K_III the reverse), elements by their mirror images (bie_mpi.bem.mesh.MIRRORS,
IMAGE_SIGNS: component 1 even in x1 and x2, component 2 odd in both). Prints the station and the
element used. Writes PREFIX.<format> (default PREFIX: <RUN>_history next to RUN); --csv the plotted
numbers (theta_deg, KII, KIII, slip1, slip2, traction1, traction2, traction_abs, bound).
Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import sys

import numpy as np

from figure_files import default_prefix, number, parse_formats, pyplot, report, save, write_csv
from h5input import InputError, fail
from run_file import KII, KIII, is_quarter, nearest_station, open_run, stored_case, whole_front

PROG = "plot_history"
NEED = ("time/theta", "time/slip", "time/traction", "sif/KII_t", "sif/KIII_t", "mesh/centroids")
FIGSIZE = (6.4, 7.8)
CSV_HEADER = ("theta_deg", "KII", "KIII", "slip1", "slip2", "traction1", "traction2", "traction_abs", "bound")


def parse_point(text):
    try:
        x1, x2 = (float(v) for v in str(text).split(","))
        if not np.isfinite([x1, x2]).all():
            raise ValueError
    except ValueError:
        raise InputError(f"--at {text}: expected two numbers x1,x2 (m)") from None
    return x1, x2


def parse_angle(text):
    try:
        beta = float(text)
    except ValueError:
        beta = float("nan")
    if not np.isfinite(beta):
        raise InputError(f"--beta {text}: expected an angle in degrees")
    return beta


def element_images(centroids, quarter):
    """(centroids (4N or N, 2), element index in the file, component signs (.., 2)) of the whole crack."""
    n = len(centroids)
    if not quarter:
        return centroids, np.arange(n), np.ones((n, 2))
    from bie_mpi.bem.mesh import IMAGE_SIGNS, MIRRORS
    return (np.concatenate([centroids * np.array(m) for m in MIRRORS]), np.tile(np.arange(n), 4),
            np.repeat(IMAGE_SIGNS, n, axis=0))


def check_contact(f, path, case):
    missing = [k for k in NEED if k not in f]
    if case.get("contact") is None or missing:
        why = f"no /{missing[0]}" if missing else "contact: null"
        raise InputError(f"{path}: not a contact run (case contact: {case.get('contact')!r}, {why}): "
                         f"time histories need a case with a contact section (plot_front.py draws any run's SIFs)")


def friction_bound(f, path, case):
    """g*tau [Pa]: /solution attr g_over_tau times load.tau."""
    tau = float((case.get("load") or {}).get("tau", 1.0))
    sol = f["solution"].attrs if "solution" in f else {}
    if "g_over_tau" in sol:
        return float(sol["g_over_tau"]) * tau
    c = case["contact"]
    try:
        return float(c["friction"]) * float(c["normal_pressure"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: no /solution attr g_over_tau and no contact.friction, normal_pressure "
                         f"in the case") from None


def read(path, beta, at):
    """The plotted series and where they were taken (a dict)."""
    with open_run(path) as f:
        case = stored_case(f, path)
        check_contact(f, path, case)
        quarter = is_quarter(f, case)
        theta = f["time/theta"][()]
        nt = len(theta)
        stations = f["sif/beta_deg"][()]
        beta_all, k_ii = whole_front(stations, f["sif/KII_t"][()], quarter, KII)
        _, k_iii = whole_front(stations, f["sif/KIII_t"][()], quarter, KIII)
        _, k_st = whole_front(stations, np.stack([f["sif/KII_static"][()], f["sif/KIII_static"][()]]), quarter)
        j = nearest_station(beta_all, beta)
        cents, index, signs = element_images(f["mesh/centroids"][()], quarter)
        e = int(np.argmin(np.hypot(cents[:, 0] - at[0], cents[:, 1] - at[1])))
        el = index[e]
        slip, q = f["time/slip"][:, el, :], f["time/traction"][:, el, :]
        if slip.shape != (nt, 2) or q.shape != (nt, 2) or k_ii.shape[0] != nt:
            raise InputError(f"{path}: /time/slip, /time/traction or /sif/K*_t do not hold Nt = {nt} samples")
        out = {"theta_deg": np.degrees(theta), "KII": k_ii[:, j], "KIII": k_iii[:, j], "K_st": np.abs(k_st[:, j]),
               "slip": slip * signs[e], "traction": q * signs[e], "bound": friction_bound(f, path, case),
               "beta": beta_all[j], "element": int(el), "centroid": cents[e], "quarter": quarter, "case": case}
    out["traction_abs"] = np.hypot(out["traction"][:, 0], out["traction"][:, 1])
    return out


def where_lines(d, beta, at):
    a, b = d["case"]["crack"]["a"], d["case"]["crack"]["b"]
    x1, x2 = d["centroid"]
    inside = (at[0] / a) ** 2 + (at[1] / b) ** 2 <= 1.0
    return [f"front station beta = {d['beta']:.4f} deg (nearest to --beta {beta:g})",
            f"element {d['element']} of /mesh/centroids{', mirrored' if d['quarter'] else ''}: centroid "
            f"({x1:.4g}, {x2:.4g}) m (nearest to --at {at[0]:g},{at[1]:g}{'' if inside else ', outside the crack'})",
            f"friction bound g*tau = {d['bound']:.6g} Pa"]


def draw(d, stem, formats):
    plt = pyplot()
    fig, (top, mid, bot) = plt.subplots(3, 1, figsize=FIGSIZE, sharex=True, constrained_layout=True)
    t = d["theta_deg"]
    for i, (name, sym) in enumerate((("KII", "K_{II}"), ("KIII", "K_{III}"))):
        top.plot(t, d[name], "-o", ms=3, color=f"C{i}", label=f"${sym}(t)$")
        for s in (1, -1):
            top.axhline(s * d["K_st"][i], color=f"C{i}", ls=":", lw=0.8,
                        label=f"$\\pm|{sym}^{{\\mathrm{{st}}}}|$" if s > 0 else None)
    top.set_ylabel(r"$K$ [Pa m$^{1/2}$]")
    top.set_title(f"front station \u03b2 = {d['beta']:.2f}\u00b0", fontsize=9)
    for i in range(2):
        mid.plot(t, d["slip"][:, i], "-o", ms=3, color=f"C{i}", label=f"$\\Delta u_{i + 1}$")
        bot.plot(t, d["traction"][:, i], "-o", ms=3, color=f"C{i}", label=f"$q_{i + 1}$")
    x1, x2 = d["centroid"]
    mid.set_ylabel(r"slip $\Delta u$ [m]")
    mid.set_title(f"element at ({x1:.3g}, {x2:.3g}) m", fontsize=9)
    bot.plot(t, d["traction_abs"], "-", color="k", lw=1.2, label="$|q|$")
    for s in (1, -1):
        label = f"$\\pm g\\tau$ = \u00b1{d['bound']:.3g} Pa" if s > 0 else None
        bot.axhline(s * d["bound"], color="k", ls="--", lw=0.9, label=label)
    bot.set_ylabel("traction $q$ [Pa]")
    bot.set_xlabel(r"$\omega t$ [deg]")
    bot.set_xlim(0, 360)
    bot.set_xticks(np.arange(0, 361, 45))
    for ax in (top, mid, bot):
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=7, loc="best", ncol=2, framealpha=0.8)
    written = save(fig, stem, formats)
    plt.close(fig)
    return written


def csv_rows(d):
    cols = [d["theta_deg"], d["KII"], d["KIII"], d["slip"][:, 0], d["slip"][:, 1], d["traction"][:, 0],
            d["traction"][:, 1], d["traction_abs"], np.full(len(d["theta_deg"]), d["bound"])]
    return [[number(c[i]) for c in cols] for i in range(len(d["theta_deg"]))]


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("run", help="output file of python -m bie_mpi CASE.yaml (a case with a contact section)")
    p.add_argument("--beta", default="0", help="front station nearest to this angle, deg (default 0)")
    p.add_argument("--at", default="0,0",
                   help="element nearest to this point x1,x2 in m (default 0,0; --at=-0.5,0.3 for negative x1)")
    p.add_argument("--out", help="output prefix (default: <RUN>_history next to RUN)")
    p.add_argument("--formats", default="png,pdf", help="comma-separated: png, pdf, svg (default png,pdf)")
    p.add_argument("--csv", help="also write the plotted numbers to this CSV file")
    args = p.parse_args(argv)
    try:
        formats = parse_formats(args.formats)
        at, beta = parse_point(args.at), parse_angle(args.beta)
        d = read(args.run, beta, at)
        written = draw(d, args.out or default_prefix(args.run, "history"), formats)
        if args.csv:
            written.append(write_csv(args.csv, CSV_HEADER, csv_rows(d)))
    except InputError as exc:
        return fail(PROG, exc)
    report(PROG, where_lines(d, beta, at), written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
