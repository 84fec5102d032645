"""The error of a friction result by refining each knob (contact.error_estimate: refine).

For R = max over the period |K|/K_st at β = 0 (K_II) and β = 90° (K_III):
  harmonics: the loop again with K/2 odd harmonics on the same assembled rows (solvers.harmonics
      reuse; only the LU is redone, the shifts γλ_k depend on the time step 2π/(4K)):
          e_K = |R(K) − R(K/2)| / (2^HARMONIC_RATE − 1),
      the backward difference's dynamic error falls about 4× per doubling of K (docs/performance.md,
      "Slip rate"; penny k2a = 1 and 3, g = 0.3, n_front 72: K = 8 → 16 moved R by 0.7–1.6 %,
      16 → 32 by ≤ 0.1 %), so HARMONIC_RATE = 2;
  mesh and closure: the same loop on a mesh with n_front × MESH_FACTOR (rounded up to a multiple of 4; its own harmonics assembled
      by the same min_ppw, so more of them): e_h = |R(n_front·4/3) − R(n_front)|. The two knobs are one
      here because the closure threshold is a number of elements per wavelength: a finer mesh
      assembles harmonics the coarse one closes, and closing a harmonic moves R by up to several %
      (benchmarks/closure_error.py), far more than the elements' own error (≤ 0.1 % without contact).
      No rate is assumed for this knob (the closure does not converge smoothly): the whole step is
      taken as the error of the coarser mesh.
The estimate is e_K + e_h; the refined mesh's own R is written too, and whether both refined loops
converged (error_loops_converged: an estimate from a stopped loop is no estimate). Cost: one more loop per friction
value and one more set of harmonics on the finer mesh (≈ 2–4× the run).
"""
import copy
import math

import numpy as np

from ..solvers import friction
from ..solvers.friction import odd_orders
from ..solvers.harmonics import HarmonicSet

HARMONIC_RATE = 2.0
MESH_FACTOR = 4.0 / 3.0
NAMES = ("KII_max_over_static_beta0", "KIII_max_over_static_beta90")


def peak(st, grid, state):
    """(R at β = 0, R at 90°) of one loop's state (rank 0)."""
    return np.array(st.peak_at_front(grid, st.sif(state["du_hat"])))


def _loops(st, grid, hset, strengths, comm):
    """(R, converged) of every friction strength on one set of harmonics (rank 0; None elsewhere)."""
    c = st.case["contact"]
    out = []
    for g in strengths:
        state = friction.solve(hset, grid, st.n, g, c, comm, lambda m: None)
        out.append((peak(st, grid, state), bool(state["converged"])) if comm.rank == 0 else None)
    return out


def refined_n_front(n_front, factor=MESH_FACTOR):
    """n_front × factor, rounded up to the multiple of 4 a quarter mesh needs (config.schema)."""
    return 4 * int(math.ceil(n_front * factor / 4 - 1e-9))


def refined_case(case):
    """The case with n_front × MESH_FACTOR (the resolved one: auto already replaced)."""
    fine = copy.deepcopy(case)
    fine["mesh"]["n_front"] = refined_n_front(case["mesh"]["n_front"])
    return fine


def estimate(st, grid, hset, strengths, results, comm, log=None):
    """Error attributes {name: value} per friction strength (rank 0; [] elsewhere), from R of the run
    (results[i] on rank 0, for strengths[i]) and the refined knobs. hset, the run's harmonics, is
    destroyed here once the K/2 set has taken its rows, before the finer mesh is assembled."""
    from .setting import Setting            # the Setting of the refined mesh (app layer)
    c = st.case["contact"]
    half = max(1, c["harmonics"] // 2)
    grid_h = friction.TimeGrid(odd_orders(half))
    hset_h = HarmonicSet(comm, st.operator, st.n, grid_h.orders, c["step"] * grid_h.rate, c["min_ppw"], reuse=hset)
    assembled = len(hset.resolved)
    hset.destroy()
    r_half = _loops(st, grid_h, hset_h, strengths, comm)
    hset_h.destroy()
    fine = Setting(refined_case(st.case))
    if log:
        log(f"error estimate: {half} harmonics on the same rows done; mesh n_front {fine.case['mesh']['n_front']} "
            f"({fine.n} points)")
    grid_f, hset_f = fine.contact_set(comm)
    r_fine = _loops(fine, grid_f, hset_f, strengths, comm)
    assembled = (assembled, len(hset_f.resolved))
    hset_f.destroy()
    if comm.rank != 0:
        return []
    out = []
    for r, (rh, ok_h), (rf, ok_f) in zip(results, r_half, r_fine):
        e_k = np.abs(r - rh) / (2.0 ** HARMONIC_RATE - 1.0)
        e_h = np.abs(rf - r)
        attrs = {"error_method": f"refine: {half} harmonics on the same rows (rate {HARMONIC_RATE:g}); "
                                 f"n_front {fine.case['mesh']['n_front']} with its own closure threshold",
                 "error_assembled_harmonics": np.array(assembled), "error_loops_converged": ok_h and ok_f}
        for i, name in enumerate(NAMES):
            attrs.update({f"{name}_error": float(e_k[i] + e_h[i]), f"{name}_error_harmonics": float(e_k[i]),
                          f"{name}_error_mesh_closure": float(e_h[i]), f"{name}_refined_mesh": float(rf[i]),
                          f"{name}_half_harmonics": float(rh[i])})
        out.append(attrs)
    return out
