"""PETSc log events for the phases of a run, so `-log_view` shows where the time goes:
BIE_Assembly (kernel fill of the rows into the PETSc matrix), BIE_Factor (LU and condition
estimate), BIE_Solve (checked back-substitutions), BIE_FrictionLoop, BIE_SIFs (results from Δu).
An event costs nothing measurable when logging is off."""
import contextlib

_EVENTS = {}


@contextlib.contextmanager
def event(name):
    """Time the block as the PETSc log event `name` (created on first use)."""
    from petsc4py import PETSc
    ev = _EVENTS.get(name)
    if ev is None:
        ev = _EVENTS[name] = PETSc.Log.Event(name)
    ev.begin()
    try:
        yield
    finally:
        ev.end()
