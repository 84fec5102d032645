# Elliptical crack a/b = 2 under a normally incident SV wave, no contact, at a high frequency, in the
# recommended accurate no-contact setting: the SIFs of n_front 256 extrapolated (order 1 in 1/n_front)
# with those of a coarser mesh, n_front 176, read with the tip estimator on 2 rows. Measured against
# the exact static values and the project's converged reference, 0 <= k2a <= 6, a/b = 1 and 2:
# |error| <= 0.24 % (one mesh, tip 4 rows: up to 1.55 %); 5.3-7.4 s per frequency on 2 ranks
# (docs/performance.md, section 2). Material of the seed's §4. Lengths in m, stresses in Pa.
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 0.5}
load: {k2a: 5.0, tau: 1.0}
contact: null
mesh: {n_front: 256, band_rings: 4, front_ratio: 1.0, richardson_n_front: 176}
solver: {symmetry: quarter, sif_method: tip, sif_rows: 2}
petsc_options: ""
output: {path: results/ellipse_a2_richardson.h5}
