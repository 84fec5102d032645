"""Command line: `python -m bie_mpi case.yaml [--set section.key=value ...] [--overwrite] [--allow-memory] [PETSc options]`.

Rank 0 reads and checks the case (and the mesh it asks for, and the output path) before any MPI
work; the verdict is broadcast, so on bad input every rank exits with status 2 and one line on
stderr, and no output file is made. Rank 0 also warns (stderr, the run goes on) when the mesh has
fewer than COARSE_PPW elements per shear wavelength at the requested k2a, and, after PETSc is
initialised, estimates the memory per rank (app.memory; printed for every run) and refuses
(status 2) when the ranks on its node need more than MemAvailable, unless --allow-memory is given.
Arguments the parser does not know (e.g. `-ksp_view`, `-bie_mat_type aij`) go to PETSc, after those
in the case's `petsc_options`; options PETSc never used are named in one warning line at the end.
An exception on any rank during the run prints one line and aborts all ranks (no hang).
SIGTERM / SIGINT stop every rank with one line; the output file is written to a temporary name and
renamed, so nothing partial is left under the final name (runtime.signals, results.writer).
Exit status: 0 done, 2 bad input (or not enough memory), 3 friction loop not converged (state
written, converged = false), 143 / 130 stopped by SIGTERM / SIGINT (as the rank's status: mpirun
may report its own), 1 anything else.
"""
import argparse
import importlib
import os
import shlex
import sys
import time

from ..config.validate import short_repr
from ..runtime import errors, faults, logs, petsc_options, signals

# Elements per shear wavelength (2π/(k2a·h), h = √(max element area)/a) below which the mesh does
# not resolve the wave at the requested frequency: warned, not refused.
COARSE_PPW = 6.0
# How long a rank other than 0 waits, after a signal, for rank 0 to print the one line and abort
# the job before it does so itself (rank 0 may be inside a C call that delays its handler) [s].
SIGNAL_GRACE = 3.0


def _warn(msg):
    print(f"bie_mpi: {msg}", file=sys.stderr, flush=True)


def _error(msg):
    print(f"bie_mpi: error: {msg}", file=sys.stderr, flush=True)


def _mesh_warning(case, mesh):
    """The coarse-mesh warning line, or None."""
    k2a = case["load"]["k2a"]
    ppw = mesh.points_per_wavelength(k2a)
    if ppw >= COARSE_PPW:
        return None
    return (f"WARNING: mesh too coarse for load.k2a = {k2a:g}: {ppw:.2f} elements per shear wavelength "
            f"(2π/(k2a·h), h = √(max element area) = {mesh.h:.4g} a) < {COARSE_PPW:g}; results are not "
            f"resolved: raise mesh.n_front (the run continues)")


def _options_problem(options):
    """One line when an -options_file / -options_file_yaml named in the options cannot be read, else None
    (PETSc would print its own multi-line error at start-up)."""
    for flag, path in zip(options, options[1:] + [None]):
        if flag in ("-options_file", "-options_file_yaml"):
            if path is None:
                return f"PETSc option {flag}: needs a file name"
            if not os.path.isfile(path) or not os.access(path, os.R_OK):
                return f"PETSc option {flag} {short_repr(path)}: no such readable file"
    return None


def _check(args, comm):
    """((case, None, warnings), mesh) or ((None, one-line message, []), None) — run on rank 0 only."""
    from .. import config
    from ..bem import mesh as meshmod
    from ..results import writer
    faults.inject(comm, stage="check")
    try:
        case = config.load_case(args.case, args.set)
        mesh = meshmod.build(case)
    except (config.CaseError, meshmod.MeshError) as exc:
        return (None, str(exc), []), None
    problem = (_options_problem(shlex.split(case["petsc_options"]) + args.petsc_args)
               or writer.check_writable(case["output"]["path"], args.overwrite)
               or writer.claim(case["output"]["path"]))
    if problem:
        return (None, problem, []), None
    notes = [w for w in (_mesh_warning(case, mesh),) if w]
    for stale in writer.stale_temporaries(case["output"]["path"]):
        try:
            os.remove(stale)
            notes.append(f"note: removed {stale!r}, the temporary file of a run that was killed")
        except OSError:
            pass
    return (case, None, notes), mesh


def _verdict(args, comm):
    """(case, problem, notes) on every rank, and rank 0's mesh (None elsewhere) for the memory estimate."""
    verdict, mesh = None, None
    if comm.rank == 0:
        try:
            verdict, mesh = _check(args, comm)
        except Exception as exc:  # a bug in the check itself: still one line, every rank out
            verdict = (None, f"internal error while checking the input: {errors.one_line(exc)}", [])
    return comm.bcast(verdict, root=0), mesh


def _memory(case, mesh, comm, ranks_on_node, allow):
    """(info line, refusal or None) on rank 0."""
    import numpy as np
    from petsc4py import PETSc
    from . import memory
    complex_build = np.iscomplexobj(np.zeros(1, dtype=PETSc.ScalarType))
    info, refusal, _ = memory.check(case, mesh, comm.size, ranks_on_node, allow, complex_build)
    return info, refusal


