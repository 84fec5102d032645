"""Lifted harmonics (contact.lift): orders the run's mesh C would put on the edge closure, assembled instead on a
finer mesh F of the same family (solvers.lifted), the friction law staying on C's points; their SIFs read on F.

The transfers are bem.transfer's: P the traction interpolant of C at F's points, R the least-squares fit of F's
slip (at F's points) by C's slip space (w·φ).
A lifted harmonic's SIF harmonics K̂_k(β) are read from Δu_F at F's stations and interpolated (cubic, in β)
to C's, where the other harmonics' are: the peak over the period at each station needs them all there.
"""
import numpy as np
from scipy.interpolate import CubicSpline

from ..bem import transfer
from ..solvers.lifted import Lift


def lifts(st, fine, orders):
    """{k: Lift} of the orders on the finer Setting `fine` for the run's Setting st (same family, same quadrant)."""
    to_fine = transfer.traction_matrix(fine.points, st.mesh, st.basis)
    to_run = transfer.slip_fit_matrix(fine.points, st.mesh, st.basis)
    return {int(k): Lift(fine.operator(k), fine.n, to_fine, to_run) for k in orders}


def dense_map(lf, to_run=None):
    """G = R H_F⁻¹ P (2 n_C square, dense) of one lifted order lf (a solvers.lifted.Lift): its map from a right-hand
    side on C to Δu_C; to_run (n_C, n_F) in place of the lift's own R. For solvers.conditioning.reflection_radius
    (tests and benchmarks), not the loop."""
    x = np.linalg.solve(lf.operator.block(0, lf.n), transfer.expand(lf.to_fine))
    return transfer.expand(lf.to_run if to_run is None else to_run) @ x


def at_stations(beta_from, values, beta_to):
    """Values (..., S) at the sorted stations beta_from, interpolated to beta_to (cubic spline in β)."""
    return CubicSpline(beta_from, values, axis=-1)(beta_to)
