"""Coulomb friction of the crack faces by harmonic balance: time samples ↔ harmonics, the
projection on the friction disk, and the Douglas–Rachford iteration (rank 0 runs it).

Units: tractions in τ (the load amplitude), lengths in a, Δu in τa/μ, time as the phase θ = ωt;
the load is p*(θ) = Re(e^{iθ}) e1 and g = kτ q_n / τ is the friction strength relative to τ: the
only friction parameter the normalised SIFs depend on (q_n enters only through kτ q_n).

Fourier convention (seed eqs. 4–7 with odd orders only): f(θ) = Re Σ_k f̂_k e^{ikθ}, k = 1, 3, …,
2K−1, sampled at θ_j = 2πj/Nt with Nt = 4K; f̂_k = (2/Nt) Σ_j f(θ_j) e^{−ikθ_j}. With Nt = 4K the
odd-harmonic signals and the samples correspond one to one (no aliasing, no locking of the
sampled problem), and products of two signals average exactly over the samples. Odd signals repeat
with the opposite sign after half a period, f(θ + π) = −f(θ), and every step of the loop keeps that
(the projection on the disk is odd, the rest is linear): the loop runs on the first half only
(TimeGrid.loop_samples), half the work of rank 0.

Friction law (seed eq. 3) at every element and sample, D = {|q| ≤ g}, in incremental form:
    q_j = P_D(q_j − γ v_j),   v_j = (Δu_j − Δu_{j−1}) / Δθ
(stick: Δu_j = Δu_{j−1}, |q_j| ≤ g; slip: |q_j| = g, v_j = −λ q_j, λ ≥ 0). The backward difference
is the return-mapping discretisation of the rate-independent law: a stick interval then holds Δu
exactly constant at the samples. The spectral rate ik Δû_k at the samples does not (an odd
trigonometric sum with zero slope at every stick sample still wiggles, and overshoots the
quasi-static plateau 1 − g/τ), while the return mapping reproduces the Jenkins
hysteresis at the samples exactly. In harmonics the difference is v̂_k = λ_k Δû_k with
λ_k = (1 − e^{−ikΔθ})/Δθ → ik as Δθ → 0, Re λ_k ≥ 0. The centred difference (tractions at
mid-steps) and BDF2 were tried and miss the quasi-static plateau; the backward difference's dynamic
error falls with K (measured: docs/performance.md, "Slip rate").
With the BIE per harmonic H_k Δû_k = p̂*_k + q̂_k and A(q) = v(q), the law is 0 ∈ A(q) + N_D(q),
A monotone (Re λ_k ≥ 0 and radiation ≥ 0). Douglas–Rachford on z:
    q = P_D(z);  y = J_γA(2q − z);  z ← z + y − q,
where J_γA needs, per harmonic, Δû_k = (H_k + γλ_k)⁻¹ (r̂_k + p̂*_k) and ŷ_k = H_k Δû_k − p̂*_k
(factorised once: solvers.harmonics). The fixed-point map is accelerated by Anderson mixing with a
restart when the residual grows. Residual: max over elements and samples of |y − q| / g
(g floored at G_FLOOR τ).
"""
import numpy as np
import scipy.fft

from .anderson import Anderson

# Anderson restarts its history when the residual exceeds this factor times the best so far.
ANDERSON_RESTART = 10.0
# The residual is relative to g, but never to less than this (units τ): below it rounding wins.
G_FLOOR = 1e-3
# A loop stops, not converged, when its residual exceeds DIVERGED × its best so far ("diverged"), or when its
# best has not fallen for STALLED iterations ("stalled"). Over 835 converged loops on record the residual rose
# to at most 2.7 × the best and the best went at most 96 iterations without falling (docs/performance.md,
# "Divergence test").
DIVERGED = 100.0
STALLED = 300


def odd_orders(count):
    """The retained harmonic orders k = 1, 3, …, 2·count − 1 (only odd ones arise under symmetric friction)."""
    return np.arange(1, 2 * count, 2)


