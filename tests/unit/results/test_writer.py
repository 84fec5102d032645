"""bie_mpi.results.writer: the HDF5 layout written by write() read back, the atomic rename (nothing
under the final name but a whole file, no temporary left), check_writable's one-line reasons, and
stale_temporaries (a dead run's temporary only)."""
import os
import signal
import stat
import subprocess
import sys

import h5py
import numpy as np
import pytest

from bie_mpi.results import layout
from bie_mpi.results import writer as output
from bie_mpi.runtime import signals

# Stored and read back through HDF5 unchanged: the comparisons below are exact (no tolerance).
ATTRS = {"bie_mpi_version": "0.1.0", "case": "material: {E: 200.0e9}\n", "mpi_size": 2, "tau": 1.5}
GROUPS = {
    "mesh": ({"centroids": np.arange(12.0).reshape(6, 2), "areas": np.linspace(0.1, 0.6, 6)}, {"quarter": True}),
    "solution": ({"du": (np.arange(12.0) + 1j * np.arange(12.0)[::-1]).reshape(6, 2)}, {"k2a": 1.5}),
    "sif": ({"beta_deg": [10.0, 45.0, 80.0], "KII": np.array([1 + 2j, 3 - 1j, 0.5j])},
            {"KII_max_over_static_beta0": 1.125, "method": "tip"}),
    "timing": ({}, {"total": 0.25}),
}


def _temporaries(folder):
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name)


def _dead_pid():
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    return dead.pid


def test_write_layout_round_trip(tmp_path):
    """Root attrs, one group per entry, its datasets (values, shapes, dtypes) and its attrs, as given;
    besides them only the dimension scales of results.layout (tests/unit/results/test_file_layout.py)."""
    path = tmp_path / "r.h5"
    output.write(str(path), ATTRS, GROUPS)
    with h5py.File(path, "r") as f:
        assert dict(f.attrs) == ATTRS
        assert set(f) == set(GROUPS)
        for name, (data, attrs) in GROUPS.items():
            assert set(f[name]) - set(data) <= set(layout.GENERATED), name
            assert set(f[name]) >= set(data), name
            for key, value in data.items():
                got = f[name][key][()]
                want = np.asarray(value)
                assert got.shape == want.shape and got.dtype == want.dtype, (name, key)
                np.testing.assert_array_equal(got, want)
            assert dict(f[name].attrs) == attrs, name
    assert _temporaries(tmp_path) == []


def test_write_replaces_an_old_file_whole(tmp_path):
    """With a file already under the final name, write() swaps the new one in by rename: afterwards the
    new content is there and no temporary is left."""
    path = tmp_path / "r.h5"
    path.write_bytes(b"an earlier result")
    output.write(str(path), {"x": 1}, {"g": ({"d": [1, 2, 3]}, {})})
    with h5py.File(path, "r") as f:
        assert f.attrs["x"] == 1 and list(f["g/d"][()]) == [1, 2, 3]
    assert _temporaries(tmp_path) == []


def test_output_write_leaves_nothing_on_interrupt(tmp_path, monkeypatch):
    """signals.Interrupted raised while writing: no file under the final name, no temporary."""
    path = tmp_path / "r.h5"

    def boom(*a, **k):
        raise signals.Interrupted(signal.SIGTERM)
    monkeypatch.setattr(h5py.Group, "create_dataset", boom)
    with pytest.raises(signals.Interrupted):
        output.write(str(path), {"x": 1}, {"g": ({"d": [1, 2]}, {})})
    assert not path.exists() and not list(tmp_path.iterdir())


def test_exception_inside_write_keeps_the_old_file(tmp_path):
    """An error half-way (a value HDF5 cannot store) leaves the earlier file under the final name as it
    was, and no temporary."""
    path = tmp_path / "r.h5"
    path.write_bytes(b"an earlier result")
    with pytest.raises(TypeError):
        output.write(str(path), {"x": 1}, {"g": ({"ok": [1.0], "bad": np.array([object()])}, {})})
    assert path.read_bytes() == b"an earlier result"
    assert _temporaries(tmp_path) == []


def test_check_writable_probe(tmp_path):
    assert output.check_writable(str(tmp_path / "x.h5"), False) is None
    assert not list(tmp_path.iterdir())  # the probe is gone
    assert "is a folder" in output.check_writable(str(tmp_path), True)
    assert "not a usable file name" in output.check_writable("a\x00b.h5", False)


def test_check_writable_messages(tmp_path):
    """One line each, naming output.path and what is wrong with it."""
    existing = tmp_path / "old.h5"
    existing.write_bytes(b"x")
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    msgs = {
        "folder": output.check_writable(str(tmp_path), False),
        "exists": output.check_writable(str(existing), False),
        "parent is a file": output.check_writable(str(blocker / "out.h5"), False),
        "unwritable": output.check_writable("/proc/bie_mpi_out.h5", False),
    }
    assert msgs["folder"] == f"output.path = {str(tmp_path)!r}: is a folder"
    assert msgs["exists"] == f"output.path = {str(existing)!r}: exists; pass --overwrite to replace it"
    assert msgs["parent is a file"].startswith(f"output.path = {str(blocker / 'out.h5')!r}: cannot create folder")
    # /proc: not writable by its mode bits for a user; root passes os.access, and the probe file fails
    assert msgs["unwritable"].startswith("output.path = '/proc/bie_mpi_out.h5': ")
    assert ("folder '/proc' is not writable" in msgs["unwritable"]
            or "cannot write in folder '/proc'" in msgs["unwritable"]), msgs["unwritable"]
    for name, msg in msgs.items():
        assert "\n" not in msg, name
    assert output.check_writable(str(existing), True) is None            # --overwrite: fine
    assert existing.read_bytes() == b"x" and _temporaries(tmp_path) == []  # nothing touched, probe gone


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder anyway")
def test_check_writable_read_only_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        msg = output.check_writable(str(folder / "x.h5"), False)
    finally:
        folder.chmod(stat.S_IRWXU)
    assert msg == f"output.path = {str(folder / 'x.h5')!r}: folder {str(folder)!r} is not writable"


def test_stale_temporary_listed_only_for_dead_pids(tmp_path):
    path = tmp_path / "r.h5"
    dead = _dead_pid()
    (tmp_path / f"r.h5.tmp-{dead}").write_text("x")
    (tmp_path / f"r.h5.tmp-{os.getpid()}").write_text("x")   # alive: must be kept
    stale = output.stale_temporaries(str(path))
    assert stale == [str(tmp_path / f"r.h5.tmp-{dead}")]


def test_stale_temporaries_ignore_other_names(tmp_path):
    """Only `path`.tmp-<digits> of this very path: another output's temporary, a non-numeric suffix and
    the result itself are not listed; a missing folder lists nothing."""
    dead = _dead_pid()
    for name in (f"other.h5.tmp-{dead}", "r.h5.tmp-abc", f"r.h5.tmp-{dead}x", "r.h5"):
        (tmp_path / name).write_text("x")
    assert output.stale_temporaries(str(tmp_path / "r.h5")) == []
    assert output.stale_temporaries(str(tmp_path / "nowhere" / "r.h5")) == []
