"""The dry-run estimate of one sweep task: memory from the one memory model (app.memory), time from
measured rates (docs/performance.md, "Sweep estimate")."""
from ... import config
from ...bem import mesh as meshmod
from .. import memory

# Assembly time per (elements)² and harmonic on 2 ranks [s], and projection-loop time per
# (1000 unknowns)² and harmonic per friction value [s]: docs/performance.md, "Sweep estimate".
ASSEMBLY_S = 2.0e-6
LOOP_S = 0.2
RANKS = 2


def estimate(case, frictions):
    """(peak bytes per rank, seconds, elements) of a task on RANKS ranks of a complex build; `case` is
    the task's case at its first friction value (as spec.task_case resolves it). With
    mesh.richardson_n_front (no contact) the coarse mesh's assembly time is added, not its memory: it
    is solved after the main mesh's system is freed (app.drivers.no_contact)."""
    mesh = meshmod.build(case)
    n = mesh.n
    mem = memory.estimate(case, mesh, RANKS, complex_build=True, free_system=None in frictions)["per_rank"]
    harmonics = max([1] + [case["contact"]["harmonics"] if f is not None else 1 for f in frictions])
    loops = sum(1 for f in frictions if f is not None)
    seconds = harmonics * ASSEMBLY_S * n * n + loops * LOOP_S * (2 * n / 1000.0) ** 2 * harmonics
    coarse = config.coarse_case(case)
    if coarse is not None:
        seconds += ASSEMBLY_S * meshmod.build(coarse).n ** 2
    return mem, seconds, n
