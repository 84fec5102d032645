"""Shared pytest set-up: make tests/ importable (for mpi_util) regardless of rootdir/import mode."""

import os
import sys

_TESTS_DIR = os.path.dirname(os.path.abspath(__file__))
if _TESTS_DIR not in sys.path:
    sys.path.insert(0, _TESTS_DIR)
