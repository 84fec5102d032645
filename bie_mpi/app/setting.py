"""The problem set-up shared by every driver: material, mesh, front stations, static references.

Internally lengths are in a, tractions in τ, Δu in τa/μ; results.groups scales back to SI units.
"""
import numpy as np

from .. import config
from . import lift
from ..config.schema import EDGE_KS
from ..bem import mesh as meshmod
from ..bem.material import Material
from ..bem import rays
from ..bem.basis import case_basis
from ..bem.operator import Operator
from ..results.groups import ratio_to_static
from ..results.sif import FrontStations, FrontValues, at_front, static_sif
from ..solvers import friction
from ..solvers.friction import odd_orders
from ..solvers.closure import closed_orders
from ..solvers.harmonics import HarmonicSet


class Setting:
    """What both paths share: material, mesh, front stations and static references (every rank)."""

    def __init__(self, case, static_cache=None):
        """static_cache: a dict of static rows kept by the caller across Settings of the same mesh (a sweep
        worker's tasks: app.sweep.tasks.StaticRows); by default a contact case's own, freed once assembled."""
        self.case = case
        self.mat = Material.from_case(case["material"])
        self.a, self.b = case["crack"]["a"], case["crack"]["b"]
        self.k2a, self.tau = case["load"]["k2a"], case["load"]["tau"]
        self.sv = case["solver"]
        self.mesh = meshmod.build(case)
        self.basis = case_basis(case, self.mesh)
        if self.basis is None:
            self.stations = FrontStations(self.mesh, self.sv["sif_rows"])
            self.points, self.areas = self.mesh.centroids, self.mesh.areas
        else:
            self.stations = FrontValues(self.mesh, self.basis, self.mat.nu)
            self.points = self.basis.points.reshape(-1, 2)
            self.areas = self.basis.point_areas(rays.Edges(self.mesh.verts, self.mesh.aspect)).reshape(-1)
        self.n = len(self.areas)
        self.order = np.argsort(self.stations.beta)
        self.beta = self.stations.beta[self.order]
        self.static = list(static_sif(self.beta, self.b / self.a, self.mat.nu))
        self.kept_static = static_cache is not None
        self.static_cache = static_cache if self.kept_static else ({} if case["contact"] is not None else None)
        self.fine, self._lifts = None, {}     # contact.lift: the finer mesh's Setting and its Lifts by order

    def release_static(self):
        """Free the shared static rows once every harmonic is assembled (unless the caller keeps them)."""
        if self.static_cache and not self.kept_static:
            self.static_cache.clear()
        if self.fine is not None:
            self.fine.release_static()

    def contact_set(self, comm, free=False, log=None):
        """(TimeGrid, HarmonicSet) of the contact case: its odd harmonics assembled and factorised once
        with the shifts step·λ_k (the static rows they share are freed afterwards)."""
        c = self.case["contact"]
        grid = friction.TimeGrid(odd_orders(c["harmonics"]))
        lifts = self.lifts(grid.orders)
        if log and lifts and comm.rank == 0:
            log(f"harmonics k = {', '.join(map(str, lifts))}: lifted to n_front {self.fine.case['mesh']['n_front']} "
                f"({self.fine.n} points; contact.lift)")
        hset = HarmonicSet(comm, self.operator, self.n, grid.orders, c["step"] * grid.rate, self.closed_orders(grid.orders),
                           log=log, free=free, lift=lifts)
        self.release_static()
        return grid, hset

    def lifted_orders(self, orders):
        """The orders of `orders` that contact.lift lifts (config.lifted_orders: the lowest the case's own harmonics
        put on the closure, so that the error estimate's 2K harmonics lift the same); [] without."""
        if self.case["contact"] is None:
            return []
        held = {int(k) for k in orders}
        return [k for k in config.lifted_orders(self.case) if k in held]

    def lifts(self, orders):
        """{k: solvers.lifted.Lift} of the lifted orders among `orders` on the finer mesh (self.fine, built once for the
        case's lifted orders and kept: its stations read their SIFs); its static rows are freed once the harmonics
        are assembled (release_static)."""
        lifted = self.lifted_orders(orders)
        if lifted and self.fine is None:
            every = config.lifted_orders(self.case)
            self.fine = Setting(config.lift_case(self.case, max(every)))
            self._lifts = lift.lifts(self, self.fine, every)
        return {k: self._lifts[k] for k in lifted}

    def operator(self, k=1):
        """The operator at frequency k·ω; with contact the harmonics share their static part."""
        if self.basis is not None:
            # here, not at the top: it loads numba (≈ 0.1 GB and 0.2 s per process), which only the
            # √-weighted families use (bem.compiled)
            from ..bem.weighted_operator import WeightedOperator
            return WeightedOperator(self.mesh, k * self.k2a, self.mat.nu, self.basis, kernel=self.sv["kernel"],
                                    static_cache=self.static_cache)
        return Operator(self.mesh, k * self.k2a, self.mat.nu, kernel=self.sv["kernel"],
                        near_factor=self.sv["near_factor"], static_cache=self.static_cache)

    def closed_orders(self, orders):
        """The orders of `orders` on the closure (solvers.closure.closed_orders with the contact keys), the lifted
        ones (lifted_orders) not among them."""
        c = self.case["contact"]
        lifted = self.lifted_orders(orders)
        return [k for k in closed_orders(self.mesh.points_per_wavelength, self.k2a, orders, c["min_ppw"], c["closure_from"], EDGE_KS)
                if k not in lifted]

    def sif(self, du, orders=None, closed=None, fine=None):
        """Complex (K_II, K_III) at the sorted stations from Δu (..., N, 2). With orders (du (K, N, 2), harmonic
        orders[j] in row j) the harmonics on the edge closure (closed; default closed_orders) take the
        half-plane SIF of their far-field slip (results.sif.FrontValues.edge_sif) on the √-weighted families;
        fine: {order: Δu_F} of lifted harmonics (a loop's du_fine), read on the finer mesh's stations."""
        k_ii, k_iii = self.stations.sif(du, self.mat.nu, self.sv["sif_method"])
        if orders is not None and isinstance(self.stations, FrontValues):
            closed = self.closed_orders(orders) if closed is None else closed
            for j, k in enumerate(orders):
                if k in closed:
                    k_ii[j], k_iii[j] = self.stations.edge_sif(du[j], k * self.k2a)
        k_ii, k_iii = k_ii[..., self.order], k_iii[..., self.order]
        if fine:
            at = list(orders)
            for k, du_f in fine.items():
                k_ii[at.index(k)], k_iii[at.index(k)] = (lift.at_stations(self.fine.beta, v, self.beta)
                                                         for v in self.fine.sif(du_f.reshape(-1, 2)))
        return k_ii, k_iii

    def at_front(self, r_ii, r_iii):
        """(r_ii at β = 0, r_iii at β = 90°) from values at the sorted stations (results.sif.at_front)."""
        return at_front(self.beta, r_ii, r_iii)

    def peak_at_front(self, grid, k_hat):
        """at_front of max over the period |K| / |K_static| from SIF harmonics (K_II, K_III), each (K, M)."""
        return self.at_front(*(ratio_to_static(grid.peak(grid.to_samples(kh)), s)
                               for kh, s in zip(k_hat, self.static)))

    @property
    def g(self):
        """The friction strength g = kτ q_n / τ of the contact case (config.friction_strength)."""
        return config.friction_strength(self.case)

    @property
    def omega(self):
        """The angular frequency ω = k2a c2 / a [rad/s]."""
        return self.k2a * self.mat.c2 / self.a

    @property
    def du_scale(self):
        return self.tau * self.a / self.mat.mu
