"""Cells for values at scattered points of the crack x1² + x2²/b² ≤ 1 (a = 1): the √-weighted families'
collocation points (bem.basis), drawn by postprocess/fig2_contact_maps.py one cell per point."""
import numpy as np

# The cells are clipped to a polygon of this many sides inscribed in the front.
ELLIPSE_SIDES = 360


def point_cells(points, aspect):
    """Cells (P, V, 2) of unknown points (P, 2) over the whole crack x1² + x2²/b² ≤ 1 (a = 1): their
    Voronoi regions (neighbours share edges exactly), counter-clockwise, clipped to a polygon of
    ELLIPSE_SIDES inscribed in the front; padded by repeating each cell's last vertex."""
    from scipy.spatial import Voronoi

    far = 4.0 * np.stack([np.cos(np.arange(32) * np.pi / 16), np.sin(np.arange(32) * np.pi / 16)], axis=1)
    vor = Voronoi(np.concatenate([points, far]))          # the far ring bounds every point's region
    beta = 2 * np.pi * np.arange(ELLIPSE_SIDES) / ELLIPSE_SIDES
    front = np.stack([np.cos(beta), aspect * np.sin(beta)], axis=1)
    cells = []
    for i in range(len(points)):
        cell = vor.vertices[vor.regions[vor.point_region[i]]]
        d = cell - cell.mean(axis=0)
        cell = cell[np.argsort(np.arctan2(d[:, 1], d[:, 0]))]       # CCW (a convex region)
        if np.any(cell[:, 0] ** 2 + (cell[:, 1] / aspect) ** 2 > 1.0):
            cell = _clip(cell, front)
        cells.append(cell)
    nv = max(len(c) for c in cells)
    return np.stack([np.concatenate([c, np.repeat(c[-1:], nv - len(c), axis=0)]) for c in cells])


def _clip(cell, clip):
    """Sutherland–Hodgman: the convex polygon `cell` inside the convex CCW polygon `clip`."""
    for p0, p1 in zip(clip, np.roll(clip, -1, axis=0)):
        side = (p1[0] - p0[0]) * (cell[:, 1] - p0[1]) - (p1[1] - p0[1]) * (cell[:, 0] - p0[0])
        if np.all(side >= 0):
            continue
        out = []
        for j in range(len(cell)):
            k = (j + 1) % len(cell)
            if side[j] >= 0:
                out.append(cell[j])
            if (side[j] >= 0) != (side[k] >= 0):
                out.append(cell[j] + side[j] / (side[j] - side[k]) * (cell[k] - cell[j]))
        cell = np.array(out)
    return cell
