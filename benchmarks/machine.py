"""Speed benchmark of this machine (run by hand, never in CI's timed path).

    python -m bie_mpi.bench [--sizes 64,96,128,192,256,384] [--ranks 1,2] [--full-sizes 64,96,128]
                            [--aspect 1] [--k2a 1] [--harmonics 2] [--g 0.3] [--json PATH]

For every rank count R and mesh size (mesh.n_front) the driver starts one MPI job
`mpirun -n R python -m bie_mpi.bench worker ...` (one job per configuration, so its peak RSS is its
own) that measures, in this order:
  1. the ceiling: dense complex matrix multiply (zgemm, n = GEMM_N, all ranks at once, one BLAS
     thread each), 8n³ flops per product; the job's rate is the sum over its ranks;
  2. the no-contact case (the default case at that size, one harmonic, LU over all R ranks), run
     NO_CONTACT_REPEATS times in the job and each phase's best kept, as for the ceiling (every LU
     time is kept too: lu_samples_s):
     assembly (on several ranks straight into ScaLAPACK's block-cyclic rows), LU (8/3 n³ flops for
     n complex unknowns), condition estimate, solve, HDF5 output;
  3. the contact case with `--harmonics` odd harmonics: per harmonic assembly and LU (each on its
     group of ranks, solvers.harmonics.HarmonicSet), the projection loop (iterations, time per iteration),
     one bare back-substitution pass `HarmonicSet.apply` (what an iteration must cost), output.
The driver fits time ∝ N^p per phase over the sizes (least squares in log–log over the
FIT_POINTS largest), compares quarter-symmetry runs with the full crack at `--full-sizes` (time
and memory ratios, on the largest rank count), prints tables and writes JSON: the headline keys
(gemm_gflops, lu_gflops, assembly_s, factor_s, iteration_s, total_s, n_unknowns, ranks) are the
no-contact case at the default size (or the largest size run) on the largest rank count, with
iteration_s from the contact case there; `runs`, `fits`, `symmetry` hold everything else.
"""
import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

# Complex GEMM size of the ceiling measurement: large enough to reach the BLAS plateau (≈ 1 s);
# a GEMM_WARMUP-sized product runs first, untimed (warm-up).
GEMM_N, GEMM_WARMUP = 2048, 256
# Growth exponents are fitted over this many of the largest sizes (small sizes are overhead-bound).
FIT_POINTS = 4
# Runs of the no-contact case per job; each phase reports its best (single runs of a 0.5 s LU on
# two ranks moved by up to 20 % between jobs, the ceiling is a best of 2 as well).
NO_CONTACT_REPEATS = 2
# Seconds one worker job may take before the driver gives up on it.
WORKER_TIMEOUT = 3600


def _case(n_front, symmetry, aspect, k2a, harmonics, g, out):
    """(no-contact case, contact case) of the benchmark at one mesh."""
    from bie_mpi import config
    keys = dict(mesh={"n_front": n_front}, solver={"symmetry": symmetry}, output={"path": out})
    return (config.build_case(aspect, k2a, **keys),
            config.build_case(aspect, k2a, friction=g, contact={"harmonics": harmonics}, **keys))


def _gemm(comm, n=GEMM_N):
    """Sum over ranks of the zgemm rate [GFLOP/s] of n × n products, every rank multiplying at the same time."""
    import numpy as np
    rng = np.random.default_rng(comm.rank)
    a = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    b = a.T.copy()
    a[:GEMM_WARMUP, :GEMM_WARMUP] @ b[:GEMM_WARMUP, :GEMM_WARMUP]       # (clipped to n for a smaller n)
    best = float("inf")
    for _ in range(2):
        comm.Barrier()
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    rates = comm.allgather(8.0 * n ** 3 / best / 1e9)
    return {"gflops": float(sum(rates)), "per_rank": [float(r) for r in rates], "n": n}


def _timed_write(path, case, comm, groups):
    from bie_mpi.app.provenance import provenance
    from bie_mpi.results import writer
    t0 = time.perf_counter()
    if comm.rank == 0:
        writer.write(path, provenance(case, comm), groups)
    comm.Barrier()
    return time.perf_counter() - t0


def _no_contact(case, comm, path):
    from bie_mpi.app.drivers import solve_case
    t0 = time.perf_counter()
    groups = solve_case(case, comm)
    total = time.perf_counter() - t0
    t = comm.bcast(groups["timing"][1] if comm.rank == 0 else None, root=0)
    out_s = _timed_write(path, case, comm, groups)
    return {"assembly_s": t["assembly"], "lu_s": t["lu"], "factor_s": t["factorisation"],
            "lu_gflops": t["lu_gflops"],
            "solve_s": t["solve"], "output_s": out_s, "total_s": total + out_s}


