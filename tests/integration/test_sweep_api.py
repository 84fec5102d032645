"""bie_mpi.run_sweep: the Python entry point of a sweep runs the tasks, merges and returns the curves,
the same numbers the CLI's merge writes."""
import subprocess

from mpi_util import REPO_ROOT, python_executable
from sweep_runs import SWEEP_TIMEOUT, needs_complex, ok, run_sweep, sweep_env, write_spec

pytestmark = needs_complex

SCRIPT = """
import json, sys
import bie_mpi
curves = bie_mpi.run_sweep(sys.argv[1], jobs=2, ranks=1, out=sys.argv[2])
print(json.dumps({k: {"k2a": list(map(float, v["k2a"])), "KII": list(map(float, v["KII_over_static_beta0"])),
                      "b_over_a": v["b_over_a"], "friction": (v["case"]["contact"] or {}).get("friction")}
                  for k, v in curves.items()}))
"""


def test_run_sweep_returns_the_merged_curves(tmp_path):
    import json
    spec = write_spec(tmp_path)
    res = subprocess.run([python_executable(), "-c", SCRIPT, str(spec), str(tmp_path / "api.h5")], cwd=str(REPO_ROOT),
                         env=sweep_env(), capture_output=True, text=True, timeout=SWEEP_TIMEOUT)
    assert res.returncode == 0, res.stderr
    curves = json.loads(res.stdout.strip().splitlines()[-1])
    assert sorted(curves) == sorted(f"a_over_b={ab}/{lab}" for ab in (1, 2)
                                    for lab in ("no_contact", "k_tau=0.02", "k_tau=0.3"))
    assert curves["a_over_b=2/k_tau=0.3"]["b_over_a"] == 0.5 and curves["a_over_b=2/k_tau=0.3"]["friction"] == 0.3
    assert all(c["k2a"] == [0.0, 1.0] for c in curves.values())
    # the CLI's merge of the same task files gives the same numbers
    ok(run_sweep("merge", spec, tmp_path / "cli.h5"))
    import h5py
    with h5py.File(tmp_path / "cli.h5", "r") as f:
        for name, c in curves.items():
            assert list(f[f"curves/{name}/KII_over_static_beta0"][()]) == c["KII"]
