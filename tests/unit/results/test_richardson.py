"""Tests of bie_mpi.results.richardson (unfolding, interpolation along the front, extrapolation) and of the
two-mesh SIFs of a no-contact run (mesh.richardson_n_front)."""
import numpy as np
import pytest

from bie_mpi.config import CaseError, build_case
from bie_mpi.results import richardson
from bie_mpi.app.setting import Setting
from bie_mpi.results.groups import no_contact_groups
from bie_mpi.bem.mesh import MeshError
from bie_mpi.results.sif import static_sif

NU = 0.25
# Order-1 extrapolation of data exactly K∞ + C h: only rounding remains.
EXACT_TOL = 1e-12
# A periodic cubic spline through n_front = 176 stations of the smooth static K(β) (a/b = 2, graded
# front): error O(Δβ⁴ K''''); measured 3.1e-8 (K_II) and 4.3e-8 (K_III) of max|K|. The extrapolation
# multiplies it by n_c/(n_f − n_c) = 2.2, far below the 0.5 % accuracy target.
SPLINE_TOL = 2e-7
# Static penny, n_front 128 with the coarse mesh 96 (seconds): the extrapolated K against the exact
# values. Measured: fine mesh alone (tip, 2 rows) −0.60 % / +0.26 %, extrapolated −0.07 % / +0.19 %;
# the tolerance is the 0.5 % accuracy target.
STATIC_TOL = 0.005


def _case(aspect, k2a, n_front, coarse, **solver):
    return build_case(aspect, k2a, mesh={"n_front": n_front, "richardson_n_front": coarse},
                      solver={"sif_rows": 2, **solver})


def test_extrapolate_exact_for_linear_in_h():
    k_inf, c = 0.8 + 0.1j, 3.0 - 2.0j
    k = {n: k_inf + c / n for n in (176, 256)}
    assert abs(richardson.extrapolate(k[256], k[176], 256, 176) - k_inf) < EXACT_TOL


@pytest.mark.parametrize("component", [0, 1])
def test_unfold_follows_the_load_symmetry(component):
    beta = np.linspace(0.1, 1.4, 5)
    k = static_sif(beta, 0.5, NU)[component]
    b, v = richardson.unfold(beta, k, component)
    assert np.all(np.diff(b) > 0) and b.min() >= 0 and b.max() < 2 * np.pi
    np.testing.assert_allclose(v, static_sif(b, 0.5, NU)[component], rtol=0, atol=EXACT_TOL)


@pytest.mark.parametrize("symmetry", ["quarter", "full"])
def test_front_interpolate_smooth_static_field(symmetry):
    coarse = Setting(_case(0.5, 0.0, 176, 0, symmetry=symmetry))
    fine = Setting(_case(0.5, 0.0, 256, 0, symmetry=symmetry))
    for i in (0, 1):
        got = richardson.front_interpolate(coarse.beta, coarse.static[i], fine.beta, coarse.mesh.quarter, i)
        err = np.abs(got - fine.static[i]).max() / np.abs(fine.static[i]).max()
        assert err < SPLINE_TOL


def test_static_penny_extrapolation_reduces_the_error():
    st = Setting(_case(1.0, 0.0, 128, 96))
    du = {}
    for s in (st, st.coarse):
        op = s.operator()
        h = op.block(0, s.mesh.n).real
        du[s] = np.linalg.solve(h, op.load(1.0).real).reshape(-1, 2)
    groups = no_contact_groups(st, du[st], du[st.coarse])
    data, attrs = groups["sif"]
    ext = (attrs["KII_max_over_static_beta0"], attrs["KIII_max_over_static_beta90"])
    plain = no_contact_groups(st, du[st])["sif"][1]
    mesh = (plain["KII_max_over_static_beta0"], plain["KIII_max_over_static_beta90"])
    assert attrs["richardson_n_front"] == 96 and "KII_mesh" in data and "KIII_mesh" in data
    assert max(abs(v - 1) for v in ext) < STATIC_TOL
    assert max(abs(v - 1) for v in ext) < max(abs(v - 1) for v in mesh)


@pytest.mark.parametrize("mesh, contact, message", [
    ({"n_front": 128, "richardson_n_front": 128}, None, "mesh.richardson_n_front = 128: must be < mesh.n_front = 128"),
    ({"n_front": 128, "richardson_n_front": 98}, None, "mesh.richardson_n_front = 98: must be auto, 0 (off) or"),
    ({"n_front": 128, "richardson_n_front": 96}, {"friction": 0.3, "normal_pressure": 1.0},
     "mesh.richardson_n_front = 96: only for contact: null"),
])
def test_bad_richardson_settings(mesh, contact, message):
    with pytest.raises(CaseError, match=message.replace("(", r"\(").replace(")", r"\)")):
        build_case(1.0, 1.0, mesh=mesh, contact=contact)


def test_coarse_mesh_error_names_the_field():
    with pytest.raises(MeshError, match=r"mesh.richardson_n_front = 96: the coarse mesh: mesh.band_rings"):
        Setting(_case(0.5, 1.0, 256, 96))
