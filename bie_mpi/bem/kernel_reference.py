"""An independent reference for the dynamic kernel coefficients: the closed form in mpmath.

    dA = A − 2γ², dB = B − 3(1 − 2γ²),  z2 = −i k2 r, z1 = γ z2, P(z) = z² − 3z + 3,
    Q(z) = z³ − 6z² + 15z − 15,
    A = 2e^{z2}(1 − z2) + 4/z2² (e^{z2} P(z2) − e^{z1} P(z1)),
    B = −e^{z2} P(z2) + 4/z2² (e^{z2} Q(z2) − e^{z1} Q(z1))     (bem.kernels, seed eqs. 21–23),
evaluated at `dps` digits, so the cancellation of ~4 log10(1/k2r) digits near k2r → 0 costs nothing.
Used by the kernel tests and postprocess/kernel_stability.py; needs mpmath (not the solver).
"""
# The accuracy the kernel module is held to: relative error of dA, dB w.r.t. |dA|, |dB| on
# 1e-6 ≤ k2r ≤ 40 (measured: docs/performance.md, "Kernel accuracy").
REL_TOL = 1e-10


def reference_coefficients(k2r, nu, dps=50):
    """(dA, dB) from the closed form in mpmath at dps digits (cancellation costs ~4 log10(1/k2r) digits)."""
    import mpmath as mp
    with mp.workdps(dps):
        g = mp.sqrt((1 - 2 * mp.mpf(nu)) / (2 * (1 - mp.mpf(nu))))
        z2 = -1j * mp.mpf(k2r)
        z1 = g * z2
        e2, e1 = mp.exp(z2), mp.exp(z1)
        P = lambda z: z * z - 3 * z + 3  # noqa: E731
        Q = lambda z: z ** 3 - 6 * z * z + 15 * z - 15  # noqa: E731
        A = 2 * e2 * (1 - z2) + 4 / z2 ** 2 * (e2 * P(z2) - e1 * P(z1))
        B = -e2 * P(z2) + 4 / z2 ** 2 * (e2 * Q(z2) - e1 * Q(z1))
        return complex(A - 2 * g * g), complex(B - 3 * (1 - 2 * g * g))
