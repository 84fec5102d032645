"""The raw cases the validator tests start from (tests/unit/config): the smallest case that validates,
and the one-line CaseError a raw case raises."""
import pytest

from bie_mpi.config import CaseError, validate


def minimal():
    """The smallest raw case that validates: the REQUIRED keys only."""
    return {
        "material": {"E": 200.0e9, "nu": 0.25, "rho": 7800.0},
        "crack": {"a": 1.0, "b": 0.5},
        "load": {"k2a": 1.0},
    }


def err(raw):
    """The message of the CaseError validate(raw) raises; fails unless it is one line."""
    with pytest.raises(CaseError) as info:
        validate(raw)
    msg = str(info.value)
    assert "\n" not in msg, "CaseError messages must be one line"
    return msg
