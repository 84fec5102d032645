"""bie_mpi.bem.weighted_operator: the √-weighted families against exact and independent values.

Static: Kassir–Sih's Δu = w·const lies in the span of both families, so the collocation solution must
reproduce it, and K read from φ at the front (results.sif.FrontValues), to quadrature accuracy.
Dynamic: the quadratic family converges like h³ to the independent values of ../shared/reference;
the quarter fold equals the full crack's block.
"""
import numpy as np
import pytest

from bie_mpi.bem import mesh as meshmod
from bie_mpi.bem.basis import Basis
from bie_mpi.bem.weighted_operator import WeightedOperator
from bie_mpi.results.sif import FrontValues, at_front, static_centre_slip, static_sif

NU = 0.25
# Static: the quadrature error of the blocks (bem.rays, the fitted element rules), measured ≤ 3e-8 in K
# and ≤ 9e-8 in φ on these meshes; the bound for "quadrature accuracy" is 1e-6.
STATIC_K_TOL = 1e-6
STATIC_PHI_TOL = 1e-6
# The quarter fold sums the same image integrals as the full block: rounding only (measured 1e-15).
FOLD_TOL = 1e-12
# Reference (the spectral Galerkin values, ../shared/reference/README.md) at k2a = 2 and 4, penny.
REFERENCE = {2.0: (1.23556, 1.17948), 4.0: (0.76902, 0.74347)}


def _solve(aspect, n_front, k2a, degree, grading=0.0):
    q = meshmod.build_quarter(aspect, n_front, 1, 1.0, grading)
    op = WeightedOperator(q, k2a, NU, degree)
    H = op.block(0, op.n)
    du = np.linalg.solve(H, op.load(1.0)).reshape(-1, 2)
    return q, op, du


def _ratios(q, op, du):
    """(|K_II/K_st| at β = 0, |K_III/K_st| at β = 90°) from φ at the front."""
    front = FrontValues(q, op.basis, NU)
    k_ii, k_iii = front.sif(du, NU)
    st = static_sif(front.beta, q.aspect, NU)
    o = np.argsort(front.beta)
    return at_front(front.beta[o], np.abs(k_ii[o]) / np.abs(st[0][o]), np.abs(k_iii[o]) / np.abs(st[1][o]))


@pytest.mark.parametrize("aspect, n_front, degree", [(1.0, 48, 2), (0.5, 64, 2), (0.5, 64, 0)])
def test_static_kassir_sih_to_quadrature_accuracy(aspect, n_front, degree):
    q, op, du = _solve(aspect, n_front, 0.0, degree)
    phi = du[:, 0].real / np.sqrt(1 - op.points[:, 0] ** 2 - (op.points[:, 1] / aspect) ** 2)
    assert np.abs(phi / static_centre_slip(aspect, NU) - 1).max() < STATIC_PHI_TOL
    assert np.abs(du[:, 1]).max() < STATIC_PHI_TOL
    r_ii, r_iii = _ratios(q, op, du)
    assert abs(r_ii - 1) < STATIC_K_TOL and abs(r_iii - 1) < STATIC_K_TOL


def test_quarter_fold_equals_full_crack():
    """H_q[p, j] = Σ_s σ(s) H_full[p, s(j)] for the quadratic family (images use the mirrored basis)."""
    q = meshmod.build_quarter(0.7, 32, 1, 1.0, 0.0)
    full = meshmod.full_from_quarter(q)
    hq = WeightedOperator(q, 2.0, NU, 2).block(0, 12)
    hf = WeightedOperator(full, 2.0, NU, Basis.mirrored(Basis(q, 2))).block(0, 12).reshape(24, 4, q.n * 6, 2)
    signs = np.array([[1, 1], [1, -1], [1, 1], [1, -1]])
    folded = np.einsum("psjb,sb->pjb", hf, signs).reshape(24, -1)
    assert np.abs(folded - hq).max() <= FOLD_TOL * np.abs(hq).max()


def test_dynamic_convergence_is_third_order():
    """Penny, k2a = 2 and 4: the error against the independent values falls like h³ from n_front 32 to 48
    (observed ≥ 2.5) and is below 0.05 % at 48."""
    for k2a, ref in REFERENCE.items():
        errs = []
        for n_front in (32, 48):
            q, op, du = _solve(1.0, n_front, k2a, 2)
            errs.append(max(abs(r / w - 1) for r, w in zip(_ratios(q, op, du), ref)))
        assert errs[1] < 5e-4
        assert np.log(errs[0] / errs[1]) / np.log(48 / 32) > 2.5
