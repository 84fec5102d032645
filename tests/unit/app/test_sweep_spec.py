"""bie_mpi.app.sweep in process: how a task's case resolves, a worker's task ids and its kept static rows."""
import pytest
import yaml

from bie_mpi.app.sweep.spec import task_case
from mpi_util import REPO_ROOT

PENNY = REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"


def test_no_contact_curve_on_friction_factorisations_resolves_auto_as_contact():
    """In a sweep with friction values the no-contact curve is solved on the friction task's mesh and
    factorisation of H_1: `auto` then means one mesh (as with contact), so that its recorded case is
    what was solved and merge finds one solver setting; a no-contact-only sweep gets the mesh of its
    wavelength (the default family at k2a = 3: n_front 48, one ring, against the contact band's split 64),
    and the friction runs' contact keys choose the shared mesh."""
    base = yaml.safe_load((REPO_ROOT / "cases" / "penny.yaml").read_text())
    base["load"]["k2a"] = 3.0
    contact = {"normal_pressure": 1.0}                      # the spec's contact: keys
    shared = task_case(base, {}, None, [None, 0.3], contact)
    alone = task_case(base, {}, None, [None], contact)
    with_friction = task_case(base, {}, 0.3, [None, 0.3], contact)
    assert shared["mesh"]["n_front"] == 64 and alone["mesh"]["n_front"] == 48
    assert shared["mesh"]["band_rings"] == 2 and alone["mesh"]["band_rings"] == 1
    fewer = task_case(base, {}, None, [None, 0.3], {**contact, "harmonics": 4})     # k <= 7: k = 7 fits on 56
    assert fewer["mesh"]["n_front"] == 56
    assert shared["contact"] is None and with_friction["contact"]["friction"] == 0.3
    # one solver setting: the two resolved cases differ in their contact section only
    core = [{k: v for k, v in c.items() if k != "contact"} for c in (shared, with_friction)]
    assert core[0] == core[1]


def test_static_rows_are_kept_per_mesh():
    """A worker's StaticRows (app.sweep.tasks): the same dict while the mesh stays (k2a and friction may
    change), a fresh one when the mesh, crack, material or solver section changes."""
    from bie_mpi.app.sweep.tasks import StaticRows
    from bie_mpi.config import build_case
    static = StaticRows()
    rows = static.for_case(build_case(1.0, 1.0, 0.3))
    rows["x"] = 1
    assert static.for_case(build_case(1.0, 3.0, 0.02)) is rows
    other = static.for_case(build_case(0.5, 1.0, 0.3))
    assert other is not rows and other == {}
    assert static.for_case(build_case(0.5, 1.0, 0.3, mesh={"n_front": 64})) is not other


def test_task_ids_of_a_worker():
    from bie_mpi.app.sweep.cli import task_ids
    from bie_mpi.app.sweep.spec import SweepError
    assert task_ids("0-2,5", 6) == [0, 1, 2, 5] and task_ids("3", 4) == [3]
    for text, msg in (("6", "task 6: must be in 0..5"), ("x", "must be ids and ranges"), ("2-1", "must be in 0..5")):
        with pytest.raises(SweepError, match=msg):
            task_ids(text, 6)


def test_worker_ids_as_ranges_round_trip():
    from bie_mpi.app.sweep.cli import task_ids
    from bie_mpi.app.sweep.runner import id_ranges
    for ids in ([0], [0, 1, 2, 5], [3, 5, 7], list(range(122)), [0, 2, 3, 4, 9, 10]):
        assert task_ids(id_ranges(ids), 200) == ids
    assert id_ranges([0, 1, 2, 5, 7, 8]) == "0-2,5,7-8"
