"""HDF5 writer (rank 0): results, mesh and provenance, written to a temporary name and renamed,
so a file under the final name is always complete.

Layout (every dataset's dims, units and description: results.layout, applied here): root attrs
bie_mpi_version, case (resolved YAML), petsc_version, scalar_type, mpi_size; /mesh/centroids (N, 2)
[m], /mesh/areas (N,) [m²]; /solution/du (N, 2) complex Δu amplitude [m]; /sif/beta_deg (M,),
/sif/KII, /sif/KIII (M,) complex amplitudes [Pa √m], /sif/KII_over_static, /sif/KIII_over_static (M,)
= max over the period |K| / |K_static| (NaN where K_static = 0) with attrs KII_max_over_static_beta0,
KIII_max_over_static_beta90; /timing attrs (seconds).
Contact runs instead of /solution/du: /solution/du_hat (K, N, 2) and orders (K,), attr g_over_tau;
/time/t, /time/theta (Nt,), /time/slip, /time/traction (Nt, N, 2) [m, Pa],
/time/slip_over_static_centre; /sif/KII_hat (K, M), /sif/KII_t, /sif/KIII_t (Nt, M), with orders and
theta; /convergence (dataset history; attrs iterations, converged, residual, tol); /energy attrs.

Each dataset of the layout carries attrs `units` and `description`, and HDF5 dimension scales in its
own group name its axes (beta, element, component, order, time, iteration; k2a in a merged sweep
curve), so `xarray.open_dataset(path, group="sif", engine="h5netcdf")` gives labelled arrays: a
dimension is a netCDF "dimension but not variable" scale (`component` holds the labels x1, x2; k2a is
the curve's own dataset), and a dataset's coordinates along it (beta_deg, orders, theta, t) are named
in its `coordinates` attribute. A dataset outside the layout, or whose shape does not fit it, is
stored as given, without dimension scales; data named like a dimension scale (a file read back by
results.result.Result.from_file) is not stored twice: the scale is made again from the layout.
"""
import io
import itertools
import os

import h5py
import numpy as np

from . import layout

# What netCDF4 writes as the NAME of a dimension scale that is not a variable (h5netcdf, netCDF-C).
NOT_A_VARIABLE = b"This is a netCDF dimension but not a netCDF variable."


class OutputError(RuntimeError):
    """The output file could not be written (a full disk, a vanished folder); str() is one line."""


def check_writable(path, overwrite):
    """One-line reason why `path` cannot be the output, or None.

    Besides the folder's permission bits, a probe file is created and removed next to `path` (the
    way write() will), which catches read-only mounts, names too long, and root on NFS alike."""
    if "\x00" in path:
        return f"output.path = {path!r}: not a usable file name (embedded NUL byte)"
    try:
        if os.path.isdir(path):
            return f"output.path = {path!r}: is a folder"
        if os.path.exists(path) and not overwrite:
            return f"output.path = {path!r}: exists; pass --overwrite to replace it"
        folder = os.path.dirname(os.path.abspath(path))
    except ValueError as exc:  # e.g. an embedded NUL byte
        return f"output.path = {path!r}: not a usable file name ({exc})"
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        return f"output.path = {path!r}: cannot create folder {folder!r} ({exc.strerror})"
    if not os.access(folder, os.W_OK):
        return f"output.path = {path!r}: folder {folder!r} is not writable"
    probe = f"{path}.tmp-{os.getpid()}"
    try:
        with open(probe, "wb"):
            pass
    except OSError as exc:
        return f"output.path = {path!r}: cannot write in folder {folder!r} ({exc.strerror})"
    finally:
        try:
            os.remove(probe)
        except OSError:
            pass
    return None


