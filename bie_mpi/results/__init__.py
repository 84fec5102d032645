"""What a solve yields: SIFs along the front, the two-mesh extrapolation, the result groups and the
HDF5 writer that owns the file layout. Nothing here assembles or solves.
"""
