"""Command line: `python -m bie_mpi case.yaml [--set section.key=value ...] [--overwrite] [PETSc options]`.

Rank 0 reads and checks the case (and the mesh it asks for, and the output path) before any MPI
work; the verdict is broadcast, so on bad input every rank exits with status 2 and one line on
stderr, and no output file is made. Arguments the parser does not know (e.g. `-ksp_view`,
`-bie_mat_type aij`) go to PETSc, after those in the case's `petsc_options`.
An exception on any rank during the run prints one line and aborts all ranks (no hang).
Exit status: 0 done, 2 bad input, 3 friction loop not converged (state written, converged = false).
"""
import argparse
import shlex
import sys


def _check(args):
    """(case, None) or (None, one-line message) — run on rank 0 only."""
    from . import case as casemod, mesh as meshmod, output
    try:
        case = casemod.load_case(args.case, args.set)
        meshmod.build(case)
        rows, rings = case["solver"]["sif_rows"], case["mesh"]["band_rings"]
        if rows > rings:
            raise casemod.CaseError(f"solver.sif_rows = {rows}: must be <= mesh.band_rings = {rings}")
    except (casemod.CaseError, meshmod.MeshError) as exc:
        return None, str(exc)
    problem = output.check_writable(case["output"]["path"], args.overwrite)
    return (None, problem) if problem else (case, None)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="bie_mpi", description=__doc__.splitlines()[0])
    parser.add_argument("case", help="case file (YAML)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a case key (value parsed as YAML); may repeat")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    args, petsc_args = parser.parse_known_args(argv)
    petsc_args = [a for a in petsc_args if a != "--"]

    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    verdict = _check(args) if comm.rank == 0 else None
    case, problem = comm.bcast(verdict, root=0)
    if problem:
        if comm.rank == 0:
            print(f"bie_mpi: error: {problem}", file=sys.stderr, flush=True)
        return 2

    import petsc4py
    petsc4py.init([sys.argv[0]] + shlex.split(case["petsc_options"]) + petsc_args)
    from .run import NotConverged, run
    try:
        run(case, comm)
    except NotConverged as exc:  # raised on every rank after the file was written
        if comm.rank == 0:
            print(f"bie_mpi: error: {exc}", file=sys.stderr, flush=True)
        return 3
    except Exception as exc:  # one line, then take every rank down: a lone failing rank must not hang the rest
        print(f"bie_mpi: error on rank {comm.rank}: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        if comm.size > 1:
            comm.Abort(1)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
