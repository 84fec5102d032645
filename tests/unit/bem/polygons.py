"""Test polygons shared by the tests of bie_mpi.bem.singular (tests/unit/bem)."""
import numpy as np

SQRT2 = np.sqrt(2.0)
TRIANGLE = np.array([[0.0, 0.0], [1.3, 0.2], [0.4, 1.1]])
PENTAGON = np.array([[0.0, 0.0], [1.0, -0.2], [1.4, 0.7], [0.6, 1.3], [-0.3, 0.8]])
NONCONVEX = np.array([[0.0, 0.0], [1.2, 0.0], [1.0, 0.5], [1.3, 1.0], [0.0, 1.0]])  # reflex vertex at (1, 0.5)


def square(h, c=(0.0, 0.0)):
    """The square of side h centred at c, CCW from its lower-left corner."""
    return np.array([[-h / 2, -h / 2], [h / 2, -h / 2], [h / 2, h / 2], [-h / 2, h / 2]]) + c
