"""The seed's Fig. 2: contact traction and slip maps over the whole crack at instants of the period.

    python postprocess/fig2_contact_maps.py H5 [--out PREFIX] [--instants 6]

H5 is the output of a contact run (a case with a `contact` section). At `--instants` phases evenly
spaced over half a period, θ_i = i·180°/n (the other half follows by antisymmetry: every field
changes sign at θ + 180°), each snapped to the nearest stored time sample (the friction solution is
defined at the samples only; the titles show the phase actually drawn), two rows of panels:

  top:    q1/τ, the x1 component of the tangential contact traction q_τ (signed, so the direction
          of the friction force shows; q2 is a small cross term and is not drawn). The stick zone,
          |q_τ| < g (1 − 1e-6) with g = kτ q_n (strictly inside the friction disk), is hatched and
          outlined in black; the rest is the slip zone, |q_τ| = g, unhatched (q1/τ = ±g/τ there).
  bottom: Δu1 / Δu1_static(centre), the slip normalised by the static (frictionless, no contact)
          slip at the centre (/time/slip_over_static_centre).

The quarter mesh is mirrored to the whole crack with the symmetry signs (bem.mesh.MIRRORS, IMAGE_SIGNS:
component 1 even in x1 and x2, component 2 odd in both). The element polygons are rebuilt from the
case stored in the file (bem.mesh.build) and their centroids checked against /mesh/centroids; the
√-weighted families (several collocation points per element, bem.basis) draw each point's value on
its Voronoi cell clipped to the crack.
Writes PREFIX.png and PREFIX.pdf (default: fig2_contact_maps next to H5) and prints the stick-area
fraction (area-weighted, over the whole crack) at every instant drawn.
Exit status 0 done, 2 bad input (one line on stderr).
"""
import argparse
import os
import sys

import numpy as np

from h5input import InputError, fail, open_h5  # first: puts the source tree's bie_mpi on sys.path
from voronoi_cells import point_cells

# An element sticks when |q_τ| < g (1 − STICK_MARGIN): strictly inside the friction disk. The loop
# converges to max|y − q|/g ~ 1e-8, so slipping elements sit at |q_τ| = g to ~1e-8 relative.
STICK_MARGIN = 1e-6
# Centroids of the rebuilt mesh must match /mesh/centroids to this, relative to a.
CENTROID_TOL = 1e-9
# Vertices closer than this (in a) are one vertex when the stick-zone outline is traced.
VERTEX_ROUND = 9
PROG = "fig2_contact_maps"


def stored_case(f, path):
    """The resolved case stored in a result file (its root attribute 'case'); InputError if the file
    is not a contact run."""
    import yaml
    from bie_mpi import config

    if "case" not in f.attrs or "mesh" not in f:
        raise InputError(f"{path}: not a bie_mpi result (no root attribute 'case' or no /mesh group)")
    text = f.attrs["case"]
    text = text.decode() if isinstance(text, bytes) else str(text)
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError:
        raise InputError(f"{path}: the root attribute 'case' is not valid YAML") from None
    contact = raw.get("contact") if isinstance(raw, dict) else None
    need = ("time/theta", "time/traction", "time/slip_over_static_centre")
    if contact is None or any(k not in f for k in need):
        raise InputError(f"{path}: not a contact run (case contact: {contact!r}, "
                         f"{'no' if 'time' not in f else 'incomplete'} /time group): "
                         f"Fig. 2 needs a result of a case with a contact section")
    try:
        return config.validate(raw)
    except config.CaseError as exc:
        raise InputError(f"{path}: the stored case does not validate: {exc}") from None


