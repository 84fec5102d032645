"""A sweep with contact.error_estimate: refine: its task files and merged curves carry the estimated
errors of the friction curves (none for the no-contact curve), and plot_sweep draws them."""
import h5py
import numpy as np

from mpi_util import REPO_ROOT, python_executable, run_command
from sweep_runs import SWEEP_TIMEOUT, TINY, needs_complex, ok, run_sweep, sweep_env, task_files, write_spec

pytestmark = needs_complex

SPEC = dict(TINY, vary={**TINY["vary"], "crack.b": [1.0], "load.k2a": [1.0], "mesh.n_front": [64]},
            friction=[None, 0.3], contact={"normal_pressure": 1.0, "error_estimate": "refine"})


def test_merged_curves_carry_the_estimated_errors(tmp_path):
    spec = write_spec(tmp_path, SPEC)
    ok(run_sweep("run", spec, "--jobs", "1", "--ranks", "1", timeout=SWEEP_TIMEOUT))
    (task,) = task_files(tmp_path)
    with h5py.File(task, "r") as f:
        a = dict(f["k_tau=0.3/sif"].attrs)
        assert a["KII_max_over_static_beta0_error"] > 0 and a["error_loops_converged"]
        assert "KII_max_over_static_beta0_error" not in f["no_contact/sif"].attrs
    ok(run_sweep("merge", spec, tmp_path / "merged.h5"))
    with h5py.File(tmp_path / "merged.h5", "r") as f:
        c = f["curves/a_over_b=1/k_tau=0.3"]
        assert np.all(c["KIII_over_static_beta90_error"][()] > 0)
        assert np.isclose(c["KIII_over_static_beta90_error"][0], a["KIII_max_over_static_beta90_error"])
        assert "KIII_over_static_beta90_error" not in f["curves/a_over_b=1/no_contact"]
    out = tmp_path / "fig"
    ok(run_command([python_executable(), str(REPO_ROOT / "postprocess" / "plot_sweep.py"), str(tmp_path / "merged.h5"),
                    "--out", str(out)], env=sweep_env(), timeout=120))
    assert list(tmp_path.glob("fig*"))
