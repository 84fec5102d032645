# Elliptical crack a/b = 2 under a normally incident SV wave (shear along the major axis x1),
# no contact: the seed's Figs 5-6, curve 1, at one frequency. Material of the seed's §4.
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 0.5}
load: {k2a: 1.0, tau: 1.0}
contact: null
mesh: {n_front: 256, band_rings: 4, front_ratio: 1.0}
solver: {symmetry: quarter, sif_method: tip, sif_rows: 4}
petsc_options: ""
output: {path: results/ellipse_a2.h5}