class TimeGrid:
    """Samples θ_j = 2πj/Nt, Nt = 4K, for K orders below Nt/2 (the odd k = 1, 3, …, 2K − 1). The transforms
    are real FFTs over the samples (the orders are bins of an Nt-point DFT; scipy's: 2.5x numpy's along the
    first axis), O(Nt log Nt) per point instead of the O(Nt K) of a matrix of exponentials."""

    def __init__(self, orders):
        self.orders = np.asarray(orders)
        self.nt = 4 * len(self.orders)
        if self.orders.min() < 1 or self.orders.max() >= self.nt // 2:
            raise ValueError(f"TimeGrid: orders must lie in 1..{self.nt // 2 - 1} (below the Nyquist bin of {self.nt} samples)")
        dtheta = 2 * np.pi / self.nt
        self.theta = dtheta * np.arange(self.nt)
        self.rate = (1.0 - np.exp(-1j * self.orders * dtheta)) / dtheta  # λ_k: backward difference
        # odd orders only: f(θ + π) = −f(θ), so the loop works on the first half of the period (loop_samples)
        self.half = bool(np.array_equal(self.orders, odd_orders(len(self.orders))))
        self.ns = self.nt // 2 if self.half else self.nt
        self._shift = np.exp(-1j * self.theta[:self.ns])

    def to_samples(self, c):
        """f(θ_j) = Re Σ_k ĉ_k e^{ikθ_j}: (K, ...) → (Nt, ...) (irfft of the bins ĉ_k Nt/2)."""
        c = np.asarray(c)
        bins = np.zeros((self.nt // 2 + 1,) + c.shape[1:], dtype=complex)
        bins[self.orders] = c
        return scipy.fft.irfft(bins, n=self.nt, axis=0, norm="forward") * 0.5

    def to_harmonics(self, f):
        """ĉ_k = (2/Nt) Σ_j f(θ_j) e^{−ikθ_j}: (Nt, ...) → (K, ...) (the rfft bins k)."""
        return scipy.fft.rfft(f, axis=0, norm="forward")[self.orders] * 2.0

    def loop_samples(self, c):
        """The projection loop's samples (ns, ...): to_samples on θ_j, j < ns. With odd orders k = 2m + 1 only the
        half period, f(θ_j) = Re e^{iθ_j} Σ_m ĉ_m e^{2πimj/(2K)} (a complex FFT of length 2K): the second half is
        −f, and so are every step of the loop (the projection, the solves, Anderson's combinations)."""
        if not self.half:
            return self.to_samples(c)
        c = np.asarray(c)
        return (scipy.fft.ifft(c, n=self.ns, axis=0, norm="forward") * self._along(self._shift.conj(), c.ndim)).real

    def loop_harmonics(self, f):
        """ĉ_k from the loop's samples (ns, ...): to_harmonics; on the half period
        ĉ_{2m+1} = (4/Nt) Σ_{j<2K} f_j e^{−iθ_j} e^{−2πimj/(2K)} (the other half doubles the sum)."""
        if not self.half:
            return self.to_harmonics(f)
        return 2.0 * scipy.fft.fft(f * self._along(self._shift, f.ndim), axis=0, norm="forward")[:len(self.orders)]

    @staticmethod
    def _along(v, ndim):
        """The per-sample factors v (ns,) shaped to multiply an (ns, ...) array of ndim dimensions."""
        return v.reshape((-1,) + (1,) * (ndim - 1))

    def full(self, f):
        """The whole period's samples (Nt, ...) from the loop's (ns, ...)."""
        return np.concatenate([f, -f]) if self.half else f

    def peak(self, f, flat=1e-6):
        """max over the period of |f| for samples f (Nt, ...): the largest |f_j|, raised to the vertex
        of the parabola through it and its two neighbours when the peak is smooth (between samples
        the samples alone miss up to 1 − cos(π/Nt)). A stick plateau keeps its sampled value, which
        the return mapping makes exact: a neighbour within `flat` of f_j (relative), or the second
        neighbour on the higher side less than c/2 below f_j, c = 2f_j − f_{j−1} − f_{j+1} (on a smooth
        peak it is 2c(1 + δ) ≥ c below, the vertex at δ ∈ [−½, ½] steps; at the end of a plateau whose
        samples agree only to the loop's tolerance the parabola would overshoot by ~c/8)."""
        a = np.abs(f)
        j = np.argmax(a, axis=0)
        take = lambda s: np.take_along_axis(a, ((j + s) % self.nt)[None], axis=0)[0]
        left, mid, right = take(-1), take(0), take(1)
        curv = 2 * mid - left - right
        second = np.where(left >= right, take(-2), take(2))     # the next sample on the higher side
        smooth = (mid - np.maximum(left, right) > flat * mid) & (mid - second > 0.5 * curv)
        vertex = mid + (left - right) ** 2 / (8 * np.where(smooth, curv, 1.0))
        return np.where(smooth, vertex, mid)


def load_hat(shape):
    """Harmonics (K, N, 2) of the face load p*(θ) = Re e^{iθ} e1 (units τ): k = 1, component 1."""
    p_hat = np.zeros(shape, dtype=complex)
    p_hat[0, :, 0] = 1.0
    return p_hat


def magnitude(v):
    """|v| over the last axis of samples (..., 2) (as one product: 4× faster than np.linalg.norm here)."""
    return np.sqrt((v * v) @ np.ones(v.shape[-1]))


def project_disk(z, g):
    """Radial return onto |q| ≤ g for samples (..., 2): q = z · min(1, g/|z|)."""
    return z * np.minimum(1.0, g / np.maximum(magnitude(z), 1e-300))[..., None]


def solve(hset, grid, n_el, g, opts, comm, log):
    """Douglas–Rachford/Anderson loop; rank 0 computes, all ranks take part in `hset.apply`.

    Returns on rank 0 a dict: du_hat (K, N, 2), q (Nt, N, 2), y (Nt, N, 2), history, converged, iterations; with
    lifted harmonics (solvers.lifted) also du_fine {order: Δu_F} of the last iterate on their finer meshes.
    A non-finite residual (a diverging iteration) stops the loop at the last finite state, not converged;
    `iterations` counts the finite iterates (0 when the first diverged: the full-stick start, history [inf]).
    `stopped` says why it ended: "converged", "non-finite", "diverged" or "stalled" (DIVERGED, STALLED), "max_iter".
    """
    return solve_many(hset, grid, n_el, [g], opts, comm, log)[0]


class _Loop:
    """The Douglas–Rachford/Anderson iterate of one friction strength g (rank 0)."""

    def __init__(self, grid, p_hat, g, opts, start=None):
        self.g, self.grid, self.p_hat = g, grid, p_hat
        # from full stick (q = −p*), or from another loop's final z on the same samples and elements
        self.z = -grid.loop_samples(p_hat) if start is None else np.array(start)
        self.acc = Anderson(opts["anderson"])
        self.history, self.best, self.best_it, self.converged, self.stopped = [], np.inf, 0, False, "max_iter"
        # (Δû, q, y) of the last finite iterate and its right-hand sides; before any: no slip, full stick
        self.last = (np.zeros_like(p_hat), self.z, self.z.copy())
        self.last_rhs = np.zeros((len(p_hat), p_hat[0].size), dtype=complex)

    def rhs(self):
        """q = P_D(z) and the right-hand sides (K, 2N) of y = J_γA(2q − z)."""
        self.q = project_disk(self.z, self.g)
        self.b = (self.grid.loop_harmonics(2 * self.q - self.z) + self.p_hat).reshape(len(self.p_hat), -1)
        return self.b

    def update(self, it, du_hat, h_du, opts, log):
        """One step from the solves' (Δû, H Δû) (K, 2N); True when this loop stops (converged or diverged)."""
        K, n_el = self.p_hat.shape[:2]
        y = self.grid.loop_samples(h_du.reshape(K, n_el, 2) - self.p_hat)
        f = y - self.q
        res = float(np.max(magnitude(f)) / max(self.g, G_FLOOR))
        if not np.isfinite(res) or not np.all(np.isfinite(du_hat)):
            log(f"friction iteration {it:5d}: the iteration diverged (residual {res}); stopped at the last "
                f"finite state, not converged")
            self.stopped = "non-finite"
            return True
        self.history.append(res)
        if it % opts["report_every"] == 0 or res < opts["tol"] or it == opts["max_iter"]:
            log(f"friction iteration {it:5d}: constraint residual max|y − q|/g = {res:.3e}")
        self.last, self.last_rhs = (du_hat.reshape(K, n_el, 2), self.q, y), self.b
        self.converged = res < opts["tol"]
        gave_up = not self.converged and self._gave_up(it, res, log)
        if self.converged:
            self.stopped = "converged"
        if res > ANDERSON_RESTART * self.best:
            self.acc.restart()
        if res < self.best:
            self.best, self.best_it = res, it
        self.z = self.acc.safe_step(self.z, f)      # also after the last iterate: the "z" a warm start takes
        return self.converged or gave_up

    def _gave_up(self, it, res, log):
        """True (and `stopped` set, one log line) when the residual left DIVERGED × its best or the best stalled."""
        if res > DIVERGED * self.best:
            self.stopped, why = "diverged", f"the residual {res:.3e} exceeds {DIVERGED:g} × its best {self.best:.3e}"
        elif it - self.best_it >= STALLED:
            self.stopped, why = "stalled", f"its best {self.best:.3e} (iteration {self.best_it}) has not fallen in {STALLED}"
        else:
            return False
        log(f"friction iteration {it:5d}: {why}; stopped, not converged")
        return True

    def result(self):
        """The dict of `solve`; history [inf] when no iterate was finite."""
        du_hat, q, y = self.last
        return {"du_hat": du_hat, "q": self.grid.full(q), "y": self.grid.full(y), "history": np.array(self.history or [np.inf]),
                "converged": self.converged, "iterations": len(self.history), "z": self.z, "stopped": self.stopped}


def solve_many(hset, grid, n_el, gs, opts, comm, log, starts=None):
    """The loop of `solve` for several friction strengths gs on the same factorisations, in lockstep:
    each iteration solves the right-hand sides of every loop still running together (DenseSystem.solve:
    one pass over each factor for all of them); a loop that converges or diverges stops, the others go
    on. Each loop's iterates are those of `solve` alone (to the rounding of the joint back-substitution).
    Returns on rank 0 the list of `solve`'s dicts, in the order of gs; the log lines name g when several.
    starts (rank 0): each loop's first z, e.g. the "z" of a loop on a nearby problem; default full stick."""
    K = len(grid.orders)
    p_hat = load_hat((K, n_el, 2))
    loops, active = None, None
    if comm.rank == 0:
        loops = [_Loop(grid, p_hat, g, opts, z) for g, z in zip(gs, starts or [None] * len(gs))]
        active = list(range(len(gs)))
    say = [log if len(gs) == 1 else (lambda m, g=g: log(f"g = {g:g}: {m}")) for g in gs]
    for it in range(1, opts["max_iter"] + 1):
        rhs = np.stack([loops[i].rhs() for i in active], axis=1) if comm.rank == 0 else None   # (K, A, 2N)
        du_hat, h_du = hset.apply(rhs)
        stop = None
        if comm.rank == 0:
            active = [i for n, i in enumerate(active)
                      if not loops[i].update(it, du_hat[:, n], h_du[:, n], opts, say[i])]
            stop = not active
        if comm.bcast(stop, root=0):
            break
    results = [lp.result() for lp in loops] if comm.rank == 0 else [None] * len(gs)
    if getattr(hset, "lift", None):      # lifted harmonics: their last iterates on the finer mesh (collective)
        fine = hset.fine_solutions(np.stack([lp.last_rhs for lp in loops], axis=1) if comm.rank == 0 else None)
        for i, r in enumerate(results if comm.rank == 0 else []):
            r["du_fine"] = {k: v[i] for k, v in fine.items()}
    return results


def energy_balance(grid, areas, state, g):
    """Per period (θ over 2π), area-weighted sums over the solved elements:

    work_in = Σ_j Σ A p*_j·v_j Δθ,  dissipation = −Σ_j Σ A q_j·v_j Δθ (= g Σ_j Σ A |v_j| Δθ by the law),
    radiated = π Σ_k Re(conj(ŝ_k)·ik Δû_k)  with ŝ_k = H_k Δû_k (the operator's traction: physical,
    ≥ 0), numerical = π Σ_k Re(conj(ŝ_k)·(λ_k − ik) Δû_k) (the backward difference's damping, O(Δθ)).
    work_in = dissipation + radiated + numerical holds up to the residual y − q.
    """
    p_hat = load_hat(state["du_hat"].shape)
    k = grid.orders[:, None, None]
    v = grid.to_samples(grid.rate[:, None, None] * state["du_hat"])
    dtheta = 2 * np.pi / grid.nt
    w = areas[None, :, None]
    s_hat = grid.to_harmonics(state["y"]) + p_hat
    power = lambda factor: float(np.pi * np.sum(np.real(np.conj(s_hat) * factor * state["du_hat"]) * w))
    return {"work_in": float(np.sum(grid.to_samples(p_hat) * v * w) * dtheta),
            "dissipation": float(-np.sum(state["q"] * v * w) * dtheta),
            "g_abs_slip_rate": float(g * np.sum(np.linalg.norm(v, axis=-1) * areas[None, :]) * dtheta),
            "radiated": power(1j * k),
            "numerical": power(grid.rate[:, None, None] - 1j * k)}
