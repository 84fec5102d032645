"""bie_mpi.solvers.closure: which harmonics take the local closure."""
from bie_mpi.bem import mesh as meshmod
from bie_mpi.config.schema import EDGE_KS
from bie_mpi.solvers.closure import closed_orders
from bie_mpi.solvers.friction import odd_orders


def test_closed_by_elements_per_wavelength_and_by_order():
    mesh = meshmod.build_quarter(1.0, 72, 1, 1.0, 0.0)
    orders = odd_orders(16)
    k2a = 1.0
    by_ppw = [int(k) for k in orders if mesh.points_per_wavelength(k * k2a) < 2.0]
    assert closed_orders(mesh.points_per_wavelength, k2a, orders, 2.0, 0, EDGE_KS) == by_ppw == [31]
    assert closed_orders(mesh.points_per_wavelength, k2a, orders, 2.0, 13, EDGE_KS) == list(range(13, 32, 2))       # k·k2a >= EDGE_KS = 10 too
    low = 0.5                                                                         # k·k2a < 10 below k = 21
    assert closed_orders(mesh.points_per_wavelength, low, orders, 2.0, 13, EDGE_KS) == [k for k in range(21, 32, 2) if k * low >= EDGE_KS]
    assert closed_orders(mesh.points_per_wavelength, 0.0, orders, 2.0, 13, EDGE_KS) == []                            # static: nothing closes
