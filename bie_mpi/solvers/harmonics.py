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

from ..runtime.errors import one_line
from ..runtime.logs import LOGGER
from ..runtime.petsc_log import event
from .conditioning import conditioning_message
from .dense import DenseSystem, SolveError
from .lifted import LiftedSystem


def factor_checked(system, order, comm):
    """Factorise; name the harmonic if LU fails; warn (rank 0 of comm) when the 1-norm condition
    estimate (DenseSystem.cond1: 6 back-substitutions) exceeds conditioning.ILL_CONDITIONED.
    The LU alone takes system.lu_seconds (the estimate is not included)."""
    try:
        system.factor()
    except Exception as exc:
        raise RuntimeError(f"harmonic k = {order}: LU failed: {one_line(exc)}") from None
    cond = system.cond1()
    msg = conditioning_message(order, cond)
    if msg and comm.rank == 0:
        LOGGER.warning(msg)
    return cond


class ImpedanceSystem:
    """An unresolved harmonic: H_k → Z, a local closure (Operator.impedance) that is either the scalar plane-wave
    impedance (Z I) or one 2×2 block per point (the edge closure of the √-weighted families, bem.edge), so
    S_k = Z + shift I is block-diagonal: no assembly, no factorisation."""

    def __init__(self, impedance, shift):
        self.z, self.s = impedance, shift
        if np.ndim(impedance) == 3:
            self.inverse = np.linalg.inv(impedance + shift * np.eye(2))

    def solve(self, rhs):
        """S_k⁻¹ rhs for rhs (2P,) or (A, 2P) (ClosureStack of this one harmonic)."""
        return ClosureStack({0: self}).apply(np.asarray(rhs)[None])[0][0]

    def multiply(self, y):
        """Z y for y (2P,) or (A, 2P)."""
        return _pair_products(self.z[None], np.asarray(y)[None])[0] if np.ndim(self.z) == 3 else self.z * y

    def destroy(self):
        pass


def _pair_products(m, v):
    """Per-point 2×2 blocks m (Kc, P, 2, 2) times v (Kc, ..., 2P), each harmonic its own blocks: four products
    over whole arrays (np.einsum per harmonic was a third of an iteration at 64 harmonics)."""
    w = v.reshape(v.shape[0], -1, m.shape[1], 2)
    mm = m[:, None]
    out = np.empty(w.shape, dtype=np.result_type(m, v))
    out[..., 0] = mm[..., 0, 0] * w[..., 0] + mm[..., 0, 1] * w[..., 1]
    out[..., 1] = mm[..., 1, 0] * w[..., 0] + mm[..., 1, 1] * w[..., 1]
    return out.reshape(v.shape)


class ClosureStack:
    """The closed harmonics' ImpedanceSystems {j: system} applied together (rank 0): rows B_j → (S_j⁻¹ B_j, Z_j S_j⁻¹ B_j)."""

    def __init__(self, systems):
        self.js = list(systems)
        sys_ = [systems[j] for j in self.js]
        self.blocks = bool(sys_) and np.ndim(sys_[0].z) == 3
        if self.blocks:
            self.inverse, self.z = np.stack([s.inverse for s in sys_]), np.stack([s.z for s in sys_])
        else:
            self.inverse = np.array([1.0 / (s.z + s.s) for s in sys_], dtype=complex)
            self.z = np.array([s.z for s in sys_], dtype=complex)

    def apply(self, rhs):
        """(Y, Z Y) for the closed rows rhs (Kc, ..., 2N)."""
        if self.blocks:
            y = _pair_products(self.inverse, rhs)
            return y, _pair_products(self.z, y)
        scale = (slice(None),) + (None,) * (rhs.ndim - 1)
        y = rhs * self.inverse[scale]
        return y, y * self.z[scale]


