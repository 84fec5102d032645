# Penny-shaped crack (a = b) under a normally incident SV wave, no contact: the seed's Figs 3-4,
# curve 1, at one frequency. Material of the seed's §4. Lengths in m, stresses in Pa.
# The default setting: Δu = w·φ with φ quadratic per element (w = √(1 − x1²/a² − x2²/b²)), front
# elements by the wavelength (auto: the coarsest of 40-64 with >= 12 per shear wavelength at k2a, else 72;
# here 40), one ring, equal front pieces, K read from φ at the front on one mesh.
# Measured against the exact static values and the independent values of ../shared/reference for
# 0 <= k2a <= 6, a/b = 1 and 2: |error| <= 0.1 % (README, "Accuracy"; docs/performance.md).
# The first version's family: --set mesh.element=constant (one mesh of 256; its two-mesh extrapolation is retired).
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 1.0}
load: {k2a: 1.0, tau: 1.0}        # k2a = shear wave number x a (0 = static); tau = face traction amplitude
contact: null                     # no contact interaction of the faces
mesh: {element: sqrt_quadratic, n_front: auto, band_rings: auto, front_grading: auto}
solver: {symmetry: quarter}
petsc_options: ""
output: {path: results/penny.h5}
