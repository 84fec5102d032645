"""Bad input under mpirun (issue 6): every case in reliability_runs.bad_cases exits 2 with one error line
naming the key, before any numerics, and leaves no file (docs/reliability.md's first table)."""
import concurrent.futures

import pytest

from mpi_util import has_mpirun
from reliability_runs import bad_cases, check_bad, run_bad


@pytest.mark.parametrize("_", [0], ids=["all"])
@pytest.mark.mpi
@pytest.mark.skipif(not has_mpirun(), reason="mpirun not found")
def test_bad_cases_under_mpirun(tmp_path, _):
    """33 bad inputs under mpirun -n 2, four at a time: status 2, one error line naming the key, no file."""
    cases = {}
    for name in bad_cases(tmp_path):  # each in its own folder so no case sees another's output
        folder = tmp_path / f"c{len(cases):02d}"
        folder.mkdir()
        cases[name] = (folder, *bad_cases(folder)[name])
    assert len(cases) >= 20
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        futures = {name: pool.submit(run_bad, folder, name, argv) for name, (folder, argv, _f, _w) in cases.items()}
        results = {name: f.result() for name, f in futures.items()}
    existing = cases["output exists"][0] / "existing.h5"
    assert existing.read_bytes() == b"old result"
    failures = []
    for name, (folder, argv, fragment, _w) in cases.items():
        try:
            check_bad(folder, name, fragment, results[name][0])
        except AssertionError as exc:
            failures.append(str(exc))
    assert not failures, "\n".join(failures)
