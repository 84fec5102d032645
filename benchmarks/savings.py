"""What each reduction of the model saves, measured: "model no more than a scene needs".

    mpirun -n 2 .venv/bin/python benchmarks/savings.py [--n-front 128] [--k2a 1] [--json PATH]

1. Quarter symmetry: the no-contact case on the quadrant (mirror images folded into the columns)
   against the whole crack: assembly, LU, total time and the matrix memory (bytes of one complex
   operator per rank).
2. Odd harmonics only: the contact set-up (assembly + LU of every resolved harmonic) for the odd
   orders 1, 3, …, 2K−1 against all orders 1 … 2K (what a solver not using the half-wave symmetry
   of the load and friction law would factorise).
3. Decoupled normal problem: LU of the 2N × 2N tangential system against a 3N × 3N system (Δu1,
   Δu2, Δu3 coupled), both dense complex through the same DenseSystem path (a random diagonally
   dominant matrix of that size: only the cost is measured here, not physics).
4. Static part shared by the harmonics: the contact set-up with the static rows computed once
   (Setting.static_cache) against once per harmonic.
5. Factorisation reuse: the contact loop (K = 16, g = 0.3) with one LU per harmonic against
   refactorising every harmonic at every iteration (iterations × measured LU time), and one
   set-up shared by three friction values (a sweep task) against three set-ups.
"""
import argparse

import bie_mpi  # noqa: F401  (first: picks the PETSc build and BLAS threads)
import numpy as np
import petsc4py

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from bie_mpi.solvers import dense as assembly  # noqa: E402
from bie_mpi import config  # noqa: E402
from bie_mpi.solvers import friction  # noqa: E402
from bie_mpi.app.setting import Setting  # noqa: E402
from bie_mpi.solvers.harmonics import HarmonicSet  # noqa: E402
from bie_mpi.solvers.friction import odd_orders  # noqa: E402
import harness  # noqa: E402

# Friction strengths g = kτ q_n/τ of the reuse study (one set-up, three loops: a sweep task).
FRICTIONS = (0.02, 0.3, 0.9)
# ScaLAPACK row/column block of both systems of the normal-coupling study (on several ranks): rows
# are dealt by whole elements, so the block must be a multiple of 2 and of 3 (the default, 64, is not).
NORMAL_BLOCK = 48
# Odd harmonics of the harmonics studies (2, 3, 4): K = 4, i.e. orders 1, 3, 5, 7 against 1 … 8.
STUDY_HARMONICS = 4


def make_case(n_front, k2a, symmetry="quarter", harmonics=None):
    """The penny on one mesh (no two-mesh extrapolation); with `harmonics`, a contact case."""
    keys = dict(mesh={"n_front": n_front}, solver={"symmetry": symmetry})
    if harmonics:
        return config.build_case(1.0, k2a, friction=harness.CASE_FRICTION, contact={"harmonics": harmonics}, **keys)
    return config.build_case(1.0, k2a, **keys)


def symmetry(n_front, k2a, comm):
    out = {}
    for sym in ("quarter", "full"):
        st = Setting(make_case(n_front, k2a, sym))
        op = st.operator()
        t_asm, system = harness.wall(comm, lambda: assembly.DenseSystem(comm, st.mesh.n, 2, op.block, real_problem=False))
        t_lu, _ = harness.wall(comm, system.factor)
        out[sym] = {"unknowns": system.n, "assembly_s": t_asm, "lu_s": t_lu,
                    "matrix_gb_per_rank": system.block.nbytes / 1e9}
        system.destroy()
    return out


def harmonic_setup(orders, st, comm):
    st.release_static()                        # every set-up computes its static rows afresh
    grid_rate = friction.TimeGrid(orders).rate
    closed = st.closed_orders(orders)
    t, hset = harness.wall(comm, lambda: HarmonicSet(comm, st.operator, st.mesh.n, orders, grid_rate, closed))
    n = len(hset.resolved)
    hset.destroy()
    return {"orders": [int(k) for k in orders], "resolved": n, "setup_s": t}


def normal_coupling(n_el, comm):
    rng = np.random.default_rng(0)
    out = {}
    for dof in (2, 3):
        def fill(lo, hi, dof=dof):
            block = rng.standard_normal(((hi - lo) * dof, n_el * dof)) * (1 + 0j)
            block[np.arange((hi - lo) * dof), lo * dof + np.arange((hi - lo) * dof)] += n_el * dof
            return block
        with harness.petsc_options({"mat_scalapack_block_sizes": f"{NORMAL_BLOCK},{NORMAL_BLOCK}"}):
            system = assembly.DenseSystem(comm, n_el, dof, fill, real_problem=False)
        t, _ = harness.wall(comm, system.factor)
        out[f"{dof}N"] = {"unknowns": system.n, "lu_s": t, "matrix_gb_per_rank": system.block.nbytes / 1e9}
        system.destroy()
    return out


