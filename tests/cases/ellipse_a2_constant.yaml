# Test copy of the first version's cases/ellipse_a2.yaml: the piecewise-constant family (mesh.element = constant),
# whose tests below check the behaviour they were written for (cases/ ships the sqrt_quadratic default).
# Elliptical crack a/b = 2 under a normally incident SV wave (shear along the major axis x1),
# no contact: the seed's Figs 5-6, curve 1, at one frequency. Material of the seed's §4.
# The first version's mesh, one mesh since its two-mesh extrapolation (mesh.richardson_n_front) was
# retired: n_front 256, the tip fit on 4 rows (sif_rows: auto). Within 0.5 % for k2a <= 3, up to
# 1.2-1.6 % at k2a 4-6 (docs/performance.md, section 2); the shipped cases/ are within 0.1 %.
material: {E: 200.0e9, nu: 0.25, rho: 7800.0}
crack: {a: 1.0, b: 0.5}
load: {k2a: 1.0, tau: 1.0}
contact: null
mesh: {element: constant, n_front: 256, band_rings: 4, front_ratio: 1.0}
solver: {symmetry: quarter, sif_method: tip, sif_rows: auto}
petsc_options: ""
output: {path: results/ellipse_a2.h5}
