"""Which harmonics of a contact run take the local closure instead of an assembled system (no PETSc here:
the memory estimate and the sweep runner use it too)."""


def closed_orders(ppw, k2a, orders, min_ppw, closure_from, edge_ks):
    """The orders on the closure: ppw(k·k2a) < min_ppw elements per shear wavelength (ppw: the mesh's
    bem.mesh.Mesh.points_per_wavelength, or the same from its h in config.validate), or
    (closure_from > 0) k >= closure_from with k·k2a >= edge_ks, where the edge closure serves
    (contact.min_ppw, contact.closure_from, config.schema.EDGE_KS)."""
    return [int(k) for k in orders if ppw(k * k2a) < min_ppw
            or (closure_from and k >= closure_from and k * k2a >= edge_ks)]
