"""Two-mesh Richardson extrapolation of the SIFs along the front (mesh.richardson_n_front).

Piecewise-constant collocation pollutes the whole solution at O(h) from the front: the discrete
crack behaves as a slightly larger one, and under a wave the SIF then carries an O(h) error that
grows with k2a (measured: docs/performance.md, "Collocation error"). With h = 1/n_front and
K(h) ≈ K∞ + C h on two meshes (fine h_f, coarse h_c),

    K∞ ≈ K_f + (K_f − K_c) h_f / (h_c − h_f),

the coarse values first carried to the fine stations by a periodic cubic spline in β (the quarter's
stations are unfolded to the whole front with K_II even about β = 0 and odd about 90°, K_III the
reverse, as the load's symmetry gives).
"""
import numpy as np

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


def front_interpolate(beta_src, k_src, beta_dst, quarter, component):
    """K (..., S_src) at the sorted stations beta_src carried to beta_dst (periodic cubic spline in β)."""
    from scipy.interpolate import CubicSpline     # here: 0.1 s of import that only two-mesh runs need
    if quarter:
        beta_src, k_src = unfold(beta_src, k_src, component)
    b = np.concatenate([beta_src, beta_src[:1] + 2 * np.pi])
    v = np.concatenate([k_src, k_src[..., :1]], axis=-1)
    spline = CubicSpline(b, v, axis=-1, bc_type="periodic")
    return spline(np.mod(beta_dst - b[0], 2 * np.pi) + b[0])


def extrapolate(k_fine, k_coarse, n_fine, n_coarse):
    """K∞ = K_f + (K_f − K_c) h_f/(h_c − h_f), h = 1/n_front (order-1 Richardson)."""
    h_f, h_c = 1.0 / n_fine, 1.0 / n_coarse
    return k_fine + (k_fine - k_coarse) * h_f / (h_c - h_f)
