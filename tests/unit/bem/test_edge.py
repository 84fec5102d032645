"""bie_mpi.bem.edge: the half-plane closure of an unresolved harmonic, derived (Wiener–Hopf), then checked.

The profile against direct quadrature of its integral and its two limits; the in-plane factor 1/√(1−ν)
against the Rayleigh function's Wiener–Hopf factor computed by quadrature; the 2×2 impedance against its
frame; and the closure's SIF against assembled solutions of the crack at high k2a, next to the plane-wave
closure it replaces.
"""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from bie_mpi.bem import edge, mesh as meshmod
from bie_mpi.bem.weighted_operator import WeightedOperator
from bie_mpi.results.sif import FrontValues
from bie_mpi.solvers.harmonics import ImpedanceSystem

NU = 0.25
# Quadrature of the Fresnel form: scipy's fresnel and quad agree to ~1e-10; 1e-8 leaves room.
PROFILE_TOL = 1e-8
# Against the assembled penny and ellipse at k2a 8-10 (7.5-9 elements per wavelength, within 0.5 % of
# converged there): the half-plane leaves out the curvature and the waves from the rest of the front,
# O((k_s a)^{-1/2}) ≈ 0.3; measured |ratio| 0.87-1.15 and phase within 12°. The plane-wave closure's
# K is 4-10 times too large there (measured |ratio| 0.15-0.32).
EDGE_RATIO = (0.7, 1.35)
EDGE_PHASE_DEG = 20.0
PLANE_WAVE_RATIO_MAX = 0.4


def test_profile_quadrature_and_limits():
    s = 2.3
    re = quad(lambda u: np.cos(u) / np.sqrt(u), 0, s, limit=200)[0]
    im = quad(lambda u: -np.sin(u) / np.sqrt(u), 0, s, limit=200)[0]
    direct = np.exp(0.25j * np.pi) / np.sqrt(np.pi) * (re + 1j * im)
    assert abs(edge.profile(s) - direct) < PROFILE_TOL
    assert edge.profile(0.0) == 0
    assert abs(edge.profile(1e8) - 1) < 1e-4                       # |E − 1| ~ (π s)^{-1/2}
    small = 1e-6
    assert abs(edge.profile(small) / (np.exp(0.25j * np.pi) * 2 * np.sqrt(small / np.pi)) - 1) < 1e-6


def test_in_plane_factor_is_the_rayleigh_wiener_hopf_factor():
    """K_II/K_III per unit far slip = k_s/(k_R S₊(0)) with S₊ the Rayleigh function's factor (Freund's
    integral over the slownesses between the P and S branch points), which must equal 1/√(1−ν)."""
    for nu in (0.1, 0.25, 0.4):
        kp2 = (1 - 2 * nu) / (2 * (1 - nu))                     # (k_p/k_s)², k_s = 1
        kp = np.sqrt(kp2)
        kr = brentq(lambda x: (2 * x * x - 1) ** 2 - 4 * x * x * np.sqrt(x * x - kp2) * np.sqrt(x * x - 1),
                    1.0 + 1e-9, 2.0)
        integrand = lambda z: np.arctan(4 * z * z * np.sqrt((z * z - kp2) * (1 - z * z)) / (1 - 2 * z * z) ** 2) / z
        s0 = np.exp(-quad(integrand, kp, 1.0, limit=200)[0] / np.pi)
        c_ii, c_iii = edge.sif_factors(7.0, nu)
        assert abs(c_ii / c_iii - 1 / (kr * s0)) < 1e-7
        assert abs(abs(c_iii) - np.sqrt(3.5)) < 1e-12 and abs(np.angle(c_iii) - np.pi / 4) < 1e-12


def test_impedance_blocks_and_far_slip():
    q = meshmod.build_quarter(1.0, 24, 1, 1.0, 0.0)
    pts = np.array([[0.1, 0.05], [0.5, 0.3], [0.97, 0.0], [0.0, 0.99]])
    closure = edge.EdgeClosure(pts, q.aspect, NU)
    k_s = 30.0
    z = closure.impedance(k_s)
    e_n, e_t = closure.profiles(k_s)
    for p in range(len(pts)):
        n, t = closure.frame[p]
        assert abs(n @ z[p] @ n - 0.5j * k_s / e_n[p]) < 1e-12 and abs(t @ z[p] @ n) < 1e-12
        assert abs(t @ z[p] @ t - 0.5j * k_s / e_t[p]) < 1e-12
    b = np.array([[1.0, 0.2], [0.3, -1.0], [0.7, 0.1], [0.0, 2.0]])
    du = ImpedanceSystem(z, 0.0).solve(b.reshape(-1)).reshape(-1, 2)
    assert np.allclose(closure.far_slip(du, k_s), b / (0.5j * k_s), atol=1e-13)
    s_t = k_s * closure.d[0]                                   # near the centre: |E − 1| → (π s)^{-1/2}
    assert abs(e_t[0] - 1) < 1.1 / np.sqrt(np.pi * s_t) and abs(e_n[0] - 1) < 1.1 / np.sqrt(np.pi * s_t / (1 - NU))


@pytest.mark.parametrize("aspect, k2a", [(1.0, 10.0), (0.5, 8.0)])
def test_edge_sif_against_assembled(aspect, k2a):
    q = meshmod.build_quarter(aspect, 72, 1, 1.0, 0.0)
    op = WeightedOperator(q, k2a, NU, 2)
    rhs = op.load(1.0)
    du = np.linalg.solve(op.block(0, op.n), rhs).reshape(-1, 2)
    front = FrontValues(q, op.basis, NU)
    order = np.argsort(front.beta)
    i0, i90 = order[0], order[-1]
    k_ii, k_iii = front.sif(du, NU)
    closed = ImpedanceSystem(op.impedance(), 0.0).solve(rhs).reshape(-1, 2)
    e_ii, e_iii = front.edge_sif(closed, k2a)
    plane = front.sif(rhs.reshape(-1, 2) / (0.5j * k2a), NU)
    for ratio, plane_ratio in ((k_ii[i0] / e_ii[i0], k_ii[i0] / plane[0][i0]),
                               (k_iii[i90] / e_iii[i90], k_iii[i90] / plane[1][i90])):
        assert EDGE_RATIO[0] < abs(ratio) < EDGE_RATIO[1]
        assert abs(np.degrees(np.angle(ratio))) < EDGE_PHASE_DEG
        assert abs(plane_ratio) < PLANE_WAVE_RATIO_MAX
