"""postprocess/voronoi_cells.py: the cells of scattered points tile the crack and hold their points."""
import importlib.util

import numpy as np
import pytest
from matplotlib.path import Path

from mpi_util import REPO_ROOT

SPEC = importlib.util.spec_from_file_location("voronoi_cells", REPO_ROOT / "postprocess" / "voronoi_cells.py")
cells_mod = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(cells_mod)
# The cells' areas add up to the inscribed polygon's to rounding of the shoelace sums.
AREA_TOL = 1e-12


def _area(poly):
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


@pytest.mark.parametrize("aspect", [1.0, 0.5])
def test_cells_tile_the_crack_and_hold_their_points(aspect):
    rng = np.random.default_rng(3)
    r, t = np.sqrt(rng.uniform(0, 0.97, 300)), rng.uniform(0, 2 * np.pi, 300)
    points = np.stack([r * np.cos(t), aspect * r * np.sin(t)], axis=1)
    cells = cells_mod.point_cells(points, aspect)
    n = cells_mod.ELLIPSE_SIDES
    beta = 2 * np.pi * np.arange(n) / n
    inscribed = _area(np.stack([np.cos(beta), aspect * np.sin(beta)], axis=1))
    areas = np.array([_area(c) for c in cells])          # padding repeats a vertex: adds nothing
    assert np.all(areas > 0)
    assert abs(areas.sum() - inscribed) < AREA_TOL * 300
    assert all(Path(c).contains_point(p) for c, p in zip(cells, points))
