"""Operations: PETSc build and BLAS threads (environment, stdlib only: it runs before numpy loads),
signals, the fault-injection test hook, PETSc options nobody used, one-line error messages.
"""
