"""bie_mpi.app.sweep.status: task files recorded before mesh.element (contact.error_estimate, contact.lift)
existed read as piecewise constants (no error estimate, nothing lifted), what the absent keys mean."""
import os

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


def test_record_without_lift_lifted_nothing():
    now = build_case(1.0, 1.0, 0.3, mesh={"element": "sqrt_quadratic"})
    old = {**now, "contact": {k: v for k, v in now["contact"].items() if k != "lift"}}
    assert first_difference(now, recorded_case(yaml.safe_dump(old))) is None
    lifted = build_case(1.0, 1.0, 0.3, mesh={"element": "sqrt_quadratic"}, contact={"lift": 1})
    assert "contact.lift: recorded 0" in first_difference(lifted, recorded_case(yaml.safe_dump(old)))


def test_bars_of_an_earlier_estimate_are_stale(tmp_path):
    """A task file with the case the spec asks but error bars made by an earlier version of
    contact.error_estimate: refine (config.ESTIMATE_VERSION) is stale, named as such; the current version is done."""
    import h5py
    from bie_mpi.app.sweep.spec import label, load_spec, spec_case, task_path, tasks
    from bie_mpi.app.sweep.status import DONE, STALE, task_state
    from bie_mpi.config import ESTIMATE_VERSION
    from mpi_util import REPO_ROOT
    spec_file = tmp_path / "spec.yaml"
    spec_file.write_text(yaml.safe_dump({"base": str(REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"),
                                         "vary": {"load.k2a": [1.0]}, "friction": [None, 0.3],
                                         "contact": {"normal_pressure": 1.0, "error_estimate": "refine"}, "output": "out"}))
    spec, base, folder = load_spec(str(spec_file))
    (_, params), = tasks(spec)
    path = task_path(spec, folder, params)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    for version, state in ((None, STALE), (1, STALE), (ESTIMATE_VERSION, DONE)):
        with h5py.File(path, "w") as f:
            for friction in spec["friction"]:
                g = f.create_group(f"{label(friction)}/sif")
                g.attrs["case"] = yaml.safe_dump(spec_case(spec, base, params, friction))
                if friction is not None and version is not None:
                    g.attrs["error_estimate_version"] = version
        got, detail = task_state(spec, base, folder, params)
        assert got == state, detail
        if state == STALE:
            assert f"error bars made by version 1 of contact.error_estimate: refine, the code's is {ESTIMATE_VERSION}" in detail
