"""Fields of one √-weighted mesh evaluated at the points of another (a mesh per harmonic: a lifted harmonic
solved on a finer mesh F while the friction law lives on the run's mesh C).

For target points x and the source mesh's nodal basis L_j of element e(x), the element holding x:
  traction (no edge factor): t(x) = Σ_j L_j(x) t_j                       (traction_matrix);
  slip (Δu = w·φ, bem.weighted_operator): Δu(x) = w(x) Σ_j L_j(x) Δu_j / w(y_j)   (slip_matrix);
  and back: the nodal slip that fits given values at a finer mesh's points best (slip_fit_matrix).
Both reproduce the fields of the source space exactly (a polynomial of the basis's degree, times w for
the slip); on the source's own points both matrices are the identity to rounding. They act on each
component of a point's 2-vector alike, so the full operators are M ⊗ I₂ (expand). Quadrant meshes
only: the symmetric images carry the same fields mirrored, on both meshes alike.
"""
import numpy as np

from .rays import weight

# Target points per chunk of the point-in-polygon test: bounds its (points × elements × vertices) arrays.
LOCATE_CHUNK = 256
# slip_fit_matrix's check that the fit reproduces the mesh's slip space: S⁺S = I to rounding (a least-squares
# solve of entries O(1); measured ≤ 1e-13 on the lifted meshes), far above it when an element holds too few points.
FIT_TOL = 1e-8


def locate(points, verts, centroids):
    """The element (N,) holding each point (P, 2) of the polygons verts (N, V, 2) (crossing number; the
    last vertex repeats as padding, a zero-length edge). A point in no polygon (between a curved front
    element's chord and its arc) takes the element of the nearest centroid."""
    a, b = verts, np.roll(verts, -1, axis=1)
    out = np.empty(len(points), dtype=int)
    for lo in range(0, len(points), LOCATE_CHUNK):
        x = points[lo:lo + LOCATE_CHUNK, None, None, :]
        straddles = (a[None, ..., 1] > x[..., 1]) != (b[None, ..., 1] > x[..., 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = a[None, ..., 0] + (x[..., 1] - a[None, ..., 1]) * (b[None, ..., 0] - a[None, ..., 0]) \
                / (b[None, ..., 1] - a[None, ..., 1])
        inside = np.sum(straddles & (x[..., 0] < cross), axis=2) % 2 == 1          # (chunk, N)
        nearest = np.argmin(np.sum((points[lo:lo + LOCATE_CHUNK, None] - centroids[None]) ** 2, axis=2), axis=1)
        out[lo:lo + LOCATE_CHUNK] = np.where(inside.any(axis=1), np.argmax(inside, axis=1), nearest)
    return out


def _basis_rows(points, mesh, basis):
    """(element of each point, L_j of that element at the point (P, M))."""
    elem = locate(points, mesh.verts, mesh.centroids)
    return elem, basis.values(points[:, None, :], elem)[:, 0]


def traction_matrix(points, mesh, basis):
    """(P, N·M): the source nodal values of a traction component → its interpolant at the points."""
    elem, values = _basis_rows(points, mesh, basis)
    out = np.zeros((len(points), mesh.n * basis.m))
    out[np.arange(len(points))[:, None], elem[:, None] * basis.m + np.arange(basis.m)] = values
    return out


def slip_matrix(points, mesh, basis):
    """(P, N·M): the source nodal values of a slip component Δu_j → w(x) Σ_j L_j(x) Δu_j / w(y_j)."""
    elem, values = _basis_rows(points, mesh, basis)
    w_nodes = weight(basis.points[elem], mesh.aspect)                  # (P, M)
    out = np.zeros((len(points), mesh.n * basis.m))
    out[np.arange(len(points))[:, None], elem[:, None] * basis.m + np.arange(basis.m)] = \
        weight(points, mesh.aspect)[:, None] * values / w_nodes
    return out


def slip_fit_matrix(points, mesh, basis):
    """(N·M, P): a slip component given at the points (P ≥ N·M, those of a finer mesh) → the nodal values of
    `mesh`'s slip space that fit it in least squares, S⁺ with S = slip_matrix(points, mesh, basis). It
    reproduces that space exactly (S⁺S = I: ValueError when the points cannot tell its functions apart). A
    lifted harmonic (solvers.lifted) brings its slip back this way rather than by sampling it at the run's
    points: R H_F⁻¹ P is then F's operator seen through the run's slip space, and the spectral radius of its
    Douglas–Rachford reflection stays within the assembled harmonics' (0.93–1.04 against 1.03–1.16), where the
    samples' reached 1.25–1.78 and slowed or stalled the loop (docs/performance.md, "Lifted harmonics")."""
    s = slip_matrix(points, mesh, basis)
    fit = np.linalg.pinv(s)
    if np.max(np.abs(fit @ s - np.eye(s.shape[1]))) > FIT_TOL:
        raise ValueError(f"slip_fit_matrix: {len(points)} points do not determine the {s.shape[1]} slip "
                         "functions of the mesh (too few in some element)")
    return fit


def expand(m):
    """M ⊗ I₂: the matrix acting on both components of each point (unknown 2p + α, as the solver orders them)."""
    return np.kron(m, np.eye(2))
