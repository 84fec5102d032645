"""Conditioning of the per-harmonic operators, and GMRES instead of LU.

    .venv/bin/python benchmarks/conditioning.py [--json benchmarks/results/conditioning.json]
        [--penny-n-front 56,64,96,128,192,256] [--ellipse-n-front 176,192,224,256,320]
        [--k2a 0,0.5,1,2,3,4,5,6] [--penny-k2a-n-front 128] [--ellipse-k2a-n-front 176]
        [--orders 1,3,5,9] [--restarts 10,30,200] [--pcs none,jacobi,bjacobi]

One rank (COMM_SELF). Per matrix H (k2a = 1 under refinement, then the k2a sweep on one mesh):
  cond1 exact ‖H‖₁‖H⁻¹‖₁ (numpy inverse), LAPACK ?gecon (solvers.conditioning.cond1_dense), the project's
  distributed lower bound (solvers.conditioning.cond1_rows via solvers.harmonics.factor_checked, as every run does),
  σ_min, σ_max (numpy SVD up to MAX_SVD_UNKNOWNS), and GMRES(restart) with each preconditioner:
  iterations, PETSc converged reason, time, and the SIF error against LU (of the last iterate
  when GMRES stops without converging). The fitted exponents p, q of cond1 ∝ n_front^p ∝ N^q
  (h ∝ 1/n_front, N ∝ n_front²) and of cond1 ∝ h_min^−p' (smallest element) are printed: a
  hypersingular operator (order 1) gives p = 1.
Contact: the shifted matrices S_k = H_k + γλ_k I of harmonic k at k2a = 1 (γ = contact.step,
λ_k = solvers.friction.TimeGrid.rate, the case defaults), cond1 of H_k and S_k (exact and cond1_rows).
a/b = 2 needs n_front ≥ 176 with the default 4 band rings (bem.mesh.min_n_front), the penny ≥ 56.
"""
import argparse
import os
import sys
import time

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402
from petsc4py import PETSc  # noqa: E402

sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # benchmarks/ when loaded by file (tests)
import harness  # noqa: E402

from bie_mpi.solvers import dense as assembly  # noqa: E402
from bie_mpi import config  # noqa: E402
from bie_mpi.solvers import conditioning  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.solvers.harmonics import factor_checked  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402

COMM = MPI.COMM_SELF
# Singular values by a full numpy SVD only up to this many unknowns: 2790 (penny, n_front 256)
# measured 6.4 s on one core; a/b = 2 at n_front 320 (~3800) would take ~15 s and 0.5 GB more.
MAX_SVD_UNKNOWNS = 3000
# GMRES stopping test: relative (preconditioned) residual, and the iteration cap that counts as failure.
RTOL, MAX_IT = 1e-10, 2000
# Sub-blocks of pc bjacobi on one rank (sub-solver LU): what `-pc_type bjacobi` gives on 2 ranks.
BJACOBI_BLOCKS = 2


def setting(aspect, n_front, k2a):
    """Setting of the default contact case (seed material, default mesh, solver and contact keys)
    at one mesh and k2a."""
    return Setting(config.build_case(aspect, k2a, friction=harness.CASE_FRICTION, mesh={"n_front": n_front}))


def system(st, block, k2a, shift=0.0):
    """DenseSystem (one rank) of the assembled block (2N, 2N), optionally shifted."""
    return assembly.DenseSystem(COMM, st.mesh.n, 2, lambda lo, hi: block[2 * lo:2 * hi],
                                real_problem=(k2a == 0), shift=shift)


def cond1_exact(a):
    """‖A‖₁ ‖A⁻¹‖₁ with the inverse from numpy."""
    return float(np.linalg.norm(a, 1) * np.linalg.norm(np.linalg.inv(a), 1))


def sif_error(st, du, ref):
    """max over both modes of max|K − K_ref| / max|K_ref| along the front."""
    k = st.sif(du.reshape(-1, 2))
    return float(max(np.abs(a - b).max() / np.abs(b).max() for a, b in zip(k, ref)))