def read(path):
    """The case and the stored arrays of a contact result (quarter or whole crack, as stored)."""
    from bie_mpi import config

    with open_h5(path) as f:
        case = stored_case(f, path)
        sol = f["solution"].attrs
        return {"case": case, "theta": f["time/theta"][()], "q": f["time/traction"][()],
                "slip": f["time/slip_over_static_centre"][()], "centroids": f["mesh/centroids"][()],
                "areas": f["mesh/areas"][()],
                "quarter": bool(f["mesh"].attrs.get("quarter", case["solver"]["symmetry"] == "quarter")),
                "g": float(sol["g_over_tau"]) if "g_over_tau" in sol else config.friction_strength(case),
                "k2a": float(sol["k2a"]) if "k2a" in sol else case["load"]["k2a"],
                "conv": dict(f["convergence"].attrs) if "convergence" in f else {}}


def rebuilt_mesh(path, stored):
    """The mesh of the stored case (bem.mesh.build) and its unknown points (the centroids of piecewise
    constants, the collocation points of the √-weighted families: bem.basis), checked against
    /mesh/centroids and the fields' shapes."""
    from bie_mpi.bem import mesh as meshmod
    from bie_mpi.bem.basis import case_basis

    case = stored["case"]
    a, centroids = case["crack"]["a"], stored["centroids"]
    try:
        mesh = meshmod.build(case)
        basis = case_basis(case, mesh)
    except meshmod.MeshError as exc:
        raise InputError(f"{path}: cannot rebuild the mesh of the stored case: {exc}") from None
    points = mesh.centroids if basis is None else basis.points.reshape(-1, 2)
    if len(points) != len(centroids) or not np.allclose(points * a, centroids, rtol=0, atol=CENTROID_TOL * a):
        err = (f"max centroid difference {np.abs(points * a - centroids).max():.3g} m"
               if len(points) == len(centroids) else f"{len(points)} rebuilt points vs {len(centroids)} stored")
        raise InputError(f"{path}: the mesh rebuilt from the stored case does not match /mesh/centroids ({err}); "
                         f"the file was written by a different mesh generator")
    nt, q, slip = len(stored["theta"]), stored["q"], stored["slip"]
    if q.shape != (nt, len(points), 2) or slip.shape != (nt, len(points), 2):
        raise InputError(f"{path}: /time/traction {q.shape} or /time/slip_over_static_centre {slip.shape} "
                         f"is not (Nt, N, 2) = ({nt}, {len(points)}, 2)")
    return mesh, (None if basis is None else points)


def load(path):
    """Read a contact result: dict with the whole-crack cells (the elements, or the cells of the
    collocation points) and fields at all samples."""
    from bie_mpi.bem import mesh as meshmod

    stored = read(path)
    mesh, points = rebuilt_mesh(path, stored)
    case = stored["case"]
    a, q, slip, areas = case["crack"]["a"], stored["q"], stored["slip"], stored["areas"]
    if stored["quarter"]:  # the four images, image-major ordering (bem.mesh.full_from_quarter)
        signs = meshmod.IMAGE_SIGNS
        q = np.concatenate([q * signs[s] for s in range(4)], axis=1)
        slip = np.concatenate([slip * signs[s] for s in range(4)], axis=1)
        areas = np.tile(areas, 4)
    if points is None:
        verts = mesh.verts
        if stored["quarter"]:
            verts = np.concatenate([meshmod.mirror(verts, s) for s in range(4)])
    else:
        if stored["quarter"]:
            points = np.concatenate([points * np.array(meshmod.MIRRORS[s]) for s in range(4)])
        verts = point_cells(points, mesh.aspect)
    return {"case": case, "a": a, "b": case["crack"]["b"], "verts": verts * a, "areas": areas, "theta": stored["theta"],
            "q_over_tau": q / case["load"]["tau"], "slip": slip, "g": stored["g"], "k2a": stored["k2a"],
            "conv": stored["conv"]}


def pick_instants(theta, n):
    """Indices of the samples nearest to θ_i = i·π/n, i = 0..n−1 (distinct)."""
    nt = len(theta)
    dtheta = 2 * np.pi / nt
    if not np.allclose(theta, dtheta * np.arange(nt), atol=1e-9):
        raise InputError("/time/theta is not the uniform grid 2πj/Nt")
    if n < 1 or n > nt // 2:
        raise InputError(f"--instants {n}: must be in 1..{nt // 2} (samples in half a period of this file)")
    return [int(round(i * np.pi / n / dtheta)) % nt for i in range(n)]


