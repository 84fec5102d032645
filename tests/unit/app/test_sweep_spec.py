"""bie_mpi.app.sweep.spec in process: how a task's case resolves."""
import yaml

from bie_mpi.app.sweep.spec import task_case
from mpi_util import REPO_ROOT

PENNY = REPO_ROOT / "tests" / "cases" / "penny_constant.yaml"


def test_no_contact_curve_on_friction_factorisations_resolves_auto_as_contact():
    """In a sweep with friction values the no-contact curve is solved on the friction task's mesh and
    factorisation of H_1: `auto` then means one mesh (as with contact), so that its recorded case is
    what was solved and merge finds one solver setting; a no-contact-only sweep gets the two meshes."""
    base = yaml.safe_load(PENNY.read_text())
    contact = {"normal_pressure": 1.0}                      # the spec's contact: keys
    shared = task_case(base, {}, None, [None, 0.3], contact)
    alone = task_case(base, {}, None, [None], contact)
    with_friction = task_case(base, {}, 0.3, [None, 0.3], contact)
    assert (shared["mesh"]["richardson_n_front"], shared["solver"]["sif_rows"]) == (0, 4)
    assert (alone["mesh"]["richardson_n_front"], alone["solver"]["sif_rows"]) == (176, 2)
    assert shared["contact"] is None and with_friction["contact"]["friction"] == 0.3
    # one solver setting: the two resolved cases differ in their contact section only
    core = [{k: v for k, v in c.items() if k != "contact"} for c in (shared, with_friction)]
    assert core[0] == core[1]