def claim(path):
    """Claim `path` for this process: `path`.lock made exclusively with our PID. One-line reason when
    another live process holds it (two runs writing one file: one result would be lost), else None;
    a lock left by a dead process is taken over."""
    lock = f"{path}.lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                with open(lock) as fh:
                    pid = int(fh.read().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid > 0 and pid != os.getpid() and _alive(pid):
                return f"output.path = {path!r}: another run (PID {pid}) is writing it; wait for it or choose another path"
            try:
                os.remove(lock)
            except FileNotFoundError:
                pass
            continue
        except OSError as exc:
            return f"output.path = {path!r}: cannot create {lock!r} ({exc.strerror})"
        with os.fdopen(fd, "w") as fh:
            fh.write(str(os.getpid()))
        return None
    return f"output.path = {path!r}: cannot claim it ({lock!r} keeps reappearing)"


def release(path):
    """Remove `path`.lock if this process holds it."""
    lock = f"{path}.lock"
    try:
        with open(lock) as fh:
            mine = fh.read().strip() == str(os.getpid())
        if mine:
            os.remove(lock)
    except OSError:
        pass


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def stale_temporaries(path):
    """Temporary files `path`.tmp-PID left by runs that were killed (SIGKILL: no clean-up) and whose
    process is gone; a live PID's file is never listed (another run may be writing it)."""
    folder = os.path.dirname(os.path.abspath(path))
    prefix = os.path.basename(path) + ".tmp-"
    out = []
    try:
        names = os.listdir(folder)
    except OSError:
        return out
    for name in names:
        if not name.startswith(prefix) or not name[len(prefix):].isdigit():
            continue
        try:
            os.kill(int(name[len(prefix):]), 0)
        except ProcessLookupError:
            out.append(os.path.join(folder, name))
        except (PermissionError, OverflowError):
            pass
    return out


def write(path, attrs, groups):
    """Write root `attrs` and `groups` {name: (datasets dict, attrs dict)}; atomic rename at the end.

    The file is built in memory by HDF5 and written to a temporary name by plain file I/O, then
    renamed: a full disk or an I/O error is one OutputError (HDF5 writing straight to a full disk left
    a file that looked complete, tracebacks from freed objects and a crash at exit). On any exception
    (including runtime.signals.Interrupted after SIGTERM) the temporary file is removed, so only a
    complete file ever appears under `path`."""
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        for k, v in attrs.items():
            f.attrs[k] = v
        dim_ids = itertools.count()
        for name, (data, gattrs) in groups.items():
            g = f.create_group(name)
            dsets = {k: g.create_dataset(k, data=np.asarray(v)) for k, v in data.items() if k not in layout.GENERATED}
            for k, v in gattrs.items():
                g.attrs[k] = v
            describe(g, dsets, gattrs, dim_ids)
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "wb") as fh:
            fh.write(buf.getbuffer())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"output {path!r}: cannot be written ({exc.strerror or type(exc).__name__}); "
                          f"no output written") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def describe(g, dsets, gattrs, dim_ids):
    """Attrs units and description (results.layout) on the datasets `dsets` {name: h5py dataset} of
    group `g`, and a dimension scale per named dimension attached to them; `dim_ids` numbers the
    scales across the file (_Netcdf4Dimid). Dimension-only names given as data were dropped (they are
    made here again: a file read back and written again keeps its layout)."""
    sizes, labelled = {}, {}
    for k, d in dsets.items():
        e = layout.entry(k, gattrs)
        if e is None:
            continue
        d.attrs["units"], d.attrs["description"] = e.units, e.description
        fits = len(e.dims) == d.ndim and all(sizes.get(n, s) == s for n, s in zip(e.dims, d.shape))
        if fits:
            sizes.update(zip(e.dims, d.shape))
            labelled[k] = e.dims
    scales = {n: _scale(g, n, size, dsets, next(dim_ids)) for n, size in sizes.items()}
    for k, dims in labelled.items():
        for axis, n in enumerate(dims):
            if dsets[k] != scales[n]:
                dsets[k].dims[axis].attach_scale(scales[n])
        coords = layout.coordinates(k, dsets)
        if coords:
            dsets[k].attrs["coordinates"] = " ".join(coords)


def _scale(g, name, size, dsets, dim_id):
    """The dimension scale `name` (length `size`) of group `g`: its own dataset when the group holds one
    of that name, else a string coordinate of the dimension's labels, else a dimension-only scale."""
    labels = layout.DIMS[name].labels
    if name in dsets:
        scale = dsets[name]
        scale.make_scale(name)
    elif labels is not None and len(labels) == size:
        scale = g.create_dataset(name, data=np.array(labels, dtype=object), dtype=h5py.string_dtype())
        scale.make_scale(name)
    else:
        scale = g.create_dataset(name, shape=(size,), dtype=">f4")   # no data stored: netCDF's own form
        scale.make_scale(NOT_A_VARIABLE + b"%10d" % size)
    if name not in dsets:
        scale.attrs["units"], scale.attrs["description"] = layout.dimension(name)
    scale.attrs["_Netcdf4Dimid"] = np.int32(dim_id)
    return scale
