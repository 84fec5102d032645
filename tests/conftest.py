"""Shared pytest set-up: make tests/ importable (for mpi_util) regardless of rootdir/import mode,
and so the helper modules that sit beside the tests using them (tests/unit/config/raw_case.py,
tests/integration/sweep_runs.py, ...): every folder under tests/ holding a .py file that is neither a
test module nor a conftest goes on sys.path too. Basenames are unique over tests/ (no __init__.py:
tests/unit/test_layout.py checks it), so no folder can shadow another's module.
"""

import os
import sys

_TESTS_DIR = os.path.dirname(os.path.abspath(__file__))


def _helper_folders(root):
    for folder, subs, files in os.walk(root):
        subs[:] = sorted(s for s in subs if s != "__pycache__")
        if folder == root or any(f.endswith(".py") and not f.startswith(("test_", "conftest")) for f in files):
            yield folder


for _folder in _helper_folders(_TESTS_DIR):
    if _folder not in sys.path:
        sys.path.insert(0, _folder)
