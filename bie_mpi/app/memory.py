"""Memory a case needs per rank, estimated before anything is assembled (rank 0, from the built mesh).

What a rank holds for one harmonic (solvers.dense.DenseSystem, solvers.harmonics.HarmonicSet), with the 2N×2N
operator (2 unknowns per element, N = bem.mesh.build(case).n) split by rows over the p ranks of its
group, one *unit* = 16 B × (2N)² / p (this rank's rows as complex numbers):

- the numpy rows block, kept for the products H·y: 1 unit (complex numpy in every build);
- the PETSc matrix handed to KSP, factorised in place (solvers.dense._factor_in_place): c units,
  c = 1 in a complex build, 2 in a real build that embeds a complex problem (x + iy ↦ (x, y):
  4 real entries of 8 B per complex entry), 1/2 for a real (static) problem in a real build;
- assembly temporaries (kernel values, the shifted copy) ≈ 1 unit; on several ranks the rows go
  straight into the MATSCALAPACK matrix (no MPIDense copy, no conversion), and the LU's ScaLAPACK
  working memory with the condition estimate's |H| add ≈ ¾ unit (SCALAPACK_WORK);
- with contact and several dynamic harmonics on the group, the static rows they share (real,
  bem.operator.Operator static_cache): ½ unit until the last harmonic is assembled.

Peak per rank = BASE (BASE_WEIGHTED where bem.compiled is loaded) + unit × (K_g (1 + c) + 1 + ¾ [p > 1] [+ ½]), K_g = harmonics on the rank's group:
1 without contact; with contact the resolved odd harmonics (elements per shear wavelength ≥
contact.min_ppw and contact.closure_from, as HarmonicSet decides; the rest take the impedance closure and cost nothing) dealt
to G = min(ranks, resolved) groups round-robin. At k2a = 0 every harmonic shares one rows block.
With contact add CONTACT_BASE. The estimate against measured peaks: docs/performance.md, "Memory model".
The `-bie_mat_type aij` (MUMPS) route stores the dense matrix sparse and needs more than this estimate.

The node total is the per-rank peak times the ranks sharing rank 0's node (MPI COMM_TYPE_SHARED),
compared with MemAvailable from /proc/meminfo.
"""
import numpy as np

from .. import config
from ..config.schema import EDGE_KS
from ..bem.basis import points_per_element
from ..solvers.closure import closed_orders
from ..solvers.friction import odd_orders

# Per harmonic after a group's first, with contact: what a rank holds beyond the rows and the factor
# [units]. Measured, not yet explained: a seed-sweep task (16 harmonics, 8 per rank) grew by 2.7
# units per harmonic where the rows and the in-place factor make 2, and 0 beyond them when the same
# systems were built outside HarmonicSet (docs/performance.md, "Memory model").
HARMONIC_EXTRA = 0.7
# The static rows shared by the harmonics of a contact run while they are assembled (real: ½ unit).
STATIC_SHARE = 0.5
# Several ranks: ScaLAPACK's working memory during the LU and the condition estimate's |H| [units]:
# the measured peaks less the 3 units of rows, matrix and temporaries, with a margin
# (measured: docs/performance.md, "Memory model").
SCALAPACK_WORK = 0.75
# Interpreter, numpy, MPI, PETSc, mesh and operator tables per rank [B], rounded up from the measured
# value (docs/performance.md, "Memory model").
BASE = 0.2e9
# The same for the runs that load numba, llvmlite and the compiled loops (bem.compiled: +0.10 GB): the
# √-weighted families, and piecewise constants at k2a > 0 (their dynamic remainder); measured 0.21 GB
# on a tiny mesh, rounded up (docs/performance.md, "Memory model").
BASE_WEIGHTED = 0.22e9
# With contact, the impedance closure, the time grid and the loop's bookkeeping on top of BASE [B]
# (measured: docs/performance.md, "Memory model"), plus LOOP_ARRAYS sample arrays (Nt, N, 2) of the
# loop's state: z, q, y, f, their temporaries and Anderson's 2m history.
CONTACT_BASE = 0.03e9
# A lifted harmonic (contact.lift) beyond its factor's c units [units of its 2 n_F unknowns]: rows 1, F's static
# rows ½, assembly temporaries 1, the condition estimate's |H| ½ (measured peak 0.768 GB on one rank, penny k2a 3,
# n_front 40, k = 7 lifted to 96 of 2676 unknowns, against 0.769 GB by these 3 units), with ½ of margin.
LIFT_EXTRA = 3.5
LOOP_ARRAYS = 8
GB = 1e9


def available_bytes(meminfo="/proc/meminfo"):
    """MemAvailable of this node [B], or None where /proc/meminfo has no such line (not Linux)."""
    try:
        with open(meminfo) as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def resolved_harmonics(case, mesh):
    """How many odd harmonics get an assembled, factorised system on the mesh (as solvers.harmonics.HarmonicSet
    decides; the lifted ones, lifted_unknowns, not counted)."""
    c = case["contact"]
    if c is None:
        return 1
    orders = odd_orders(c["harmonics"])
    return len(orders) - len(closed_orders(mesh.points_per_wavelength, case["load"]["k2a"], orders, c["min_ppw"], c["closure_from"], EDGE_KS))


def lifted_unknowns(case):
    """(lifted harmonics, unknowns of each on its finer mesh) of contact.lift (app.lift, app.setting.Setting.lifts)."""
    lifted = config.lifted_orders(case)
    if not lifted:
        return 0, 0
    from ..bem import mesh as meshmod
    fine = config.lift_case(case, max(lifted))
    return len(lifted), 2 * meshmod.build(fine).n * points_per_element(case["mesh"]["element"])


