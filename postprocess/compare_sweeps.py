"""How far two merged sweep files' curves are apart: per a/b and curve, the largest relative difference.

    python postprocess/compare_sweeps.py A.h5 B.h5

For each curve (a/b, no_contact | k_tau=V) present in both files, at the k2a values both hold (to
K2A_TOL): max over k2a of |B/A − 1| for |K_II/K_st|(β = 0) and |K_III/K_st|(β = 90°), with the k2a
where it occurs, and the same over k2a ≤ 3. E.g. the seed sweep's one-mesh no-contact curves against
the two-mesh ones (jobs/seed_figs.yaml, jobs/seed_no_contact.yaml). Exit status 0 done, 2 bad input.
"""
import argparse
import sys

import numpy as np

from h5input import InputError, fail
from sweep_curves import by_aspect
from sweep_curves import load as load_curves

PROG = "compare_sweeps"
# k2a values of two sweeps match to this (both are start + i·step in double precision).
K2A_TOL = 1e-9
# The frequency range of the seed sweep's stated accuracy split (docs/performance.md §5).
LOW_K2A = 3.0
QUANTITIES = (("KII_over_static_beta0", "K_II(0)"), ("KIII_over_static_beta90", "K_III(90)"))


def compare(a, b):
    """Rows (a/b, friction, quantity, max |b/a − 1| %, at k2a, max over k2a ≤ LOW_K2A %, points)."""
    rows = []
    for ab in sorted(set(a) & set(b)):
        for f in [f for f in a[ab] if f in b[ab]]:
            ca, cb = a[ab][f], b[ab][f]
            ia, ib = np.nonzero(np.abs(ca["k2a"][:, None] - cb["k2a"][None, :]) < K2A_TOL)
            if not len(ia):
                continue
            k2a = ca["k2a"][ia]
            for key, name in QUANTITIES:
                rel = 100 * np.abs(cb[key][ib] / ca[key][ia] - 1)
                worst = int(np.nanargmax(rel))
                low = rel[k2a <= LOW_K2A + K2A_TOL]
                rows.append((ab, f, name, float(rel[worst]), float(k2a[worst]),
                             float(np.nanmax(low)) if len(low) else float("nan"), len(ia)))
    return rows


def load(path):
    """{a/b: {friction: dict of arrays}} of a merged sweep file without extra levels (sweep_curves)."""
    return by_aspect(load_curves(path), path)


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("a", help="merged sweep file A (the reference of the ratio B/A)")
    p.add_argument("b", help="merged sweep file B")
    args = p.parse_args(argv)
    try:
        rows = compare(load(args.a), load(args.b))
    except InputError as exc:
        return fail(PROG, exc)
    if not rows:
        return fail(PROG, "the files share no curve at common k2a values")
    print(f"a/b  curve        quantity    max |B/A-1| [%]  at k2a  max for k2a <= {LOW_K2A:g} [%]  points")
    for ab, f, name, worst, at, low, n in rows:
        label = "no_contact" if f is None else f"k_tau={f:g}"
        print(f"{ab:3g}  {label:11s}  {name:10s}  {worst:14.3f}  {at:6.2f}  {low:21.3f}  {n:6d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
