"""The Python API: `solve` one case, `run_sweep` a spec, `load` a file; the CLI runs through `run_case`.

    import bie_mpi
    r = bie_mpi.solve("cases/penny.yaml", overrides={"load.k2a": 2.0, "mesh.n_front": 128})
    r.peak_ratios            # (|K_II/K_st| at β = 0, |K_III/K_st| at β = 90°)
    r.front()["KII"]         # complex K_II amplitude on the whole front [Pa √m]
    r.to_xarray()            # labelled arrays with units (xarray)

Under mpirun every rank calls `solve` (the matrix rows are split over `comm`); the Result is
returned on rank 0 and None elsewhere. Progress goes to the `bie_mpi` logger (runtime.logs):
`verbose=True` prints it as the CLI does; otherwise only warnings reach stderr.
"""
import copy
import importlib
import os

from .. import config
from ..results import writer
from ..results.result import Result
from ..runtime import logs


def _petsc(argv=()):
    """Initialise PETSc once (petsc4py.init before the first `from petsc4py import PETSc`)."""
    import petsc4py
    petsc4py.init(list(argv))
    importlib.import_module("petsc4py.PETSc")   # PETSc starts here


def resolve(case_or_path, overrides=None):
    """The resolved case of a case file path or a (raw or resolved) case mapping, with `overrides`
    ({"section.key": value} or ["section.key=value", ...]) applied; CaseError on bad input."""
    items = config.override_items(overrides)
    if isinstance(case_or_path, (str, os.PathLike)):
        return config.load_case(os.fspath(case_or_path), items)
    raw = copy.deepcopy(dict(case_or_path))
    for item in items:
        config.apply_override(raw, item)
    return config.validate(raw)


def run_case(case, comm, output=None):
    """Solve a resolved case on `comm`; write `output` (rank 0, atomic, claimed against other runs) when
    given. Result on rank 0, None elsewhere. OutputError on every rank when the file cannot be written."""
    from .drivers import solve_case
    from .provenance import provenance
    groups = solve_case(case, comm)
    result = Result(case, groups, provenance(case, comm)) if comm.rank == 0 else None
    failed = None
    if output and comm.rank == 0:
        try:
            result.write(output)
            logs.LOGGER.info(f"wrote {output}")
        except writer.OutputError as exc:
            failed = str(exc)
    if comm.size > 1:
        failed = comm.bcast(failed, root=0)
    if failed:
        raise writer.OutputError(failed)
    return result


def solve(case_or_path, overrides=None, comm=None, verbose=False, output=None, petsc_options=()):
    """Solve one case: a case file path or a case mapping, with `overrides` (see resolve). `comm`: the
    MPI communicator (default COMM_WORLD); `output`: also write the HDF5 file there; `petsc_options`:
    PETSc command-line options, used if PETSc is not initialised yet. Returns a Result on rank 0
    (None on the others); a friction loop that did not converge is returned with
    result.convergence["converged"] False and a warning."""
    _petsc(petsc_options)
    from mpi4py import MPI
    comm = MPI.COMM_WORLD if comm is None else comm
    case = resolve(case_or_path, overrides)
    with logs.verbose(verbose):
        result = run_case(case, comm, output)
    if result is not None and result.convergence is not None and not result.convergence["converged"]:
        logs.LOGGER.warning(f"the friction loop did not reach contact.tol = {case['contact']['tol']:g} in "
                            f"contact.max_iter = {case['contact']['max_iter']} iterations")
    return result


def load(path):
    """The Result stored in an output file of `python -m bie_mpi` (results.result.Result.from_file)."""
    return Result.from_file(path)


def run_sweep(spec_path, jobs=1, ranks=2, out=None, force=False, overwrite=True):
    """Run every task of a sweep spec that is not done (each as `mpirun -n ranks python -m bie_mpi.sweep
    task`, `jobs` at a time), merge them into `out` (default: `<task folder>.h5` beside the task folder)
    and return the curves (load_curves). SweepError on a bad spec or a failed task."""
    from .sweep.merge import merge
    from .sweep.runner import run_all
    from .sweep.spec import SweepError, check_spec
    verdict = check_spec(spec_path)
    if isinstance(verdict, str):
        raise SweepError(verdict)
    spec, base, folder, _ = verdict
    status = run_all(spec_path, spec, base, folder, jobs, ranks, None, force=force)
    if status:
        raise SweepError(f"sweep {spec_path}: a task failed (exit {status}); see its log in the task folder")
    out = out or os.path.join(folder, spec["output"].rstrip("/") + ".h5")
    merge(spec, base, folder, out, overwrite=overwrite)
    return load_curves(out)


def load_curves(path):
    """The curves of a merged sweep file: {curve path: {k2a, KII_over_static_beta0,
    KIII_over_static_beta90, converged, task, b_over_a, case (dict), differs (dict)}}."""
    import h5py
    import yaml
    curves = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Group) and "k2a" in obj:
                a = obj.attrs
                curves[name[len("curves/"):]] = {**{k: obj[k][()] for k in obj},
                                                "b_over_a": float(a["b_over_a"]),
                                                "case": yaml.safe_load(a["case"]) if "case" in a else None,
                                                "differs": yaml.safe_load(a["differs"]) if "differs" in a else {}}
        f["curves"].visititems(lambda n, o: visit("curves/" + n, o))
    return curves
