"""Result groups {name: (datasets, attrs)} of one solve, scaled back to SI units, for the writer.

Internally lengths are in a, tractions in τ, Δu in τa/μ: Δu is scaled by τa/μ, tractions by τ,
K by τ√a. `st` is the problem set-up (app.setting.Setting: mesh, stations, static SIFs, scales).
The layout these groups make in the file (every dataset's dims, units, description) is results.layout,
summed up in results.writer; the contact /sif group repeats orders and theta, the coordinates of its
harmonics and samples, so that it is labelled on its own.
"""
import numpy as np

from ..solvers import friction
from .sif import static_centre_slip

# |K_static| below this fraction of its maximum counts as zero (ratio reported as NaN).
STATIC_ZERO = 1e-9


def ratio_to_static(k, static):
    """|K| / |K_static|, NaN where K_static = 0."""
    s = np.abs(static)
    out = np.full(np.shape(k), np.nan)
    ok = s > STATIC_ZERO * max(s.max(), 1e-300)
    out[..., ok] = np.abs(k[..., ok]) / s[ok]
    return out


def sif_group(st, r_ii, r_iii, data):
    """/sif: K datasets (units τ√a in, Pa √m out), the ratios r at the stations and their front values."""
    at_0, at_90 = st.at_front(r_ii, r_iii)
    attrs = {"KII_max_over_static_beta0": at_0, "KIII_max_over_static_beta90": at_90,
             "method": st.sv["sif_method"] if st.basis is None else "phi_at_front", "rows": st.sv["sif_rows"]}
    root_a = st.tau * np.sqrt(st.a)
    data = {k: v * root_a if k.startswith("K") else v for k, v in data.items()}
    data.update({"beta_deg": np.degrees(st.beta), "KII_static": st.static[0] * root_a,
                 "KIII_static": st.static[1] * root_a, "KII_over_static": r_ii, "KIII_over_static": r_iii})
    return data, attrs


def mesh_group(st):
    m = st.mesh
    return ({"centroids": st.points * st.a, "areas": st.areas * st.a ** 2},
            {"quarter": m.quarter, "element": st.case["mesh"]["element"], "points_per_element": st.n // m.n})


def no_contact_groups(st, du):
    """Result groups of the no-contact solution Δu (N, 2) (units τa/μ)."""
    k_ii, k_iii = st.sif(du)
    data = {"KII": k_ii, "KIII": k_iii}
    return {"mesh": mesh_group(st),
            "solution": ({"du": du * st.du_scale}, {"omega": st.omega, "k2a": st.k2a}),
            "sif": sif_group(st, ratio_to_static(k_ii, st.static[0]), ratio_to_static(k_iii, st.static[1]), data)}


def contact_groups(st, grid, state, g):
    """Result groups of one converged (or stopped) projection loop at friction strength g (rank 0)."""
    c = st.case["contact"]
    du_hat = state["du_hat"]
    k_hat = st.sif(du_hat, grid.orders, fine=state.get("du_fine"))     # each (K, M), complex
    k_t = [grid.to_samples(kh) for kh in k_hat]               # (Nt, M)
    k_max = [grid.peak(kt) for kt in k_t]
    energy = friction.energy_balance(grid, st.areas, state, g)
    omega = st.omega
    t_s = grid.theta / omega if omega > 0 else grid.theta
    slip = grid.to_samples(du_hat)
    return {
        "mesh": mesh_group(st),
        "solution": ({"du_hat": du_hat * st.du_scale, "orders": grid.orders},
                     {"omega": omega, "k2a": st.k2a, "g_over_tau": g, "lifted_orders": np.array(sorted(state.get("du_fine", {})), dtype=int),
                      "lift_n_front": st.fine.case["mesh"]["n_front"] if state.get("du_fine") else 0}),
        "time": ({"t": t_s, "theta": grid.theta, "slip": slip * st.du_scale, "traction": state["q"] * st.tau,
                  "slip_over_static_centre": slip / static_centre_slip(st.b / st.a, st.mat.nu)},
                 {"unit_t": "s" if omega > 0 else "rad (k2a = 0: quasi-static, time is the load phase)"}),
        "sif": sif_group(st, ratio_to_static(k_max[0], st.static[0]), ratio_to_static(k_max[1], st.static[1]),
                         {"KII_hat": k_hat[0], "KIII_hat": k_hat[1], "KII_t": k_t[0], "KIII_t": k_t[1],
                          "orders": grid.orders, "theta": grid.theta}),
        "convergence": ({"history": state["history"]},
                        {"iterations": state["iterations"], "converged": state["converged"],
                         "residual": state["history"][-1], "tol": c["tol"], "stopped": state["stopped"]}),
        "energy": ({}, energy),
    }
