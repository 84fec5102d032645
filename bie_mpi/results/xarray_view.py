"""A Result as one xarray.Dataset: named dimensions, coordinates, and the units and description of every
variable from results.layout (the table the writer applies to the files).

Variables keep the file's names: KII, KIII (beta) complex amplitudes, or with contact KII_hat, KIII_hat
(order, beta) and the samples KII_t, KIII_t (time, beta); KII_over_static, KIII_over_static,
KII_static, KIII_static (beta); du (element, component), or du_hat (order, element, component) and
slip, traction, slip_over_static_centre (time, element, component) with contact; areas (element);
history (iteration). Coordinates: beta_deg (beta), orders (order), theta and t (time), x1 and x2 (the
centroid of each element), component ("x1", "x2"). The whole front (Result.front()): KII_front,
KIII_front, KII_over_static_front, KIII_over_static_front on the dimension beta_front, coordinate
beta_front_deg. Attrs: `case` (the resolved case as YAML), the front values of the ratios
(KII_max_over_static_beta0, KIII_max_over_static_beta90) and the other scalars of the groups (sif,
solution, time, mesh as they are; convergence_*, energy_*). xarray is imported here only: the solver
does not need it.
"""
import numpy as np
import yaml

from . import layout

# Groups whose datasets become variables, in this order (a name met twice keeps its first values:
# /sif repeats orders and theta of /solution and /time).
GROUPS = ("mesh", "solution", "time", "sif", "convergence")
# Groups whose scalars become attrs as they are, and those whose scalars are prefixed.
PLAIN_ATTRS = ("sif", "solution", "time", "mesh")
PREFIXED_ATTRS = ("convergence", "energy")
FRONT = ("KII", "KIII", "KII_over_static", "KIII_over_static")


def to_dataset(result):
    """xarray.Dataset of a bie_mpi.results.result.Result (layout in the module docstring)."""
    import xarray as xr
    variables = _variables(result)
    coord_names = {c for d in layout.DIMS.values() for c in d.coords}
    coords = {k: v for k, v in variables.items() if k in coord_names}
    data = {k: v for k, v in variables.items() if k not in coord_names}
    coords.update(_element_coords(result))
    data.update(_front(result, coords))
    return xr.Dataset(data, coords=coords, attrs=_attrs(result))


def _variables(result):
    """{name: (dims, values, attrs)} of every dataset of the layout in GROUPS (centroids as x1, x2)."""
    out = {}
    for group in GROUPS:
        if group not in result.groups:
            continue
        data, gattrs = result.groups[group]
        for name, values in data.items():
            e = layout.entry(name, gattrs)
            v = np.asarray(values)
            if e is None or name in out or name == "centroids" or v.ndim != len(e.dims):
                continue
            out[name] = (e.dims, v, {"units": e.units, "description": e.description})
    return out


def _element_coords(result):
    c = np.asarray(result.centroids)
    units, _ = layout.dimension("component")
    return {"x1": ("element", c[:, 0], {"units": "m", "description": "element centroid x1"}),
            "x2": ("element", c[:, 1], {"units": "m", "description": "element centroid x2"}),
            "component": ("component", list(layout.DIMS["component"].labels),
                          {"units": units, "description": layout.DIMS["component"].description})}


def _front(result, coords):
    """The whole-front SIFs (Result.front()) on the dimension beta_front (coordinate beta_front_deg)."""
    front = result.front()
    e = layout.entry("beta_deg")
    coords["beta_front_deg"] = ("beta_front", front["beta_deg"],
                                {"units": e.units, "description": "front point β on the whole front (0° to 360°)"})
    out = {}
    for name in FRONT:
        source = f"{name}_hat" if result.contact and name in ("KII", "KIII") else name
        e = layout.entry(source)
        dims = ("order", "beta_front") if np.ndim(front[name]) == 2 else ("beta_front",)
        what = e.description.replace("at the front stations", "on the whole front (unfolded by symmetry)")
        out[f"{name}_front"] = (dims, front[name], {"units": e.units, "description": what})
    return out


def _attrs(result):
    """The resolved case, the ratios at the front and the groups' scalars (bools as 0 / 1)."""
    out = {"case": result.attrs.get("case") or yaml.safe_dump(result.case, sort_keys=False)}
    for group in PLAIN_ATTRS + PREFIXED_ATTRS:
        prefix = f"{group}_" if group in PREFIXED_ATTRS else ""
        for k, v in result.groups.get(group, ({}, {}))[1].items():
            if np.ndim(v) == 0 and not isinstance(v, bytes):
                out.setdefault(prefix + k, int(v) if isinstance(v, (bool, np.bool_)) else v)
    return out
