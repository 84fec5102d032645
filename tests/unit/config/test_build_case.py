"""bie_mpi.config.build_case, the one case builder of code and tests: the same resolved case as the raw
case file it stands for, sections merged key by key, and validation as for a file."""
import pytest

from bie_mpi.config import SEED_MATERIAL, SILENT, CaseError, build_case, friction_strength, validate


def _raw(aspect, k2a, **sections):
    """The raw case build_case stands for: the seed's material, a = 1, output.path unused.h5."""
    raw = {"material": dict(SEED_MATERIAL), "crack": {"a": 1.0, "b": aspect}, "load": {"k2a": k2a},
           "output": {"path": "unused.h5"}}
    raw.update(sections)
    return raw


def test_no_contact_case_is_the_raw_case():
    got = build_case(0.5, 1.5, mesh={"n_front": 176}, solver={"sif_rows": 2})
    want = validate(_raw(0.5, 1.5, mesh={"n_front": 176}, solver={"sif_rows": 2}))
    assert got == want
    assert got["material"] == SEED_MATERIAL and got["crack"] == {"a": 1.0, "b": 0.5}
    assert got["contact"] is None and got["output"] == {"path": "unused.h5"}


def test_friction_presses_with_unit_pressure_and_a_silent_loop():
    got = build_case(1.0, 1.0, 0.3, mesh={"n_front": 64}, contact={"harmonics": 8, "tol": 1e-10})
    want = validate(_raw(1.0, 1.0, mesh={"n_front": 64},
                         contact={"friction": 0.3, "normal_pressure": 1.0, "harmonics": 8, "tol": 1e-10,
                                  "report_every": SILENT}))
    assert got == want
    assert got["contact"]["report_every"] == SILENT and friction_strength(got) == pytest.approx(0.3)


def test_sections_merge_over_the_defaults_of_the_builder():
    """A keyword section updates the builder's own keys (crack.b kept when only crack.a is given),
    a non-mapping value replaces the section (contact=None, petsc_options)."""
    case = build_case(0.5, 0.0, 0.3, crack={"a": 2.0}, contact=None, petsc_options="-ksp_view")
    assert case["crack"] == {"a": 2.0, "b": 0.5} and case["contact"] is None
    assert case["petsc_options"] == "-ksp_view"


def test_as_contact_resolves_auto_as_with_friction():
    """n_front auto of the default family follows the wavelength without contact (40 at k2a = 1) and, with
    contact or as_contact (a no-contact curve on friction factorisations), its harmonics: the contact band's
    64 at k2a = 1 (no coarser mesh assembles k = 31), 40 at k2a = 0.5, both on the split front ring."""
    mesh = {"element": "sqrt_quadratic"}
    assert build_case(1.0, 1.0, mesh=mesh)["mesh"]["n_front"] == 40
    assert build_case(1.0, 1.0, mesh=mesh)["mesh"]["band_rings"] == 1
    assert build_case(1.0, 1.0, mesh=mesh, as_contact=True)["mesh"]["n_front"] == 64
    assert build_case(1.0, 1.0, mesh=mesh, as_contact=True)["mesh"]["band_rings"] == 2
    assert build_case(1.0, 0.5, mesh=mesh, as_contact=True)["mesh"]["n_front"] == 40


def test_validated_like_a_file():
    with pytest.raises(CaseError, match=r"^crack\.b = 2\.0: must be <= crack\.a"):
        build_case(2.0, 1.0)
    with pytest.raises(TypeError, match="unknown section"):
        build_case(1.0, 1.0, meshes={"n_front": 64})
