"""The solve drivers: one case from the resolved case dict to the HDF5 file.

No contact (seed curve 1): one harmonic; the operator at ω = k2a·c2/a is assembled once (rows
split over the ranks), factorised once and solved for the uniform shear load.
Contact (seed §4): the faces pressed by q_n interact by Coulomb friction; odd harmonics
k = 1, 3, … are each factorised once (solvers.harmonics) and rank 0 runs the projection loop
(solvers.friction).
"""
import time

import numpy as np
from petsc4py import PETSc

from ..runtime.logs import LOGGER
from ..runtime.petsc_log import event
from ..results.groups import contact_groups, no_contact_groups
from ..solvers import dense, friction
from ..solvers.harmonics import factor_checked
from .estimate import estimate, recorded
from .setting import Setting


def log(comm, msg):
    """A progress line on rank 0 (the `bie_mpi` logger, runtime.logs)."""
    if comm.rank == 0:
        LOGGER.info(msg)


def free_solve(st, comm):
    """Δu (N, 2) of the faces free of each other on st's mesh, and the timing of its phases."""
    op = st.operator()
    t0 = time.perf_counter()
    with event("BIE_Assembly"):
        system = dense.DenseSystem(comm, st.n, 2, op.block, real_problem=(st.k2a == 0))
    comm.Barrier()
    t1 = time.perf_counter()
    log(comm, f"assembled {system.n}x{system.n} in {t1 - t0:.2f} s")
    with event("BIE_Factor"):
        cond = factor_checked(system, 1, comm)
    comm.Barrier()
    t2 = time.perf_counter()
    log(comm, f"factorised in {t2 - t1:.2f} s (1-norm condition estimate {cond:.3g})")
    with event("BIE_Solve"):
        du = system.solve_checked(op.load(1.0))[0].reshape(-1, 2)
    t3 = time.perf_counter()
    system.destroy()
    return du, {"assembly": t1 - t0, "factorisation": t2 - t1, "lu": system.lu_seconds,
                "lu_gflops": dense.lu_flops(system.n) / system.lu_seconds / 1e9,
                "solve": t3 - t2}


def no_contact(st, comm):
    """(result groups on rank 0, timing): the faces free of each other."""
    du, timing = free_solve(st, comm)
    with event("BIE_SIFs"):
        groups = no_contact_groups(st, du)
    return groups, timing


def contact(st, comm):
    """(result groups on rank 0 / None elsewhere, timing): the friction case."""
    c = st.case["contact"]
    g = st.g
    log(comm, f"contact: g = k_tau q_n / tau = {g:.6g}, {c['harmonics']} odd harmonics "
              f"(k <= {2 * c['harmonics'] - 1}), step {c['step']:g}, Anderson memory {c['anderson']}")
    t0 = time.perf_counter()
    grid, hset = st.contact_set(comm, log=LOGGER.info)
    t1 = time.perf_counter()
    log(comm, f"projection loop on {grid.nt} time samples per period")
    with event("BIE_FrictionLoop"):
        state = friction.solve(hset, grid, st.n, g, c, comm, lambda m: log(comm, m))
    t2 = time.perf_counter()
    timing = {"assembly": hset.timing["assembly"], "factorisation": hset.timing["factorisation"],
              "setup": t1 - t0, "solve": t2 - t1, "iteration": (t2 - t1) / max(1, state["iterations"] if state else 1)}
    groups = None
    if comm.rank == 0:
        with event("BIE_SIFs"):
            groups = contact_groups(st, grid, state, g)
    if c["error_estimate"] == "refine":
        log(comm, "error estimate: refining each knob (app.estimate)")
        errors = estimate(st, grid, hset, [g], [recorded(groups["sif"][1]) if comm.rank == 0 else None], comm,
                          lambda m: log(comm, m))
        timing["error_estimate"] = time.perf_counter() - t2
        if errors:
            groups["sif"][1].update(errors[0])
            e = errors[0]
            log(comm, f"estimated error: K_II/K_st(β=0) ± {e['KII_max_over_static_beta0_error']:.2e}, "
                      f"K_III/K_st(β=90°) ± {e['KIII_max_over_static_beta90_error']:.2e} (harmonics "
                      f"{e['KII_max_over_static_beta0_error_harmonics']:.1e}/{e['KIII_max_over_static_beta90_error_harmonics']:.1e}, "
                      f"mesh and closure {e['KII_max_over_static_beta0_error_mesh_closure']:.1e}/"
                      f"{e['KIII_max_over_static_beta90_error_mesh_closure']:.1e}, loop "
                      f"{e['KII_max_over_static_beta0_error_loop']:.1e}/{e['KIII_max_over_static_beta90_error_loop']:.1e})")
    else:
        hset.destroy()
    if comm.rank != 0:
        return None, timing
    energy = groups["energy"][1]
    log(comm, f"friction loop: {state['iterations']} iterations, residual {state['history'][-1]:.3e}, "
              f"{'converged' if state['converged'] else 'NOT converged'}; energy in {energy['work_in']:.6g} = "
              f"dissipated {energy['dissipation']:.6g} + radiated {energy['radiated']:.6g} "
              f"+ numerical {energy['numerical']:.3g}")
    return groups, timing


def solve_case(case, comm):
    """Solve one case on `comm`; return the result groups on rank 0 (None elsewhere)."""
    t_start = time.perf_counter()
    st = Setting(case)
    log(comm, f"{st.mesh.n} elements ({st.sv['symmetry']}, {case['mesh']['element']}), {2 * st.n} complex unknowns "
              f"per harmonic, "
              f"k2a = {st.k2a:g}, {comm.size} rank(s), PETSc scalar {np.dtype(PETSc.ScalarType).name}")
    driver = no_contact if case["contact"] is None else contact
    groups, timing = driver(st, comm)
    timing["total"] = time.perf_counter() - t_start
    if comm.rank != 0:
        return None
    groups["timing"] = ({}, timing)
    a = groups["sif"][1]
    log(comm, f"K_II/K_st(β=0) = {a['KII_max_over_static_beta0']:.6f}, "
              f"K_III/K_st(β=90°) = {a['KIII_max_over_static_beta90']:.6f}; total {timing['total']:.2f} s")
    return groups
