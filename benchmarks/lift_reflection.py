"""Why a lifted harmonic brings its slip back by a least-squares fit: the spectral radius of each harmonic's
Douglas–Rachford reflection (solvers.conditioning.reflection_radius) for the assembled orders and for the lifted
ones with R the fit (bem.transfer.slip_fit_matrix, shipped) or the samples of F's slip at C's points (slip_matrix).

    .venv/bin/python benchmarks/lift_reflection.py --cases 24:1:1,40:1:1,32:3:2 [--friction 0.9] [--json PATH]

Each case n_front:k2a:lift is the penny of cases/penny_friction.yaml (the contact band, contact.step auto) with
n_front, k2a and contact.lift set. Dense: G = H⁻¹ per assembled order, R H_F⁻¹ P per lifted one, on one process.
A radius above 1 means the loop's linear step expands some mode: the loop slows down or stalls.
"""
import argparse

import numpy as np

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
from bie_mpi import config  # noqa: E402
from bie_mpi.app.lift import dense_map  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.bem import transfer  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.conditioning import reflection_radius  # noqa: E402
import harness  # noqa: E402

FRICTION = "cases/penny_friction.yaml"


def radii(n_front, k2a, lift, kt):
    """{order: {"assembled" | "fit" | "sample": radius}} of one case's assembled and lifted orders."""
    case = config.load_case(FRICTION, config.override_items(
        {"mesh.n_front": n_front, "load.k2a": k2a, "contact.lift": lift, "contact.friction": kt}))
    st = Setting(case)
    grid = friction.TimeGrid(friction.odd_orders(case["contact"]["harmonics"]))
    lifts, closed = st.lifts(grid.orders), st.closed_orders(grid.orders)
    sample = transfer.slip_matrix(st.points, st.fine.mesh, st.fine.basis) if lifts else None
    out = {}
    for j, k in enumerate(grid.orders):
        s = case["contact"]["step"] * grid.rate[j]
        if k in lifts:
            lf = lifts[int(k)]
            out[int(k)] = {"fit": reflection_radius(dense_map(lf), s),
                           "sample": reflection_radius(dense_map(lf, sample), s)}
        elif k not in closed:
            out[int(k)] = {"assembled": reflection_radius(np.linalg.inv(st.operator(k).block(0, st.n)), s)}
    return {"n_front": n_front, "k2a": k2a, "lift": lift, "fine_n_front": st.fine.case["mesh"]["n_front"] if lifts else 0,
            "radii": out}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", default="24:1:1,40:1:1,32:3:2", help="n_front:k2a:lift, comma-separated")
    p.add_argument("--friction", type=float, default=0.9, help="kτ (only contact.step auto depends on the case)")
    p.add_argument("--json")
    args = p.parse_args()
    rows = []
    for item in args.cases.split(","):
        n, k2a, lift = item.split(":")
        row = radii(int(n), float(k2a), int(lift), args.friction)
        assembled = [v["assembled"] for v in row["radii"].values() if "assembled" in v]
        lifted = {k: v for k, v in row["radii"].items() if "fit" in v}
        print(f"n_front {n}, k2a {k2a}: assembled orders {min(assembled):.3f}-{max(assembled):.3f}; lifted to "
              f"{row['fine_n_front']}: " + ", ".join(f"k = {k} fit {v['fit']:.3f} / samples {v['sample']:.3f}"
                                                      for k, v in lifted.items()), flush=True)
        rows.append(row)
    if args.json:
        harness.write_json(args.json, rows)


if __name__ == "__main__":
    main()