def _no_contact_best(case, comm, path):
    """_no_contact NO_CONTACT_REPEATS times: each figure its best (least seconds, most GF/s)."""
    runs = [_no_contact(case, comm, path) for _ in range(NO_CONTACT_REPEATS)]
    best = {k: (max if k.endswith("gflops") else min)(r[k] for r in runs) for k in runs[0]}
    best["lu_samples_s"] = [r["lu_s"] for r in runs]
    return best


def _contact(case, comm, path):
    import numpy as np
    from mpi4py import MPI
    from bie_mpi.app.setting import Setting
    from bie_mpi.results.groups import contact_groups
    from bie_mpi.solvers import dense, friction
    c = case["contact"]
    t0 = time.perf_counter()
    st = Setting(case)
    grid, hset = st.contact_set(comm)
    t1 = time.perf_counter()
    per = {}
    for part in comm.allgather(hset.per_harmonic if hset.group.rank == 0 else {}):
        per.update(part)
    harmonics = [{"order": k, "assembly_s": v["assembly"], "lu_s": v["lu"], "unknowns": v["unknowns"],
                  "ranks": v["ranks"], "lu_gflops": dense.lu_flops(v["unknowns"]) / v["lu"] / 1e9}
                 for k, v in sorted(per.items())]
    g = st.g
    state = friction.solve(hset, grid, st.mesh.n, g, c, comm, lambda m: None)
    t2 = time.perf_counter()
    rhs = np.ones((len(grid.orders), 2 * st.mesh.n), dtype=complex) if comm.rank == 0 else None
    comm.Barrier()
    t3 = time.perf_counter()
    hset.apply(rhs)
    apply_s = time.perf_counter() - t3
    iterations = comm.bcast(state["iterations"] if comm.rank == 0 else None, root=0)
    lu_wall = comm.allreduce(sum(h["lu"] for h in hset.per_harmonic.values()), op=MPI.MAX)
    asm_wall = comm.allreduce(sum(h["assembly"] for h in hset.per_harmonic.values()), op=MPI.MAX)
    hset.destroy()
    groups = contact_groups(st, grid, state, g) if comm.rank == 0 else None
    out_s = _timed_write(path, case, comm, groups)
    flops = sum(dense.lu_flops(h["unknowns"]) for h in harmonics)
    return {"harmonics": harmonics, "resolved": len(harmonics), "assembly_s": asm_wall, "lu_s": lu_wall,
            "setup_s": t1 - t0, "lu_gflops": flops / lu_wall / 1e9 if lu_wall else 0.0,
            "iterations": iterations, "loop_s": t2 - t1, "iteration_s": (t2 - t1) / max(iterations, 1),
            "apply_s": apply_s, "output_s": out_s, "total_s": time.perf_counter() - t0}


def worker(args):
    """One configuration under mpirun; rank 0 writes its figures to args.out (JSON)."""
    import petsc4py
    petsc4py.init([])
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    with tempfile.TemporaryDirectory() as tmp:
        tmp = comm.bcast(tmp, root=0)
        free, contact = _case(args.n_front, args.symmetry, args.aspect, args.k2a, args.harmonics, args.g,
                              os.path.join(tmp, "bench.h5"))
        from bie_mpi.bem import mesh as meshmod
        n_el = meshmod.build(free).n
        fig = {"n_front": args.n_front, "symmetry": args.symmetry, "ranks": comm.size, "aspect": args.aspect,
               "k2a": args.k2a, "n_elements": n_el, "n_unknowns": 2 * n_el, "gemm": _gemm(comm, args.gemm_n),
               "no_contact": _no_contact_best(free, comm, os.path.join(tmp, "free.h5")),
               "contact": _contact(contact, comm, os.path.join(tmp, "contact.h5"))}
        rss = comm.gather(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, root=0)
        comm.Barrier()
    if comm.rank == 0:
        fig["peak_rss_gb"] = max(rss) / 1e9
        fig["peak_rss_total_gb"] = sum(rss) / 1e9
        with open(args.out, "w") as fh:
            json.dump(fig, fh)


