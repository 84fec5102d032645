"""One case from the resolved case dict to the HDF5 file.

No contact (seed curve 1): one harmonic; the operator at ω = k2a·c2/a is assembled once (rows
split over the ranks), factorised once and solved for the uniform shear load; with
mesh.richardson_n_front the same on a coarser mesh afterwards, and the SIFs extrapolated from both
(richardson.py).
Contact (seed §4): the faces pressed by q_n interact by Coulomb friction; odd harmonics
k = 1, 3, … are each factorised once (harmonics.py) and rank 0 runs the projection loop
(friction.py). Internally lengths are in a, tractions in τ, Δu in τa/μ; results are scaled back
to SI units on output (Δu by τa/μ, tractions by τ, K by τ√a).
"""
import time

import numpy as np
from petsc4py import PETSc

from . import __version__, assembly, case as casemod, friction, mesh as meshmod, output, richardson
from .harmonics import HarmonicSet, factor_checked, odd_orders
from .material import Material
from .operator import Operator
from .sif import FrontStations, even_extrapolate, static_centre_slip, static_sif

# |K_static| below this fraction of its maximum counts as zero (ratio reported as NaN).
STATIC_ZERO = 1e-9


class NotConverged(RuntimeError):
    """The projection loop stopped at max_iter; the last state was written with converged = false."""


def log(comm, msg):
    if comm.rank == 0:
        print(f"bie_mpi: {msg}", flush=True)


def _ratio(k, static):
    """|K| / |K_static|, NaN where K_static = 0."""
    s = np.abs(static)
    out = np.full(np.shape(k), np.nan)
    ok = s > STATIC_ZERO * max(s.max(), 1e-300)
    out[..., ok] = np.abs(k[..., ok]) / s[ok]
    return out


class Setting:
    """What both paths share: material, mesh, front stations and static references (every rank)."""

    def __init__(self, case):
        self.case = case
        self.mat = Material.from_case(case["material"])
        self.a, self.b = case["crack"]["a"], case["crack"]["b"]
        self.k2a, self.tau = case["load"]["k2a"], case["load"]["tau"]
        self.sv = case["solver"]
        self.mesh = meshmod.build(case)
        self.stations = FrontStations(self.mesh, self.sv["sif_rows"])
        self.order = np.argsort(self.stations.beta)
        self.beta = self.stations.beta[self.order]
        self.static = list(static_sif(self.beta, self.b / self.a, self.mat.nu))
        self.static_cache = {} if case["contact"] is not None else None
        self.coarse = self._coarse_setting()

    def _coarse_setting(self):
        """The Setting of the coarse mesh of the Richardson extrapolation (None when off)."""
        coarse = casemod.coarse_case(self.case)
        if coarse is None:
            return None
        try:
            return Setting(coarse)
        except meshmod.MeshError as exc:
            raise meshmod.MeshError(f"mesh.richardson_n_front = {coarse['mesh']['n_front']}: "
                                    f"the coarse mesh: {exc}") from None

    def release_static(self):
        """Free the shared static rows once every harmonic is assembled."""
        if self.static_cache:
            self.static_cache.clear()

    def contact_set(self, comm, free=False, log=None):
        """(TimeGrid, HarmonicSet) of the contact case: its odd harmonics assembled and factorised once
        with the shifts step·λ_k (the static rows they share are freed afterwards)."""
        c = self.case["contact"]
        grid = friction.TimeGrid(odd_orders(c["harmonics"]))
        hset = HarmonicSet(comm, self.operator, self.mesh.n, grid.orders, c["step"] * grid.rate, c["min_ppw"],
                           log=log, free=free)
        self.release_static()
        return grid, hset

    def operator(self, k=1):
        """The operator at frequency k·ω; with contact the harmonics share their static part."""
        return Operator(self.mesh, k * self.k2a, self.mat.nu, kernel=self.sv["kernel"],
                        near_factor=self.sv["near_factor"], static_cache=self.static_cache)

    def sif(self, du):
        """Complex (K_II, K_III) at the sorted stations from Δu (..., N, 2)."""
        k_ii, k_iii = self.stations.sif(du, self.mat.nu, self.sv["sif_method"])
        return k_ii[..., self.order], k_iii[..., self.order]

    def extrapolated(self, k_fine, k_coarse):
        """(K_II, K_III) at the stations, Richardson-extrapolated from this mesh's and the coarse mesh's."""
        n_f, n_c = self.case["mesh"]["n_front"], self.coarse.case["mesh"]["n_front"]
        return tuple(richardson.extrapolate(
            k_fine[i], richardson.front_interpolate(self.coarse.beta, k_coarse[i], self.beta, self.mesh.quarter, i),
            n_f, n_c) for i in (0, 1))

    def at_front(self, r_ii, r_iii):
        """(r_ii at β = 0, r_iii at β = 90°) from values at the sorted stations of the first quadrant
        (even extrapolation, sif.even_extrapolate)."""
        first = self.beta < np.pi / 2
        return (float(even_extrapolate(self.beta[first], r_ii[first], 0.0)),
                float(even_extrapolate(self.beta[first], r_iii[first], np.pi / 2)))

    def peak_at_front(self, grid, k_hat):
        """at_front of max over the period |K| / |K_static| from SIF harmonics (K_II, K_III), each (K, M)."""
        return self.at_front(*(_ratio(grid.peak(grid.to_samples(kh)), s) for kh, s in zip(k_hat, self.static)))

    def sif_group(self, r_ii, r_iii, data):
        at_0, at_90 = self.at_front(r_ii, r_iii)
        attrs = {"KII_max_over_static_beta0": at_0, "KIII_max_over_static_beta90": at_90,
                 "method": self.sv["sif_method"], "rows": self.sv["sif_rows"],
                 "richardson_n_front": self.case["mesh"]["richardson_n_front"]}
        root_a = self.tau * np.sqrt(self.a)
        data = {k: v * root_a if k.startswith("K") else v for k, v in data.items()}
        data.update({"beta_deg": np.degrees(self.beta), "KII_static": self.static[0] * root_a,
                     "KIII_static": self.static[1] * root_a, "KII_over_static": r_ii, "KIII_over_static": r_iii})
        return data, attrs

    def mesh_group(self):
        m = self.mesh
        return {"centroids": m.centroids * self.a, "areas": m.areas * self.a ** 2}, {"quarter": m.quarter}

    @property
    def du_scale(self):
        return self.tau * self.a / self.mat.mu


