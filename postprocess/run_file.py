"""One run's output file (`python -m bie_mpi CASE.yaml`) as plot_front.py and plot_history.py read it:
the stored case, whether the mesh is a quarter, the front stations and the unfolding of a quarter's
front values to the whole front (the signs of bie_mpi.results.result.unfold, in degrees: K_II even
about beta = 0 and odd about 90 deg, K_III the reverse; magnitudes and ratios even about both)."""
import numpy as np

from h5input import InputError, open_h5  # first: puts the source tree's bie_mpi on sys.path

SIF_DATA = ("beta_deg", "KII_over_static", "KIII_over_static", "KII_static", "KIII_static")
KII, KIII = 0, 1   # the components of result.unfold


def open_run(path):
    """The file at `path`, open, checked to be one run's output (a /sif and a /mesh group)."""
    f = open_h5(path)
    if "curves" in f:
        f.close()
        raise InputError(f"{path}: a merged sweep file (/curves), not one run's output: draw it with plot_sweep.py")
    labels = [k for k in f if k == "no_contact" or k.startswith("k_tau=")]
    if labels and "sif" not in f:
        f.close()
        raise InputError(f"{path}: a sweep task file (groups {', '.join(labels)}), not one run's output: "
                         f"merge the sweep and draw it with plot_sweep.py")
    missing = [f"/sif/{k}" for k in SIF_DATA if f"sif/{k}" not in f] + [g for g in ("/mesh",) if g[1:] not in f]
    if missing:
        f.close()
        raise InputError(f"{path}: no {missing[0]}: not the output of python -m bie_mpi CASE.yaml")
    return f


def stored_case(f, path):
    """The resolved case (a dict) from the root attribute 'case'; InputError if absent or not YAML."""
    import yaml
    text = f.attrs.get("case")
    if text is None:
        raise InputError(f"{path}: no root attribute 'case': not the output of python -m bie_mpi CASE.yaml")
    text = text.decode() if isinstance(text, bytes) else str(text)
    try:
        case = yaml.safe_load(text)
    except yaml.YAMLError:
        case = None
    if not isinstance(case, dict):
        raise InputError(f"{path}: the root attribute 'case' is not a YAML mapping")
    return case


def is_quarter(f, case):
    """Whether the run solved a quarter of the crack (/mesh attr quarter; else the case's symmetry)."""
    if "quarter" in f["mesh"].attrs:
        return bool(f["mesh"].attrs["quarter"])
    return (case.get("solver") or {}).get("symmetry", "quarter") == "quarter"


def whole_front(beta_deg, values, quarter, component=None):
    """(β in degrees on [0, 360), values (..., M')) of stations and values (..., M) of one run: a
    quarter's unfolded to its images β, −β, 180° − β, 180° + β with the signs of `component` (KII or
    KIII: result.UNFOLD, the table result.unfold uses; None: an even quantity such as a
    magnitude or a ratio to the static magnitude), a whole front's sorted."""
    from bie_mpi.results.result import UNFOLD
    beta = np.asarray(beta_deg, dtype=float)
    values = np.asarray(values)
    if quarter:
        signs = (1.0, 1.0, 1.0, 1.0) if component is None else UNFOLD[component]
        beta = np.concatenate([beta, -beta, 180.0 - beta, 180.0 + beta])
        values = np.concatenate([s * values for s in signs], axis=-1)
    beta = np.mod(beta, 360.0)
    order = np.argsort(beta, kind="stable")
    return beta[order], values[..., order]


def nearest_station(beta_whole_deg, beta_deg):
    """Index of the station (on the whole front) nearest to β = beta_deg (periodic distance)."""
    d = np.abs((np.asarray(beta_whole_deg) - beta_deg + 180.0) % 360.0 - 180.0)
    return int(np.argmin(d))
