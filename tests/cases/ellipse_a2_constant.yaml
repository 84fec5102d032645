# Test copy of the first version's cases/ellipse_a2.yaml: the piecewise-constant family (mesh.element = constant),
# whose tests below check the behaviour they were written for (cases/ ships the sqrt_quadratic default).
# Elliptical crack a/b = 2 under a normally incident SV wave (shear along the major axis x1),
# no contact: the seed's Figs 5-6, curve 1, at one frequency. Material of the seed's §4.
# The default accuracy setting: the SIFs of n_front 256 extrapolated at order 1 in 1/n_front with
# those of a coarser mesh (richardson_n_front: auto = 176 without contact), read with the tip fit on
# 2 rows (sif_rows: auto). Measured against the exact static values and the project's converged
# reference for 0 <= k2a <= 6, a/b = 1 and 2: |error| <= 0.24 %, 3-7 s per frequency on 2 ranks
# (docs/performance.md, section 2). One mesh instead: --set mesh.richardson_n_front=0.
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 0.5}
load: {k2a: 1.0, tau: 1.0}
contact: null
mesh: {element: constant, n_front: 256, band_rings: 4, front_ratio: 1.0, richardson_n_front: auto}
solver: {symmetry: quarter, sif_method: tip, sif_rows: auto}
petsc_options: ""
output: {path: results/ellipse_a2.h5}