def _interrupted(exc, comm, path):
    """One line and every rank down, after SIGTERM / SIGINT."""
    line = (f"bie_mpi: error: stopped by {exc}; no partial output under {path!r}"
            if path else f"bie_mpi: error: stopped by {exc}")
    if comm is None or comm.size == 1:
        print(line, file=sys.stderr, flush=True)
        return exc.exit_status
    if comm.rank != 0:  # give rank 0 the chance to say it once and take the job down
        time.sleep(SIGNAL_GRACE)
        line += f" (rank {comm.rank})"
    print(line, file=sys.stderr, flush=True)
    comm.Abort(exc.exit_status)
    return exc.exit_status


def _parse(argv):
    parser = argparse.ArgumentParser(prog="bie_mpi", description=__doc__.splitlines()[0])
    parser.add_argument("case", help="case file (YAML)")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                        help="override a case key (value parsed as YAML); may repeat")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output file")
    parser.add_argument("--allow-memory", action="store_true",
                        help="run even when the memory estimate exceeds the available memory")
    args, petsc_args = parser.parse_known_args(argv)
    args.petsc_args = [a for a in petsc_args if a != "--"]
    return args, args.petsc_args


def _start(case, mesh, comm, ranks_on_node, petsc_args, allow):
    """Initialise PETSc with the case's and the command line's options; 2 when memory refuses, else None."""
    import petsc4py
    options = shlex.split(case["petsc_options"]) + petsc_args
    try:
        petsc4py.init([sys.argv[0]] + options)
        importlib.import_module("petsc4py.PETSc")  # PETSc starts here and reads the options
    except Exception as exc:  # every rank reads the same options and fails alike
        if comm.rank == 0:
            _error(f"PETSc options {short_repr(' '.join(options))}: PETSc did not start "
                   f"({errors.one_line(exc)}); check them (an -options_file that does not exist?)")
        return 2
    info, refusal = _memory(case, mesh, comm, ranks_on_node, allow) if comm.rank == 0 else (None, None)
    refusal = comm.bcast(refusal, root=0)
    if refusal:
        if comm.rank == 0:
            _error(refusal)
        return 2
    if comm.rank == 0:
        print(f"bie_mpi: {info}", flush=True)
    return None


def why_not_converged(c, conv):
    """The end of the line naming why the loop stopped (convergence attr `stopped`, solvers.friction.solve)."""
    from ..solvers import friction
    done = conv["iterations"]
    return {"non-finite": f"diverged after {done} finite iterations (a non-finite residual)",
            "diverged": f"diverged after {done} iterations (its residual grew past {friction.DIVERGED:g} × its best)",
            "stalled": f"stalled after {done} iterations (its best residual had not fallen in {friction.STALLED})",
            }.get(conv.get("stopped"),
                  f"did not reach contact.tol = {c['tol']:g} in contact.max_iter = {c['max_iter']} iterations")


def _solve(case, comm):
    """Run the case; exit status 0, 3 (not converged) or 1 (every rank taken down)."""
    from ..results import writer
    from ..solvers.dense import SolveError
    from .api import run_case
    try:
        faults.inject(comm)
        result = run_case(case, comm, output=case["output"]["path"])
        if not comm.bcast(result is None or result.convergence is None or result.convergence["converged"], root=0):
            if comm.rank == 0:
                why = why_not_converged(case["contact"], result.convergence)
                _error(f"the friction loop {why}; last finite state written with converged = false to "
                       f"{case['output']['path']}")
            return 3
    except SolveError as exc:  # raised on every rank alike, before any file was written
        if comm.rank == 0:
            _error(f"{exc}; no output written")
        return 1
    except writer.OutputError as exc:  # raised on every rank after rank 0 failed to write
        if comm.rank == 0:
            _error(exc)
        return 1
    except Exception as exc:  # one line, then take every rank down: a lone failing rank must not hang the rest
        print(f"bie_mpi: error on rank {comm.rank}: {errors.one_line(exc)}", file=sys.stderr, flush=True)
        _release(comm, case["output"]["path"])
        if comm.size > 1:
            comm.Abort(1)
        return 1
    return 0


def main(argv=None):
    args, petsc_args = _parse(argv)
    logs.console()
    signals.install_signal_handlers()
    comm, path = None, None
    try:
        from mpi4py import MPI
        comm = MPI.COMM_WORLD
        node = comm.Split_type(MPI.COMM_TYPE_SHARED)
        ranks_on_node = node.size
        node.Free()
        (case, problem, notes), mesh = _verdict(args, comm)
        if problem:
            if comm.rank == 0:
                _error(problem)
            return 2 if not problem.startswith("internal error") else 1
        path = case["output"]["path"]
        if comm.rank == 0:
            for note in notes:
                _warn(note)
        refused = _start(case, mesh, comm, ranks_on_node, petsc_args, args.allow_memory)
        if refused:
            return refused
        status = _solve(case, comm)
        if status == 1:
            return 1
        if comm.rank == 0:
            unused = petsc_options.unused_options_message(petsc_options.unused_petsc_options())
            if unused:
                _warn(unused)
        return status
    except signals.Interrupted as exc:
        _release(comm, path)
        return _interrupted(exc, comm, path)
    finally:
        _release(comm, path)


def _release(comm, path):
    """Give up rank 0's claim on the output path (results.writer.claim)."""
    if path and comm is not None and comm.rank == 0:
        from ..results import writer
        writer.release(path)
