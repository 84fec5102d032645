"""What the figure scripts share: the one-line input error and opening a result file."""
import os


class InputError(Exception):
    """A file a figure cannot be drawn from; str() is the one-line message."""


def open_h5(path):
    """The HDF5 file at `path`, open for reading, or InputError naming why not."""
    import h5py
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    try:
        return h5py.File(path, "r")
    except OSError:
        raise InputError(f"{path}: not an HDF5 file") from None
