"""The error of a friction result by refining each knob (contact.error_estimate: refine).

For R = max over the period |K|/K_st at β = 0 (K_II) and β = 90° (K_III), with the error of a knob
at level x taken as |R(x) − R(x')| / (1 − (x/x')^p) (Richardson's bound for a rate p, x' = x refined):
  harmonics: the loop again with 2K odd harmonics, the run's K on their assembled rows (solvers.harmonics
      reuse; only the LU is redone, the shifts γλ_k depend on the time step 2π/(8K)), the new ones assembled
      where the mesh resolves them:
          e_K = HARMONIC_FACTOR · |R(2K) − R(K)|.
      The steps in K follow no power law (observed rates −3 … 7 over 40 points, benchmarks/harmonic_rate.py),
      so no rate is assumed: HARMONIC_FACTOR bounds the measured |R(K) − R(4K)| / |R(K) − R(2K)| ≤ 3.6
      (K = 16, both shapes, kτ 0.02 and 0.3, k2a 0.5–5, benchmarks/results/harmonic_rate.json). The backward
      step |R(K) − R(K/2)| (used before) covered |R(K) − R(4K)| at only 30 of those 40 points, short by up to 9×.
      At K = 64 (contact.harmonics auto from k2a 0.8) it covers 31 of 32 (k2a 1–5, harmonic_rate_64.json); the
      miss is 0.010 % against a bar of 0.004 % where the step happened to be 0.001 %, below the loop's term.
  mesh and closure: the loop on 2K harmonics again, on a mesh with n_front × MESH_FACTOR (rounded up to a
      multiple of 4; its own harmonics assembled by the same min_ppw, so more of them) and contact.closure_from
      about doubled (config.refined_case: 13 → 25, the edge closure by order starting higher), R_f; and on that
      mesh with the run's mesh's closed harmonics held on the closure (HarmonicSet.closing: the same
      factorisations, the extra ones unused; its loop started from the finer mesh's own final z, a nearby fixed
      point: task 10 of the error-bar sweep 61/87 → 45/41 iterations, R within 1.3e-5), R_held. Each step is
      counted, so that they cannot cancel:
          e_h = (|R_held − R(n_front, 2K)| + |R_f − R_held|) / (1 − (3/4)^p),  p = MESH_RATE[mesh.element].
      The elements' step and the closure's had opposite signs where the bar of version 2, |R_f − R(2K)|/(1 − …),
      missed (penny, k2a 6, kτ 0.3, K_II: −0.175 % and +0.195 %, a bar of 0.14 % against +0.33 % on n_front
      × 16/9; benchmarks/mesh_rate.py, benchmarks/results/mesh_rate.json).
      The step is taken at 2K, not K, so that e_K + e_h bound the run refined in both knobs at once
      (|R(fine, 2K) − R| ≤ step_K + step_h): at K the two single steps can both vanish while the joint one
      does not (penny, k2a 5, kτ 0.3 at K = 64: steps 0.0000 and −0.00005, together −0.0004;
      benchmarks/results/error_check_64.json against error_check_cross.json).
      The two knobs are one refinement because the closure threshold is a number of elements per wavelength:
      a finer mesh assembles harmonics the coarse one closes. The rates are the slowest measured:
      piecewise constants converge like h^0.7–1 (README, "Refinement"); for the √-weighted families,
      h³ without contact, but with friction their elements' steps at a held closure shrank by 0.02–0.87 per
      refinement at 18 of 24 results, stayed (0.99–1.04) at 3 and grew (1.74–1.86) at 3 (k2a 3–6,
      mesh_rate.json; pre-asymptotic, the steps ≤ 0.24 %): 1.
  projection loop: it stops at the residual contact.tol, not at the fixed point:
          e_tol = LOOP_FACTOR · tol · |R|.
      Measured over the 488 friction results of the seed sweep (64 harmonics from k2a 0.8): tol 3e-5 against
      1e-6 moved R by at most 2.8 · tol relative, tol 1e-5 by 1.5 · tol (at 16 harmonics 5.3 · tol; 1e-6 against
      1e-8: 0.11 · 1e-6; docs/performance.md, "The seed sweep").
The estimate is e_K + e_h + e_tol; the two refined results (K doubled; then the mesh refined too) are written, and whether both refined loops
converged (error_loops_converged: an estimate from a stopped loop is no estimate). Checked against
runs refined in every knob: benchmarks/error_check.py. Cost: one more loop per friction value on twice the harmonics (those the
mesh resolves assembled), and one more on the finer mesh with its harmonics assembled, also on 2K (≈ 2–4× the run).
"""
import time

import numpy as np

from .. import config
from ..solvers import friction
from ..solvers.friction import odd_orders
from ..solvers.harmonics import HarmonicSet

HARMONIC_FACTOR = 4.0
LOOP_FACTOR = 10.0
MESH_FACTOR = config.REFINE_FACTOR
MESH_RATE = {"constant": 0.7, "sqrt_constant": 1.0, "sqrt_quadratic": 1.0}
NAMES = ("KII_max_over_static_beta0", "KIII_max_over_static_beta90")


def peak(st, grid, state, closed=None):
    """(R at β = 0, R at 90°) of one loop's state (rank 0); closed: its orders on the closure (default: the mesh's)."""
    return np.array(st.peak_at_front(grid, st.sif(state["du_hat"], grid.orders, closed=closed, fine=state.get("du_fine"))))


