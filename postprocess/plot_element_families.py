"""Speed–accuracy chart of the element families from benchmarks/element_families.py, and the table
behind it (worst error over k2a = 0..6 against the independent values, time per frequency).

    .venv/bin/python postprocess/plot_element_families.py benchmarks/results/element_families.json docs/figures/element_families.png

Left: worst |error| of |K_II/K_st|(β = 0) and |K_III/K_st|(β = 90°) over 0 ≤ k2a ≤ 6 against the mean
time per frequency, one marker per setting and shape. Right: error against elements per shear
wavelength 2π/(k2a·h), per family (every point with k2a ≥ 1), with the 0.5 % line that contact.min_ppw
is read from.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"constant": "tab:blue", "sqrt_constant": "tab:orange", "sqrt_quadratic": "tab:green"}
MARKERS = {"penny": "o", "a/b = 2": "s"}


def family(label):
    return label.split()[0]


def table(runs):
    """Rows (setting, shape, worst error %, mean seconds per frequency), sorted by setting."""
    rows = []
    for run in runs.values():
        pts = run["points"].values()
        worst = max(abs(e) for p in pts for e in p["errors"])
        rows.append((run["label"], run["shape"], 100 * worst, sum(p["seconds"] for p in pts) / len(pts)))
    return sorted(rows)


def main(path, out):
    runs = json.load(open(path))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    for label, shape, worst, secs in table(runs):
        ax.loglog(secs, worst, MARKERS[shape], color=COLOURS[family(label)])
        ax.annotate(label.split(" ", 1)[1], (secs, worst), fontsize=7, xytext=(3, 3), textcoords="offset points")
        print(f"{label:22s} {shape:8s} worst {worst:7.3f} %  {secs:6.2f} s per frequency")
    for run in runs.values():
        for p in run["points"].values():
            if p["ppw"]:
                bx.loglog(p["ppw"], 100 * max(abs(e) for e in p["errors"]), MARKERS[run["shape"]],
                          color=COLOURS[family(run["label"])], ms=3, alpha=0.6)
    for name, c in COLOURS.items():
        ax.plot([], [], "o", color=c, label=name)
    ax.axhline(0.1, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("mean wall time per frequency on the run's ranks [s]")
    ax.set_ylabel("worst |error| over k2a = 0..6 [%]")
    ax.set_title("speed against accuracy (o penny, □ a/b = 2)")
    ax.legend(fontsize=8)
    bx.axhline(0.5, color="grey", lw=0.8, ls=":")
    bx.set_xlabel("elements per shear wavelength 2π/(k2a h)")
    bx.set_ylabel("|error| at that k2a [%]")
    bx.set_title("error against resolution, per family")
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    main(*sys.argv[1:3])
