"""One case from the resolved case dict to the HDF5 file (no contact: one harmonic, seed curve 1).

The operator at ω = k2a·c2/a is assembled once (rows split over the ranks), factorised once, and
solved for the uniform shear load; SIFs follow from Δu near the front. Internally μ = 1, a = 1,
τ = 1; results are scaled back to SI units on output (Δu by τa/μ, K by τ√a).
"""
import time

import numpy as np
from petsc4py import PETSc

from . import __version__, assembly, case as casemod, mesh as meshmod, output
from .material import Material
from .operator import Operator
from .sif import FrontStations, even_extrapolate, static_sif

# |K_static| below this fraction of its maximum counts as zero (ratio reported as NaN).
STATIC_ZERO = 1e-9


def log(comm, msg):
    if comm.rank == 0:
        print(f"bie_mpi: {msg}", flush=True)


def solve_case(case, comm):
    """Solve one no-contact case on `comm`; return the result groups (on every rank)."""
    t_start = time.perf_counter()
    mat = Material.from_case(case["material"])
    a, b = case["crack"]["a"], case["crack"]["b"]
    k2a, tau = case["load"]["k2a"], case["load"]["tau"]
    sv = case["solver"]
    mesh = meshmod.build(case)
    op = Operator(mesh, k2a, mat.nu, kernel=sv["kernel"], near_factor=sv["near_factor"])
    log(comm, f"{mesh.n} elements ({sv['symmetry']}), {2 * mesh.n} complex unknowns, k2a = {k2a:g}, "
              f"{comm.size} rank(s), PETSc scalar {np.dtype(PETSc.ScalarType).name}")
    t0 = time.perf_counter()
    system = assembly.DenseSystem(comm, mesh.n, 2, op.block, real_problem=(k2a == 0))
    comm.Barrier()
    t1 = time.perf_counter()
    log(comm, f"assembled {system.n}x{system.n} in {t1 - t0:.2f} s")
    system.factor()
    comm.Barrier()
    t2 = time.perf_counter()
    log(comm, f"factorised in {t2 - t1:.2f} s")
    du = system.solve(op.load(1.0)).reshape(-1, 2)
    t3 = time.perf_counter()
    system.destroy()

    stations = FrontStations(mesh, sv["sif_rows"])
    k_ii, k_iii = stations.sif(du, mat.nu, sv["sif_method"])
    st_ii, st_iii = static_sif(stations.beta, b / a, mat.nu)
    order = np.argsort(stations.beta)
    beta, k_ii, k_iii, st_ii, st_iii = (v[order] for v in (stations.beta, k_ii, k_iii, st_ii, st_iii))
    r_ii = _ratio(k_ii, st_ii)
    r_iii = _ratio(k_iii, st_iii)
    first = beta < np.pi / 2
    sif_attrs = {
        "KII_max_over_static_beta0": even_extrapolate(beta[first], r_ii[first], 0.0),
        "KIII_max_over_static_beta90": even_extrapolate(beta[first], r_iii[first], np.pi / 2),
        "method": sv["sif_method"],
        "rows": sv["sif_rows"],
    }
    root_a = np.sqrt(a)
    groups = {
        "mesh": ({"centroids": mesh.centroids * a, "areas": mesh.areas * a * a}, {"quarter": mesh.quarter}),
        "solution": ({"du": du * tau * a / mat.mu}, {"omega": k2a * mat.c2 / a, "k2a": k2a}),
        "sif": ({"beta_deg": np.degrees(beta), "KII": k_ii * tau * root_a, "KIII": k_iii * tau * root_a,
                 "KII_static": st_ii * tau * root_a, "KIII_static": st_iii * tau * root_a,
                 "KII_over_static": r_ii, "KIII_over_static": r_iii}, sif_attrs),
    }
    t_end = time.perf_counter()
    timing = {"assembly": t1 - t0, "factorisation": t2 - t1, "solve": t3 - t2, "total": t_end - t_start}
    groups["timing"] = ({}, timing)
    log(comm, f"K_II/K_st(β=0) = {sif_attrs['KII_max_over_static_beta0']:.6f}, "
              f"K_III/K_st(β=90°) = {sif_attrs['KIII_max_over_static_beta90']:.6f}; total {timing['total']:.2f} s")
    return groups


def _ratio(k, static):
    """max over the period |Re(K e^{iωt})| / |K_static| = |K|/|K_static|; NaN where K_static = 0."""
    s = np.abs(static)
    out = np.full(k.shape, np.nan)
    ok = s > STATIC_ZERO * max(s.max(), 1e-300)
    out[ok] = np.abs(k[ok]) / s[ok]
    return out


def run(case, comm):
    """Solve and write the output file on rank 0."""
    groups = solve_case(case, comm)
    if comm.rank == 0:
        attrs = {"bie_mpi_version": __version__, "case": casemod.dump(case),
                 "petsc_version": "%d.%d.%d" % PETSc.Sys.getVersion(),
                 "scalar_type": np.dtype(PETSc.ScalarType).name, "mpi_size": comm.size}
        output.write(case["output"]["path"], attrs, groups)
        log(comm, f"wrote {case['output']['path']}")
    comm.Barrier()
    return groups