def estimate(case, mesh, ranks, complex_build=True, free_system=False):
    """Peak bytes per rank (the worst rank) and what it is made of, as a dict. free_system: H_1 is
    also factorised unshifted (a sweep task's no-contact curve beside its friction runs), c more
    units on the first harmonic's group when the contact shift is non-zero. With
    contact.error_estimate: refine the largest of this mesh's, the 2K harmonics' on it while the run's are
    still held (app.estimate builds them from the run's rows, then frees the run's) and the refined mesh's (on 2K
    too: config.refined_case)."""
    out = _estimate(case, mesh, ranks, complex_build, free_system)
    if case["contact"] is not None and case["contact"].get("error_estimate") == "refine":
        from ..bem import mesh as meshmod
        both = _estimate(config.doubled_harmonics(case), mesh, ranks, complex_build, free_system)
        both = {**both, "per_rank": both["per_rank"] + out["matrices"]}
        fine = config.refined_case(case)
        other = _estimate(fine, meshmod.build(fine), ranks, complex_build, free_system)
        out = max(out, both, other, key=lambda e: e["per_rank"])
    return out


def _estimate(case, mesh, ranks, complex_build, free_system):
    n_el = mesh.n * points_per_element(case["mesh"]["element"])   # unknown points
    unknowns = 2 * n_el
    k_res = resolved_harmonics(case, mesh)
    k2a = case["load"]["k2a"]
    contact = case["contact"] is not None
    real_problem = k2a == 0  # the static operator is real; with contact the shift γλ_k is imaginary
    shifted_complex = contact and case["contact"]["step"] > 0
    if complex_build:
        c = 1.0
    elif real_problem and not shifted_complex:
        c = 0.5
    else:
        c = 2.0
    groups = max(1, min(ranks, k_res))
    worst = 0.0
    worst_kg, worst_p = 1, ranks
    for color in range(groups):
        p = len(range(color, ranks, groups))                 # ranks of this group (rank % groups == color)
        k_g = len(range(color, k_res, groups)) if k_res else 0  # harmonics dealt to this group
        unit = 16.0 * unknowns ** 2 / p
        blocks = min(k_g, 1) if real_problem else k_g
        static = STATIC_SHARE if (contact and k_g > 1 and not real_problem) else 0.0
        free = c if (free_system and contact and shifted_complex and color == 0) else 0.0
        extra = HARMONIC_EXTRA * (k_g - 1) if contact and k_g > 1 else 0.0
        units = (blocks + k_g * c + free + 1.0 + (SCALAPACK_WORK if p > 1 else 0.0) + static + extra) if k_g else 0.0
        if unit * units > worst:
            worst, worst_kg, worst_p = unit * units, k_g, p
    compiled = case["mesh"]["element"] != "constant" or case["load"]["k2a"] > 0
    base = BASE_WEIGHTED if compiled else BASE
    loop = 0.0
    if contact:
        c_ = case["contact"]
        loop = CONTACT_BASE + (LOOP_ARRAYS + 2 * c_["anderson"]) * 8.0 * 4 * c_["harmonics"] * unknowns
    n_lift, n_fine = lifted_unknowns(case)
    # each lifted system on the worst group (a bound) in units of its own size: its rows, its factor, F's static rows
    # while assembled, the temporaries of assembly and of the condition estimate, LIFT_EXTRA in all with c; and the
    # transfers P, R and P R (8 B each, n_F × n_C, n_C × n_F, n_F × n_F per component)
    worst += n_lift * 16.0 * n_fine ** 2 / worst_p * (LIFT_EXTRA + c) if n_lift else 0.0
    worst += 8.0 * (n_fine * unknowns / 2 + (n_fine / 2) ** 2) if n_lift else 0.0
    return {"per_rank": base + loop + worst, "matrices": worst, "unknowns": unknowns, "harmonics": k_res,
            "harmonics_per_group": worst_kg, "ranks_per_group": worst_p, "groups": groups, "lifted": n_lift,
            "lifted_unknowns": n_fine}


def check(case, mesh, ranks, ranks_on_node, allow, complex_build=True, available=None):
    """(info line, refusal or None): the estimate for the log, and a one-line refusal when the ranks
    on this node need more than MemAvailable (None when allowed, or when the memory is unknown)."""
    est = estimate(case, mesh, ranks, complex_build)
    need = est["per_rank"] * ranks_on_node
    avail = available_bytes() if available is None else available
    what = (f"{est['unknowns']} complex unknowns per harmonic, {est['harmonics']} assembled harmonic(s), "
            f"{est['harmonics_per_group']} per group of {est['ranks_per_group']} rank(s)"
            + (f", {est['lifted']} lifted of {est['lifted_unknowns']} complex unknowns" if est.get("lifted") else ""))
    info = (f"memory: about {est['per_rank'] / GB:.3g} GB per rank, {need / GB:.3g} GB for the "
            f"{ranks_on_node} rank(s) on this node ({what}); "
            + (f"{avail / GB:.3g} GB available" if avail else "available memory unknown"))
    refusal = None
    if avail and need > avail and not allow:
        refusal = (f"memory: the case needs about {need / GB:.3g} GB on this node ({est['per_rank'] / GB:.3g} GB "
                   f"per rank x {ranks_on_node} rank(s); {what}) but {avail / GB:.3g} GB is available "
                   f"(MemAvailable); use a coarser mesh.n_front, more nodes, or pass --allow-memory")
    return info, refusal, est