class HarmonicSet:
    """The systems S_k: assembled and factorised on this rank's group; `apply` runs them all (collective).

    The harmonics `closed` (closed_orders: too few elements per wavelength for the mesh, where the collocation
    operator is not even passive, or high enough that the edge closure serves) take the local closure of the
    operator (ImpedanceSystem: i k·k2a/2, with the half-plane edge response for the √-weighted families), on rank 0.
    """

    def __init__(self, comm, operator_for, n_el, orders, shifts, closed, log=None, free=False, reuse=None, lift=None):
        """operator_for(k) → Operator at frequency k·ω (physics side; built lazily per owned harmonic);
        shifts[j] = γ λ_k added to the diagonal of harmonic j; closed: the orders on the closure; free: also factorise H_1 itself
        (the no-contact problem) from the same assembled block; reuse: another HarmonicSet of the same
        operators whose assembled rows serve the orders both hold (factorised anew with these shifts);
        lift: {order: solvers.lifted.Lift} the orders assembled on a finer mesh (LiftedSystem), not on closed."""
        self.comm, self.orders, self.n_el, self.viewed = comm, [int(k) for k in orders], n_el, False
        self.lift = dict(lift or {})
        ops = {j: self.lift[k].operator if k in self.lift else operator_for(k) for j, k in enumerate(self.orders)}
        closed = set(closed)
        self.resolved = [j for j in ops if self.orders[j] not in closed]
        self.closure = {j: ImpedanceSystem(ops[j].impedance(), complex(shifts[j])) for j in ops if j not in self.resolved}
        self.closure_stack = ClosureStack(self.closure) if comm.rank == 0 else None
        self._row = {j: n for n, j in enumerate(self.resolved)}     # harmonic j → its row among the broadcast ones
        groups = max(1, min(comm.size, len(self.resolved)))
        self.color = comm.rank % groups
        self.group = comm.Split(self.color, comm.rank)
        self.mine = [j for n, j in enumerate(self.resolved) if n % groups == self.color]
        self.systems = {}
        self.free_system = None
        if free and 0 not in self.resolved:
            raise ValueError("the first harmonic is not resolved by the mesh: no no-contact solution")
        self.timing = {"assembly": 0.0, "factorisation": 0.0}
        self.per_harmonic = {}  # order → {"assembly", "lu", "unknowns"} on this group (benchmarks/machine.py, benchmarks/savings.py)
        self.condition = {}
        last = None  # (k2a, system): only k2a = 0 repeats an operator, and its harmonics share the rows
        assembled = {} if reuse is None else {reuse.orders[j]: s for j, s in reuse.systems.items() if isinstance(s, DenseSystem)}
        for j in self.mine:
            op = ops[j]
            t0 = time.perf_counter()
            with event("BIE_Assembly"):
                sys_ = self._system(j, op, complex(shifts[j]), assembled.get(self.orders[j],
                                    last[1] if last and last[0] == op.k2a else None))
            last = (op.k2a, sys_) if isinstance(sys_, DenseSystem) else None
            t1 = time.perf_counter()
            with event("BIE_Factor"):
                self.condition[self.orders[j]] = factor_checked(sys_, self.orders[j], self.group)
            self.timing["assembly"] += t1 - t0
            self.timing["factorisation"] += time.perf_counter() - t1
            self.per_harmonic[self.orders[j]] = {"assembly": t1 - t0, "lu": sys_.lu_seconds, "unknowns": sys_.n,
                                                 "ranks": self.group.size}
            self.systems[j] = sys_
            if free and j == 0 and shifts[0] == 0:
                self.free_system = sys_
            elif free and j == 0:
                self.free_system = DenseSystem(self.group, n_el, 2, op.block, real_problem=(op.k2a == 0),
                                               rows_from=sys_)
                factor_checked(self.free_system, 1, self.group)
            if log and self.group.rank == 0:
                log(f"harmonic k = {self.orders[j]}: assembled and factorised on group {self.color} "
                    f"({op.points_per_wavelength():.1f} elements per wavelength)")
        if log and comm.rank == 0 and self.closure:
            edge = np.ndim(next(iter(self.closure.values())).z) == 3
            log(f"harmonics k = {', '.join(str(self.orders[j]) for j in self.closure)}: "
                f"{'edge closure (plane-wave impedance and the half-plane response at the front)' if edge else 'impedance closure'}")
        comm.Barrier()

    def _system(self, j, op, shift, rows_from):
        """Harmonic j's system on this group: lifted (its finer mesh's rows and transfers) or DenseSystem."""
        lf = self.lift.get(self.orders[j])
        if lf is not None:
            return LiftedSystem(self.group, lf.n, op.block, shift, lf.to_fine, lf.to_run)
        return DenseSystem(self.group, self.n_el, 2, op.block, real_problem=(op.k2a == 0), shift=shift,
                           rows_from=rows_from)

    def fine_solutions(self, rhs):
        """{order: Δu_F (..., 2 n_F)} of the lifted harmonics on their finer meshes (rank 0; {} elsewhere) for the
        right-hand sides rhs (K, ..., 2N) on rank 0: the SIFs of a lifted harmonic are read there (collective)."""
        rows = self.comm.bcast(rhs[self.resolved] if self.comm.rank == 0 else None, root=0)
        part = {self.orders[j]: s.fine(rows[self._row[j]]) for j, s in self.systems.items() if isinstance(s, LiftedSystem)}
        parts = self.comm.gather(part if self.group.rank == 0 else {}, root=0)
        return {k: v for p in parts for k, v in p.items()} if self.comm.rank == 0 else {}

    def apply(self, rhs):
        """For B (K, 2N) given on rank 0: (Y, H Y) with Y_k = S_k⁻¹ B_k, both (K, 2N), on rank 0.

        Back-substitutions and products only: nothing is assembled or factorised here. Only the assembled
        rows are broadcast (the closed ones stay on rank 0)."""
        rows = self.comm.bcast(rhs[self.resolved] if self.comm.rank == 0 else None, root=0)
        row = self._row
        part, error = {}, None
        for j, sys_ in self.systems.items():
            try:
                with event("BIE_Solve"):
                    part[j] = sys_.solve_checked(rows[row[j]])
            except SolveError as exc:
                error = f"harmonic k = {self.orders[j]}: {exc}"
                break
        self._raise_on_all(error)
        parts = self.comm.gather(part if self.group.rank == 0 else {}, root=0)
        if self.comm.rank != 0:
            return None, None
        y = np.empty_like(rhs)
        hy = np.empty_like(rhs)
        if self.closure:
            js = self.closure_stack.js
            y[js], hy[js] = self.closure_stack.apply(rhs[js])
        for p in parts:
            for j, (a, b) in p.items():
                y[j], hy[j] = a, b
        return y, hy

    def closing(self, orders, operator_for, shifts):
        """This set with the assembled harmonics of `orders` on the closure too: a view sharing the others'
        factorisations (nothing assembled or factorised; destroying it frees nothing: destroy this set). The
        error estimate's finer mesh with the run's closed harmonics (app.estimate: the elements' step alone)."""
        view = HarmonicSet.__new__(HarmonicSet)
        held = set(orders)
        more = {j for j in self.resolved if self.orders[j] in held}
        view.__dict__.update(self.__dict__, viewed=True, free_system=None, resolved=[j for j in self.resolved if j not in more],
                             mine=[j for j in self.mine if j not in more],
                             systems={j: s for j, s in self.systems.items() if j not in more})
        more_closed = {j: ImpedanceSystem(operator_for(self.orders[j]).impedance(), complex(shifts[j])) for j in more}
        view.closure = dict(sorted({**self.closure, **more_closed}.items()))
        view.closure_stack = ClosureStack(view.closure) if self.comm.rank == 0 else None
        view._row = {j: n for n, j in enumerate(view.resolved)}
        return view

    def solve_free(self, rhs):
        """H_1⁻¹ rhs (no contact) for rhs (2N,) given on rank 0; the solution on rank 0 (collective)."""
        rhs = self.comm.bcast(rhs, root=0)
        y, error = None, None
        if self.free_system is not None:
            try:
                y = self.free_system.solve_checked(rhs)[0]
            except SolveError as exc:
                error = f"no-contact solve: {exc}"
        self._raise_on_all(error)
        parts = self.comm.gather(y if self.group.rank == 0 else None, root=0)
        return next((p for p in parts if p is not None), None) if self.comm.rank == 0 else None

    def _raise_on_all(self, error):
        """Raise SolveError on every rank when a solve failed on any group's ranks (no rank left waiting)."""
        errors = [e for e in self.comm.allgather(error) if e]
        if errors:
            raise SolveError(errors[0])

    def destroy(self):
        if self.viewed:
            return
        for s in {id(s): s for s in list(self.systems.values()) + [self.free_system] if s is not None}.values():
            s.destroy()
        self.group.Free()
