"""Static (k2a = 0) solves against the exact penny / Kassir–Sih ellipse solutions (in-process, COMM_SELF)."""
import numpy as np
import pytest
import yaml

import bie_mpi  # noqa: F401  (picks the PETSc build before petsc4py loads)
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi import config as casemod  # noqa: E402
from bie_mpi.bem import mesh as meshmod  # noqa: E402
from bie_mpi.bem.material import Material  # noqa: E402
from bie_mpi.app.drivers import solve_case  # noqa: E402
from bie_mpi.results.sif import FrontStations, even_extrapolate, static_sif  # noqa: E402
from mpi_util import REPO_ROOT  # noqa: E402

# The first version's tolerance for K_II(β=0) and K_III(β=90°) in its setting, now one mesh (n_front
# 256, tip fit on 4 rows, since the two-mesh extrapolation was retired; measured: penny −0.33 % / +0.16 %,
# a/b = 2 −0.49 % / +0.02 %; with the retired extrapolation −0.17 % / −0.02 %, −0.23 % / +0.16 %).
SIF_TOL = 0.005
# The ratio at every front station: measured worst 0.77 % (a/b = 2, toward β = 90°, where the flat part of
# the front has the longest pieces; 0.25 % with the retired extrapolation), bound 1 %.
STATION_TOL = 0.01
# The one-mesh discretisation tests read the tip fit on the one-mesh default of 4 rows.
ONE_MESH_ROWS = 4
# The seed's eq. (26) on the front element is ~+25 % high (README calibration facts: ρ_0 = √(π/2));
# it must stay above 20 % on every mesh (measured 22.6 %, 24.0 %, 24.5 % for n_front 64, 128, 256).
FRONT_BIAS_MIN = 0.20
# Centre Δu1 vs exact, the brief's 2 % (measured 1.8 %, 1.0 %, 0.5 % for n_front 64, 128, 256).
CENTRE_TOL = 0.02
# Statically Δu2 = 0 for both shapes; the collocation solution mixes in O(h) (measured max|Δu2|/max|Δu1|
# 2.7e-3 at n_front = 64, 7.0e-4 at 256). 5e-3 bounds the default meshes with margin.
DU2_TOL = 5e-3
# Interior Δu1 profile error, r < 0.8: measured 0.41 w, 0.45 w, 0.45 w (w = ring width ≈ h) for
# n_front 64, 128, 256, i.e. first order; bound 0.6 w, and each halving of h must cut it by > 1.6.
PROFILE_H_FACTOR = 0.6
PROFILE_MIN_RATIO = 1.6
# Exact static values from /work/shared/reference/README.md (ν = 0.25, μ = τ = a = 1).
PENNY_CENTRE_DU1 = 1.091348
ELLIPSE_A2_CENTRE_DU1 = 0.759817


def load_raw(name, **overrides):
    raw = yaml.safe_load((REPO_ROOT / "tests" / "cases" / f"{name}_constant.yaml").read_text())
    for path, value in overrides.items():
        sec, key = path.split("__")
        raw[sec][key] = value
    return casemod.validate(raw)


class Result:
    def __init__(self, case):
        self.case = case
        self.groups = solve_case(case, MPI.COMM_SELF)
        self.sif, self.sif_attrs = self.groups["sif"]
        mat = Material.from_case(case["material"])
        self.nu = mat.nu
        scale = case["load"]["tau"] * case["crack"]["a"] / mat.mu
        self.du = self.groups["solution"][0]["du"] / scale      # dimensionless Δu·μ/(τa)
        self.mesh = meshmod.build(case)

    def estimator_errors(self, method):
        """(K_II(0)/K_st − 1, |K_III(90°)|/|K_st| − 1) for an estimator on ONE_MESH_ROWS applied to
        the solved Δu (the main mesh's own: at n_front 256 the default run also solves 176)."""
        st = FrontStations(self.mesh, ONE_MESH_ROWS)
        k2, k3 = st.sif(self.du, self.nu, method)
        s2, s3 = static_sif(st.beta, self.mesh.aspect, self.nu)
        o = np.argsort(st.beta)
        b = st.beta[o]
        return (even_extrapolate(b, (np.abs(k2) / np.abs(s2))[o], 0.0) - 1.0,
                even_extrapolate(b, (np.abs(k3) / np.abs(s3))[o], np.pi / 2) - 1.0)

    def attr_errors(self):
        return (self.sif_attrs["KII_max_over_static_beta0"] - 1.0,
                self.sif_attrs["KIII_max_over_static_beta90"] - 1.0)


_cache = {}


def solved(name, n_front):
    """The static run of a first-version case (tests/cases/*_constant.yaml) on n_front."""
    key = (name, n_front)
    if key not in _cache:
        _cache[key] = Result(load_raw(name, load__k2a=0, mesh__n_front=n_front))
    return _cache[key]


