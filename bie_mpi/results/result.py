"""One solved case as an object with named fields: what `bie_mpi.solve` returns and a file reads back.

`Result` wraps the result groups {name: (datasets, attrs)} that results.groups makes and
results.writer stores (the file layout is documented there), so a Result and its HDF5 file hold the
same numbers. Fields are SI (K in Pa √m, Δu in m, tractions in Pa, t in s). SIFs are given at the
solved stations (β in (0°, 90°) for a quarter-symmetry run) and, by `front()`, on the whole front:
the load's symmetry makes K_II even about β = 0 and odd about 90°, K_III the reverse
(unfold); the ratios |K|/|K_static| are even about both axes.
"""
import numpy as np
import yaml

# Signs of (K_II, K_III) at β, −β, π − β, π + β (the images of a quadrant station).
UNFOLD = ((1.0, 1.0, -1.0, -1.0), (1.0, -1.0, 1.0, -1.0))


def unfold(beta, k, component):
    """Stations of one quadrant (S,) and K (..., S) → the whole front (4S,), sorted in [0, 2π)."""
    signs = UNFOLD[component]
    b = np.concatenate([beta, -beta, np.pi - beta, np.pi + beta])
    v = np.concatenate([s * k for s in signs], axis=-1)
    b = np.mod(b, 2 * np.pi)
    order = np.argsort(b)
    return b[order], v[..., order]


class Result:
    """A solved case: `case` (the resolved case dict), `groups` (what the file holds) and named views."""

    def __init__(self, case, groups, attrs=None):
        self.case, self.groups, self.attrs = case, groups, dict(attrs or {})

    @classmethod
    def from_file(cls, path):
        """The Result stored in an output file of `python -m bie_mpi` (or of Result.write)."""
        import h5py
        from .layout import GENERATED

        def visit(name, obj):
            if isinstance(obj, h5py.Group):
                data = {k: v[()] for k, v in obj.items() if isinstance(v, h5py.Dataset) and k not in GENERATED}
                if data or len(obj.attrs):
                    groups[name] = (data, dict(obj.attrs))

        groups = {}
        with h5py.File(path, "r") as f:
            f.visititems(visit)
            attrs = dict(f.attrs)
        return cls(yaml.safe_load(attrs["case"]), groups, attrs)

    def _data(self, group, name):
        return self.groups[group][0][name]

    def _attr(self, group, name):
        return self.groups[group][1][name]

    @property
    def contact(self):
        """True for a friction run (the faces pressed together)."""
        return self.case["contact"] is not None

    @property
    def k2a(self):
        return self.case["load"]["k2a"]

    @property
    def beta_deg(self):
        """Front stations β [deg] (polar angle of the front point X(β) = (a cos β, b sin β))."""
        return self._data("sif", "beta_deg")

    @property
    def KII(self):
        """Complex K_II amplitude at the stations [Pa √m] (no contact), or its harmonics (K, M) with contact."""
        return self._data("sif", "KII_hat" if self.contact else "KII")

    @property
    def KIII(self):
        """Complex K_III amplitude (or harmonics) at the stations [Pa √m]."""
        return self._data("sif", "KIII_hat" if self.contact else "KIII")

    @property
    def KII_over_static(self):
        """max over the period |K_II| / |K_II,static| at the stations (NaN where K_static = 0)."""
        return self._data("sif", "KII_over_static")

    @property
    def KIII_over_static(self):
        return self._data("sif", "KIII_over_static")

    @property
    def peak_ratios(self):
        """(|K_II/K_st| at β = 0, |K_III/K_st| at β = 90°): the seed's Figs 3–6 ordinates."""
        a = self.groups["sif"][1]
        return float(a["KII_max_over_static_beta0"]), float(a["KIII_max_over_static_beta90"])

    @property
    def du(self):
        """Δu: complex amplitude (N, 2) [m] without contact, harmonics (K, N, 2) with contact."""
        return self._data("solution", "du_hat" if self.contact else "du")

    @property
    def centroids(self):
        return self._data("mesh", "centroids")

    @property
    def time(self):
        """With contact: {t [s], theta [rad], slip (Nt, N, 2) [m], traction (Nt, N, 2) [Pa], KII_t, KIII_t}."""
        if not self.contact:
            return None
        out = dict(self.groups["time"][0])
        out.update(KII_t=self._data("sif", "KII_t"), KIII_t=self._data("sif", "KIII_t"))
        return out

    @property
    def convergence(self):
        """With contact: {iterations, converged, residual, tol, history}; None without."""
        if "convergence" not in self.groups:
            return None
        data, attrs = self.groups["convergence"]
        return {**attrs, "history": data["history"]}

    @property
    def timing(self):
        """Seconds per phase (assembly, factorisation, solve, total, ...)."""
        return dict(self.groups.get("timing", ({}, {}))[1])

    @property
    def quarter(self):
        return bool(self.groups["mesh"][1]["quarter"])

    def front(self):
        """The SIFs on the whole front, β in [0°, 360°): {beta_deg, KII, KIII, KII_over_static,
        KIII_over_static} (complex amplitudes, or the harmonics (K, 4M) with contact)."""
        beta = np.radians(self.beta_deg)
        fields = {"KII": (self.KII, 0), "KIII": (self.KIII, 1), "KII_over_static": (self.KII_over_static, None),
                  "KIII_over_static": (self.KIII_over_static, None)}
        if not self.quarter:
            return {"beta_deg": self.beta_deg, **{k: v for k, (v, _) in fields.items()}}
        out = {}
        for name, (values, component) in fields.items():
            b, v = unfold(beta, values, 0 if component is None else component)
            out[name] = np.abs(v) if component is None else v
        out["beta_deg"] = np.degrees(b)
        return out

    def to_xarray(self):
        """The result as an xarray.Dataset with named dimensions and units (needs xarray)."""
        from .xarray_view import to_dataset
        return to_dataset(self)

    def write(self, path):
        """Write the file `python -m bie_mpi` writes for this case (results.writer.write, atomic)."""
        from .writer import write
        write(path, self.attrs or {"case": yaml.safe_dump(self.case, sort_keys=False)}, self.groups)
        return path

    def __repr__(self):
        r2, r3 = self.peak_ratios
        kind = f"contact k_tau = {self.case['contact']['friction']:g}" if self.contact else "no contact"
        return (f"Result(a/b = {self.case['crack']['a'] / self.case['crack']['b']:g}, k2a = {self.k2a:g}, {kind}: "
                f"|K_II/K_st|(0) = {r2:.6f}, |K_III/K_st|(90°) = {r3:.6f})")
