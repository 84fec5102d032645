"""The seam between physics and PETSc: (rows, columns, k2a) → complex numpy influence blocks.

Units: lengths in a, tractions in μ (so μ = 1, k2 = k2a). Entry H[p, e, α, β] is the traction
component α at collocation point x_p due to a unit Δu_β on element e (seed eqs. 24–25):
    H = −∫_{Ω_e} F_αβ(y − x_p) dy,   F = F_static + ΔF,
with F_static = 1/(4π(1−ν)r³)[(1−2ν)δ_αβ + 3ν r̂_α r̂_β] integrated exactly (Hadamard finite part
on the element itself, closed-form contour integrals everywhere: singular.static_integrals) and
the weakly singular remainder ΔF = O(k²/r) by quadrature: a polar rule on the element itself, a
subdivided degree-5 fan rule on near elements (centroid distance below near_factor element
diameters), the centroid rule elsewhere; the sums are compiled (bem.compiled.dynamic_rule_sums, with
(dA, dB) from kernels.CoefficientTable, within 6e-12 of kernels.dynamic_remainder's NumPy sums).

Quarter symmetry folds the four images of each column element: H_q[p, j, α, β] = Σ_s σ_β(s) H[p, s(j), α, β]
with σ from mesh.IMAGE_SIGNS (Δu1 even/even, Δu2 odd/odd).
"""
import numpy as np

from . import kernels, mesh as meshmod, singular

# Rows per chunk: bounds the (rows × elements) temporaries to a few tens of MB.
ROW_CHUNK = 96
# Near-field rule for ΔF: degree-5 fan triangles, each split into SUBDIVIDE² pieces.
NEAR_DEGREE, NEAR_SUBDIVIDE = 5, 2
# Self-element polar rule (per triangle from the collocation point): angle × radius points.
SELF_THETA, SELF_R = 8, 6


class Columns:
    """One set of column elements with the quadrature data the blocks need (built once per mesh).

    The near-field rule is only needed for the dynamic remainder (dynamic=True)."""

    def __init__(self, verts, dynamic):
        self.verts = verts
        self.areas, self.centroids = singular.polygon_area_centroid(verts)
        self.diam = 2.0 * np.linalg.norm(verts - self.centroids[:, None, :], axis=2).max(axis=1)
        if dynamic:
            self.near_pts, self.near_w = singular.fan_rule(verts, NEAR_DEGREE, subdivide=NEAR_SUBDIVIDE)


