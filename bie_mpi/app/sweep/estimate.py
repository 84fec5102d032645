"""The dry-run estimate of one sweep task: memory from the one memory model (app.memory), time from
a cost model calibrated on measured tasks (docs/performance.md, "Sweep estimate").

Time of a task on R ranks, N elements, K_r resolved harmonics (app.memory.resolved_harmonics: the
others take the impedance closure and cost nothing to set up), dealt to G = min(R, K_r) groups:
    T = START + ceil(K_r / G) · A · N² · G / R            assembly (per harmonic, R/G ranks each)
          + loops · ITERATIONS · (ceil(K_r / G) · S · (2N)² · G / R + C · K · N)   projection loops
with A the assembly rate (A_STATIC at k2a = 0, where every harmonic shares one static block),
S the back-substitution + product rate per unknown², and C the per-element work of rank 0 per
harmonic and iteration. The fitted A holds the LU of these sizes; a lifted harmonic (contact.lift, 2 n_F unknowns
on its finer mesh: app.memory.lifted_unknowns) adds its assembly A · n_F², its LU (8/3)(2 n_F)³ / LU_FLOPS and its
back-substitutions S · (2 n_F)² per iteration, on its group's R/G ranks.
"""
import math

from ... import config
from ...bem import mesh as meshmod
from ...bem.basis import points_per_element
from .. import memory

# The rates, fitted (non-negative least squares) to measured tasks of jobs/seed_figs.yaml by
# benchmarks/sweep_estimate.py --fit (docs/performance.md, "Sweep estimate"):
# start-up of one task run alone (interpreter, numpy, numba, MPI, PETSc, mesh, the static rows,
# output) [s]: a sweep worker pays it once for all its tasks (app.sweep.runner);
START = 2.54
# assembly per element² of one dynamic harmonic on one rank, and of the static block [s] (the static
# block is shared by every harmonic at k2a = 0 and cheap beside its loops: fitted 0, kept at the
# static kernel's share of the dynamic rate measured by the bench, 1/3);
A_DYNAMIC, A_STATIC = 9.3e-7, 3.1e-7
# back-substitution and product per (unknown)² and harmonic per iteration, one rank [s]; rank 0's
# per-element work per harmonic and iteration (fitted 0: below the solves at these sizes) [s].
S_SOLVE, C_ELEMENT = 2.03e-9, 0.0
# Projection iterations per friction value (the fitted rates absorb the actual mean).
ITERATIONS = 120
RANKS = 2
# The LU of a lifted harmonic [flop/s]: 0.37 s for 1236 complex unknowns on one core of the development machine
# (13.6 GF/s, its peak; docs/performance.md, "The seed sweep"), 9.2 s for 4500 (benchmarks/lifted_order.py).
LU_FLOPS = 13.0e9


def cost_terms(case, frictions, ranks=RANKS, mesh=None):
    """The terms of the cost model (module docstring), each to be multiplied by its rate:
    {start, assembly_dynamic, assembly_static [element²], solve [unknown²], element [element·harmonic]},
    the last two summed over projection iterations as ITERATIONS per friction loop."""
    mesh = mesh or meshmod.build(case)
    n = mesh.n * points_per_element(case["mesh"]["element"])   # unknown points
    k_res = memory.resolved_harmonics(case, mesh)
    groups = max(1, min(ranks, k_res))
    per_group = math.ceil(k_res / groups) if k_res else 0
    share = groups / ranks                                     # 1 / ranks per group
    static = case["load"]["k2a"] == 0
    assembled = (min(per_group, 1) if static else per_group) * n * n * share
    loops = sum(1 for f in frictions if f is not None) if case["contact"] is not None else 0
    harmonics = case["contact"]["harmonics"] if loops else 0
    n_lift, n_fine = memory.lifted_unknowns(case)
    return {"start": 1.0, "assembly_dynamic": 0.0 if static else assembled + n_lift * (n_fine / 2) ** 2 * share,
            "assembly_static": assembled if static else 0.0,
            "solve": loops * ITERATIONS * (per_group * (2 * n) ** 2 + n_lift * n_fine ** 2) * share,
            "element": loops * ITERATIONS * harmonics * n, "lu": n_lift * 8.0 / 3.0 * float(n_fine) ** 3 * share}


# Rates of the terms [s per unit]; RATES[k] · cost_terms()[k] summed is the task's time.
RATES = {"start": START, "assembly_dynamic": A_DYNAMIC, "assembly_static": A_STATIC, "solve": S_SOLVE,
         "element": C_ELEMENT, "lu": 1.0 / LU_FLOPS}


def task_seconds_of(case, frictions, ranks=RANKS, mesh=None):
    """Seconds of one task whose case at its first friction value is `case` (the cost model above);
    with contact.error_estimate: refine (app.estimate) plus the refined mesh's assembly and loops (twice: its own
    closure and the run's) and the loops on 2K harmonics with the assembly of the harmonics the run does not hold."""
    terms = cost_terms(case, frictions, ranks, mesh)
    seconds = sum(RATES[k] * v for k, v in terms.items())
    contact = [f for f in frictions if f is not None]
    if case["contact"] is not None and contact and case["contact"]["error_estimate"] == "refine":
        fine = cost_terms(config.refined_case(case), contact, ranks)
        seconds += sum(RATES[k] * v for k, v in fine.items() if k != "start")
        # the loops on the refined mesh once more with the run's closure (no assembly; fewer harmonics solved:
        # counted as many, an upper bound)
        seconds += RATES["solve"] * fine["solve"] + RATES["element"] * fine["element"]
        double = cost_terms(config.doubled_harmonics(case), contact, ranks, mesh)
        seconds += RATES["solve"] * double["solve"] + RATES["element"] * double["element"]
        seconds += sum(RATES[k] * max(0.0, double[k] - terms[k]) for k in ("assembly_dynamic", "assembly_static"))
        seconds += RATES["lu"] * double["lu"]         # the lifted harmonics factorised anew with 2K's shifts
    return seconds


def task_seconds(spec, base, params, ranks=RANKS, meshes=None):
    """task_seconds_of for the task with varied values `params` of a spec; meshes: a dict that keeps the
    meshes from task to task (spec.mesh_of: a sweep along k2a has a few; building one per task took 4 s for
    the seed sweep's 122 before its workers started)."""
    from .spec import FRICTION_KEY, mesh_of, spec_case
    first = next((f for f in spec[FRICTION_KEY] if f is not None), None)
    case = spec_case(spec, base, params, first)
    return task_seconds_of(case, spec[FRICTION_KEY], ranks, mesh_of(case, {} if meshes is None else meshes))


def estimate(case, frictions, ranks=RANKS):
    """(peak bytes per rank, seconds, elements) of a task on `ranks` ranks of a complex build; `case` is
    the task's case at its first friction value (as spec.spec_case resolves it)."""
    mesh = meshmod.build(case)
    mem = memory.estimate(case, mesh, ranks, complex_build=True, free_system=None in frictions)["per_rank"]
    return mem, task_seconds_of(case, frictions, ranks, mesh), mesh.n