def reuse(n_front, k2a, comm):
    case = make_case(n_front, k2a, harmonics=config.default("contact", "harmonics"))
    st, c = Setting(case), case["contact"]
    t_setup, (grid, hset) = harness.wall(comm, lambda: st.contact_set(comm))
    lu = comm.allreduce(sum(h["lu"] for h in hset.per_harmonic.values()), op=MPI.MAX)
    loops = []
    for g in FRICTIONS:
        t, state = harness.wall(comm, lambda: friction.solve(hset, grid, st.mesh.n, g, c, comm, lambda m: None))
        loops.append({"g": g, "loop_s": t, "iterations": comm.bcast(state["iterations"] if comm.rank == 0 else None)})
    hset.destroy()
    return {"setup_s": t_setup, "lu_wall_s": lu, "resolved": len(hset.resolved), "loops": loops}


def table(res):
    """Rows (reduction, size, measured saving) of the summary table."""
    s, n, r = res["symmetry"], res["normal"], res["reuse"]
    q, f = s["quarter"], s["full"]
    it = sum(x["iterations"] for x in r["loops"])
    loops = sum(x["loop_s"] for x in r["loops"])
    rows = [
        ("quarter symmetry", f"{f['unknowns']} → {q['unknowns']} unknowns",
         f"assembly ×{f['assembly_s'] / q['assembly_s']:.1f}, LU ×{f['lu_s'] / q['lu_s']:.1f}, "
         f"memory ×{f['matrix_gb_per_rank'] / q['matrix_gb_per_rank']:.0f}"),
        ("odd harmonics only", f"{len(res['all_orders']['orders'])} → {len(res['odd_only']['orders'])} orders "
         f"({res['all_orders']['resolved']} → {res['odd_only']['resolved']} factorised)",
         f"set-up ×{res['all_orders']['setup_s'] / res['odd_only']['setup_s']:.1f}"),
        ("static part shared by the harmonics", f"{res['odd_only']['resolved']} harmonics assembled",
         f"set-up ×{res['static_per_harmonic']['setup_s'] / res['odd_only']['setup_s']:.2f}"),
        ("decoupled normal problem", f"{n['3N']['unknowns']} → {n['2N']['unknowns']} unknowns",
         f"LU ×{n['3N']['lu_s'] / n['2N']['lu_s']:.1f}, memory ×{n['3N']['matrix_gb_per_rank'] / n['2N']['matrix_gb_per_rank']:.2f}"),
        ("one LU per harmonic, all iterations", f"{it} iterations over {len(FRICTIONS)} friction values",
         f"×{(it * r['lu_wall_s'] + loops) / (r['lu_wall_s'] + loops):.0f} (refactorising each iteration: "
         f"{it * r['lu_wall_s']:.0f} s of LU against {r['lu_wall_s']:.1f} s)"),
        ("one set-up for all friction values", f"{len(FRICTIONS)} friction values per task",
         f"×{(len(FRICTIONS) * r['setup_s'] + loops) / (r['setup_s'] + loops):.2f} (set-up {r['setup_s']:.1f} s, "
         f"loops {loops:.1f} s)"),
    ]
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n-front", type=int, default=128)
    p.add_argument("--k2a", type=float, default=1.0)
    p.add_argument("--json")
    args = p.parse_args()
    comm = MPI.COMM_WORLD
    res = {"n_front": args.n_front, "k2a": args.k2a, "ranks": comm.size}
    res["symmetry"] = symmetry(args.n_front, args.k2a, comm)
    st = Setting(make_case(args.n_front, args.k2a, harmonics=STUDY_HARMONICS))
    res["odd_only"] = harmonic_setup(odd_orders(STUDY_HARMONICS), st, comm)
    res["all_orders"] = harmonic_setup(np.arange(1, 2 * STUDY_HARMONICS + 1), st, comm)
    st.static_cache = None
    res["static_per_harmonic"] = harmonic_setup(odd_orders(STUDY_HARMONICS), st, comm)
    res["normal"] = normal_coupling(st.mesh.n, comm)
    res["reuse"] = reuse(args.n_front, args.k2a, comm)
    if comm.rank != 0:
        return
    res["table"] = rows = table(res)
    print(f"savings, penny, n_front {args.n_front}, k2a {args.k2a:g}, {comm.size} ranks")
    print("| reduction | size | measured saving |\n|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    if args.json:
        harness.write_json(args.json, res)


if __name__ == "__main__":
    main()