@pytest.mark.parametrize("name", ["penny", "ellipse_a2"])
def test_default_setting_sifs_within_half_percent(name):
    case = load_raw(name)
    assert case["mesh"]["n_front"] == 256 and case["solver"]["sif_method"] == "tip"
    assert case["solver"]["sif_rows"] == 4
    r = solved(name, case["mesh"]["n_front"])
    e2, e3 = r.attr_errors()
    assert abs(e2) < SIF_TOL, f"K_II(0) error {e2:+.4%}"
    assert abs(e3) < SIF_TOL, f"K_III(90) error {e3:+.4%}"
    # the same through the K values themselves (β = 0 and 90° are not stations: even extrapolation)
    aspect = case["crack"]["b"] / case["crack"]["a"]
    ex2 = static_sif(0.0, aspect, r.nu)[0]
    ex3 = static_sif(np.pi / 2, aspect, r.nu)[1]
    beta = np.radians(r.sif["beta_deg"])
    k2 = even_extrapolate(beta, r.sif["KII"].real, 0.0)
    k3 = even_extrapolate(beta, r.sif["KIII"].real, np.pi / 2)
    assert abs(k2 / ex2 - 1) < SIF_TOL and abs(k3 / ex3 - 1) < SIF_TOL


@pytest.mark.parametrize("name", ["penny", "ellipse_a2"])
def test_default_mesh_every_station(name):
    r = solved(name, 256)
    for key in ("KII_over_static", "KIII_over_static"):
        ratio = r.sif[key]
        assert np.all(np.isfinite(ratio))
        assert np.max(np.abs(ratio - 1)) < STATION_TOL, key
    # statically the solution is real and K has the sign of the exact K
    assert np.all(r.sif["KII"].imag == 0) and np.all(r.sif["KIII"].imag == 0)
    assert np.all(np.sign(r.sif["KII"].real) == np.sign(r.sif["KII_static"]))
    assert np.all(np.sign(r.sif["KIII"].real) == np.sign(r.sif["KIII_static"]))


def test_reported_sifs_are_the_tip_estimator():
    r = solved("penny", 64)
    e_attr = r.attr_errors()
    e_tip = r.estimator_errors("tip")
    np.testing.assert_allclose(e_attr, e_tip, atol=1e-12)
    # and a run asking for the front estimator reports what FrontStations(..).sif(.., "front") gives
    front_case = load_raw("penny", load__k2a=0, mesh__n_front=64, solver__sif_method="front")
    rf = Result(front_case)
    np.testing.assert_allclose(rf.attr_errors(), r.estimator_errors("front"), atol=1e-12)
    assert rf.sif_attrs["method"] == "front"


def test_penny_refinement_tip_converges_front_biased():
    errs_tip, errs_front = [], []
    for nf in (64, 128, 256):
        r = solved("penny", nf)
        errs_tip.append(np.abs(r.estimator_errors("tip")))
        errs_front.append(np.array(r.estimator_errors("front")))
    errs_tip = np.array(errs_tip)
    errs_front = np.array(errs_front)
    # |error| of K_II(0) and of K_III(90°) decreases monotonically with refinement
    assert np.all(np.diff(errs_tip[:, 0]) < 0), errs_tip[:, 0]
    assert np.all(np.diff(errs_tip[:, 1]) < 0), errs_tip[:, 1]
    # eq. (26) on the front element: biased high by > 20 % on every mesh, never converging
    assert np.all(errs_front > FRONT_BIAS_MIN), errs_front
    assert errs_front[-1].min() > errs_front[0].min(), "the front estimator's bias does not shrink"


@pytest.mark.parametrize("name,nf,exact", [("penny", 256, PENNY_CENTRE_DU1), ("penny", 64, PENNY_CENTRE_DU1),
                                           ("ellipse_a2", 256, ELLIPSE_A2_CENTRE_DU1)])
def test_centre_opening(name, nf, exact):
    r = solved(name, nf)
    cen = r.groups["mesh"][0]["centroids"] / r.case["crack"]["a"]
    i = np.argmin(np.hypot(cen[:, 0], cen[:, 1]))
    assert np.hypot(*cen[i]) < 2 * r.mesh.w      # the curvature-graded a/b = 2 mesh: 1.4 w
    du1 = r.du[i, 0]
    assert du1.imag == 0
    aspect = r.case["crack"]["b"] / r.case["crack"]["a"]
    at_centroid = exact * np.sqrt(1 - cen[i, 0] ** 2 - (cen[i, 1] / aspect) ** 2)  # elliptic profile
    assert abs(du1.real / at_centroid - 1) < CENTRE_TOL, du1
    assert np.abs(r.du[:, 1]).max() < DU2_TOL * np.abs(r.du[:, 0]).max()


def test_penny_opening_profile_converges():
    """Δu1 vs 8(1−ν)√(1 − r²)/(π(2−ν)) on the elements with r < 0.8: the error is first order in h
    (the front's apparent outward shift of ~h/4, README calibration facts)."""
    errs = []
    for nf in (64, 128, 256):
        r = solved("penny", nf)
        c = r.mesh.centroids
        rr = np.hypot(c[:, 0], c[:, 1])
        inner = rr < 0.8
        exact = 8 * (1 - r.nu) * np.sqrt(1 - rr[inner] ** 2) / (np.pi * (2 - r.nu))
        err = np.max(np.abs(r.du[inner, 0] - exact))
        assert err < PROFILE_H_FACTOR * r.mesh.w
        errs.append(err)
    assert errs[0] / errs[1] > PROFILE_MIN_RATIO and errs[1] / errs[2] > PROFILE_MIN_RATIO, errs
