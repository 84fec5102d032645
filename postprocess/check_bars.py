"""A merged sweep's error bars against runs refined in every knob (benchmarks/error_check.py's JSON files).

    python postprocess/check_bars.py MERGED.h5 REFERENCES.json [MORE.json ...]

For every reference run (b, kτ, k2a) whose point the sweep holds (a/b = 1/b, the curve k_tau=kτ, k2a on its
grid within K2A_TOL) and each result R = max|K|/K_st (β = 0, 90°): the sweep's R ± e, the reference's R_ref,
|R_ref − R| / e and whether it lies within. A point both files hold twice is read from the first file that has it.
Exit status 0 when every compared result lies within its bar, 1 when one does not, 2 bad input (one line on stderr).
"""
import argparse
import json
import sys

import numpy as np

from h5input import InputError, fail
from sweep_curves import load as load_curves, same_aspect, same_friction

PROG = "check_bars"
# The sweep's k2a grid is start + i·step in floating point; a reference's k2a is a short decimal.
K2A_TOL = 1e-9
# (the sweep's dataset, the reference file's key, the name printed)
RESULTS = (("KII_over_static_beta0", "KII_max_over_static_beta0", "K_II(0)"),
           ("KIII_over_static_beta90", "KIII_max_over_static_beta90", "K_III(90)"))


def references(paths):
    """{(a/b, kτ, k2a): {reference key: R_ref}} from error_check JSON files, the first file's run of a point kept."""
    out = {}
    for path in paths:
        try:
            with open(path) as f:
                runs = json.load(f)["runs"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{path}: not an error_check result file ({exc})")
        for r in runs:
            key = (1.0 / r["b"], r["g"], r["k2a"])
            out.setdefault(key, {ref: r[ref]["R_ref"] for _, ref, _ in RESULTS})
    return out


def compare(curves, refs):
    """Rows (a/b, kτ, k2a, name, R, e, R_ref, |R_ref − R|/e) for every reference point the sweep holds."""
    rows = []
    for (ab, g, k2a), r_ref in sorted(refs.items()):
        for c in curves:
            if not (same_aspect(c.aspect, ab) and c.friction is not None and same_friction(c.friction, g)):
                continue
            at = np.flatnonzero(np.abs(c.data["k2a"] - k2a) < K2A_TOL)
            for key, ref, name in RESULTS:
                if at.size and f"{key}_error" in c.data:
                    r, e = float(np.abs(c.data[key][at[0]])), float(c.data[f"{key}_error"][at[0]])
                    rows.append((ab, g, k2a, name, r, e, r_ref[ref], abs(r_ref[ref] - r) / e))
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    p.add_argument("merged", help="merged sweep file with error bars (contact.error_estimate: refine)")
    p.add_argument("references", nargs="+", help="benchmarks/error_check.py result files")
    args = p.parse_args(argv)
    try:
        rows = compare(load_curves(args.merged), references(args.references))
    except InputError as exc:
        return fail(PROG, exc)
    if not rows:
        return fail(PROG, f"{args.merged}: holds none of the reference points with error bars")
    print("a/b  k_tau  k2a  quantity    R ± e                 R_ref     |R_ref - R|/e  within")
    for ab, g, k2a, name, r, e, r_ref, ratio in rows:
        print(f"{ab:3g}  {g:5g}  {k2a:3g}  {name:10s}  {r:.5f} ± {e:.5f}     {r_ref:.5f}   {ratio:6.2f}        "
              f"{'yes' if ratio <= 1 else 'NO'}")
    ratios = np.array([row[-1] for row in rows])
    print(f"{int(np.sum(ratios <= 1))} of {len(rows)} within their bars; |R_ref - R|/e {ratios.min():.2f}-{ratios.max():.2f}")
    return 0 if np.all(ratios <= 1) else 1


if __name__ == "__main__":
    sys.exit(main())
