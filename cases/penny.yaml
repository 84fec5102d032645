# Penny-shaped crack (a = b) under a normally incident SV wave, no contact: the seed's Figs 3-4,
# curve 1, at one frequency. Material of the seed's §4. Lengths in m, stresses in Pa.
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 1.0}
load: {k2a: 1.0, tau: 1.0}        # k2a = shear wave number x a (0 = static); tau = face traction amplitude
contact: null                     # no contact interaction of the faces
mesh: {n_front: 256, band_rings: 4, front_ratio: 1.0}
solver: {symmetry: quarter, sif_method: tip, sif_rows: 4}
petsc_options: ""
output: {path: results/penny.h5}