class Operator:
    """Influence blocks of one mesh at one frequency; knows physics, not PETSc."""

    @property
    def row_chunk(self):
        """Rows per chunk of `block` (the module's ROW_CHUNK, read when used)."""
        return ROW_CHUNK

    def __init__(self, mesh, k2a, nu, kernel="hybrid", near_factor=3.0, n_terms=kernels.N_TERMS, static_cache=None):
        """kernel: solver.kernel (hybrid, series, closed); n_terms: terms of the series (benchmarks vary it);
        static_cache: a dict shared by the operators of one mesh at several frequencies (the harmonics of
        a contact run): the static part of each row chunk is computed once and kept (real, ½ of a
        complex block)."""
        self.mesh, self.k2a, self.nu = mesh, float(k2a), float(nu)
        self.kernel, self.near_factor, self.n_terms = kernel, float(near_factor), int(n_terms)
        self.static_cache = static_cache
        self.gamma = kernels.wave_ratio(nu)
        self._columns = None
        self._coefficient_table = None

    @property
    def columns(self):
        """Column elements of every image, with their quadrature rules (built on first use)."""
        if self._columns is None:
            images = range(4) if self.mesh.quarter else range(1)
            dynamic = self.k2a > 0
            self._columns = [Columns(meshmod.mirror(self.mesh.verts, s) if s else self.mesh.verts, dynamic)
                             for s in images]
            if dynamic:
                self.self_pts, self.self_w = singular.polar_rule(self.mesh.centroids, self.mesh.verts,
                                                                 SELF_THETA, SELF_R)
        return self._columns

    @property
    def n(self):
        """Unknown points (one per element here; bem.weighted_operator has M per element)."""
        return self.mesh.n

    def block(self, lo, hi):
        """Complex block for unknown points lo..hi−1 against all unknowns: shape (2(hi−lo), 2n).

        Row index 2p + α, column index 2j + β (unknowns interleaved per point).
        """
        out = np.empty((hi - lo, 2, self.n, 2), dtype=complex)
        for c0 in range(lo, hi, self.row_chunk):
            c1 = min(hi, c0 + self.row_chunk)
            self._rows(np.arange(c0, c1), out[c0 - lo:c1 - lo])
        return out.reshape(2 * (hi - lo), 2 * self.n)

    def _sign(self, s):
        return meshmod.IMAGE_SIGNS[s] if self.mesh.quarter else np.ones(2)

    def _rows(self, rows, out):
        """H for collocation rows (P,) against the solved elements into out (P, 2, N, 2) (row point, α, column, β)."""
        x = self.mesh.centroids[rows]
        total = np.zeros((len(rows), self.mesh.n, 2, 2), dtype=complex)
        total += self._static_rows(rows, x)
        if self.k2a > 0:
            for s, cols in enumerate(self.columns):
                total += self._dynamic(rows, x, cols, own=(s == 0)) * self._sign(s)[None, None, None, :]
        np.negative(total.transpose(0, 2, 1, 3), out=out)

    def _static_rows(self, rows, x):
        """Σ over images of the static integrals for the rows (P, N, 2, 2), real; from the cache if there."""
        key = (int(rows[0]), int(rows[-1]) + 1)
        if self.static_cache is not None and key in self.static_cache:
            return self.static_cache[key]
        f = sum(self._static(x, cols, s) * self._sign(s)[None, None, None, :] for s, cols in enumerate(self.columns))
        if self.static_cache is not None:
            self.static_cache[key] = f
        return f

    def _static(self, x, cols, s):
        """∫ F_static over the columns (image s): (1/4π)[A0 S δ + B0 M] with (A0, B0) = kernels.static_coefficients."""
        S, M11, M12, M22 = singular.static_integrals(x, cols.verts)
        A0, B0 = kernels.static_coefficients(self.nu)
        f = np.empty(S.shape + (2, 2))
        f[..., 0, 0] = (A0 * S + B0 * M11) / (4 * np.pi)
        f[..., 1, 1] = (A0 * S + B0 * M22) / (4 * np.pi)
        f[..., 0, 1] = f[..., 1, 0] = B0 * M12 / (4 * np.pi)
        return f

    def _table(self):
        """(dA, dB)(k2·r) for every separation on the crack (kernels.CoefficientTable), built on first use;
        the √-weighted families' element rules and rays use it too (bem.weighted_operator)."""
        if self._coefficient_table is None:
            r_max = 2.0 * np.sqrt(1.0 + self.mesh.aspect ** 2) + 1.0
            self._coefficient_table = kernels.CoefficientTable(self.k2a, self.gamma, r_max, method=self.kernel,
                                                               n_terms=self.n_terms)
        return self._coefficient_table

    def _dynamic(self, rows, x, cols, own):
        """∫ ΔF over every column element for the rows x (P, 2): (P, E, 2, 2), by the compiled rule sums
        (bem.compiled.dynamic_rule_sums): the centroid rule on far pairs, the fan rule on near ones, the
        polar rule on the own element."""
        from . import compiled          # numba: loaded only by dynamic runs
        table = self._table()
        dist = np.linalg.norm(cols.centroids[None, :, :] - x[:, None, :], axis=2)
        near = dist < self.near_factor * cols.diam[None, :]
        rule = np.zeros(near.shape, dtype=np.int8)          # 0 far, 1 near, 2 own
        rule[near] = 1
        if own:
            rule[np.arange(len(rows)), rows] = 2
        out = np.empty((len(rows), cols.areas.shape[0], 1, 3), dtype=complex)
        # the own element's polar rule is indexed by element like the others (one point per element)
        own_rule = (self.self_pts, self.self_w) if own else (None, None)
        for kind, (pts, wts) in enumerate(((cols.centroids[:, None, :], cols.areas[:, None]),
                                           (cols.near_pts, cols.near_w), own_rule)):
            p, e = np.nonzero(rule == kind)
            if len(p):
                compiled.dynamic_rule_sums(x, p, e, pts, wts[..., None], table.k2, kernels.TABLE_STEP,
                                           table.table, out)
        d11, d12, d22 = out[:, :, 0, 0], out[:, :, 0, 1], out[:, :, 0, 2]
        f = np.empty(d11.shape + (2, 2), dtype=complex)
        f[..., 0, 0], f[..., 0, 1], f[..., 1, 0], f[..., 1, 1] = d11, d12, d12, d22
        return f

    def points_per_wavelength(self):
        """Elements per shear wavelength at this frequency (bem.mesh.Mesh.points_per_wavelength)."""
        return self.mesh.points_per_wavelength(self.k2a)

    def impedance(self):
        """High-frequency limit of the operator, H → (μω/(2c2)) ∂/∂(ωt) = i k2a/2 per unit Δu (units μ/a):
        each face radiates a plane S-wave, traction μ/c2 · u̇ with u = ±Δu/2 (checked against H
        applied to a uniform slip: i·k2a/2 plus edge diffraction)."""
        return 0.5j * self.k2a

    def load(self, tau=1.0):
        """Right-hand side for a uniform face traction τ along x1 (units of μ): (2N,), p1 = τ, p2 = 0."""
        rhs = np.zeros((self.mesh.n, 2), dtype=complex)
        rhs[:, 0] = tau
        return rhs.reshape(-1)
