"""The dry-run estimate of one sweep task: memory from the one memory model (app.memory), time from
a cost model calibrated on measured tasks (docs/performance.md, "Sweep estimate").

Time of a task on R ranks, N elements, K_r resolved harmonics (app.memory.resolved_harmonics: the
others take the impedance closure and cost nothing to set up), dealt to G = min(R, K_r) groups:
    T = START + ceil(K_r / G) · A · N² · G / R            assembly (per harmonic, R/G ranks each)
          + loops · ITERATIONS · (ceil(K_r / G) · S · (2N)² · G / R + C · K · N)   projection loops
with A the assembly rate (A_STATIC at k2a = 0, where every harmonic shares one static block),
S the back-substitution + product rate per unknown², C the per-element work of rank 0 per harmonic
and iteration, and the coarse mesh of a two-mesh no-contact task adding its own assembly.
"""
import math

from ... import config
from ...bem import mesh as meshmod
from .. import memory

# Start-up of one task (interpreter, numpy, MPI, PETSc, mesh, output) [s].
START = 2.0
# Assembly per element² of one dynamic harmonic on one rank, and of the static block [s].
A_DYNAMIC, A_STATIC = 3.7e-6, 1.2e-6
# Back-substitution and product per (unknown)² and harmonic, one rank [s]; rank 0's per-element work
# per harmonic and iteration (FFTs in time, projection) [s].
S_SOLVE, C_ELEMENT = 1.7e-9, 2.0e-7
# Projection iterations per friction value (typical of the seed's settings).
ITERATIONS = 120
RANKS = 2


def task_seconds_of(case, frictions, ranks=RANKS, mesh=None):
    """Seconds of one task whose case at its first friction value is `case` (the cost model above)."""
    mesh = mesh or meshmod.build(case)
    n = mesh.n
    contact = case["contact"] is not None
    k_res = memory.resolved_harmonics(case, mesh)
    groups = max(1, min(ranks, k_res))
    per_group = math.ceil(k_res / groups) if k_res else 0
    share = groups / ranks                                     # 1 / ranks per group
    a = A_STATIC if case["load"]["k2a"] == 0 else A_DYNAMIC
    seconds = START + (min(per_group, 1) if case["load"]["k2a"] == 0 else per_group) * a * n * n * share
    if contact:
        loops = sum(1 for f in frictions if f is not None)
        harmonics = case["contact"]["harmonics"]
        per_iteration = per_group * S_SOLVE * (2 * n) ** 2 * share + C_ELEMENT * harmonics * n
        seconds += loops * ITERATIONS * per_iteration
    coarse = config.coarse_case(case)
    if coarse is not None:
        seconds += a * meshmod.build(coarse).n ** 2 / ranks
    return seconds


def task_seconds(spec, base, params, ranks=RANKS):
    """task_seconds_of for the task with varied values `params` of a spec."""
    from .spec import FRICTION_KEY, spec_case
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    return task_seconds_of(spec_case(spec, base, params, first), spec[FRICTION_KEY], ranks)


def estimate(case, frictions, ranks=RANKS):
    """(peak bytes per rank, seconds, elements) of a task on `ranks` ranks of a complex build; `case` is
    the task's case at its first friction value (as spec.spec_case resolves it)."""
    mesh = meshmod.build(case)
    mem = memory.estimate(case, mesh, ranks, complex_build=True, free_system=None in frictions)["per_rank"]
    return mem, task_seconds_of(case, frictions, ranks, mesh), mesh.n
