"""Parallel linear algebra and the time loop: dense systems and their LU (PETSc), conditioning,
the harmonics factorised once and solved many times, and the friction projection loop.

Nothing here knows a kernel: systems are filled through a `fill(lo, hi)` callable (bem.Operator.block).
"""
