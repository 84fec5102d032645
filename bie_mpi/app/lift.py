"""Lifted harmonics (contact.lift): orders the run's mesh C would put on the edge closure, assembled instead on a
finer mesh F of the same family (solvers.lifted), the friction law staying on C's points; their SIFs read on F.

The transfers are bem.transfer's: P the traction interpolant of C at F's points, R the least-squares fit of F's
slip (at F's points) by C's slip space (w·φ).
A lifted harmonic's SIF harmonics K̂_k(β) are read from Δu_F at F's stations and interpolated (cubic, in β)
to C's, where the other harmonics' are: the peak over the period at each station needs them all there.
"""
from scipy.interpolate import CubicSpline

from ..bem import transfer
from ..solvers.lifted import Lift


def lifts(st, fine, orders):
    """{k: Lift} of the orders on the finer Setting `fine` for the run's Setting st (same family, same quadrant)."""
    to_fine = transfer.traction_matrix(fine.points, st.mesh, st.basis)
    to_run = transfer.slip_fit_matrix(fine.points, st.mesh, st.basis)
    return {int(k): Lift(fine.operator(k), fine.n, to_fine, to_run) for k in orders}


def at_stations(beta_from, values, beta_to):
    """Values (..., S) at the sorted stations beta_from, interpolated to beta_to (cubic spline in β)."""
    return CubicSpline(beta_from, values, axis=-1)(beta_to)