def gmres(st, block, k2a, rhs, ref, restart, pc):
    """GMRES(restart) with preconditioner pc on H x = rhs: iterations, reason, SIF error against ref."""
    values = {"ksp_type": "gmres", "ksp_gmres_restart": restart, "pc_type": pc,
              "ksp_rtol": RTOL, "ksp_max_it": MAX_IT}
    if pc == "bjacobi":
        values.update({"pc_bjacobi_blocks": BJACOBI_BLOCKS, "sub_pc_type": "lu"})
    s = system(st, block, k2a)
    t0 = time.perf_counter()
    with harness.petsc_options(values):
        s.factor()
    try:
        x = s.solve(rhs)
    except RuntimeError:  # not converged: judge the last iterate
        x = s.x.getArray().copy()
    out = {"restart": restart, "pc": pc, "iterations": s.ksp.getIterationNumber(),
           "reason": int(s.ksp.getConvergedReason()), "time_s": time.perf_counter() - t0,
           "sif_err": sif_error(st, x, ref), "ksp": s.ksp.getType()}
    out["converged"] = out["reason"] > 0
    s.destroy()
    return out


def assemble(aspect, n_front, k2a):
    """(Setting, Operator, the whole complex matrix H (2N, 2N)) on this rank."""
    st = setting(aspect, n_front, k2a)
    op = st.operator()
    return st, op, op.block(0, st.mesh.n)


def lu(st, op, block, k2a):
    """LU as every run does it (solvers.harmonics.factor_checked): (cond1_rows, SIFs, Δu) for the uniform load."""
    s = system(st, block, k2a)
    est = factor_checked(s, 1, COMM)
    du = s.solve(op.load(1.0))
    s.destroy()
    return est, st.sif(du.reshape(-1, 2)), du


def study(aspect, n_front, k2a, restarts, pcs):
    """Condition numbers of H at (aspect, n_front, k2a) and the GMRES variants against LU."""
    t0 = time.perf_counter()
    st, op, block = assemble(aspect, n_front, k2a)
    row = {"a_over_b": 1 / aspect, "n_front": n_front, "N": st.mesh.n, "unknowns": 2 * st.mesh.n, "k2a": k2a,
           "h_min": float(np.sqrt(st.mesh.areas.min())), "h_median": float(np.sqrt(np.median(st.mesh.areas))),
           "assembly_s": time.perf_counter() - t0, "cond1_exact": cond1_exact(block),
           "cond1_gecon": conditioning.cond1_dense(block)}
    if block.shape[0] <= MAX_SVD_UNKNOWNS:
        sv = np.linalg.svd(block, compute_uv=False)
        row.update(sigma_max=float(sv[0]), sigma_min=float(sv[-1]))
    t0 = time.perf_counter()
    row["cond1_rows"], ref, _ = lu(st, op, block, k2a)
    row["lu_s"] = time.perf_counter() - t0
    row["gmres"] = [gmres(st, block, k2a, op.load(1.0), ref, r, pc) for r in restarts for pc in pcs]
    print_row(row)
    return row


def print_row(r):
    sv = f"σ_min {r['sigma_min']:.4f} σ_max {r['sigma_max']:.2f}" if "sigma_min" in r else "σ: skipped"
    print(f"a/b={r['a_over_b']:g} n_front={r['n_front']:4d} N={r['N']:5d} k2a={r['k2a']:<4g} cond1 exact "
          f"{r['cond1_exact']:8.2f} gecon {r['cond1_gecon']:8.2f} rows {r['cond1_rows']:8.2f} "
          f"(rows/exact {r['cond1_rows'] / r['cond1_exact']:.3f})  {sv}  LU {r['lu_s']:.2f} s", flush=True)
    for g in r["gmres"]:
        print(f"      gmres({g['restart']:3d}) pc {g['pc']:8s} {g['iterations']:5d} it  reason {g['reason']:3d} "
              f"{'ok ' if g['converged'] else 'FAIL'}  SIF err {g['sif_err']:.2e}  {g['time_s']:.2f} s", flush=True)


