"""A harmonic lifted to a finer mesh: assembled on F while the friction law and the other harmonics stay on
the run's points C (a mesh per harmonic; the mesh too coarse for harmonic k is where it would be closed).

The loop hands harmonic k a right-hand side b on C and needs Δu_C = (H + s I)⁻¹ b and H Δu_C (s = γλ_k,
solvers.harmonics): the faces' traction on C is t = b − s Δu_C. With t taken to F by its interpolant P and the
slip brought back by R (bem.transfer: P = traction_matrix ⊗ I₂ at F's points, R = slip_fit_matrix ⊗ I₂, the
least-squares fit of F's slip by C's slip space),
H_F Δu_F = P t and Δu_C = R Δu_F give

    (H_F + s P R) Δu_F = P b,    Δu_C = R Δu_F,    H Δu_C := b − s Δu_C,

one LU of 2 n_F unknowns, factorised once like every harmonic. The SIFs of harmonic k are read on F (Δu_F:
`fine`). With F = C (P = R = I) this is the run's own system.
"""
from collections import namedtuple

import numpy as np

from .dense import DenseSystem

# A lifted order for solvers.harmonics.HarmonicSet: its operator on F (block(lo, hi) gives H_F's rows), F's
# point count and the transfers P (n_F, n_C) and R (n_C, n_F) per component.
Lift = namedtuple("Lift", "operator n to_fine to_run")


class LiftedSystem:
    """The system above; the same interface as DenseSystem in solvers.harmonics (factor, cond1, solve_checked)."""

    def __init__(self, comm, n_fine, fill, shift, to_fine, to_run):
        """fill(lo, hi): the complex rows of H_F for F's points lo..hi−1 (2 per point); to_fine (n_F, n_C) and
        to_run (n_C, n_F): P and R per component (bem.transfer); shift: s = γλ_k."""
        self.shift = complex(shift)
        self.to_fine, self.to_run = np.asarray(to_fine), np.asarray(to_run)
        coupling = self.shift * (self.to_fine @ self.to_run)                  # s P R per component (n_F, n_F)

        def rows(lo, hi):
            """H_F's rows + (s P R ⊗ I₂)'s, added in place (unknown 2p + α)."""
            out = fill(lo, hi)
            out = out if out.flags.owndata else out.copy()          # never into the caller's array
            out[0::2, 0::2] += coupling[lo:hi]
            out[1::2, 1::2] += coupling[lo:hi]
            return out
        self.system = DenseSystem(comm, n_fine, 2, rows, real_problem=False)
        self.n = self.system.n

    @property
    def lu_seconds(self):
        return self.system.lu_seconds

    def factor(self):
        self.system.factor()

    def cond1(self):
        """The 1-norm condition estimate of H_F + s P R (DenseSystem.cond1)."""
        return self.system.cond1()

    def _fine_rhs(self, rhs):
        """P b for b (..., 2 n_C) (points-major, 2 components per point)."""
        b = np.asarray(rhs)
        b = b.reshape(b.shape[:-1] + (-1, 2))
        return np.einsum("fc,...ca->...fa", self.to_fine, b).reshape(b.shape[:-2] + (-1,))

    def fine(self, rhs):
        """Δu_F (..., 2 n_F) for right-hand side(s) b on C, the residual checked (DenseSystem.solve_checked)."""
        return self.system.solve_checked(self._fine_rhs(rhs))[0]

    def solve_checked(self, rhs):
        """(Δu_C, H Δu_C) for right-hand side(s) b (2 n_C,) or (m, 2 n_C) on C."""
        x = self.fine(rhs)
        x = x.reshape(x.shape[:-1] + (-1, 2))
        du = np.einsum("cf,...fa->...ca", self.to_run, x).reshape(np.shape(rhs))
        return du, np.asarray(rhs) - self.shift * du

    def destroy(self):
        self.system.destroy()