def stick_mask(q_over_tau, g):
    return np.linalg.norm(q_over_tau, axis=-1) < g * (1.0 - STICK_MARGIN)


def outline(verts, mask):
    """Edges of the elements in `mask` not shared with another masked element (the zone boundary)."""
    count, seg = {}, {}
    for poly in verts[mask]:
        pts = np.round(poly, VERTEX_ROUND) + 0.0          # + 0.0: −0.0 → 0.0
        for p0, p1 in zip(pts, np.roll(pts, -1, axis=0)):
            if np.array_equal(p0, p1):                     # padding (repeated last vertex)
                continue
            key = tuple(sorted((tuple(p0), tuple(p1))))
            count[key] = count.get(key, 0) + 1
            seg[key] = (p0, p1)
    return [np.array(seg[k]) for k, c in count.items() if c == 1]


def stick_fraction(data, stick):
    """Area-weighted fraction of the whole crack in the stick zone."""
    return float(np.sum(data["areas"][stick]) / np.sum(data["areas"]))


def frame(ax, aspect):
    """The crack outline and the axes of one map (x/a, aspect = b/a)."""
    beta = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(beta), aspect * np.sin(beta), color="k", lw=0.8)
    ax.set_xlim(-1.05, 1.05)
    ax.set_ylim(-1.05 * aspect, 1.05 * aspect)
    ax.set_aspect("equal")
    ax.set_xlabel("$x_1/a$", fontsize=9)
    ax.tick_params(labelsize=8)


def draw_instant(top, bot, data, verts, j, smax):
    """The traction map (top, stick zone hatched and outlined) and the slip map (bottom) at sample j:
    (stick fraction, traction collection, slip collection)."""
    from matplotlib.collections import LineCollection, PolyCollection

    g = data["g"]
    stick = stick_mask(data["q_over_tau"][j], g)
    frac = stick_fraction(data, stick)
    phase = np.degrees(data["theta"][j])
    pc = PolyCollection(verts, array=data["q_over_tau"][j, :, 0], cmap="coolwarm", edgecolors="face", linewidths=0.2)
    pc.set_clim(-g, g)
    top.add_collection(pc)
    if stick.any():
        top.add_collection(PolyCollection(verts[stick], facecolors="none", edgecolors="0.15", hatch="////",
                                          linewidths=0))
        top.add_collection(LineCollection(outline(verts, stick), colors="k", linewidths=1.2))
    top.set_title(f"ωt = {phase:.1f}°, p*/τ = cos ωt = {np.cos(data['theta'][j]):+.2f}\n"
                  f"stick {100 * frac:.0f} % of the area", fontsize=9)
    pb = PolyCollection(verts, array=data["slip"][j, :, 0], cmap="RdBu_r", edgecolors="face", linewidths=0.2)
    pb.set_clim(-smax, smax)
    bot.add_collection(pb)
    bot.set_title(f"ωt = {phase:.1f}°", fontsize=9)
    return frac, pc, pb