def _free_solve(st, comm):
    """Δu (N, 2) of the faces free of each other on st's mesh, and the timing of its phases."""
    op = st.operator()
    t0 = time.perf_counter()
    system = assembly.DenseSystem(comm, st.mesh.n, 2, op.block, real_problem=(st.k2a == 0))
    comm.Barrier()
    t1 = time.perf_counter()
    log(comm, f"assembled {system.n}x{system.n} in {t1 - t0:.2f} s")
    cond = factor_checked(system, 1, 0.0, comm)
    comm.Barrier()
    t2 = time.perf_counter()
    log(comm, f"factorised in {t2 - t1:.2f} s (1-norm condition estimate {cond:.3g})")
    du = system.solve(op.load(1.0)).reshape(-1, 2)
    t3 = time.perf_counter()
    system.destroy()
    return du, {"assembly": t1 - t0, "factorisation": t2 - t1, "lu": system.lu_seconds,
                "lu_gflops": assembly.lu_flops(system.n) / system.lu_seconds / 1e9,
                "solve": t3 - t2}


def no_contact(st, comm):
    du, timing = _free_solve(st, comm)
    du_coarse = None
    if st.coarse is not None:
        log(comm, f"Richardson extrapolation: coarse mesh n_front = {st.coarse.case['mesh']['n_front']}, "
                  f"{st.coarse.mesh.n} elements")
        t0 = time.perf_counter()
        du_coarse = _free_solve(st.coarse, comm)[0]
        timing["richardson_coarse"] = time.perf_counter() - t0
    return no_contact_groups(st, du, du_coarse), timing


def no_contact_groups(st, du, du_coarse=None):
    """Result groups of the no-contact solution Δu (N, 2) (units τa/μ); with the coarse mesh's Δu the
    SIFs are extrapolated (KII, KIII) and the main mesh's own kept (KII_mesh, KIII_mesh)."""
    k_ii, k_iii = st.sif(du)
    data = {"KII": k_ii, "KIII": k_iii}
    if du_coarse is not None:
        k_ii, k_iii = st.extrapolated((k_ii, k_iii), st.coarse.sif(du_coarse))
        data = {"KII": k_ii, "KIII": k_iii, "KII_mesh": data["KII"], "KIII_mesh": data["KIII"]}
    return {"mesh": st.mesh_group(),
            "solution": ({"du": du * st.du_scale}, {"omega": st.k2a * st.mat.c2 / st.a, "k2a": st.k2a}),
            "sif": st.sif_group(_ratio(k_ii, st.static[0]), _ratio(k_iii, st.static[1]), data)}


