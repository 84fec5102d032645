"""The estimated errors of a merged sweep's friction curves (contact.error_estimate: refine), summarised.

    python postprocess/error_bars.py MERGED.h5 [--limit 0.5]

For each curve with error bars (a/b, k_tau=V) and quantity (|K_II/K_st|(β = 0), |K_III/K_st|(β = 90°)):
the relative bar e/R in % over its points — median, largest and the k2a where it occurs — and how many
points lie within `limit` % (issue 14 asks 0.5 % of every point), with the k2a of those that do not.
Points without an estimate (NaN: no contact, k2a = 0 where nothing is refined) are not counted.
Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import sys

import numpy as np

from compare_sweeps import QUANTITIES
from h5input import InputError, fail
from sweep_curves import load as load_curves

PROG = "error_bars"


def summary(curves, limit):
    """Rows (a/b, label, quantity, median %, max %, at k2a, within, points, k2a beyond limit)."""
    rows = []
    for c in curves:
        for key, name in QUANTITIES:
            err = c.data.get(f"{key}_error")
            if err is None:
                continue
            rel = 100 * err / np.abs(c.data[key])
            ok = np.isfinite(rel)
            if not ok.any():
                continue
            k2a, rel = c.data["k2a"][ok], rel[ok]
            worst = int(np.argmax(rel))
            rows.append((c.aspect, c.label, name, float(np.median(rel)), float(rel[worst]), float(k2a[worst]),
                         int(np.sum(rel <= limit)), len(rel), k2a[rel > limit]))
    return rows


def ranges(k2a, step_tol=0.11):
    """'1.2-2.4, 3.1' from sorted k2a values, consecutive ones (within step_tol) joined."""
    parts, start, prev = [], None, None
    for x in k2a:
        if start is None or x - prev > step_tol:
            if start is not None:
                parts.append(f"{start:g}" if start == prev else f"{start:g}-{prev:g}")
            start = x
        prev = x
    if start is not None:
        parts.append(f"{start:g}" if start == prev else f"{start:g}-{prev:g}")
    return ", ".join(parts) or "-"


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("merged", help="merged sweep file (python -m bie_mpi.sweep merge)")
    p.add_argument("--limit", type=float, default=0.5, help="the bar to count points within, %% of R (default 0.5)")
    args = p.parse_args(argv)
    if not args.limit > 0:
        return fail(PROG, f"--limit {args.limit}: must be > 0 (%)")
    try:
        rows = summary(load_curves(args.merged), args.limit)
    except InputError as exc:
        return fail(PROG, exc)
    if not rows:
        return fail(PROG, f"{args.merged}: no curve has error bars (run the sweep with contact.error_estimate: refine)")
    print(f"a/b  curve        quantity    median [%]  max [%]  at k2a  within {args.limit:g} %  k2a beyond")
    for ab, label, name, med, worst, at, within, n, beyond in rows:
        print(f"{ab:3g}  {label:11s}  {name:10s}  {med:10.3f}  {worst:7.3f}  {at:6.2f}  {within:4d}/{n:<4d}  {ranges(beyond)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