def _launch(ranks, n_front, symmetry, args):
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as fh:
        out = fh.name
    mpirun = os.environ.get("BIE_MPIRUN", "mpirun")
    cmd = [mpirun, "-n", str(ranks), sys.executable, "-m", "bie_mpi.bench", "worker", "--n-front", str(n_front),
           "--symmetry", symmetry, "--aspect", str(args.aspect), "--k2a", str(args.k2a),
           "--harmonics", str(args.harmonics), "--g", str(args.g), "--gemm-n", str(args.gemm_n), "--out", out]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=WORKER_TIMEOUT)
    if proc.returncode != 0:
        os.remove(out)
        errors = [ln for ln in (proc.stderr + proc.stdout).splitlines() if re.match(r"^[\w.]+(Error|Exception): ", ln)]
        why = errors[-1] if errors else f"exit status {proc.returncode}"
        raise SystemExit(f"bie_mpi.bench: worker ranks={ranks} n_front={n_front} {symmetry} failed: {why}")
    with open(out) as fh:
        fig = json.load(fh)
    os.remove(out)
    fig["job_wall_s"] = time.perf_counter() - t0
    return fig


PHASES = {"assembly": lambda r: r["no_contact"]["assembly_s"], "lu": lambda r: r["no_contact"]["lu_s"],
          "solve": lambda r: r["no_contact"]["solve_s"], "output": lambda r: r["no_contact"]["output_s"],
          "iteration": lambda r: r["contact"]["iteration_s"], "apply": lambda r: r["contact"]["apply_s"]}


def fit_exponent(n, t):
    """p in t ≈ c N^p: least squares in log–log over the FIT_POINTS largest N."""
    import numpy as np
    order = np.argsort(n)[-FIT_POINTS:]
    return float(np.polyfit(np.log(np.asarray(n, float)[order]), np.log(np.asarray(t, float)[order]), 1)[0])


def summarise(runs, args):
    """Fits, symmetry ratios and the headline figures from the worker results."""
    quarter = [r for r in runs if r["symmetry"] == "quarter"]
    fits = {}
    for ranks in sorted({r["ranks"] for r in quarter}):
        rr = sorted((r for r in quarter if r["ranks"] == ranks), key=lambda r: r["n_unknowns"])
        if len(rr) >= 2:
            fits[str(ranks)] = {k: fit_exponent([r["n_unknowns"] for r in rr], [f(r) for r in rr])
                                for k, f in PHASES.items()}
    top = max(r["ranks"] for r in quarter)
    sizes = [r["n_front"] for r in quarter if r["ranks"] == top]
    from bie_mpi import config
    n_front = config.default("mesh", "n_front")
    head_size = n_front if n_front in sizes else max(sizes)
    head = next(r for r in quarter if r["ranks"] == top and r["n_front"] == head_size)
    symmetry = []
    for full in (r for r in runs if r["symmetry"] == "full"):
        q = next((r for r in quarter if r["ranks"] == full["ranks"] and r["n_front"] == full["n_front"]), None)
        if q:
            symmetry.append({"n_front": full["n_front"], "ranks": full["ranks"],
                             "unknowns_quarter": q["n_unknowns"], "unknowns_full": full["n_unknowns"],
                             **{f"{k}_ratio": full["no_contact"][f"{k}_s"] / q["no_contact"][f"{k}_s"]
                                for k in ("assembly", "lu", "total")},
                             "memory_ratio": full["peak_rss_total_gb"] / q["peak_rss_total_gb"]})
    nc = head["no_contact"]
    return {"gemm_gflops": head["gemm"]["gflops"], "lu_gflops": nc["lu_gflops"],
            "lu_fraction_of_gemm": nc["lu_gflops"] / head["gemm"]["gflops"],
            "assembly_s": nc["assembly_s"], "factor_s": nc["lu_s"], "iteration_s": head["contact"]["iteration_s"],
            "total_s": nc["total_s"], "n_unknowns": head["n_unknowns"], "ranks": head["ranks"],
            "n_front": head["n_front"], "headline": "no-contact case at this n_front on `ranks`; "
            "iteration_s from the contact case there", "fits": fits, "symmetry": symmetry, "runs": runs,
            "settings": {"aspect": args.aspect, "k2a": args.k2a, "harmonics": args.harmonics, "g": args.g}}


