"""Boundary-element numerics: material, kernels, singular integrals, mesh and the operator.

The seam to the rest: `Operator.block(lo, hi)` gives the complex numpy rows of the influence
matrix for row elements lo..hi−1; nothing here knows PETSc or MPI.
"""
