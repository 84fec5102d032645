"""bie_mpi.results.result.unfold: a quadrant's front stations carried to the whole front by the load's
symmetry (K_II even about β = 0 and odd about 90°, K_III the reverse)."""
import numpy as np
import pytest

from bie_mpi.results.result import unfold
from bie_mpi.results.sif import static_sif

NU = 0.25
# The unfolded values are the quadrant's times ±1: only rounding of the exact static K remains.
EXACT_TOL = 1e-12


@pytest.mark.parametrize("component", [0, 1])
def test_unfold_follows_the_load_symmetry(component):
    beta = np.linspace(0.1, 1.4, 5)
    k = static_sif(beta, 0.5, NU)[component]
    b, v = unfold(beta, k, component)
    assert np.all(np.diff(b) > 0) and b.min() >= 0 and b.max() < 2 * np.pi
    np.testing.assert_allclose(v, static_sif(b, 0.5, NU)[component], rtol=0, atol=EXACT_TOL)