def contact(aspect, n_front, k2a, orders):
    """cond1 of H_k and S_k = H_k + γλ_k I for the given harmonic orders (case-default γ, K, min_ppw)."""
    st = setting(aspect, n_front, k2a)
    c = st.case["contact"]
    all_orders = odd_orders(c["harmonics"])
    shifts = c["step"] * friction.TimeGrid(all_orders).rate
    rows = []
    for k in orders:
        op = st.operator(k)
        shift = complex(shifts[list(all_orders).index(k)])
        if op.points_per_wavelength() < c["min_ppw"]:
            print(f"a/b={1 / aspect:g} k={k}: {op.points_per_wavelength():.1f} elements per wavelength < "
                  f"min_ppw {c['min_ppw']:g}: impedance closure, no matrix", flush=True)
            continue
        block = op.block(0, st.mesh.n)
        r = {"a_over_b": 1 / aspect, "n_front": n_front, "N": st.mesh.n, "k2a": k2a, "order": int(k),
             "frequency_k2a": k * k2a, "shift_re": shift.real, "shift_im": shift.imag,
             "ppw": op.points_per_wavelength(), "cond1_H": cond1_exact(block),
             "cond1_S": cond1_exact(block + shift * np.eye(block.shape[0]))}
        for key, sh in (("cond1_rows_H", 0.0), ("cond1_rows_S", shift)):
            s = system(st, block, k * k2a, shift=sh)
            r[key] = factor_checked(s, int(k), COMM)
            s.destroy()
        rows.append(r)
        print(f"a/b={r['a_over_b']:g} n_front={n_front} k={k:2d} (k·k2a={k * k2a:g}, shift γλ_k = {shift:.3f}): "
              f"cond1 H_k {r['cond1_H']:8.2f} (rows {r['cond1_rows_H']:7.2f})  S_k {r['cond1_S']:8.2f} "
              f"(rows {r['cond1_rows_S']:7.2f})  S/H {r['cond1_S'] / r['cond1_H']:.3f}", flush=True)
    return rows


def fit(rows, x):
    """Least-squares slope of log cond1_exact against log x(row)."""
    return float(np.polyfit(np.log([x(r) for r in rows]), np.log([r["cond1_exact"] for r in rows]), 1)[0])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", default=os.path.join("benchmarks", "results", "conditioning.json"))
    p.add_argument("--penny-n-front", type=harness.ints, default=harness.ints("56,64,96,128,192,256"))
    p.add_argument("--ellipse-n-front", type=harness.ints, default=harness.ints("176,192,224,256,320"))
    p.add_argument("--k2a", type=harness.floats, default=[0, 0.5, 1, 2, 3, 4, 5, 6])
    p.add_argument("--penny-k2a-n-front", type=int, default=128)
    p.add_argument("--ellipse-k2a-n-front", type=int, default=176)
    p.add_argument("--orders", type=harness.ints, default=harness.ints("1,3,5,9"))
    p.add_argument("--restarts", type=harness.ints, default=harness.ints("10,30,200"))
    p.add_argument("--pcs", type=lambda s: s.split(","), default=["none", "jacobi", "bjacobi"])
    args = p.parse_args()
    shapes = [(1.0, args.penny_n_front, args.penny_k2a_n_front), (0.5, args.ellipse_n_front, args.ellipse_k2a_n_front)]
    out = {"settings": {"rtol": RTOL, "max_it": MAX_IT, "bjacobi_blocks": BJACOBI_BLOCKS, "refinement_k2a": 1.0,
                        "restarts": args.restarts, "pcs": args.pcs, "ranks": COMM.size,
                        "petsc_version": "%d.%d.%d" % PETSc.Sys.getVersion()},
           "refinement": [], "frequency": [], "contact": [], "fits": []}
    for aspect, n_fronts, _ in shapes:
        rows = [study(aspect, nf, 1.0, args.restarts, args.pcs) for nf in n_fronts]
        out["refinement"] += rows
        f = {"a_over_b": 1 / aspect, "p_n_front": fit(rows, lambda r: r["n_front"]),
             "q_N": fit(rows, lambda r: r["N"]), "p_h_min": fit(rows, lambda r: 1 / r["h_min"])}
        out["fits"].append(f)
        print(f"a/b={1 / aspect:g}: cond1 ∝ n_front^{f['p_n_front']:.3f} (h ∝ 1/n_front), ∝ N^{f['q_N']:.3f}, "
              f"∝ (1/h_min)^{f['p_h_min']:.3f} (h_min = √(smallest element area))", flush=True)
    for aspect, _, nf in shapes:
        out["frequency"] += [study(aspect, nf, k2a, args.restarts, args.pcs) for k2a in args.k2a]
        out["contact"] += contact(aspect, nf, 1.0, args.orders)
    harness.write_json(args.json, out)
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
