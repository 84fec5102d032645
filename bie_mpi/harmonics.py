"""Which ranks own which harmonics; assemble and factorise each harmonic once, solve it many times.

The ranks are split into G = min(size, K) groups (sub-communicators), harmonic j of the K
retained odd orders k_j = 1, 3, 5, … going to group j mod G; a group of several ranks splits each
of its harmonics' rows (more ranks than harmonics). For harmonic k the system at frequency kω is

    S_k Y_k = B_k,   S_k = H_k + γ λ_k I,

factorised once: γ (the projection step) and λ_k (the slip-rate factor of harmonic k, see
friction.TimeGrid.rate) are fixed for the whole run, so the same factorisations serve every
projection iteration and every friction value. With γ = 0, S_k = H_k.
At k2a = 0 every H_k is the static operator: its block is assembled once and reused.
"""
import time

import numpy as np

from .assembly import DenseSystem


def odd_orders(count):
    """The retained harmonic orders k = 1, 3, …, 2·count − 1."""
    return np.arange(1, 2 * count, 2)


class HarmonicSet:
    """The factorised systems S_k of this rank's group; `apply` runs them all (collective)."""

    def __init__(self, comm, operator_for, n_el, orders, shifts, log=None):
        """operator_for(k) → Operator at frequency k·ω (physics side; built lazily per owned harmonic);
        shifts[j] = γ λ_k added to the diagonal of harmonic j."""
        self.comm, self.orders, self.n_el = comm, list(orders), n_el
        groups = min(comm.size, len(self.orders))
        self.color = comm.rank % groups
        self.group = comm.Split(self.color, comm.rank)
        self.mine = [j for j in range(len(self.orders)) if j % groups == self.color]
        self.systems = {}
        self.timing = {"assembly": 0.0, "factorisation": 0.0}
        cache = {}
        for j in self.mine:
            k = int(self.orders[j])
            op = operator_for(k)
            key = op.k2a
            if key not in cache:
                cache = {key: _rows_cache(op)}  # keep one block: consecutive harmonics rarely share
            fill = cache[key]
            t0 = time.perf_counter()
            sys_ = DenseSystem(self.group, n_el, 2, fill, real_problem=(op.k2a == 0), shift=complex(shifts[j]))
            t1 = time.perf_counter()
            sys_.factor()
            self.timing["assembly"] += t1 - t0
            self.timing["factorisation"] += time.perf_counter() - t1
            self.systems[j] = sys_
            if log and self.group.rank == 0:
                log(f"harmonic k = {k}: assembled and factorised (group {self.color})")
        comm.Barrier()

    def apply(self, rhs):
        """For B (K, 2N) given on rank 0: (Y, H Y) with Y_k = S_k⁻¹ B_k, both (K, 2N), on rank 0.

        Back-substitutions and products only: nothing is assembled or factorised here."""
        rhs = self.comm.bcast(rhs, root=0)
        part = {}
        for j, sys_ in self.systems.items():
            y = sys_.solve(rhs[j])
            part[j] = (y, sys_.multiply(y))
        parts = self.comm.gather(part if self.group.rank == 0 else {}, root=0)
        if self.comm.rank != 0:
            return None, None
        y = np.empty_like(rhs)
        hy = np.empty_like(rhs)
        for p in parts:
            for j, (a, b) in p.items():
                y[j], hy[j] = a, b
        return y, hy

    def destroy(self):
        for s in self.systems.values():
            s.destroy()
        self.group.Free()


def _rows_cache(op):
    """fill(lo, hi) for DenseSystem that computes the operator rows once and returns them again."""
    store = {}

    def fill(lo, hi):
        if (lo, hi) not in store:
            store[(lo, hi)] = op.block(lo, hi)
        return store[(lo, hi)]
    return fill