def annotate(fig, axes, key, pc, pb, data):
    """Colour bars, the stick/slip key and the title."""
    from matplotlib.patches import Patch

    a, b, g = data["a"], data["b"], data["g"]
    cb = fig.colorbar(pc, ax=axes[0, :], shrink=0.9, pad=0.01)
    cb.set_label(r"$q_1/\tau$ (contact traction; slip: $|q_\tau| = g$)", fontsize=9)
    cb.ax.axhline(g, color="k", lw=0.8)
    cb.ax.axhline(-g, color="k", lw=0.8)
    cb = fig.colorbar(pb, ax=axes[1, :], shrink=0.9, pad=0.01)
    cb.set_label(r"$\Delta u_1/\Delta u_1^{\mathrm{static}}(0)$", fontsize=9)
    key.legend(handles=[Patch(facecolor="white", edgecolor="k", hatch="////",
                              label=r"stick: $|q_\tau| < k_\tau q_n$"),
                        Patch(facecolor="white", edgecolor="0.5", label=r"slip: $|q_\tau| = k_\tau q_n$")],
               loc="center", ncol=2, fontsize=9, frameon=False)
    shape = "penny-shaped crack" if a == b else f"elliptical crack b/a = {b / a:g}"
    note = "" if data["conv"].get("converged", True) else "  [friction loop NOT converged]"
    fig.suptitle(f"{shape}, $k_2a$ = {data['k2a']:g}, $k_\\tau q_n/\\tau$ = {g:g}: contact traction (top) "
                 f"and slip (bottom) over half a period, load $p^* = \\tau\\cos\\omega t\\, e_1${note}",
                 fontsize=10)


def draw(data, idx, prefix):
    """Write PREFIX.png and PREFIX.pdf: a column of two maps per instant; the stick fractions."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams["hatch.linewidth"] = 0.6
    verts = data["verts"] / data["a"]
    n = len(idx)
    smax = max(np.abs(data["slip"][..., 0]).max(), 1e-12)
    fig = plt.figure(figsize=(2.55 * n + 1.6, 6.6), constrained_layout=True)
    grid = fig.add_gridspec(3, n, height_ratios=[1, 1, 0.07])
    axes = np.array([[fig.add_subplot(grid[r, c]) for c in range(n)] for r in range(2)])
    key = fig.add_subplot(grid[2, :])
    key.axis("off")
    fractions = []
    for col, j in enumerate(idx):
        top, bot = axes[0, col], axes[1, col]
        frac, pc, pb = draw_instant(top, bot, data, verts, j, smax)
        fractions.append(frac)
        for ax in (top, bot):
            frame(ax, data["b"] / data["a"])
            if col == 0:
                ax.set_ylabel("$x_2/a$", fontsize=9)
            else:
                ax.set_yticklabels([])
    annotate(fig, axes, key, pc, pb, data)
    for ext in ("png", "pdf"):
        fig.savefig(f"{prefix}.{ext}", dpi=150)
    plt.close(fig)
    return fractions


def main(argv=None):
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    parser.add_argument("h5", help="output file of a contact run")
    parser.add_argument("--out", metavar="PREFIX", help="writes PREFIX.png and PREFIX.pdf "
                        "(default: fig2_contact_maps next to H5)")
    parser.add_argument("--instants", type=int, default=6, help="phases over half a period (default 6)")
    args = parser.parse_args(argv)
    prefix = args.out or os.path.join(os.path.dirname(os.path.abspath(args.h5)), PROG)
    try:
        data = load(args.h5)
        idx = pick_instants(data["theta"], args.instants)
        folder = os.path.dirname(os.path.abspath(prefix))
        if not os.path.isdir(folder):
            raise InputError(f"--out {prefix}: folder {folder} does not exist")
    except InputError as exc:
        return fail(PROG, exc)
    if not data["conv"].get("converged", True):
        print(f"{PROG}: warning: {args.h5}: the friction loop did not converge (residual "
              f"{data['conv'].get('residual', float('nan')):.3g}); drawing its last state", file=sys.stderr)
    fractions = draw(data, idx, prefix)
    print(f"g/tau = k_tau q_n / tau = {data['g']:g}, k2a = {data['k2a']:g}, "
          f"{len(data['theta'])} samples per period; stick-area fraction (|q_tau| < g(1 - {STICK_MARGIN:g})):")
    for j, frac in zip(idx, fractions):
        print(f"  wt = {np.degrees(data['theta'][j]):7.3f} deg: stick fraction {frac:.4f}")
    print(f"wrote {prefix}.png, {prefix}.pdf")
    return 0


if __name__ == "__main__":
    sys.exit(main())