def _contact(st, comm):
    c = st.case["contact"]
    g = c["friction"] * c["normal_pressure"] / st.tau
    log(comm, f"contact: g = k_tau q_n / tau = {g:.6g}, {c['harmonics']} odd harmonics "
              f"(k <= {2 * c['harmonics'] - 1}), step {c['step']:g}, Anderson memory {c['anderson']}")
    t0 = time.perf_counter()
    grid, hset = st.contact_set(comm, log=lambda m: print(f"bie_mpi: {m}", flush=True))
    t1 = time.perf_counter()
    log(comm, f"projection loop on {grid.nt} time samples per period")
    state = friction.solve(hset, grid, st.mesh.n, g, c, comm, lambda m: log(comm, m))
    t2 = time.perf_counter()
    timing = {"assembly": hset.timing["assembly"], "factorisation": hset.timing["factorisation"],
              "setup": t1 - t0, "solve": t2 - t1, "iteration": (t2 - t1) / max(1, state["iterations"] if state else 1)}
    hset.destroy()
    if comm.rank != 0:
        return None, timing
    groups = contact_groups(st, grid, state, g)
    energy = groups["energy"][1]
    log(comm, f"friction loop: {state['iterations']} iterations, residual {state['history'][-1]:.3e}, "
              f"{'converged' if state['converged'] else 'NOT converged'}; energy in {energy['work_in']:.6g} = "
              f"dissipated {energy['dissipation']:.6g} + radiated {energy['radiated']:.6g} "
              f"+ numerical {energy['numerical']:.3g}")
    return groups, timing


def contact_groups(st, grid, state, g):
    """Result groups of one converged (or stopped) projection loop at friction strength g (rank 0)."""
    c = st.case["contact"]
    orders = grid.orders
    du_hat = state["du_hat"]
    k_hat = st.sif(du_hat)                                     # each (K, M), complex
    k_t = [grid.to_samples(kh) for kh in k_hat]               # (Nt, M)
    k_max = [grid.peak(kt) for kt in k_t]
    energy = friction.energy_balance(grid, st.mesh.areas, state, g)
    omega = st.k2a * st.mat.c2 / st.a
    t_s = grid.theta / omega if omega > 0 else grid.theta
    slip = grid.to_samples(du_hat)
    groups = {
        "mesh": st.mesh_group(),
        "solution": ({"du_hat": du_hat * st.du_scale, "orders": orders},
                     {"omega": omega, "k2a": st.k2a, "g_over_tau": g}),
        "time": ({"t": t_s, "theta": grid.theta, "slip": slip * st.du_scale, "traction": state["q"] * st.tau,
                  "slip_over_static_centre": slip / static_centre_slip(st.b / st.a, st.mat.nu)},
                 {"unit_t": "s" if omega > 0 else "rad (k2a = 0: quasi-static, time is the load phase)"}),
        "sif": st.sif_group(_ratio(k_max[0], st.static[0]), _ratio(k_max[1], st.static[1]),
                            {"KII_hat": k_hat[0], "KIII_hat": k_hat[1], "KII_t": k_t[0], "KIII_t": k_t[1]}),
        "convergence": ({"history": state["history"]},
                        {"iterations": state["iterations"], "converged": state["converged"],
                         "residual": state["history"][-1], "tol": c["tol"]}),
        "energy": ({}, energy),
    }
    return groups


def solve_case(case, comm):
    """Solve one case on `comm`; return the result groups on rank 0 (None elsewhere)."""
    t_start = time.perf_counter()
    st = Setting(case)
    log(comm, f"{st.mesh.n} elements ({st.sv['symmetry']}), {2 * st.mesh.n} complex unknowns per harmonic, "
              f"k2a = {st.k2a:g}, {comm.size} rank(s), PETSc scalar {np.dtype(PETSc.ScalarType).name}")
    run = no_contact if case["contact"] is None else _contact
    groups, timing = run(st, comm)
    timing["total"] = time.perf_counter() - t_start
    if comm.rank != 0:
        return None
    groups["timing"] = ({}, timing)
    a = groups["sif"][1]
    log(comm, f"K_II/K_st(β=0) = {a['KII_max_over_static_beta0']:.6f}, "
              f"K_III/K_st(β=90°) = {a['KIII_max_over_static_beta90']:.6f}; total {timing['total']:.2f} s")
    return groups


def provenance(case, comm):
    """Root attributes of every output file."""
    return {"bie_mpi_version": __version__, "case": casemod.dump(case),
            "petsc_version": "%d.%d.%d" % PETSc.Sys.getVersion(),
            "scalar_type": np.dtype(PETSc.ScalarType).name, "mpi_size": comm.size}


def run(case, comm):
    """Solve and write the output file on rank 0; raise NotConverged (every rank) after writing it."""
    groups = solve_case(case, comm)
    converged = True
    if comm.rank == 0:
        converged = bool(groups.get("convergence", ({}, {"converged": True}))[1]["converged"])
        output.write(case["output"]["path"], provenance(case, comm), groups)
        log(comm, f"wrote {case['output']['path']}")
    if not comm.bcast(converged, root=0):
        raise NotConverged(f"the friction loop did not reach contact.tol = {case['contact']['tol']:g} in "
                           f"contact.max_iter = {case['contact']['max_iter']} iterations; last state written "
                           f"with converged = false to {case['output']['path']}")
    return groups
