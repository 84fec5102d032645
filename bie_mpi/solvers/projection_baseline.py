"""The seed's plain fixed-point projection (forward–backward / Uzawa) for the friction law: the
baseline against which benchmarks/projection_stability.py and
tests/unit/solvers/test_projection_stability.py measure the shipped Douglas–Rachford/Anderson loop
(friction.solve). Same units, time grid, slip
rate and residual as solvers.friction; γ = opts["step"], in the same units as the shipped step.

With the unshifted BIE per harmonic (a HarmonicSet built with zero shifts, S_k = H_k):
    Δû_k = H_k⁻¹ (p̂*_k + q̂_k),  y = H Δu − p*,  v̂_k = λ_k Δû_k,  q ← P_D(y − γ v)
(an explicit step on A(q) = v(q), then the projection on the Coulomb disk). A = λ H⁻¹ is monotone
but not cocoercive (quasi-static: λ_k H_k⁻¹ ≈ ik × compliance, nearly skew): on a stuck mode of
compliance c the map multiplies by 1 − γcλ_k,
    |1 − γcλ_k|² = 1 − 2γc (1 − cos kΔθ)/Δθ · (1 − γc/Δθ):
a contraction only for γc < Δθ, and on k = 1 never by less than 1 − Δθ²/8. The projection keeps
|q| ≤ g, so the residual stays below (1 + g)/max(g, G_FLOOR) and cannot blow up: an unstable step
shows as a stall at O(1) (no convergence by max_iter) or as a residual climbing back from its best;
the loop stops as diverged when the residual exceeds DIVERGED × its best so far, or is not finite.
"""
import numpy as np

from .friction import G_FLOOR, load_hat, project_disk

# Diverged: residual above this factor times its best so far: above how far converging runs stray
# from their best, below how far failing runs climb back (measured: docs/performance.md, "Divergence
# test"). At smaller g a run locked in the 2g oscillation from the start (residual ≈ 2 against a
# start of (1 − g)/g) does not trip it and runs to max_iter.
DIVERGED = 10.0


def solve(hset, grid, n_el, g, opts, comm, log):
    """Plain projection loop; rank 0 computes, all ranks take part in `hset.apply`.

    Returns on rank 0 the dict of friction.solve: du_hat (K, N, 2), q (Nt, N, 2), y (Nt, N, 2),
    history, converged, iterations; and diverged (stopped by the DIVERGED test).
    """
    K = len(grid.orders)
    gamma = opts["step"]
    p_hat = load_hat((K, n_el, 2))
    state = None
    if comm.rank == 0:
        q = -grid.to_samples(p_hat)                         # start from full stick, as friction.solve
        history, best = [], np.inf
    converged = diverged = False
    for it in range(1, opts["max_iter"] + 1):
        rhs = (grid.to_harmonics(q) + p_hat).reshape(K, -1) if comm.rank == 0 else None
        du_hat, h_du = hset.apply(rhs)
        stop = None
        if comm.rank == 0:
            du_hat = du_hat.reshape(K, n_el, 2)
            y = grid.to_samples(h_du.reshape(K, n_el, 2) - p_hat)
            v = grid.to_samples(grid.rate[:, None, None] * du_hat)
            q = project_disk(y - gamma * v, g)
            res = float(np.max(np.linalg.norm(y - q, axis=-1)) / max(g, G_FLOOR))
            history.append(res)
            if it % opts["report_every"] == 0 or res < opts["tol"]:
                log(f"plain projection iteration {it:5d}: constraint residual max|y − q|/g = {res:.3e}")
            state = {"du_hat": du_hat, "q": q, "y": y, "history": np.array(history)}
            converged = res < opts["tol"]
            best = min(best, res)
            diverged = not res <= DIVERGED * best                 # also NaN
            stop = converged or diverged
        if comm.bcast(stop, root=0):
            break
    converged = comm.bcast(converged, root=0)
    if comm.rank == 0:
        state["converged"], state["diverged"] = converged, diverged
        state["iterations"] = len(state["history"])
    return state
