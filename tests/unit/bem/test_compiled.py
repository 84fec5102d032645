"""bie_mpi.bem.compiled: the compiled loops equal the same sums written with NumPy on the kernels of
bem.kernels and the basis of bem.basis (independent of the loops' own arithmetic)."""
import numpy as np

from bie_mpi.bem import compiled, kernels, mesh as meshmod, rays
from bie_mpi.bem.basis import Basis

NU = 0.25
# Same sums, other order of the additions: rounding (measured 2e-16 relative to the largest entry).
SUM_TOL = 1e-13
# The cubic table against the hybrid series/closed form (kernels.TABLE_STEP): measured 7e-14 of the largest sum.
TABLE_TOL = 1e-11
# (dA, dB) from the table against dynamic_coefficients over k2·r ∈ [0, 18]: measured 2.5e-14 relative to
# their largest value.
COEFFICIENT_TOL = 1e-12


def _pairs(seed=3, P=5, E=7, Q=9, M=6):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.5, 0.5, (P, 2))
    pts = rng.uniform(0.6, 1.2, (E, Q, 2)) * rng.choice([-1.0, 1.0], (E, 1, 2))
    wts = rng.normal(size=(E, Q, M))
    p, e = np.indices((P, E)).reshape(2, -1)
    return x, pts, wts, p, e


def _numpy_sums(x, pts, wts, comps):
    r = pts[None] - x[:, None, None, :]
    return np.stack([np.einsum("peq,eqj->pej", c, wts) for c in comps(r[..., 0], r[..., 1])], axis=-1)


def test_static_rule_sums_equal_numpy():
    x, pts, wts, p, e = _pairs()
    A0, B0 = kernels.static_coefficients(NU)
    out = np.full((len(x), pts.shape[0], wts.shape[2], 3), np.nan)
    compiled.static_rule_sums(x, p, e, pts, wts, A0, B0, out)
    want = _numpy_sums(x, pts, wts, lambda r1, r2: kernels.static_kernel(r1, r2, 1.0, NU))
    assert np.abs(out - want).max() <= SUM_TOL * np.abs(want).max()


def test_dynamic_rule_sums_equal_the_hybrid_kernel():
    x, pts, wts, p, e = _pairs(seed=4)
    k2, gamma = 4.0, kernels.wave_ratio(NU)
    table = kernels.CoefficientTable(k2, gamma, 4.0)
    out = np.full((len(x), pts.shape[0], wts.shape[2], 3), np.nan, dtype=complex)
    compiled.dynamic_rule_sums(x, p, e, pts, wts, k2, kernels.TABLE_STEP, table.table, out)
    want = _numpy_sums(x, pts, wts, lambda r1, r2: kernels.dynamic_remainder(r1, r2, k2, gamma, 1.0))
    assert np.abs(out - want).max() <= TABLE_TOL * np.abs(want).max()


def test_table_coefficients_from_zero_to_the_end():
    k2, gamma = 6.0, kernels.wave_ratio(NU)
    table = kernels.CoefficientTable(k2, gamma, 3.0)
    r = np.linspace(0.0, 3.0, 4001)
    got, want = table(r), kernels.dynamic_coefficients(k2 * r, gamma)
    for g, w in zip(got, want):
        assert np.abs(g - w).max() <= COEFFICIENT_TOL * np.abs(w).max()


def test_ray_sums_equal_numpy_with_the_basis():
    """The finite part of one element seen from one of its collocation points and from a neighbour:
    ray_sums (monomials along the rays, mapped once per pair) against Σ W_t L(x + rê)(iso δ + aniso êê)
    with L from Basis.values at r = 0, R/2, R (the exact quadratic through them)."""
    aspect = 0.5
    q = meshmod.build_quarter(aspect, 48, 1, 1.0, 0.0)
    basis, edges = Basis(q, 2), rays.Edges(q.verts, aspect)
    e = int(np.nonzero(q.ring == 0)[0][-2])
    for image in (0, 1, 3):
        x = np.array([basis.points[e, 3], q.centroids[e - 1]]) * np.array(meshmod.MIRRORS[image])
        elems = np.array([e, e])
        mirrored = rays.Edges(meshmod.mirror(q.verts, image), aspect)
        ray = rays.Rays(mirrored if image else edges, x, elems, 12, 1)
        rng = np.random.default_rng(image)
        iso, aniso = rng.normal(size=(2, 3) + ray.R.shape)
        got = compiled.ray_sums(ray.Wt, np.ascontiguousarray(ray.e), iso, aniso, *basis.lines(ray.x, ray.e, elems, image))
        L = [basis.values(ray.x[:, None, None, :] + c * ray.R[..., None] * ray.e, elems, image) for c in (0.0, 0.5, 1.0)]
        R = ray.R[..., None]
        P = (L[0], (4 * L[1] - 3 * L[0] - L[2]) / R, 2 * (L[2] - 2 * L[1] + L[0]) / R ** 2)
        s_iso = sum(Pk * (ray.Wt * m)[..., None] for Pk, m in zip(P, iso))
        s_aniso = sum(Pk * (ray.Wt * m)[..., None] for Pk, m in zip(P, aniso))
        ee = np.stack([ray.e[..., 0] ** 2, ray.e[..., 0] * ray.e[..., 1], ray.e[..., 1] ** 2], axis=-1)
        want = np.einsum("kvtm,kvtc->kmc", s_aniso, ee)
        want[..., 0] += s_iso.sum(axis=(1, 2))
        want[..., 2] += s_iso.sum(axis=(1, 2))
        want /= 4 * np.pi
        assert np.abs(got - want).max() <= 1e-11 * np.abs(want).max()


def test_subtract_image_is_the_scaled_signed_tensor():
    """out −= scale · sign_β · (F11, F12; F12, F22) in the (point, α, unknown, β) layout of Operator.block."""
    rng = np.random.default_rng(5)
    P, E, M = 4, 3, 6
    f = rng.normal(size=(P, E, M, 3)) + 1j * rng.normal(size=(P, E, M, 3))
    scale = rng.uniform(1.0, 3.0, (E, M))
    start = rng.normal(size=(P, 2, E * M, 2)) + 0j
    for signs in ((1.0, 1.0), (-1.0, 1.0), (1.0, -1.0)):
        out = start.copy()
        compiled.subtract_image(out, f, scale, *signs)
        g = (f * scale[None, :, :, None]).reshape(P, E * M, 3)
        tensor = np.stack([np.stack([g[..., 0], g[..., 1]], -1), np.stack([g[..., 1], g[..., 2]], -1)], -2)  # (P, n, α, β)
        want = start - (tensor * np.array(signs)).transpose(0, 2, 1, 3)
        assert np.abs(out - want).max() <= SUM_TOL * np.abs(want).max()