def recorded(sif_attrs):
    """(R at β = 0, R at 90°) as a run's /sif attributes hold them."""
    return np.array([sif_attrs[name] for name in NAMES])


def _loops(st, grid, hset, strengths, comm, closed=None, log=None, what="", starts=None):
    """(R, converged, final z) of every friction strength on one set of harmonics, the loops in lockstep
    (friction.solve_many from `starts`; rank 0; None elsewhere); closed: the set's orders on the closure
    (default: the mesh's). log: one line with the loops' iterations and seconds, naming them `what`."""
    t0 = time.perf_counter()
    states = friction.solve_many(hset, grid, st.n, strengths, st.case["contact"], comm, lambda m: None, starts)
    if log and comm.rank == 0:
        log(f"error estimate: {what}: iterations {[int(s['iterations']) for s in states]} in "
            f"{time.perf_counter() - t0:.1f} s")
    return [(peak(st, grid, s, closed), bool(s["converged"]), s["z"]) if comm.rank == 0 else None for s in states]


def _held(st, fine, grid, hset, strengths, comm, log=None, starts=None):
    """(R, converged, z) per strength on the finer mesh with the run's mesh's closure (HarmonicSet.closing: the
    harmonics only the finer mesh resolves back on the closure, its factorisations shared), or None when
    the finer mesh assembles no more harmonics than the run's. starts: the finer mesh's own loops' final z
    (the two problems differ only in a few harmonics: the loop starts near its fixed point)."""
    held = st.closed_orders(grid.orders)
    view = hset.closing(held, fine.operator, fine.case["contact"]["step"] * grid.rate)
    if len(view.resolved) == len(hset.resolved):
        return None
    return _loops(fine, grid, view, strengths, comm, closed=[grid.orders[j] for j in view.closure], log=log,
                  what=f"finer mesh, the run's closure ({len(view.resolved)} assembled)", starts=starts)


def mesh_divisor(element):
    """1 − (1/MESH_FACTOR)^p for the family's MESH_RATE p."""
    return 1.0 - MESH_FACTOR ** (-MESH_RATE[element])


def estimate(st, grid, hset, strengths, results, comm, log=None):
    """Error attributes {name: value} per friction strength (rank 0; [] elsewhere), from R of the run
    (results[i] on rank 0, for strengths[i]) and the refined knobs. hset, the run's harmonics, is
    destroyed here once the 2K set has taken its rows, before the finer mesh is assembled."""
    from .setting import Setting            # the Setting of the refined mesh (app layer)
    c = st.case["contact"]
    double = config.doubled_harmonics(st.case)["contact"]["harmonics"]
    grid_d = friction.TimeGrid(odd_orders(double))
    hset_d = HarmonicSet(comm, st.operator, st.n, grid_d.orders, c["step"] * grid_d.rate, st.closed_orders(grid_d.orders),
                         reuse=hset, lift=st.lifts(grid_d.orders))
    assembled = len(hset.resolved)
    hset.destroy()
    st.release_static()
    r_double = _loops(st, grid_d, hset_d, strengths, comm, log=log, what=f"{double} harmonics on the run's mesh")
    hset_d.destroy()
    fine = Setting(config.refined_case(st.case))
    t0 = time.perf_counter()
    grid_f, hset_f = fine.contact_set(comm)
    if log:
        log(f"error estimate: mesh n_front {fine.case['mesh']['n_front']} ({fine.n} points), "
            f"{len(hset_f.resolved)} harmonics assembled in {time.perf_counter() - t0:.1f} s")
    r_fine = _loops(fine, grid_f, hset_f, strengths, comm, log=log, what="finer mesh, its own closure")
    starts = [r[2] for r in r_fine] if comm.rank == 0 else None
    r_held = _held(st, fine, grid_f, hset_f, strengths, comm, log, starts) or r_fine
    assembled = (assembled, len(hset_f.resolved))
    hset_f.destroy()
    if comm.rank != 0:
        return []
    out = []
    for r, (rd, ok_d, _), (rf, ok_f, _), (rh, ok_h, _) in zip(results, r_double, r_fine, r_held):
        e_k = HARMONIC_FACTOR * np.abs(rd - r)
        e_h = (np.abs(rh - rd) + np.abs(rf - rh)) / mesh_divisor(st.case["mesh"]["element"])
        e_tol = LOOP_FACTOR * c["tol"] * np.abs(r)
        rate = MESH_RATE[st.case["mesh"]["element"]]
        attrs = {"error_method": f"refine: {HARMONIC_FACTOR:g} x the step to {double} harmonics (the run's on the same rows); "
                                 f"then n_front {fine.case['mesh']['n_front']} at {double}, |the elements' step| (the run's closure) + "
                                 f"|the closure's step| (its own threshold), rate {rate:g}; "
                                 f"{LOOP_FACTOR:g} x tol for the loop",
                 "error_assembled_harmonics": np.array(assembled), "error_loops_converged": ok_d and ok_f and ok_h,
                 "error_estimate_version": config.ESTIMATE_VERSION}
        for i, name in enumerate(NAMES):
            attrs.update({f"{name}_error": float(e_k[i] + e_h[i] + e_tol[i]), f"{name}_error_harmonics": float(e_k[i]),
                          f"{name}_error_mesh_closure": float(e_h[i]), f"{name}_error_loop": float(e_tol[i]),
                          f"{name}_refined_mesh": float(rf[i]), f"{name}_refined_mesh_run_closure": float(rh[i]),
                          f"{name}_double_harmonics": float(rd[i])})
        out.append(attrs)
    return out
