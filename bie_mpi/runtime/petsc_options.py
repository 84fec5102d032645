"""PETSc options that nothing queried (misspelled, or for an object this run does not create),
read with PetscOptionsLeftGet from the loaded libpetsc (petsc4py 3.18 does not wrap it)."""
import ctypes

import numpy as np


def _libpetsc():
    with open("/proc/self/maps") as fh:
        for line in fh:
            path = line.split()[-1]
            if "/libpetsc" in path and ".so" in path:
                return ctypes.CDLL(path)
    return None


def unused_petsc_options():
    """[(name, value or None)] PETSc options never queried in this process; None if it cannot tell."""
    try:
        from petsc4py import PETSc
        lib = _libpetsc()
        if lib is None:
            return None
        int_t = ctypes.c_int64 if np.dtype(PETSc.IntType).itemsize == 8 else ctypes.c_int32
        n = int_t()
        names, values = ctypes.POINTER(ctypes.c_char_p)(), ctypes.POINTER(ctypes.c_char_p)()
        args = (None, ctypes.byref(n), ctypes.byref(names), ctypes.byref(values))
        for f in (lib.PetscOptionsLeftGet, lib.PetscOptionsLeftRestore):
            f.argtypes = [ctypes.c_void_p] * 4
            f.restype = ctypes.c_int
        if lib.PetscOptionsLeftGet(*args):
            return None
        left = [(names[i].decode(), None if values[i] is None else values[i].decode()) for i in range(n.value)]
        lib.PetscOptionsLeftRestore(*args)
        return left
    except (OSError, AttributeError, ImportError, ValueError):
        return None


def unused_options_message(left):
    """One line naming the unused options, or None."""
    if not left:
        return None
    words = ", ".join(f"-{k}" + ("" if v is None else f" {v}") for k, v in left)
    return (f"WARNING: PETSc options not used (misspelled, or for something this run does not create): "
            f"{words}")