def report(res):
    """The tables the driver prints."""
    lines = ["ranks n_front unknowns | gemm GF/s | no contact: assembly  LU (GF/s, % of gemm)  solve  output"
             " | contact: per-harmonic LU GF/s  it  s/iteration  apply  | peak GB/rank"]
    for r in sorted(res["runs"], key=lambda r: (r["symmetry"], r["ranks"], r["n_front"])):
        nc, c = r["no_contact"], r["contact"]
        per = "/".join(f"{h['lu_gflops']:.0f}" for h in c["harmonics"])
        lines.append(f"{r['ranks']:5d} {r['n_front']:7d} {r['n_unknowns']:8d}{'' if r['symmetry'] == 'quarter' else ' full'}"
                     f" | {r['gemm']['gflops']:9.1f} | {nc['assembly_s']:8.2f} {nc['lu_s']:8.3f} "
                     f"({nc['lu_gflops']:5.1f}, {100 * nc['lu_gflops'] / r['gemm']['gflops']:3.0f} %) "
                     f"{nc['solve_s']:7.3f} {nc['output_s']:6.3f} | {per:>12s} {c['iterations']:4d} "
                     f"{c['iteration_s']:9.4f} {c['apply_s']:7.4f} | {r['peak_rss_gb']:5.2f}")
    for ranks, f in res["fits"].items():
        lines.append(f"growth on {ranks} rank(s), time ∝ N^p: " + ", ".join(f"{k} {v:.2f}" for k, v in f.items()))
    for s in res["symmetry"]:
        lines.append(f"full/quarter at n_front {s['n_front']} ({s['ranks']} ranks, {s['unknowns_full']}/"
                     f"{s['unknowns_quarter']} unknowns): assembly ×{s['assembly_ratio']:.1f}, LU ×{s['lu_ratio']:.1f},"
                     f" total ×{s['total_ratio']:.1f}, memory ×{s['memory_ratio']:.2f}")
    lines.append(f"headline ({res['ranks']} ranks, n_front {res['n_front']}, {res['n_unknowns']} unknowns): "
                 f"gemm {res['gemm_gflops']:.1f} GF/s, LU {res['lu_gflops']:.1f} GF/s "
                 f"({100 * res['lu_fraction_of_gemm']:.0f} %), assembly {res['assembly_s']:.2f} s, "
                 f"LU {res['factor_s']:.2f} s, iteration {res['iteration_s'] * 1e3:.1f} ms, total {res['total_s']:.2f} s")
    return "\n".join(lines)


def _ints(text):
    return [int(v) for v in text.split(",") if v]


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m bie_mpi.bench", description=__doc__.splitlines()[0])
    p.add_argument("mode", nargs="?", default="driver", choices=["driver", "worker"])
    p.add_argument("--sizes", default="64,96,128,192,256,384", help="mesh.n_front values (multiples of 4)")
    p.add_argument("--ranks", default="1,2")
    p.add_argument("--full-sizes", default="64,96,128", help="n_front values also run on the full crack")
    p.add_argument("--aspect", type=float, default=1.0, help="b/a")
    p.add_argument("--k2a", type=float, default=1.0)
    p.add_argument("--harmonics", type=int, default=2, help="odd harmonics of the contact case")
    p.add_argument("--g", type=float, default=0.3, help="kτ (q_n = τ = 1) of the contact case")
    p.add_argument("--json", help="write the figures here")
    p.add_argument("--gemm-n", type=int, default=GEMM_N, help=f"zgemm ceiling's size (default {GEMM_N}; tests: small)")
    p.add_argument("--n-front", type=int, help=argparse.SUPPRESS)
    p.add_argument("--symmetry", default="quarter", help=argparse.SUPPRESS)
    p.add_argument("--out", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.mode == "worker":
        return worker(args)
    ranks, sizes, full = _ints(args.ranks), _ints(args.sizes), _ints(args.full_sizes)
    if len(sizes) < FIT_POINTS:
        p.error(f"--sizes: need at least {FIT_POINTS} mesh sizes to fit growth exponents")
    runs = []
    jobs = [(r, s, "quarter") for r in ranks for s in sizes] + [(max(ranks), s, "full") for s in full]
    for n, (r, s, sym) in enumerate(jobs, 1):
        print(f"bie_mpi.bench: [{n}/{len(jobs)}] {r} rank(s), n_front {s}, {sym} ...", flush=True)
        runs.append(_launch(r, s, sym, args))
        x = runs[-1]
        print(f"bie_mpi.bench:     {x['n_unknowns']} unknowns, LU {x['no_contact']['lu_s']:.2f} s, "
              f"job {x['job_wall_s']:.1f} s", flush=True)
    res = summarise(runs, args)
    print(report(res))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=1)
        print(f"bie_mpi.bench: wrote {args.json}")


if __name__ == "__main__":
    sys.exit(main())
