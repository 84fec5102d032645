"""The layout of the output files, documented once: every dataset's named dimensions, SI units and
one-line description, and every dimension's coordinates. results.writer applies it (HDF5 attributes
`units`, `description`, dimension scales that netCDF4 / h5netcdf / xarray read as dimensions);
results.xarray_view labels a Result with it.

Units are SI text: "Pa m^0.5" (K), "m" (Δu, lengths), "m^2", "Pa", "s", "rad", "deg", "1" for ratios
and other dimensionless numbers (never ""). Harmonics and amplitudes are complex: f(t) = Re f̂ e^{iωt},
or Re Σ_k f̂_k e^{ikωt} over the odd orders k with contact.
"""
from collections import namedtuple

Dim = namedtuple("Dim", "coords labels description")
Entry = namedtuple("Entry", "dims units description")

# Dimension name -> the datasets that are its coordinates (when the group holds them), fixed labels
# (stored as the dimension's own string coordinate) and a description. A dimension named like a
# dataset of its group (k2a of a merged curve) is that dataset; the others are written as netCDF
# "dimension but not variable" scales.
DIMS = {
    "beta": Dim(("beta_deg",), None, "front stations (polar angle β of the front point (a cos β, b sin β))"),
    "element": Dim((), None, "unknown points: the element centroids (mesh.element = constant) or the "
                             "collocation points, /mesh points_per_element per element (√-weighted families)"),
    "component": Dim((), ("x1", "x2"), "tangential component along x1 (the load's direction) or x2"),
    "order": Dim(("orders",), None, "odd harmonic orders k of the periodic solution"),
    "time": Dim(("theta", "t"), None, "time samples θ_j = 2πj/Nt over one period"),
    "iteration": Dim((), None, "iterations of the projection loop"),
    "k2a": Dim(("k2a",), None, "load frequencies k2·a of a sweep curve"),
}

_K = "Pa m^0.5"
_STATIONS = "at the front stations"
DATASETS = {
    # /mesh
    "centroids": Entry(("element", "component"), "m", "the unknown points (x1, x2): element centroids or collocation points"),
    "areas": Entry(("element",), "m^2", "the area each unknown point stands for (element areas; ∫ L_j dA per collocation point)"),
    # /solution
    "du": Entry(("element", "component"), "m", "complex amplitude of the displacement jump Δu at the centroids"),
    "du_hat": Entry(("order", "element", "component"), "m", "odd harmonics of the displacement jump Δu at the centroids"),
    "orders": Entry(("order",), "1", "harmonic order k (odd)"),
    # /time
    "t": Entry(("time",), "s", "time of the samples θ/ω (k2a = 0: the load phase, rad)"),
    "theta": Entry(("time",), "rad", "load phase ωt of the samples"),
    "slip": Entry(("time", "element", "component"), "m", "displacement jump Δu(t) at the centroids"),
    "traction": Entry(("time", "element", "component"), "Pa", "friction traction q(t) on the crack faces"),
    "slip_over_static_centre": Entry(("time", "element", "component"), "1",
                                     "Δu(t) / static Δu1 at the crack centre (exact, same load)"),
    # /sif
    "beta_deg": Entry(("beta",), "deg", "front station β"),
    "KII": Entry(("beta",), _K, f"complex amplitude of K_II {_STATIONS}"),
    "KIII": Entry(("beta",), _K, f"complex amplitude of K_III {_STATIONS}"),
    "KII_static": Entry(("beta",), _K, f"static K_II under the load amplitude {_STATIONS} (exact, Kassir–Sih)"),
    "KIII_static": Entry(("beta",), _K, f"static K_III under the load amplitude {_STATIONS} (exact, Kassir–Sih)"),
    "KII_over_static": Entry(("beta",), "1", f"max over the period |K_II| / |K_II,static| {_STATIONS} (NaN where 0)"),
    "KIII_over_static": Entry(("beta",), "1", f"max over the period |K_III| / |K_III,static| {_STATIONS} (NaN where 0)"),
    "KII_hat": Entry(("order", "beta"), _K, f"odd harmonics of K_II {_STATIONS}"),
    "KIII_hat": Entry(("order", "beta"), _K, f"odd harmonics of K_III {_STATIONS}"),
    "KII_t": Entry(("time", "beta"), _K, f"K_II(t) at the time samples {_STATIONS}"),
    "KIII_t": Entry(("time", "beta"), _K, f"K_III(t) at the time samples {_STATIONS}"),
    # /convergence
    "history": Entry(("iteration",), "1", "residual max|y − q| / g of each projection iteration"),
    # merged sweep curves /curves/a_over_b=X/<label>
    "k2a": Entry(("k2a",), "1", "load frequency k2·a (shear wave number × semi-axis a)"),
    "KII_over_static_beta0": Entry(("k2a",), "1", "max over the period |K_II| / |K_II,static| at β = 0"),
    "KIII_over_static_beta90": Entry(("k2a",), "1", "max over the period |K_III| / |K_III,static| at β = 90°"),
    "KII_over_static_beta0_error": Entry(("k2a",), "1", "estimated error of KII_over_static_beta0 (contact.error_estimate: refine; NaN: none)"),
    "KIII_over_static_beta90_error": Entry(("k2a",), "1", "estimated error of KIII_over_static_beta90 (contact.error_estimate: refine; NaN: none)"),
    "task": Entry(("k2a",), "1", "sweep task number of the point"),
    "converged": Entry(("k2a",), "1", "the projection loop converged (always true without contact)"),
}

# Written with a dimension of its own (labels): not a variable of the groups' data.
GENERATED = frozenset(name for name, d in DIMS.items() if name not in d.coords)


def entry(name, group_attrs=None):
    """(dims, units, description) of dataset `name`, or None for a name outside the layout; `t` of a
    quasi-static run (group attribute unit_t other than "s") is the load phase in rad."""
    e = DATASETS.get(name)
    if e is not None and name == "t" and (group_attrs or {}).get("unit_t", "s") != "s":
        e = e._replace(units="rad")
    return e


def dimension(name):
    """(units, description) of the dimension scale `name` itself."""
    d = DIMS[name]
    return DATASETS[name].units if name in DATASETS else "1", d.description


def coordinates(name, present):
    """The coordinate datasets of dataset `name` among `present` (its group's datasets), in dims order."""
    e = DATASETS.get(name)
    if e is None:
        return []
    return [c for d in e.dims for c in DIMS[d].coords if c in present and c != name]
