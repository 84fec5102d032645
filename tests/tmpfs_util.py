"""A tiny tmpfs for the full-disk tests (tests/unit/results, tests/integration): `mount -t tmpfs -o
size=64k` where the test may mount (root here); the calling test is skipped cleanly where it may not,
and the mount is always undone."""
import contextlib
import os
import subprocess

import pytest

# Small enough that any result file of the solver fills it; a kernel tmpfs rounds up to whole pages.
SIZE = "64k"


@contextlib.contextmanager
def tiny_tmpfs(folder, size=SIZE):
    """Mount a tmpfs of `size` on `folder` (made if missing) for the block; pytest.skip if not permitted."""
    folder = str(folder)
    os.makedirs(folder, exist_ok=True)
    try:
        res = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", folder],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"cannot mount a tmpfs: {exc}")
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.strip() or res.returncode}")
    try:
        yield folder
    finally:
        if subprocess.run(["umount", folder], capture_output=True, timeout=30).returncode != 0:
            subprocess.run(["umount", "-l", folder], capture_output=True, timeout=30)

