"""bie_mpi.app.sweep.status: task files recorded before mesh.element (contact.error_estimate) existed read as
piecewise constants (no error estimate), what the absent keys mean."""
import yaml

from bie_mpi.app.sweep.status import first_difference, recorded_case
from bie_mpi.config import build_case


def test_record_without_element_is_the_constant_family():
    now = build_case(1.0, 1.0, 0.3, mesh={"element": "constant", "n_front": 176})
    old = {**now, "mesh": {k: v for k, v in now["mesh"].items() if k != "element"}}
    assert first_difference(now, yaml.safe_load(yaml.safe_dump(old))) is not None     # raw: differs
    assert first_difference(now, recorded_case(yaml.safe_dump(old))) is None           # read as recorded: same
    weighted = build_case(1.0, 1.0, 0.3, mesh={"element": "sqrt_quadratic"})
    assert "mesh.element: recorded 'constant'" in first_difference(weighted, recorded_case(yaml.safe_dump(old)))


def test_record_without_error_estimate_estimated_none():
    now = build_case(1.0, 1.0, 0.3, mesh={"element": "constant", "n_front": 176})
    old = {**now, "contact": {k: v for k, v in now["contact"].items() if k != "error_estimate"}}
    assert first_difference(now, recorded_case(yaml.safe_dump(old))) is None
    refine = build_case(1.0, 1.0, 0.3, mesh={"element": "constant", "n_front": 176}, contact={"error_estimate": "refine"})
    assert "contact.error_estimate" in first_difference(refine, recorded_case(yaml.safe_dump(old)))
